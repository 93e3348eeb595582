"""Generate a synthetic dataset: ``python generate.py dataset=<name> n=<samples> out=datasets/<name>``.

    python generate.py dataset=ring_seg n=2000 jobs=2
    python generate.py dataset=pose_pairs n=12000 out=datasets/pose_pairs_12k
    python generate.py -m dataset=obb_keypoints n=4000 'shard=0/2,1/2' hydra/launcher=joblib

Rerunning a command resumes it (only missing or damaged shards are made). Keys:
percept/data/config.py (GenerateConfig; configs/generate.yaml lists them), the format:
datasets/README.md; the work is done by percept.data.generate.generate. A config error
(unknown key, a value of the wrong type, a dataset that cannot be built) prints one line
naming it and exits with code 1 before anything is written.
"""
import logging
import sys

import hydra
from omegaconf import DictConfig

import percept  # noqa: F401 - chooses the offscreen GL backend before anything imports mujoco


@hydra.main(config_path="configs", config_name="generate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    from percept.data.config import generate_config_from_dict
    from percept.data.generate import generate
    from percept.strict import ConfigError, to_plain

    plain = to_plain(cfg)
    if plain.get("out") is not None:
        plain["out"] = hydra.utils.to_absolute_path(plain["out"])
    try:
        gcfg = generate_config_from_dict(plain)
        if not plain.get("out"):
            gcfg.out = hydra.utils.to_absolute_path(gcfg.out)
        report = generate(gcfg)
    except ConfigError as exc:
        print(f"generate.py: error: {exc}", file=sys.stderr)
        sys.exit(1)
    state = "complete" if report.complete else "incomplete (other shards pending)"
    print(f"{gcfg.kind}: {len(report.generated)} shard(s) made, {len(report.skipped)} already present, "
          f"{report.seconds:.1f} s; dataset {state}: {report.out}")


if __name__ == "__main__":
    main()
