# python generate.py dataset=<ring_seg|obb_keypoints|pose_pairs> n=<samples> [out=datasets/<name>] [jobs=N]
# Keys and their defaults: percept/data/config.py (GenerateConfig); null here = that default.
# Fan out: python generate.py -m dataset=pose_pairs n=4000 'shard=0/4,1/4,2/4,3/4' [hydra/launcher=joblib]
# Resume: rerun the same command; only missing or damaged shards are made. Format: datasets/README.md.
defaults:
  - dataset: obb_keypoints
  - _self_

n: null             # samples in the dataset (default 1000)
seed: null          # shard s is drawn from np.random.default_rng([seed, s])
shard_size: null    # samples per shard (the last one may hold fewer)
out: null           # null = datasets/<dataset.name>
compress: null      # deflate shards: ~3-6x smaller, slower to write, no memory-mapped reads
shard: null         # "i/n": this process makes shards s with s % n == i
jobs: null          # local worker processes (spawn; they die with this one); 1 = in this process
progress: null

hydra:
  job:
    chdir: false
  run:
    dir: outputs/hydra/generate/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/hydra/generate/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
