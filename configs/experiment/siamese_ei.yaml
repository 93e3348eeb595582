# @package _global_
# Siamese pose-offset net on OBB-masked images (M_ei, EA-CTFVS fine stage) on a pose_pairs dataset:
#   python train.py experiment=siamese_ei data.root=datasets/pose_pairs trainer.max_epochs=24
defaults:
  - override /model: siamese
experiment: siamese_ei
data:
  masked: true
  batch_size: 32
  # full-resolution 192 x 128 crop at the window of the bottleneck image's box (0.33-0.45 mm
  # per pixel on the receptacle), not a resize of the 640 x 480 frame (1.2 mm per pixel at 128 px)
  crop: [192, 128]
