description: >-
  EA-CTFVS with the whole-image Siamese net (M_whole) in place of the OBB-masked one (seed 004, Table 3's comparison).
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  refiner: checkpoints/obb_refine.pt   # the detector's second stage on the full frame (class, polarity, corners)
  polarity_check: "off"   # the refiner's polarity is trusted (two_views: the hand looks again half a turn round)
  align_refine: 5         # the same final alignment as ea_ctfvs (refined box shift, ECC turn): only the net differs
  align_turn: ecc
  align_tol_mm: 0.1
  yaw_tol_deg: 0.05
  track_box: true          # after a small move the detector looks in a 160 x 128 window round the last box (11 -> 3 ms)
  align_ecc_iterations: 30  # ECC's cap in a look (100: up to 22 ms, one turn of 12 changed by 0.09 deg)
  align_stride: 2          # a look's face plane from a quarter of the box's depth pixels
  siamese: checkpoints/siamese_whole.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
