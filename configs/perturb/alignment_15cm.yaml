# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: EA-CTFVS 15 cm initial alignment error (random horizontal direction, 5 cm higher).
effects:
  alignment_error: {}   # 150 mm, lifted 50 mm
