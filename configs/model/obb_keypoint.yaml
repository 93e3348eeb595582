# Oriented box + keypoint detector (percept/models/obb_keypoint.py, ObbKeypointConfig); null = that default.
name: obb_keypoint
in_channels: null
num_classes: null
width: null
stride: null
wing_w: null
wing_eps: null
backbone: null
backbone_weights: null
class_head: null   # true: one objectness heat map + class logits (cross-entropy); false: a heat map per class
