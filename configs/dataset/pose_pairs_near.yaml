# Near-bottleneck pose_pairs (evaluation of the Siamese nets where the servo loop ends): the
# pose_pairs kind with perturbations of +-0.5 mm / +-0.5 deg per image, so that pair offsets
# D = P_A inv(P_B) stay within about +-1 mm / +-1 deg (the near_* rows of
# python -m percept.models.evaluate). Use a seed of its own:
#   python generate.py dataset=pose_pairs_near n=600 seed=101
defaults:
  - pose_pairs
  - _self_
name: pose_pairs_near
trans_range: [0.0005, 0.0005, 0.0005]   # +- along the bottleneck E frame's x, y, z, m
rot_range_deg: [0.5, 0.5, 0.5]          # +- roll (x), pitch (y), yaw (z), degrees
