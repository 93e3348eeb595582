# Siamese pose-offset net (percept/models/siamese.py, SiameseConfig); null = that default.
# input_size follows the data (data.image_size, or the dataset's own size).
name: siamese
in_channels: null
channels: null
fc_hidden: null
t_scale: null
loss_w: null
backbone: null
backbone_weights: null
pivot: null          # regression-frame origin in E*, m; null: train.py puts it at the receptacle
