# EA-CTFVS (seed 004) coarse stage: receptacles at random positions and yaw seen from working
# height, with distractors, random backgrounds and lighting; OBB corners + keypoints + visibility.
kind: obb_keypoints
name: obb_keypoints
parts: [dsub_a1, dsub_a2, dsub_a3]
camera:
  preset: d435_wrist   # RealSense-D435-like, 87 x 58 deg at 640 x 480 (percept/sim/cameras.py)
  scale: 0.5           # -> 320 x 240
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
held_object: true    # the male plug in the gripper
depth: true
distractors: [0, 8]
table_half: [0.8, 0.6]   # m; larger than the insertion scenes so views rarely see past the edge
ee_height: [0.18, 0.30]    # tool-centre height above the table, m (camera 27-39 cm above it)
ee_xy: [0.1, 0.08]
ee_tilt_deg: 5.0
ee_yaw_deg: 180.0
image_margin: 0.12         # receptacle centre drawn inside the image less this margin
edge_fraction: 0.25        # views with the receptacle on an image edge (keypoints out of frame)
edge_band: 0.06            # +- band around the edge, fraction of the image size
behind_held_fraction: 0.2  # views with the receptacle behind the held part (keypoints occluded)
visibility_tol: 0.003
