# One cell, chosen on the command line:
#   python eval.py suite=adhoc cell.task=square_peg_square_hole cell.controller=direct \
#     'cell.perturb=[calib_noise,knock]' cell.episodes=5
name: adhoc
description: One ad-hoc cell (cell.task / cell.controller / cell.perturb / cell.episodes).
cells:
  - {task: default, controller: oracle, perturb: none}
