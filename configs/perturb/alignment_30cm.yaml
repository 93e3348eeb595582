# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: >-
  EA-CTFVS 30 cm initial alignment error: a random horizontal direction, 28 cm higher, the
  hand turned (+-5 deg) so that the receptacle is in the wrist camera's view (about 0.8 of the
  way to the image edge from the TCP's 31 cm above the opening, the detector's training height).
effects:
  alignment_error: {distance_mm: 300.0, lift_mm: 280.0, face_receptacle: true, yaw_deg: 5.0}
