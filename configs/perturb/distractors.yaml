description: Distractor objects on the table (EA-CTFVS chaotic scenes).
effects:
  distractors: {n: 4}
