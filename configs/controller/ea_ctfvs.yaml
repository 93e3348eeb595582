description: >-
  EA-CTFVS (seed 004): detector + keypoints + depth -> one coarse move to the bottleneck, Siamese M_ei servo (Algorithm 2), then the fixed 12 cm move down.
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  refiner: checkpoints/obb_refine.pt   # the detector's second stage on the full frame (class, polarity, corners)
  polarity_check: "off"   # the refiner's polarity is trusted (two_views: the hand looks again half a turn round)
  yaw_refine: 3           # after the servo, up to 3 yaw-only turns about the pivot by the box angle against the stored box's
  yaw_source: box
  yaw_tol_deg: 0.5        # the box angle's noise; dsub_a3 jams beyond 1.2 deg
  siamese: checkpoints/siamese_ei.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
