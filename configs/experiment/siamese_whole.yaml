# @package _global_
# Siamese pose-offset net on whole images (M_whole, the seed's comparison) on a pose_pairs dataset:
#   python train.py experiment=siamese_whole data.root=datasets/pose_pairs trainer.max_epochs=20
defaults:
  - override /model: siamese
experiment: siamese_whole
data:
  masked: false
  batch_size: 32
