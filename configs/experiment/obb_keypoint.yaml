# @package _global_
# Oriented box + keypoint detector (EA-CTFVS coarse stage) on an obb_keypoints dataset:
#   python train.py experiment=obb_keypoint data.root=datasets/obb_keypoints trainer.max_epochs=40
defaults:
  - override /model: obb_keypoint
experiment: obb_keypoint
data:
  batch_size: 16
