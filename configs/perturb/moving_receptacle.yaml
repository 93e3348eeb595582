# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: DLR moving hole, static for 1 s, then 100 mm at 2 mm/s along +x.
effects:
  moving_receptacle: {}   # 1 s static, then 100 mm at 2 mm/s along +x
