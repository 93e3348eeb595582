# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Seeded lighting randomisation per episode (key-light direction and intensity, ambient, fill).
effects:
  lighting: {}
