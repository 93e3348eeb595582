# The default task: an alias of the DLR round peg in the round hole (every part pair is also a
# task of its own name, built by percept/eval/catalog.py; files here only add something).
description: "Default task, the DLR round peg (78.9 mm) in the round hole (79.1 mm), in-hand start."
env:
  scene:
    part: round_peg_round_hole
