name: insert_one_table2
description: >-
  Insert-One (seed 000) Table II: noise resistance on the AMP 15-pin connector (the paper: 10
  trials; we run 20): T_EO noise (the part sits in the hand away from the demonstrated grasp,
  8 mm / 8 deg sigma in the grasp plane) and T_BC noise (the believed camera pose, 8 mm / 8 deg).
  Episodes start with the part in the hand over the receptacle, so the scripted `direct`
  reference can run beside the three Insert-One variants.
episodes: 20
tables:
  - title: "Insert-One Table II: results of experiments on noise resistance (AMP 15-pin connector)"
    source: seed 000, Table II
    metric: count
    row_header: [Noise]
    columns:
      - {label: Direct Control, controller: insert_one_dc}
      - {label: Insert-One (w/o ICS), controller: insert_one_wo_ics}
      - {label: Insert-One (Ours), controller: insert_one}
      - {label: Scripted direct (our reference), controller: direct}
    rows:
      - {label: T_EO Noise, task: amp15, perturb: in_hand_noise}
      - {label: T_BC Noise, task: amp15, perturb: calib_noise}
    published:
      - ["0/10", "3/10", "7/10"]
      - ["4/10", "0/10", "9/10"]
