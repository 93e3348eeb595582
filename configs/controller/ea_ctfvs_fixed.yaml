description: >-
  EA-CTFVS's predefined move alone (seed 004, Table 1): from wherever the episode starts, straight down by the bottleneck height along world z (the seed's), pressing onto the stop. No vision; with the bottleneck_start / start_tilt perturbations its success per offset is the tolerance map.
params:
  bottleneck: demos/ea_ctfvs.npz   # its height (0.12 m)
  descend: world
env:
  obs_cameras: {}
