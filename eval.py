"""Closed-loop evaluation: ``python eval.py`` runs the default suite and prints its table.

    python eval.py suite=<name> episodes=N jobs=2
    python eval.py suite=default 'suite.cells.0.perturb=[none]' suite.episodes=3
    python eval.py suite=adhoc cell.task=square_peg_square_hole cell.controller=direct 'cell.perturb=[calib_noise,knock]' episodes=5
    python eval.py -m 'shard=0/2,1/2' jobs=1

Keys: percept/eval/config.py (EvalConfig; configs/eval.yaml lists them); the work is done by
percept.eval.cli.evaluate. A task
that cannot be built (e.g. a missing mesh file) exits with code 2 and a one-line reason.
"""
import logging
import os
import sys

import hydra
from omegaconf import DictConfig

import percept  # noqa: F401 - chooses the offscreen GL backend before anything imports mujoco


@hydra.main(config_path="configs", config_name="eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    from percept.eval.cli import TaskBuildError, evaluate
    from percept.eval.config import eval_config_from_dict
    from percept.strict import ConfigError

    try:
        ecfg = eval_config_from_dict(cfg)
        evaluate(ecfg, config_root=os.path.join(os.path.dirname(os.path.abspath(__file__)), "configs"))
    except ConfigError as exc:  # an unknown key, value or name: one line naming it
        print(f"eval.py: error: {exc}", file=sys.stderr)
        sys.exit(1)
    except TaskBuildError as exc:
        print(f"eval.py: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)


if __name__ == "__main__":
    main()
