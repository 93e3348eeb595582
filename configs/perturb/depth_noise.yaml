# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Depth-sensor noise, 1 mm sigma, no return closer than 12 cm (EA-CTFVS D435), 1 % dropout.
effects:
  depth_noise: {dropout: 0.01}   # 1 mm sigma, 120 mm minimum range
