name: default
description: >-
  Oracle (upper bound) and direct control on the three DLR part pairs, without and with
  T_BC calibration noise (a well-calibrated cell, 1 mm / 0.1 deg, and Insert-One's 8 mm / 8 deg);
  one short cell per vision method: Insert-One (AMP connector, well-calibrated cell) and Yan's
  hybrid visual servoing (ring connector, random poses of A and B), 3 episodes each.
episodes: 10
cells:
  - task: [round_peg_round_hole, square_peg_square_hole, round_peg_square_hole]
    controller: [oracle, direct]
    perturb: [none, calib_noise_small, calib_noise]
  - {task: amp15, controller: insert_one, perturb: calib_noise_small, episodes: 3}
  - {task: ring_hvs, controller: hybrid_vs, perturb: hvs_start, episodes: 3}
