description: Insert-One Table II T_BC noise, 8 mm / 8 deg (sigma), reaching the receptacle prior through the front camera.
effects:
  calibration_noise: {sigma_mm: 8.0, sigma_deg: 8.0, camera: front}
