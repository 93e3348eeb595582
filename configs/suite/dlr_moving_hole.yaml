name: dlr_moving_hole
description: >-
  DLR visual-tactile particle filter (seed 001, sec. 6.2-6.3): the three peg-in-hole pairs
  with a static hole and with a hole that is static, then moves 100 mm at 2 mm/s; 10 runs
  each. The paper reports every run of the visual-tactile filter successful. The peg starts
  10 cm above and about 12 cm beside the opening (2 cm in a random direction around a point
  12 cm along -x: clear of the fixed camera's view of the hole and of its own shadow on it);
  the filter observes for 25 steps (5 s) before the peg moves, so the hole is already
  drifting while the robot approaches.
episodes: 10
tasks:
  round_peg_round_hole: {max_sim_s: 60.0, env: {start_offset: [-0.12, 0.0, 0.0, 0.0]}}
  square_peg_square_hole: {max_sim_s: 60.0, env: {start_offset: [-0.12, 0.0, 0.0, 0.0]}}
  round_peg_square_hole: {max_sim_s: 60.0, env: {start_offset: [-0.12, 0.0, 0.0, 0.0]}}
perturbations:
  static:
    description: static hole, start 10 cm above and ~12 cm beside the opening
    effects: {alignment_error: {distance_mm: 20.0, lift_mm: 100.0}}
  moving:
    description: static for 1 s, then 100 mm at 2 mm/s along +x; start as static
    effects:
      alignment_error: {distance_mm: 20.0, lift_mm: 100.0}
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
