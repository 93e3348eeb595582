# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Insert-One Table II T_BC noise, 8 mm / 8 deg (sigma), reaching the receptacle prior through the front camera.
effects:
  calibration_noise: {}   # 8 mm / 8 deg through the front camera
