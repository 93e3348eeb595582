name: default
description: >-
  Oracle (upper bound) and direct control on the three DLR part pairs, without and with
  T_BC calibration noise (a well-calibrated cell, 1 mm / 0.1 deg, and Insert-One's 8 mm / 8 deg);
  one short Insert-One cell (AMP connector, well-calibrated cell, 3 episodes).
episodes: 10
cells:
  - task: [round_peg_round_hole, square_peg_square_hole, round_peg_square_hole]
    controller: [oracle, direct]
    perturb: [none, calib_noise_small, calib_noise]
  - {task: amp15, controller: insert_one, perturb: calib_noise_small, episodes: 3}
