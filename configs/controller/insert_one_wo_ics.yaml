description: >-
  Insert-One without the impedance control search: the same tracking-based alignment, then a plain push down.
params:
  demo: demos/insert_one.json
env:
  obs_cameras: {front: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 0.2}, {preset: front, scale: 0.5}]
