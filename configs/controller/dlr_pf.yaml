description: >-
  DLR visual-tactile particle filter (seed 001): a 320-sample filter on the hole position fed by a
  blob detector on one fixed camera and the wrist wrench (voxelmap-pointshell contact model, bridge
  test), steering the object-centric tilt-and-align path with the adaptive executor of Algorithm 3
  on the Table 1 impedance (5000/5000/3000 N/m, 300/300/50 Nm/rad, oscillation overlay).
params:
  likelihood: visual_tactile   # visual_tactile | tactile | visual
env:
  obs_cameras: {dlr: rgb}
  scene:
    # The fixed monocular camera (the seed's is 1.5 m above the table at 1620 x 1220): 0.92 m from
    # the opening, 45 deg down from the -y side, 1.0 mm per pixel at the hole.
    cameras:
      - {name: dlr, mount: world, pos: [0.05, -0.65, 0.72], lookat: [0.05, 0.0, 0.07], up: [0.0, 0.0, 1.0],
         fovy: 30.0, width: 640, height: 480}
