name: insert_one_table1
description: >-
  Insert-One (seed 000) Table I: insertion success per task and initial yaw offset, 2 trials
  per offset and 10 for the gear (knocked after the grasp). Every method sees the same
  well-calibrated cell (T_BC noise 1 mm / 0.1 deg). Cells whose part or controller does not
  exist yet are listed as pending and skipped.
episodes: 2
pending: [amp15, nema_1_15, spur_gear_shaft]   # the parts wait for the table start (issue 12 item 3)
perturbations:
  yaw_0: {description: "no yaw offset", effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}}}
  yaw_p30: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, yaw_offset: {deg: 30}}}
  yaw_p45: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, yaw_offset: {deg: 45}}}
  yaw_m30: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, yaw_offset: {deg: -30}}}
  yaw_m45: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, yaw_offset: {deg: -45}}}
  gear_knock: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, knock: {}}}   # knock: +-10 mm, +-10 deg (its defaults)
tables:
  - title: "Insert-One Table I: results of insertion experiments on a variety of tasks"
    source: seed 000, Table I
    metric: count
    row_header: [Task, "Offset (deg)"]
    columns:
      - {label: Direct Control, controller: insert_one_dc}
      - {label: Insert-One (w/o ICS), controller: insert_one_wo_ics}
      - {label: Insert-One (Ours), controller: insert_one}
      - {label: Scripted direct (our reference), controller: direct}
    rows:
      - {label: [AMP Connector, "0"], task: amp15, perturb: yaw_0}
      - {label: ["", "30"], task: amp15, perturb: yaw_p30}
      - {label: ["", "45"], task: amp15, perturb: yaw_p45}
      - {label: ["", "-30"], task: amp15, perturb: yaw_m30}
      - {label: ["", "-45"], task: amp15, perturb: yaw_m45}
      - {label: [Plug Adapter, "0"], task: nema_1_15, perturb: yaw_0}
      - {label: ["", "30"], task: nema_1_15, perturb: yaw_p30}
      - {label: ["", "45"], task: nema_1_15, perturb: yaw_p45}
      - {label: ["", "-30"], task: nema_1_15, perturb: yaw_m30}
      - {label: ["", "-45"], task: nema_1_15, perturb: yaw_m45}
      - {label: [Gear, "-"], task: spur_gear_shaft, perturb: gear_knock, episodes: 10}
      - {label: [Overall, "-"], task: [amp15, nema_1_15, spur_gear_shaft], perturb: "*"}
    published:
      - ["2/2", "2/2", "2/2"]
      - ["1/2", "0/2", "2/2"]
      - ["2/2", "0/2", "2/2"]
      - ["2/2", "0/2", "1/2"]
      - ["2/2", "0/2", "2/2"]
      - ["1/2", "2/2", "2/2"]
      - ["0/2", "2/2", "2/2"]
      - ["0/2", "2/2", "2/2"]
      - ["0/2", "2/2", "2/2"]
      - ["1/2", "2/2", "2/2"]
      - ["0/10", "8/10", "10/10"]
      - ["11/30", "20/30", "29/30"]
