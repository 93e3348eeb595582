# Yan et al. (seed 002) cell: component A (ring_connector's object) in our gripper, the
# eye-in-hand structured-light camera (yan_gocator, 192 x 125) 60 mm beside it along E's x,
# component B on its holder lifted 60 mm above the table. The episode starts at the camera
# alignment state of the desired-image capture (percept/eval/hybrid_vs_demo.py): A retreated
# D1 = 165 mm along E's z from the seated pose (tip 157 mm above B's face, the ring 181 mm in
# front of the camera, as the seed's 180 mm) and shifted D2 = -60 mm along E's x, so the camera
# looks straight at B. Random 6-DoF poses of A and B come from the hvs_start perturbation
# (configs/suite/hybrid_vs.yaml). The controllers never read T_BH_prior.
description: "Yan's grooved ring connector, eye-in-hand camera beside the held part, B on a holder (hybrid VS cell)."
max_sim_s: 40.0
env:
  obs_cameras: {hand: rgbd}
  approach_height: 0.157          # D1 - insertion depth: the tip above B's face at the capture pose, m
  start_offset_E: [-0.06, 0.0, 0.0, 0.0, 0.0, 0.0]   # D2 along E's x: the camera over B
  scene:
    part: ring_connector
    receptacle_pos: [0.0, 0.0, 0.06]
    cameras: [{preset: yan_gocator, scale: 0.1}]
    # 4x multisampling: each pixel integrates its area, as a real sensor's does (point-sampled
    # edges jump with the pixel grid; at 0.6 mm per pixel that alone moved the groove rotation
    # by 0.1-0.7 deg). Measured by the sweeps in benchmarks/hybrid_vs.py (mode sweep).
    offsamples: 4
