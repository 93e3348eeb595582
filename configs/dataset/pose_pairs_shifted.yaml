# Shifted split of pose_pairs (evaluation only): what the dataset config exposes, pushed outside
# the training ranges -- a new seed (new table materials and lighting draws; pass seed= on the
# command line), a larger background bank, colour jitter 0.25 (training 0.1), and distractors
# in every image at the top of the allowed count (8; the world allows no more than 8, and the
# lighting has no range to widen: percept/sim/randomize.py exposes it as on/off only).
#   python generate.py dataset=pose_pairs_shifted n=600 seed=202
defaults:
  - pose_pairs
  - _self_
name: pose_pairs_shifted
backgrounds: 48
appearance:
  color_jitter: 0.25
distractors: [6, 8]
distractor_fraction: 1.0
