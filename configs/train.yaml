# python train.py experiment=<unet_ring|obb_keypoint|obb_refine|siamese_ei|siamese_whole> data.root=<dataset> [key=value ...]
# Keys and their defaults: percept/models/training/config.py (TrainConfig); null here = that default.
# GPU: trainer=gpu; several GPUs / nodes: trainer=ddp trainer.devices=4 trainer.num_nodes=2 (Lightning's DDP).
# Resume: rerun the same command (resume=auto continues from <out>/checkpoints/last.ckpt).
defaults:
  - model: unet
  - data: default
  - trainer: cpu
  - _self_
  - optional experiment: null

experiment: train   # a name: the default out folder is outputs/train/<experiment>
out: null           # null = outputs/train/<experiment>
resume: auto        # auto | true | false
init: null          # a percept checkpoint (model.pt) of the same model to start from (warm start)
seed: null          # seed_everything (default 0)
optim:
  lr: null          # AdamW step size (default 1e-3)
  weight_decay: null
  scheduler: null   # cosine | none

hydra:
  job:
    chdir: false
  run:
    dir: outputs/hydra/train/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/hydra/train/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
