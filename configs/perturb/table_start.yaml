# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: >-
  The part starts standing on the table (Insert-One's setting), +-20 mm around (120, -70) mm,
  no yaw offset; the robot must find it, grasp it and carry it over.
effects:
  table_start: {}   # center_mm (120, -70), jitter_mm 20, yaw_deg 0
