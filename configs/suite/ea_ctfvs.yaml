name: ea_ctfvs
description: >-
  EA-CTFVS (seed 004) Tables 2, 4 and 5 on the D-sub plugs A1-A3 with 15 cm / 30 cm initial
  alignment error and distractors, 50 poses per group. KVOIS and P2HNet are published-only
  rows; oracle and direct are our reference rows; EA-CTFVS with M_whole (the whole-image net in
  place of M_ei, everything else the same) is ours, the seed compares the two nets only offline
  (its Table 3).
episodes: 50
pending: []
tables:
  - title: "EA-CTFVS Table 2: success rates, 15 cm / 30 cm initial alignment error"
    source: seed 004, Table 2
    metric: rate
    split:
      - {perturb: alignment_15cm+distractors}
      - {perturb: alignment_30cm+distractors}
    row_header: [Method]
    columns:
      - {label: Avg, task: [dsub_a1, dsub_a2, dsub_a3]}
      - {label: A1, task: dsub_a1}
      - {label: A2, task: dsub_a2}
      - {label: A3, task: dsub_a3}
    rows:
      - {label: ICP, controller: icp}
      - {label: ICP w/ kpts, controller: icp_kpts}
      - {label: KVOIS}
      - {label: P2HNet}
      - {label: EA-CTFVS (ours), controller: ea_ctfvs}
      - {label: EA-CTFVS with M_whole (ours), controller: ea_ctfvs_whole}
      - {label: Direct (reference), controller: direct}
      - {label: Oracle (reference), controller: oracle}
    published:
      - ["0.00/0.00", "0.00/0.00", "0.00/0.00", "0.00/0.00"]
      - ["0.03/0.01", "0.02/0.02", "0.06/0.02", "0.02/0.00"]
      - ["0.14/0.01", "0.14/0.00", "0.16/0.03", "0.12/0.00"]
      - ["0.85/0.82", "0.84/0.80", "0.90/0.88", "0.82/0.78"]
      - ["0.92/0.89", "0.90/0.88", "0.94/0.90", "0.92/0.88"]
      - [null, null, null, null]
  - title: "EA-CTFVS Table 4: success rates of EA-CTFVS and the end-to-end baseline, 15 cm / 30 cm"
    source: seed 004, Table 4
    metric: rate
    split:
      - {perturb: alignment_15cm+distractors}
      - {perturb: alignment_30cm+distractors}
    row_header: [Method]
    columns:
      - {label: Avg, task: [dsub_a1, dsub_a2, dsub_a3]}
      - {label: A1, task: dsub_a1}
      - {label: A2, task: dsub_a2}
      - {label: A3, task: dsub_a3}
    rows:
      - {label: End-to-end, controller: end_to_end}
      - {label: EA-CTFVS (ours), controller: ea_ctfvs}
    published:
      - ["0.72/0.00", "0.70/0.00", "0.76/0.00", "0.72/0.00"]
      - ["0.92/0.89", "0.90/0.88", "0.94/0.90", "0.92/0.88"]
  - title: "EA-CTFVS Table 5: visual servoing time (s) by initial alignment error"
    source: seed 004, Table 5
    metric: median_sim_s
    note: "Ours: median simulated episode time of successful episodes (s), over A1-A3."
    row_header: [Method]
    columns:
      - {label: 15 cm, perturb: alignment_15cm+distractors}
      - {label: 30 cm, perturb: alignment_30cm+distractors}
    rows:
      - {label: End-to-end, controller: end_to_end, task: [dsub_a1, dsub_a2, dsub_a3]}
      - {label: EA-CTFVS (ours), controller: ea_ctfvs, task: [dsub_a1, dsub_a2, dsub_a3]}
    published:
      - ["10", ">20"]
      - ["5", "7.5"]
