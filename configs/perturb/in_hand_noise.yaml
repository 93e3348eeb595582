# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Insert-One Table II T_EO noise, 8 mm / 8 deg (sigma) between the true and the nominal grasp.
effects:
  in_hand_noise: {}   # 8 mm / 8 deg
