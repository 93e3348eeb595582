# Shifted split of obb_keypoints (evaluation only): a new seed (pass seed= on the command line:
# new table materials and lighting draws), a larger background bank, colour jitter 0.25
# (training 0.1) and many distractors (6-8; training 0-8; 8 is the world's maximum, and the
# lighting has only an on/off switch in percept/sim/randomize.py, no range to widen).
#   python generate.py dataset=obb_keypoints_shifted n=500 seed=202
defaults:
  - obb_keypoints
  - _self_
name: obb_keypoints_shifted
backgrounds: 48
appearance:
  color_jitter: 0.25
distractors: [6, 8]
