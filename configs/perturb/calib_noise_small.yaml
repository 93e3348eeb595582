# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: A well-calibrated cell, T_BC noise 1 mm / 0.1 deg (sigma), through the front camera.
effects:
  calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}
