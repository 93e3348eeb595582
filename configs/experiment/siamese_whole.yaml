# @package _global_
# Siamese pose-offset net on whole images (M_whole, the seed's comparison) on a pose_pairs dataset:
#   python train.py experiment=siamese_whole data.root=datasets/pose_pairs trainer.max_epochs=24
defaults:
  - override /model: siamese
experiment: siamese_whole
data:
  masked: false
  batch_size: 32
  # full-resolution 192 x 128 crop at the window of the bottleneck image's box (0.33-0.45 mm
  # per pixel on the receptacle), not a resize of the 640 x 480 frame (1.2 mm per pixel at 128 px)
  crop: [192, 128]
