description: Insert-One Table II T_EO noise, 8 mm / 8 deg (sigma) between the true and the nominal grasp.
effects:
  in_hand_noise: {sigma_mm: 8.0, sigma_deg: 8.0}
