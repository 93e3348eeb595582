description: >-
  EA-CTFVS (seed 004): detector + keypoints + depth -> one coarse move to the bottleneck, Siamese M_ei servo (Algorithm 2), then the fixed 12 cm move down.
params:
  bottleneck: demos/ea_ctfvs.npz   # python -m percept.eval.ea_ctfvs_capture task=<part> out=demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  refiner: checkpoints/obb_refine.pt   # the detector's second stage on the full frame (class, polarity, corners)
  polarity_check: "off"   # the refiner's polarity is trusted (two_views: the hand looks again half a turn round)
  align_refine: 5         # after the servo: onto the taught axis, then up to 5 looks correcting the shift (refined box) and the turn (ECC)
  align_turn: ecc
  align_tol_mm: 0.1
  yaw_tol_deg: 0.05       # ends the looks with the shift (ECC turn: 0.06 deg median error at the bottleneck)
  track_box: true          # after a small move the detector looks in a 160 x 128 window round the last box (11 -> 3 ms)
  align_ecc_iterations: 30  # ECC's cap in a look (100: up to 22 ms, one turn of 12 changed by 0.09 deg)
  align_stride: 2          # a look's face plane from a quarter of the box's depth pixels
  siamese: checkpoints/siamese_ei.pt
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]   # 640 x 480: the Siamese crop needs full resolution
