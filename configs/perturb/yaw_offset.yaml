# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: >-
  Receptacle yaw unknown to the robot (EnvConfig.receptacle_yaw; the prior and the start pose
  assume 0), Insert-One Table I uses 0, +-30, +-45 deg; override deg or choices (deg).
effects:
  yaw_offset: {}   # 30 deg
