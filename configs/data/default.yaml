# Data of a training run (percept/models/training/config.py, DataConfig); null = that default.
root: ???            # the dataset folder, e.g. datasets/ring_seg (made by generate.py)
image_size: null     # [H, W] network input; null = the dataset's size rounded to the model's multiple
crop: null           # pose_pairs: [h, w] crop at full resolution around image A's box (no resize)
train_crop: null     # obb_keypoints: [h, w] random crop around the receptacle for training steps
batch_size: null
num_workers: null
val_fraction: null   # split by source image (pose_pairs: pairs inside each split)
test_fraction: null
split_seed: null
pairs_per_epoch: null   # pose_pairs: random pairs per training epoch
eval_pairs: null        # pose_pairs: fixed random pairs of val / test (0 = all)
masked: null            # pose_pairs: OBB-masked images (M_ei); false = whole image (M_whole)
by_group: null
augment:                # brightness / contrast / saturation jitter, +- fraction
  enabled: null
  brightness: null
  contrast: null
  saturation: null
