name: ea_ctfvs_table1
description: >-
  EA-CTFVS (seed 004) Table 1, the tolerance map of the predefined move: the plug starts at the
  true bottleneck (12 cm above its seated pose) with the end-effector shifted by the column's
  distance in a random direction across the tool axis and turned by the row's angle about a
  random axis through its origin (roll, pitch and yaw together), then `ea_ctfvs_fixed` goes
  straight down world z, as the seed's move does, and presses onto the stop. No vision: this
  is how well the servo must end. The seed ran A1 once per offset; we run every part, 20 per
  cell. Columns past 0.7 mm and the rows past 1 deg are ours.
episodes: 20
perturbations:
  shift_000: {description: "the true bottleneck, the end-effector shifted 0.00 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.0}}}
  shift_010: {description: "the true bottleneck, the end-effector shifted 0.10 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.1}}}
  shift_020: {description: "the true bottleneck, the end-effector shifted 0.20 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.2}}}
  shift_030: {description: "the true bottleneck, the end-effector shifted 0.30 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.3}}}
  shift_040: {description: "the true bottleneck, the end-effector shifted 0.40 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.4}}}
  shift_050: {description: "the true bottleneck, the end-effector shifted 0.50 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.5}}}
  shift_060: {description: "the true bottleneck, the end-effector shifted 0.60 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.6}}}
  shift_070: {description: "the true bottleneck, the end-effector shifted 0.70 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 0.7}}}
  shift_100: {description: "the true bottleneck, the end-effector shifted 1.00 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 1.0}}}
  shift_150: {description: "the true bottleneck, the end-effector shifted 1.50 mm across the tool axis", effects: {bottleneck_start: {height_mm: 120, shift_mm: 1.5}}}
  tilt_000: {description: "the start turned 0.00 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 0.0}}}
  tilt_025: {description: "the start turned 0.25 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 0.25}}}
  tilt_050: {description: "the start turned 0.50 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 0.5}}}
  tilt_075: {description: "the start turned 0.75 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 0.75}}}
  tilt_100: {description: "the start turned 1.00 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 1.0}}}
  tilt_125: {description: "the start turned 1.25 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 1.25}}}
  tilt_150: {description: "the start turned 1.50 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 1.5}}}
  tilt_200: {description: "the start turned 2.00 deg about a random axis through the end-effector", effects: {start_tilt: {deg: 2.0}}}
tables:
  - title: "EA-CTFVS Table 1 (A1): insertion success by rotation (rows, deg) and translation (columns, mm) offset at the bottleneck"
    source: seed 004, Table 1 (A1)
    metric: count
    note: "Paper: x = failed, ok = inserted (one trial per offset). The text of the paper we have keeps only the x marks, so many per row (1, 1, 3, 4, 5); they are placed at the row's largest offsets, which agrees with its 0.6 mm tolerance claim. Ours: inserted / episodes, the fixed world-z move of ea_ctfvs_fixed."
    row_header: ["Rotation (deg)"]
    columns:
      - {label: "0.00 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_000}
      - {label: "0.10 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_010}
      - {label: "0.20 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_020}
      - {label: "0.30 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_030}
      - {label: "0.40 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_040}
      - {label: "0.50 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_050}
      - {label: "0.60 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_060}
      - {label: "0.70 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_070}
      - {label: "1.00 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_100}
      - {label: "1.50 mm", task: dsub_a1, controller: ea_ctfvs_fixed, perturb: shift_150}
    rows:
      - {label: "0.00", perturb: tilt_000}
      - {label: "0.25", perturb: tilt_025}
      - {label: "0.50", perturb: tilt_050}
      - {label: "0.75", perturb: tilt_075}
      - {label: "1.00", perturb: tilt_100}
      - {label: "1.25", perturb: tilt_125}
      - {label: "1.50", perturb: tilt_150}
      - {label: "2.00", perturb: tilt_200}
    published:
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "x", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "x", "x", "x", "x", "x", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
  - title: "EA-CTFVS Table 1 (A2): insertion success by rotation (rows, deg) and translation (columns, mm) offset at the bottleneck"
    source: seed 004, Table 1 (measured on A1 only; shown for comparison)
    metric: count
    note: "Paper: x = failed, ok = inserted (one trial per offset). The text of the paper we have keeps only the x marks, so many per row (1, 1, 3, 4, 5); they are placed at the row's largest offsets, which agrees with its 0.6 mm tolerance claim. Ours: inserted / episodes, the fixed world-z move of ea_ctfvs_fixed."
    row_header: ["Rotation (deg)"]
    columns:
      - {label: "0.00 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_000}
      - {label: "0.10 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_010}
      - {label: "0.20 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_020}
      - {label: "0.30 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_030}
      - {label: "0.40 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_040}
      - {label: "0.50 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_050}
      - {label: "0.60 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_060}
      - {label: "0.70 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_070}
      - {label: "1.00 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_100}
      - {label: "1.50 mm", task: dsub_a2, controller: ea_ctfvs_fixed, perturb: shift_150}
    rows:
      - {label: "0.00", perturb: tilt_000}
      - {label: "0.25", perturb: tilt_025}
      - {label: "0.50", perturb: tilt_050}
      - {label: "0.75", perturb: tilt_075}
      - {label: "1.00", perturb: tilt_100}
      - {label: "1.25", perturb: tilt_125}
      - {label: "1.50", perturb: tilt_150}
      - {label: "2.00", perturb: tilt_200}
    published:
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "x", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "x", "x", "x", "x", "x", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
  - title: "EA-CTFVS Table 1 (A3): insertion success by rotation (rows, deg) and translation (columns, mm) offset at the bottleneck"
    source: seed 004, Table 1 (measured on A1 only; shown for comparison)
    metric: count
    note: "Paper: x = failed, ok = inserted (one trial per offset). The text of the paper we have keeps only the x marks, so many per row (1, 1, 3, 4, 5); they are placed at the row's largest offsets, which agrees with its 0.6 mm tolerance claim. Ours: inserted / episodes, the fixed world-z move of ea_ctfvs_fixed."
    row_header: ["Rotation (deg)"]
    columns:
      - {label: "0.00 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_000}
      - {label: "0.10 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_010}
      - {label: "0.20 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_020}
      - {label: "0.30 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_030}
      - {label: "0.40 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_040}
      - {label: "0.50 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_050}
      - {label: "0.60 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_060}
      - {label: "0.70 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_070}
      - {label: "1.00 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_100}
      - {label: "1.50 mm", task: dsub_a3, controller: ea_ctfvs_fixed, perturb: shift_150}
    rows:
      - {label: "0.00", perturb: tilt_000}
      - {label: "0.25", perturb: tilt_025}
      - {label: "0.50", perturb: tilt_050}
      - {label: "0.75", perturb: tilt_075}
      - {label: "1.00", perturb: tilt_100}
      - {label: "1.25", perturb: tilt_125}
      - {label: "1.50", perturb: tilt_150}
      - {label: "2.00", perturb: tilt_200}
    published:
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "ok", "ok", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "ok", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "ok", "x", "x", "x", "x", "-", "-"]
      - ["ok", "ok", "ok", "x", "x", "x", "x", "x", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
      - ["-", "-", "-", "-", "-", "-", "-", "-", "-", "-"]
