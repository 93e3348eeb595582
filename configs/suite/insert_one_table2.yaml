name: insert_one_table2
description: >-
  Insert-One (seed 000) Table II: noise resistance on the AMP 15-pin connector, 10 trials:
  T_EO noise (in-hand pose, 8 mm / 8 deg sigma) and T_BC noise (camera pose, 8 mm / 8 deg).
episodes: 10
pending: [amp15]   # waits for the table start (issue 12 item 3)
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
