name: insert_one_table1
description: >-
  Insert-One (seed 000) Table I: insertion success per task and initial yaw offset. Every
  episode starts with the part standing on the table (+-20 mm around (120, -70) mm, turned by
  the cell's offset angle), so each method must find it, grasp it and carry it over; the gear
  (round, so no offset) is knocked in the hand once lifted (+-10 mm, +-10 deg). The paper ran 2
  trials per offset and 10 for the gear; we run 20 per cell. Every method sees the same
  well-calibrated cell (T_BC noise 1 mm / 0.1 deg). The scripted `direct` reference cannot pick
  a part from the table, so it appears only in Table II (in-hand start).
episodes: 20
perturbations:
  yaw_0: {description: "part on the table, no yaw offset", effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_deg: 0}}}
  yaw_p30: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_deg: 30}}}
  yaw_p45: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_deg: 45}}}
  yaw_m30: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_deg: -30}}}
  yaw_m45: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_deg: -45}}}
  gear_knock: {effects: {calibration_noise: {sigma_mm: 1.0, sigma_deg: 0.1}, table_start: {yaw_jitter_deg: 180}, knock: {}}}   # knock: +-10 mm, +-10 deg once lifted
tables:
  - title: "Insert-One Table I: results of insertion experiments on a variety of tasks"
    source: seed 000, Table I
    metric: count
    row_header: [Task, "Offset (deg)"]
    columns:
      - {label: Direct Control, controller: insert_one_dc}
      - {label: Insert-One (w/o ICS), controller: insert_one_wo_ics}
      - {label: Insert-One (Ours), controller: insert_one}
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
      - {label: [Gear, "-"], task: spur_gear_shaft, perturb: gear_knock}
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
