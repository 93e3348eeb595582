name: dlr_modalities
description: >-
  DLR particle filter (seed 001, sec. 6.1-6.3, Figs. 12 and 14-16): the visual-tactile, tactile-only
  and visual-only likelihoods on the round peg in the round hole, static hole and moving hole (static
  for 1 s, then 100 mm at 2 mm/s), started as in dlr_moving_hole (10 cm above, ~12 cm beside). All three
  initialise from the first blob; tactile-only then ignores the camera, visual-only ignores the wrench.
  The estimate error and sample spread over time and the per-axis sample mean +- spread come from
  `python benchmarks/dlr_modalities.py outputs/eval/dlr_modalities/results.jsonl --plots <dir>`.
episodes: 2
tasks:
  round_peg_round_hole: {max_sim_s: 60.0, env: {start_offset: [-0.12, 0.0, 0.0, 0.0]}}
controllers:
  # configs/controller/dlr_pf.yaml with the likelihood changed (a suite-local controller repeats its camera)
  dlr_pf_tactile:
    controller: dlr_pf
    params: {likelihood: tactile}
    env:
      obs_cameras: {dlr: rgb}
      scene:
        cameras:
          - {name: dlr, mount: world, pos: [0.05, -0.65, 0.72], lookat: [0.05, 0.0, 0.07], up: [0.0, 0.0, 1.0],
             fovy: 30.0, width: 640, height: 480}
  dlr_pf_visual:
    controller: dlr_pf
    params: {likelihood: visual}
    env:
      obs_cameras: {dlr: rgb}
      scene:
        cameras:
          - {name: dlr, mount: world, pos: [0.05, -0.65, 0.72], lookat: [0.05, 0.0, 0.07], up: [0.0, 0.0, 1.0],
             fovy: 30.0, width: 640, height: 480}
perturbations:
  static:
    description: static hole, start 10 cm above and ~12 cm beside the opening
    effects: {alignment_error: {distance_mm: 20.0, lift_mm: 100.0}}
  moving:
    description: static for 1 s, then 100 mm at 2 mm/s along +x; start as static
    effects:
      alignment_error: {distance_mm: 20.0, lift_mm: 100.0}
      moving_receptacle: {}
tables:
  - title: "DLR likelihood modalities: successful insertions (round peg, round hole)"
    source: seed 001, sec. 6.1-6.3 (only the visual-tactile filter succeeded with the moving hole)
    metric: count
    row_header: [Hole]
    columns:
      - {label: Visual-tactile, controller: dlr_pf}
      - {label: Tactile, controller: dlr_pf_tactile}
      - {label: Visual, controller: dlr_pf_visual}
    rows:
      - {label: [static], task: round_peg_round_hole, perturb: static}
      - {label: [moving], task: round_peg_round_hole, perturb: moving}
