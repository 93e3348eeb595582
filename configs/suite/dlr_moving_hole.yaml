name: dlr_moving_hole
description: >-
  DLR visual-tactile particle filter (seed 001, sec. 6.2-6.3): the three peg-in-hole pairs
  with a static hole and with a hole that is static, then moves 100 mm at 2 mm/s; 10 runs
  each. The paper reports every run of the visual-tactile filter successful. The peg starts
  10 cm above the opening, so the hole is already drifting while the robot approaches.
episodes: 10
pending: [dlr_pf]
perturbations:
  static:
    description: static hole, start 10 cm above the opening
    effects: {alignment_error: {distance_mm: 0.0, lift_mm: 100.0}}
  moving:
    description: static for 1 s, then 100 mm at 2 mm/s along +x; start 10 cm above the opening
    effects:
      alignment_error: {distance_mm: 0.0, lift_mm: 100.0}
      moving_receptacle: {}   # the defaults: 1 s static, then 100 mm at 2 mm/s along +x
tables:
  - title: "DLR moving-hole experiment: successful insertions"
    source: seed 001, sec. 6.2 (moving hole, 10 runs per case) and 6.3 (static)
    metric: count
    row_header: [Pair, Hole]
    columns:
      - {label: Visual-tactile PF, controller: dlr_pf}
      - {label: Oracle, controller: oracle}
      - {label: Direct, controller: direct}
    rows:
      - {label: [round/round, static], task: round_peg_round_hole, perturb: static}
      - {label: ["", moving], task: round_peg_round_hole, perturb: moving}
      - {label: [square/square, static], task: square_peg_square_hole, perturb: static}
      - {label: ["", moving], task: square_peg_square_hole, perturb: moving}
      - {label: [round/square, static], task: round_peg_square_hole, perturb: static}
      - {label: ["", moving], task: round_peg_square_hole, perturb: moving}
    published:
      - ["all", null, null]
      - ["10/10", null, null]
      - ["all", null, null]
      - ["10/10", null, null]
      - ["all", null, null]
      - ["10/10", null, null]
