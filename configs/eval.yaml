# python eval.py [suite=<name>] [episodes=N] [jobs=N] [key=value ...]
# Keys and their defaults: percept/eval/config.py (EvalConfig); null here = that default.
# Change a suite's cells like any key:  'suite.cells.0.perturb=[none]'  suite.episodes=3
# One ad-hoc cell:  suite=adhoc cell.task=<name> cell.controller=<name> 'cell.perturb=[a,b]'
# Fan out:  -m 'shard=0/2,1/2'  (then python -m percept.eval.merge <folders> --out <folder>)
defaults:
  - suite: default
  - _self_

cell:               # the one cell of suite=adhoc: task, controller, perturb, episodes
  task: null
  controller: null
  perturb: null
  episodes: null
episodes: null      # override every cell's episode count
jobs: null          # worker processes; null = all cores; 1 = in this process
seed: null
videos: null        # film episode 0 of the first N cells (default 2)
out: null           # null = outputs/eval/<suite> (stable, so a rerun resumes)
shard: null         # "i/n": run every n-th episode from i
fresh: null         # true = discard earlier results in `out`
progress: null
config_root: null   # null = this repository's configs/

hydra:
  job:
    chdir: false
  run:
    dir: outputs/hydra/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweep:
    dir: outputs/hydra/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}
