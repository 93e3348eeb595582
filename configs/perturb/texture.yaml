# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: Seeded table texture and part / distractor colour randomisation per episode.
effects:
  texture: {}   # table pattern and tints within +-0.25
