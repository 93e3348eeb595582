# EA-CTFVS (seed 004) fine stage: images around each receptacle's bottleneck pose (12 cm above
# the seated pose), half with distractors; pairs (N^2 per group) are formed when loading.
# Keys and their defaults live once, in the kind's Config dataclass (percept/data/<kind>.py,
# KindConfig in percept/data/base.py); null here = that default. Override any key, e.g.
#   python generate.py dataset=pose_pairs n=2000 dataset.camera.scale=0.25 'dataset.distractors=[0,2]'
kind: pose_pairs
name: pose_pairs
parts: null
camera:
  preset: null
  scale: null          # 1.0 -> 640 x 480 (the fine stage needs the resolution)
  width: null          # null: scale x native width; set both to render another size
  height: null
appearance:            # percept/sim/randomize.py, the same as evaluation episodes
  table_texture: null  # a background material from the bank on the table
  colors: null
  lighting: null
  color_jitter: null
  distractor_colors: null
backgrounds: null      # table materials in the bank (drawn once from the seed)
depth_noise: null      # null: the camera preset's depth model
shadowsize: null       # key-light shadow map (0 = no shadows); cost: datasets/README.md
held_object: null
depth: null
distractors: null          # count when an image is in the distractor group
table_half: null         # m; larger than the insertion scenes so views rarely see past the edge
bottleneck_height: null
bottleneck_yaw_deg: null
trans_range: null                    # +- along the bottleneck E frame's x, y, z, m
rot_range_deg: null                  # +- roll (x), pitch (y), yaw (z), degrees
distractor_fraction: null
near_fraction: null       # fraction of images perturbed only within near_range (the last servo steps)
near_range: null          # +- x, y, z (m), roll, pitch, yaw (deg)
receptacle_xy: null
seg_mask: null             # also store the rendered instance mask
visibility_tol: null
