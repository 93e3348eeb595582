# @package _global_
# Second stage of the detector (class + polarity + refined corners / keypoints from a box-aligned
# crop of the full-resolution frame) on an obb_keypoints dataset rendered at the hand camera's
# full 640 x 480 (where the D-sub trapezoid differs from its half-turned self by 2-3 px):
#   python generate.py dataset=obb_keypoints n=4000 jobs=2 dataset.camera.scale=1.0 out=datasets/obb_keypoints_640
#   python train.py experiment=obb_refine data.root=datasets/obb_keypoints_640 trainer.max_epochs=40
defaults:
  - override /model: obb_refine
experiment: obb_refine
model:
  crop_size: [80, 160]   # crop px; the 24.5 mm flange height at 40 px: 0.61 mm per crop px,
  short_side_px: 40      # about the 640 x 480 frame's own 0.59 mm per px at 0.2 m
data:
  batch_size: 32
