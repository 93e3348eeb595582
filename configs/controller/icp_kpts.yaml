description: >-
  The seed's ICP w/ kpts baseline (Table 2): ICP initialised by the coarse stage's keypoint frame, then the same open-loop move and insertion.
params:
  bottleneck: demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  refiner: checkpoints/obb_refine.pt   # the detector's second stage on the full frame (class, polarity, corners)
  siamese: checkpoints/siamese_ei.pt   # unused (hashed with the cell like the other files)
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]
