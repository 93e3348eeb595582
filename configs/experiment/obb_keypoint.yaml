# @package _global_
# Oriented box + keypoint detector (EA-CTFVS coarse stage) on an obb_keypoints dataset:
#   python train.py experiment=obb_keypoint data.root=datasets/obb_keypoints trainer.max_epochs=30
defaults:
  - override /model: obb_keypoint
experiment: obb_keypoint
data:
  batch_size: 16
  image_size: [120, 160]   # half the 320 x 240 dataset images: 4x cheaper on CPU; the box is ~13 px
