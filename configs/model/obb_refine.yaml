# Second-stage box head: class, polarity and refined points from a box-aligned crop
# (percept/models/obb_refine.py, ObbRefineConfig); null = that default.
name: obb_refine
in_channels: null
num_classes: null
crop_size: null        # (h, w) crop px; default [64, 128]
short_side_px: null    # crop px spanned by the box's short side (the 24.5 mm flange height); default 32
width: null
hidden: null
jitter_shift: null     # training jitter of the true box, as the first stage errs
jitter_angle_deg: null
jitter_scale: null
