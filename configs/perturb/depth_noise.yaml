description: Depth-sensor noise, 1 mm sigma, no return closer than 12 cm (EA-CTFVS D435), 1 % dropout.
effects:
  depth_noise: {sigma_mm: 1.0, min_range_mm: 120.0, dropout: 0.01}
