"""Closed-loop evaluation: ``python eval.py`` runs the default suite and prints its table.

    python eval.py suite=<name> episodes=N jobs=2
    python eval.py task=square_peg_square_hole controller=direct 'perturb=[calib_noise,knock]' episodes=5

See configs/eval.yaml for the keys; the work is done by percept.eval.cli.evaluate. A task
that cannot be built (e.g. a missing mesh file) exits with code 2 and a one-line reason.
"""
import os
import sys

os.environ.setdefault("MUJOCO_GL", "egl")

import logging  # noqa: E402

import hydra  # noqa: E402
from omegaconf import DictConfig  # noqa: E402


@hydra.main(config_path="configs", config_name="eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    from percept.eval.cli import TaskBuildError, evaluate

    try:
        evaluate(cfg, config_root=os.path.join(os.path.dirname(os.path.abspath(__file__)), "configs"))
    except TaskBuildError as exc:
        print(f"eval.py: error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)


if __name__ == "__main__":
    main()
