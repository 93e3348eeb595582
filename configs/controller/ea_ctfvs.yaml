description: >-
  EA-CTFVS (seed 004): detector + keypoints + depth -> one coarse move to the bottleneck, Siamese M_ei servo (Algorithm 2), then the fixed 12 cm move down.
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  siamese: checkpoints/siamese_ei.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
