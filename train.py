"""Train a perception model: ``python train.py experiment=<name> data.root=<dataset> [key=value ...]``.

    python train.py experiment=unet_ring data.root=datasets/ring_seg trainer.max_epochs=30
    python train.py experiment=siamese_ei data.root=datasets/pose_pairs trainer.max_epochs=20 trainer=gpu
    python train.py experiment=obb_keypoint data.root=datasets/obb_keypoints out=outputs/train/det_a
    python train.py experiment=obb_keypoint data.root=datasets/obb_keypoints init=checkpoints/obb_keypoint.pt

Experiments: configs/experiment/ (unet_ring, obb_keypoint, siamese_ei, siamese_whole). Keys:
percept/models/training/config.py (TrainConfig; configs/train.yaml lists them). Rerunning a
command resumes it from <out>/checkpoints/last.ckpt. The work is done by
percept.models.training.run.train; the run folder's layout is in its docstring. A config
error (unknown key, wrong value, missing dataset) prints one line naming it and exits with 1.
"""
import logging
import shlex
import sys

import hydra
from omegaconf import DictConfig

import percept  # noqa: F401 - chooses the offscreen GL backend before anything imports mujoco


@hydra.main(config_path="configs", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> None:
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    from percept.data.format import DatasetError
    from percept.models.checkpoint import CheckpointError
    from percept.models.training.config import train_config_from_dict
    from percept.models.training.run import train
    from percept.strict import ConfigError, to_plain

    from omegaconf import OmegaConf

    if OmegaConf.is_missing(cfg.data, "root"):
        print("train.py: error: data.root is required (the dataset folder, e.g. data.root=datasets/ring_seg)", file=sys.stderr)
        sys.exit(1)
    plain = to_plain(cfg)
    if plain.get("out") is not None:
        plain["out"] = hydra.utils.to_absolute_path(plain["out"])
    if plain.get("init") is not None:
        plain["init"] = hydra.utils.to_absolute_path(plain["init"])
    if plain.get("data", {}).get("root"):
        plain["data"]["root"] = hydra.utils.to_absolute_path(plain["data"]["root"])
    plain["command"] = shlex.join(["python", "train.py", *sys.argv[1:]])
    try:
        tcfg = train_config_from_dict(plain)
        result = train(tcfg)
    except (ConfigError, DatasetError, CheckpointError) as exc:
        print(f"train.py: error: {exc}", file=sys.stderr)
        sys.exit(1)
    shown = {k: round(v, 4) for k, v in result.test_metrics.items() if "_zero_" not in k and not k.startswith("near_")}
    print(f"{tcfg.experiment}: {result.epoch} epoch(s), step {result.global_step}, {result.seconds:.0f} s; "
          f"checkpoint {result.checkpoint}; test: {shown}")


if __name__ == "__main__":
    main()
