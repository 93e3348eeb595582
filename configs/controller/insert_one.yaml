description: >-
  Insert-One (seed 000): tracks the object with the fixed front camera, aligns it to the one-shot
  demonstration (eq. 5, then eqs. 6-8 until e_c < eps), then the windmill impedance search with drop detection.
params:
  demo: demos/insert_one.json   # python -m percept.eval.insert_one_demo task=<part> out=demos/insert_one.json
env:
  obs_cameras: {front: rgbd}
  scene:
    cameras: [{preset: d435_wrist, scale: 0.2}, {preset: front, scale: 0.5}]   # front at 320 x 320 for tracking
