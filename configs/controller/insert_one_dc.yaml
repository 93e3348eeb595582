description: >-
  Insert-One's Direct Control baseline: the demonstrated pre-insertion pose by eq. 5 once (no feedback), then
  the same windmill impedance search.
params:
  demo: demos/insert_one.json
env:
  obs_cameras: {front: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 0.2}, {preset: front, scale: 0.5}]
