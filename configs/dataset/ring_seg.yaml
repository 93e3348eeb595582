# Yan et al. (seed 002): eye-in-hand RGB-D views of ring connector B for U-Net ring segmentation,
# with the Fig. 9 variations (distance, tilt about x and y, rotation about z) and lighting.
kind: ring_seg
name: ring_seg
parts: [ring_connector]
camera:
  preset: yan_gocator  # Yan's close-range structured-light sensor, 98 x 71 mm at 164 mm
  scale: 0.1           # -> 192 x 125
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
held_object: true    # component A in the gripper beside the camera
depth: true
distractors: [0, 4]
table_half: [0.8, 0.6]   # m; larger than the insertion scenes so views rarely see past the edge
distance: [0.17, 0.27]     # ring-centre depth along the optical axis, m (Yan's sensor: 164-274 mm)
tilt_deg: 25.0             # ring plane tilt about the camera x and y axes, +-
roll_deg: 180.0            # rotation about the ring axis, +-
centre_jitter: 0.3         # ring centre offset from the image centre, fraction of half the image
holder_tilt_deg: 20.0      # world tilt of the receptacle on its holder
holder_height: [0.03, 0.12]
holder_xy: [0.1, 0.1]
visibility_tol: 0.002
