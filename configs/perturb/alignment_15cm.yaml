# Effect parameters and their defaults: percept/eval/perturb.py; only values that differ are written here.
description: >-
  EA-CTFVS 15 cm initial alignment error: a random horizontal direction, 20 cm higher, the
  hand turned (+-5 deg) so that the receptacle is in the wrist camera's view (about half-way
  to the image edge from the TCP's 23 cm above the opening).
effects:
  alignment_error: {distance_mm: 150.0, lift_mm: 200.0, face_receptacle: true, yaw_deg: 5.0}
