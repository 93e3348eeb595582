# Yan et al. (seed 002): eye-in-hand RGB-D views of ring connector B for U-Net ring segmentation,
# with the Fig. 9 variations (distance, tilt about x and y, rotation about z) and lighting.
# Keys and their defaults live once, in the kind's Config dataclass (percept/data/<kind>.py,
# KindConfig in percept/data/base.py); null here = that default. Override any key, e.g.
#   python generate.py dataset=ring_seg n=2000 dataset.camera.scale=0.25 'dataset.distractors=[0,2]'
kind: ring_seg
name: ring_seg
parts: null
camera:
  preset: null         # Yan's close-range structured-light sensor, 98 x 71 mm at 164 mm
  scale: null          # -> 192 x 125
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
held_object: null    # component A in the gripper beside the camera
depth: null
distractors: null
table_half: null         # m; larger than the insertion scenes so views rarely see past the edge
distance: null             # ring-centre depth along the optical axis, m (Yan's sensor: 164-274 mm)
tilt_deg: null             # ring plane tilt about the camera x and y axes, +-
roll_deg: null             # rotation about the ring axis, +-
centre_jitter: null        # ring centre offset from the image centre, fraction of half the image
holder_tilt_deg: null      # world tilt of the receptacle on its holder
holder_height: null
holder_xy: null
visibility_tol: null
