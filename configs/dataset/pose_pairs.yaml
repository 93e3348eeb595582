# EA-CTFVS (seed 004) fine stage: images around each receptacle's bottleneck pose (12 cm above
# the seated pose), half with distractors; pairs (N^2 per group) are formed when loading.
kind: pose_pairs
name: pose_pairs
parts: [dsub_a1, dsub_a2, dsub_a3]
camera:
  preset: d435_wrist
  scale: 0.4           # -> 256 x 192
  width: null          # null: scale x native width; set both to render another size
  height: null
appearance:            # percept/sim/randomize.py, the same as evaluation episodes
  table_texture: true  # a background material from the bank on the table
  colors: true
  lighting: true
  color_jitter: 0.1
  distractor_colors: true
backgrounds: 24        # table materials in the bank (drawn once from the seed)
depth_noise: null      # null: the camera preset's depth model
shadowsize: 256        # key-light shadow map (0 = no shadows); cost: datasets/README.md
held_object: true
depth: false
distractors: [2, 8]        # count when an image is in the distractor group
table_half: [0.8, 0.6]   # m; larger than the insertion scenes so views rarely see past the edge
bottleneck_height: 0.12
bottleneck_yaw_deg: 0.0
trans_range: [0.005, 0.005, 0.010]   # +- along the bottleneck E frame's x, y, z, m
rot_range_deg: [10.0, 5.0, 5.0]      # +- roll (x), pitch (y), yaw (z), degrees
distractor_fraction: 0.5
receptacle_xy: [0.15, 0.1]
seg_mask: false            # also store the rendered instance mask
visibility_tol: 0.003
