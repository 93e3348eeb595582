description: EA-CTFVS 30 cm initial alignment error (random horizontal direction, 5 cm higher).
effects:
  alignment_error: {distance_mm: 300.0, lift_mm: 50.0, yaw_deg: 0.0, scale: 1.0}
