name: default
description: >-
  Oracle (upper bound) and direct control on the three DLR part pairs, without and with
  T_BC calibration noise (a well-calibrated cell, 1 mm / 0.1 deg, and Insert-One's 8 mm / 8 deg);
  one short cell per vision method: Insert-One (AMP connector, well-calibrated cell) and Yan's
  hybrid visual servoing (ring connector, random poses of A and B), 3 episodes each, and the DLR
  visual-tactile particle filter (round peg, moving hole, as in dlr_moving_hole) and EA-CTFVS
  (D-sub A1, 15 cm start, distractors), 2 episodes each.
episodes: 10
tasks:
  dlr_round_moving_start:
    description: the DLR round peg, starting as in the dlr_moving_hole suite (12 cm beside, 10 cm above)
    max_sim_s: 60.0
    env: {scene: {part: round_peg_round_hole}, start_offset: [-0.12, 0.0, 0.0, 0.0]}
perturbations:
  moving_hole:
    description: static for 1 s, then 100 mm at 2 mm/s along +x; start 10 cm above, ~12 cm beside
    effects:
      alignment_error: {distance_mm: 20.0, lift_mm: 100.0}
      moving_receptacle: {}
cells:
  - task: [round_peg_round_hole, square_peg_square_hole, round_peg_square_hole]
    controller: [oracle, direct]
    perturb: [none, calib_noise_small, calib_noise]
  - {task: amp15, controller: insert_one, perturb: calib_noise_small+table_start, episodes: 2}   # the seed's setting: pick from the table
  - {task: ring_hvs, controller: hybrid_vs, perturb: hvs_start, episodes: 3}
  - {task: dlr_round_moving_start, controller: dlr_pf, perturb: moving_hole, episodes: 2}
  - {task: dsub_a1, controller: ea_ctfvs, perturb: alignment_15cm+distractors, episodes: 2}
