# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Four distractor objects on the table (EA-CTFVS chaotic scenes).
effects:
  distractors: {}   # n = 4
