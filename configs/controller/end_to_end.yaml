description: >-
  The seed's end-to-end baseline (Table 4): the Siamese fine servo alone from the start pose, no coarse stage.
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  refiner: checkpoints/obb_refine.pt   # the detector's second stage on the full frame (class, polarity, corners)
  siamese: checkpoints/siamese_ei.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
