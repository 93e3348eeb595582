description: >-
  Insert-One's Direct Control baseline: the demonstrated pre-insertion pose by eq. 5 once (no feedback), then
  the same windmill impedance search.
params:
  demo: demos/insert_one.json
  tracker: {depth_only_final: 2, fit_gates_m: [0.003]}   # the last 2 of 5 searches on depth alone (the region term's edges are biased ~1 px), then one depth-fit iteration (README, Insert-One)
  regrasp: {depth_m: 0.002}          # ours: a part > 2 mm deeper in the fingers than demonstrated is put down and picked again (README)
  pick_tracker: {depth_only_final: 0, fit_gates_m: []}   # ours: ICG's schedule (region term in every search, no depth fit) while finding and picking the part (README)
  repick: {max_repicks: 1}             # ours: a part knocked out of the hand is found on the table and picked again (README)
  grasp: {hold_below_m: 0.015}         # ours: hold at 15 mm below the part's width, not shut: the same 30 N squeeze, and fingers that lose the part stop there (README)
env:
  obs_cameras: {front: rgbd, side: rgbd}   # the seed's two tracking cameras; front is the major one
  calib_rig: front                          # calibrated to each other: one T_BC error for both
  scene:
    cameras: [{preset: d435_wrist, scale: 0.2}, {preset: front, scale: 0.5}, {preset: side, scale: 0.5}]   # 320 x 320 for tracking
