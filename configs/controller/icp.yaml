description: >-
  The seed's ICP baseline (Table 2): register the receptacle template against the hand camera's depth cloud from the workspace centre, move to the registered bottleneck, insert (open loop).
params:
  bottleneck: demos/ea_ctfvs.npz
  detector: checkpoints/obb_keypoint.pt
  siamese: checkpoints/siamese_ei.pt   # unused (hashed with the cell like the other files)
env:
  obs_cameras: {hand: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 1.0}]
