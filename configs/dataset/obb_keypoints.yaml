# EA-CTFVS (seed 004) coarse stage: receptacles at random positions and yaw seen from working
# height, with distractors, random backgrounds and lighting; OBB corners + keypoints + visibility.
# Keys and their defaults live once, in the kind's Config dataclass (percept/data/<kind>.py,
# KindConfig in percept/data/base.py); null here = that default. Override any key, e.g.
#   python generate.py dataset=obb_keypoints n=2000 dataset.camera.scale=0.25 'dataset.distractors=[0,2]'
kind: obb_keypoints
name: obb_keypoints
parts: null
camera:
  preset: null         # RealSense-D435-like, 87 x 58 deg at 640 x 480 (percept/sim/cameras.py)
  scale: null          # -> 320 x 240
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
held_object: null    # the male plug in the gripper
depth: null
distractors: null
table_half: null         # m; larger than the insertion scenes so views rarely see past the edge
ee_height: null            # tool-centre height above the table, m (camera 21-39 cm above it)
ee_xy: null
ee_tilt_deg: null
ee_yaw_deg: null
image_margin: null         # receptacle centre drawn inside the image less this margin
edge_fraction: null        # views with the receptacle on an image edge (keypoints out of frame)
edge_band: null            # +- band around the edge, fraction of the image size
behind_held_fraction: null # views with the receptacle behind the held part (keypoints occluded)
visibility_tol: null
