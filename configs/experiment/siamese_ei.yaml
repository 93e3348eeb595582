# @package _global_
# Siamese pose-offset net on OBB-masked images (M_ei, EA-CTFVS fine stage) on a pose_pairs dataset:
#   python train.py experiment=siamese_ei data.root=datasets/pose_pairs trainer.max_epochs=20
defaults:
  - override /model: siamese
experiment: siamese_ei
data:
  masked: true
  batch_size: 32
