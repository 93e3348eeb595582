"""One training run: :func:`train` (what ``train.py`` calls) and the pieces it is built from.

Run folder ``cfg.out`` (default ``outputs/train/<experiment>``)::

    config.yaml            the resolved TrainConfig (model section as {name, ...})
    checkpoints/last.ckpt  Lightning checkpoint of the last epoch (resume point)
    checkpoints/best-*.ckpt  the best epoch by the kind's validation metric
    logs/version_N/metrics.csv   per-step train loss, per-epoch val metrics (one version per session;
                                 logs/tensorboard/ too when tensorboard is installed)
    model.pt               the percept checkpoint (percept.models.checkpoint) of the best weights,
                           with camera preset, input size, dataset checksum, command, test metrics
    metrics.json           the test-split metrics

Resume: ``resume=auto`` (default) continues from ``checkpoints/last.ckpt`` when it exists --
the global step, epoch, optimiser and scheduler state carry on -- so rerunning the same
command after an interruption finishes the run; ``resume=true`` requires it, ``resume=false``
refuses to run into a folder that has one.
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import lightning.pytorch as pl
import numpy as np
import torch
import yaml

from percept.data.readers import DatasetReader
from percept.models.base import MODELS
from percept.models.checkpoint import CheckpointMeta, load_model, read_checkpoint, save_checkpoint
from percept.models.siamese import receptacle_pivot
from percept.models.training.config import TrainConfig, train_config_to_dict
from percept.models.training.data import PerceptDataModule, dataset_info, round_size
from percept.models.training.modules import MODULES
from percept.strict import ConfigError, from_dict, to_plain


@dataclass
class TrainResult:
    """out: the run folder; checkpoint: the percept checkpoint (model.pt); test_metrics;
    global_step and epoch reached; resumed_from: the Lightning checkpoint continued, if any."""

    out: Path
    checkpoint: Path
    test_metrics: dict
    global_step: int
    epoch: int
    resumed_from: Path | None
    seconds: float


def input_size(cfg: TrainConfig, image_size: tuple[int, int]) -> tuple[int, int]:
    """The network input (H, W): data.crop, data.image_size, or the dataset's size rounded to the model's multiple."""
    if cfg.data.crop is not None:
        if cfg.model_name != "siamese":
            raise ValueError(f"data.crop is for the siamese model (pose_pairs), not {cfg.model_name!r}")
        return tuple(cfg.data.crop)
    if cfg.model_name == "obb_refine":  # box-aligned crops of the full-resolution image
        return tuple(cfg.model.crop_size)
    if cfg.data.train_crop is not None and cfg.model_name != "obb_keypoint":
        raise ValueError(f"data.train_crop is for the obb_keypoint detector, not {cfg.model_name!r}")
    if cfg.data.image_size is not None:
        return tuple(cfg.data.image_size)
    multiple = {"unet": 16, "obb_keypoint": getattr(cfg.model, "stride", 4)}.get(cfg.model_name, 1)
    if cfg.model_name == "unet" and getattr(cfg.model, "backbone", None):
        multiple = 32
    return round_size(image_size, multiple)


def data_module(cfg: TrainConfig, info: dict) -> PerceptDataModule:
    """The data module of ``cfg`` over its dataset (``info``: :func:`dataset_info` of it)."""
    return PerceptDataModule(cfg.data, cfg.data_kind, input_size(cfg, info["image_size"]),
                             refine=cfg.model if cfg.model_name == "obb_refine" else None)


def build_module(cfg: TrainConfig, dm: PerceptDataModule) -> pl.LightningModule:
    """The model (from cfg.model; a Siamese net's input_size follows the data) in its Lightning module."""
    model_cfg = cfg.model
    if cfg.model_name == "siamese":
        plain = {**to_plain(model_cfg), "input_size": list(dm.size)}
        if plain.get("pivot") is None:  # the receptacle, seen from the bottleneck (percept.models.siamese)
            plain["pivot"] = list(receptacle_pivot([c["T_HE_bottleneck"] for c in dm.info["meta"]["classes"]]))
        model_cfg = from_dict(type(model_cfg), plain, "model")
    net = MODELS.get(cfg.model_name)(model_cfg)
    cls = MODULES[cfg.model_name]
    if cfg.model_name == "obb_keypoint":
        (h0, w0), (h, w) = dm.info["image_size"], dm.size
        return cls(net, cfg.optim, cfg.trainer.max_epochs, scale=(w0 / w, h0 / h))
    if cfg.model_name == "siamese":
        meta = dm.info["meta"]
        T_star = np.array([c["T_HE_bottleneck"] for c in meta["classes"]])
        groups = _distractor_groups(cfg.data.root)
        return cls(net, cfg.optim, cfg.trainer.max_epochs, T_star, groups)
    return cls(net, cfg.optim, cfg.trainer.max_epochs)


def _distractor_groups(root: str) -> np.ndarray:
    """(N_images,) bool: image drawn with distractors."""
    return DatasetReader(root, kind="pose_pairs").column("distractor_group").astype(bool)


def _loggers(cfg: TrainConfig, out: Path) -> list:
    from lightning.pytorch.loggers import CSVLogger

    loggers = [CSVLogger(save_dir=str(out), name="logs")]
    want_tb = cfg.trainer.logger in ("tensorboard", "auto")
    try:
        import tensorboard  # noqa: F401
        has_tb = True
    except ImportError:
        has_tb = False
    if cfg.trainer.logger == "tensorboard" and not has_tb:
        raise ConfigError("trainer.logger=tensorboard but the tensorboard package is not installed (use csv or auto)")
    if want_tb and has_tb:
        from lightning.pytorch.loggers import TensorBoardLogger

        loggers.append(TensorBoardLogger(save_dir=str(out / "logs"), name="tensorboard"))
    return loggers


def warm_start(cfg: TrainConfig, module: pl.LightningModule) -> dict | None:
    """Load the weights of the percept checkpoint ``cfg.init`` into ``module.net``; returns
    what the new checkpoint records of it (None without init). Raises CheckpointError for a
    file of another kind, ConfigError where its constructor arguments differ from the run's
    (naming the keys)."""
    if cfg.init is None:
        return None
    src = load_model(cfg.init, expect_kind=cfg.model_name)
    mine, theirs = to_plain(module.net.config), to_plain(src.config)
    diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
    if diff:
        raise ConfigError(f"init={cfg.init}: its model differs from this run's in {diff} "
                          f"({', '.join(f'{k}: {theirs.get(k)!r} vs {mine.get(k)!r}' for k in diff)})")
    module.net.load_state_dict(src.state_dict(), strict=True)
    return init_record(cfg.init, src.meta)


def init_record(path: str, m: CheckpointMeta) -> dict:
    """What a checkpoint records of the checkpoint ``path`` (meta ``m``) it was warm-started from."""
    return {"path": str(path), "training_command": m.training_command, "dataset_checksum": m.dataset_checksum,
            "epochs": m.extra.get("epochs"), "wall_s": m.extra.get("wall_s_this_session"),
            "init": m.extra.get("init_from")}


def resume_point(cfg: TrainConfig, out: Path) -> Path | None:
    last = out / "checkpoints" / "last.ckpt"
    if cfg.resume is True and not last.is_file():
        raise ConfigError(f"resume=true but there is no {last}")
    if cfg.resume is False and last.is_file():
        raise ConfigError(f"{last} exists: rerun with resume=auto (or true) to continue it, or choose another out=")
    return last if last.is_file() else None


def make_trainer(cfg: TrainConfig, out: Path, monitor: str | None, mode: str) -> pl.Trainer:
    from lightning.pytorch.callbacks import ModelCheckpoint, TQDMProgressBar

    t = cfg.trainer
    ckpt = ModelCheckpoint(dirpath=str(out / "checkpoints"), filename="best-{epoch:03d}", monitor=monitor,
                           mode=mode, save_top_k=1, save_last=True, auto_insert_metric_name=False)
    callbacks = [ckpt] + ([TQDMProgressBar(refresh_rate=10)] if t.progress_bar else [])
    return pl.Trainer(accelerator=t.accelerator, devices=t.devices, strategy=t.strategy, num_nodes=t.num_nodes,
                      precision=t.precision, max_epochs=t.max_epochs, max_time=t.max_time,
                      limit_train_batches=t.limit_train_batches, limit_val_batches=t.limit_val_batches,
                      limit_test_batches=t.limit_test_batches, log_every_n_steps=t.log_every_n_steps,
                      enable_progress_bar=t.progress_bar, logger=_loggers(cfg, out), callbacks=callbacks,
                      gradient_clip_val=t.gradient_clip_val, deterministic=t.deterministic,
                      default_root_dir=str(out), enable_model_summary=t.progress_bar)


def train(cfg: TrainConfig) -> TrainResult:
    """Train ``cfg`` into ``cfg.out`` (resuming when asked / possible), test the best weights
    on the test split and write the percept checkpoint ``model.pt`` and ``metrics.json``."""
    t0 = time.time()
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.trainer.threads is not None:
        torch.set_num_threads(cfg.trainer.threads)
    pl.seed_everything(cfg.seed, workers=True, verbose=False)
    info = dataset_info(cfg.data.root)
    dm = data_module(cfg, info)
    module = build_module(cfg, dm)
    resumed = resume_point(cfg, out)
    init = (warm_start(cfg, module) if resumed is None
            else init_record(cfg.init, read_checkpoint(cfg.init)["meta"]) if cfg.init else None)
    (out / "config.yaml").write_text(yaml.safe_dump(train_config_to_dict(cfg), sort_keys=False))
    # without a validation split there is nothing to rank epochs by: the best is the last
    has_val = cfg.data.val_fraction > 0 and cfg.trainer.limit_val_batches != 0
    trainer = make_trainer(cfg, out, module.monitor if has_val else None, module.mode)
    trainer.fit(module, datamodule=dm, ckpt_path=str(resumed) if resumed else None)
    best = trainer.checkpoint_callback.best_model_path if trainer.checkpoint_callback else ""
    trainer.test(module, datamodule=dm, ckpt_path=best or None, verbose=False)
    metrics = {k: float(v) for k, v in module.test_metrics.items()}
    net = module.net.cpu().eval()
    meta = CheckpointMeta(
        camera_preset=info["camera_preset"], input_size=info["image_size"], in_channels=getattr(net.config, "in_channels", 3),
        dataset_checksum=info["checksum"], training_command=cfg.command, test_metrics=metrics,
        extra={"experiment": cfg.experiment, "dataset_kind": info["kind"], "dataset_root": str(Path(cfg.data.root).resolve()),
               "network_input_size": list(dm.size),
               "resize": ("box-aligned crop (bilinear), percept.models.obb_refine" if cfg.model_name == "obb_refine"
                          else "none: crop at full resolution" if cfg.data.crop else "bilinear (antialiased); masks nearest"),
               "crop": list(cfg.data.crop) if cfg.data.crop else None,
               "classes": [c.get("part", "") for c in info["meta"].get("classes", [])],
               "masked": cfg.data.masked if cfg.model_name == "siamese" else None,
               "split": {"val_fraction": cfg.data.val_fraction, "test_fraction": cfg.data.test_fraction,
                         "split_seed": cfg.data.split_seed},
               "epochs": int(trainer.current_epoch), "global_step": int(trainer.global_step),
               "best_lightning_checkpoint": Path(best).name if best else "",
               "wall_s_this_session": round(time.time() - t0, 1), "seed": cfg.seed,
               **({"init_from": init} if init else {})})
    path = save_checkpoint(out / "model.pt", net, meta)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1, sort_keys=True))
    return TrainResult(out, path, metrics, int(trainer.global_step), int(trainer.current_epoch), resumed,
                       time.time() - t0)
