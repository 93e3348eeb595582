# U-Net ring segmenter (percept/models/unet.py, UNetConfig); null = that default.
name: unet
in_channels: null
base_channels: null
backbone: null
backbone_weights: null
