# Shifted split of ring_seg (evaluation only): a new seed (pass seed= on the command line: new
# table materials and lighting draws), a larger background bank, colour jitter 0.25 (training
# 0.1) and 5-8 distractors (training 0-4; 8 is the world's maximum; lighting is on/off only in
# percept/sim/randomize.py, so it cannot be pushed outside a range).
#   python generate.py dataset=ring_seg_shifted n=300 seed=202
defaults:
  - ring_seg
  - _self_
name: ring_seg_shifted
backgrounds: 48
appearance:
  color_jitter: 0.25
distractors: [5, 8]
