# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: External knock after the grasp (Insert-One Fig. 6), about +-1 cm and +-10 deg in the grasp plane.
effects:
  knock: {}   # +-10 mm, +-10 deg, uniform, at the first step after 0.2 s with the part held
