description: >-
  EA-CTFVS with the whole-image Siamese net (M_whole) in place of the OBB-masked one (seed 004, Table 3's comparison).
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  siamese: checkpoints/siamese_whole.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
