# @package _global_
# Oriented box + keypoint detector (EA-CTFVS coarse stage) on an obb_keypoints dataset:
#   python train.py experiment=obb_keypoint data.root=datasets/obb_keypoints trainer.max_epochs=30
defaults:
  - override /model: obb_keypoint
experiment: obb_keypoint
model:
  class_head: true         # objectness + class cross-entropy (per-class heat maps: 74 % right class on clear views)
data:
  batch_size: 16
  image_size: [240, 320]   # the dataset's own 320 x 240: boxes 18-54 px long (half size left 9-27 px: too few for polarity)
  train_crop: [128, 160]   # train on object crops (3.75x fewer pixels a step); validate / test on the whole frame
