description: External knock after the grasp (Insert-One Fig. 6), about +-1 cm and +-10 deg in the grasp plane.
effects:
  knock: {trans_mm: 10.0, rot_deg: 10.0, at_s: 0.2}
