# @package _global_
# U-Net ring segmentation (seed 002) on a ring_seg dataset:
#   python train.py experiment=unet_ring data.root=datasets/ring_seg trainer.max_epochs=30
defaults:
  - override /model: unet
experiment: unet_ring
data:
  batch_size: 8
