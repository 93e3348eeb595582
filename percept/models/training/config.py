"""Training configuration: the composed Hydra config -> dataclasses (defaults live here, once).

``train_config_from_dict(values)`` builds a :class:`TrainConfig` from a plain mapping (a
resolved Hydra config, or a dict in tests). Every section is strict: an unknown key is a
:class:`percept.strict.ConfigError` naming it and listing the valid ones. The ``model``
section is ``{name: <registered model>, <keys of that model's Config>}``; its keys are checked
against the model's own dataclass (``percept.models.<name>``), so model defaults also live once.

>>> cfg = train_config_from_dict({"experiment": "unet_ring", "model": {"name": "unet"},
...                               "data": {"root": "datasets/ring_seg"}})
>>> cfg.model_name, cfg.model.base_channels, cfg.data.batch_size, cfg.trainer.accelerator
('unet', 6, 8, 'cpu')
>>> train_config_from_dict({"model": {"name": "unet"}, "data": {"root": "x", "batch": 4}})  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
ConfigError: unknown key(s) ['batch'] in data; valid keys: [...]
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from percept.models.base import MODELS, _load_all
from percept.strict import ConfigError, check_types, from_dict, to_plain

#: model name -> the dataset kind it trains on
DATA_KIND = {"unet": "ring_seg", "obb_keypoint": "obb_keypoints", "obb_refine": "obb_keypoints", "siamese": "pose_pairs"}


@dataclass
class AugmentConfig:
    """Photometric augmentation of training images (the seed's: brightness, contrast,
    saturation; nothing that moves pixels, so every label stays valid). Each factor is drawn
    per image uniformly in [1 - x, 1 + x]; 0 disables that jitter."""

    enabled: bool = True
    brightness: float = 0.25
    contrast: float = 0.25
    saturation: float = 0.25

    def __post_init__(self) -> None:
        check_types(self, "data.augment")
        for k in ("brightness", "contrast", "saturation"):
            if not 0 <= getattr(self, k) < 1:
                raise ValueError(f"data.augment.{k} must be in [0, 1), got {getattr(self, k)}")


@dataclass
class DataConfig:
    """root: the dataset folder (made by generate.py). image_size: (H, W) the network sees;
    None = the dataset's size rounded to the model's multiple (U-Net 16, detector its
    stride), by bilinear resizing (labels in pixels are scaled with it). batch_size,
    num_workers: DataLoader settings. val_fraction, test_fraction: fractions of the source
    images held out (split by image: for pose_pairs, pairs are formed inside each split, so
    no image is in two splits); split_seed: the permutation's seed. pairs_per_epoch
    (pose_pairs): pairs drawn (without replacement, fresh each epoch) per training epoch;
    eval_pairs: fixed random pairs of the val / test splits (0 = all). masked (pose_pairs):
    multiply each image by its OBB mask (M_ei); False = the whole image (M_whole). by_group
    (pose_pairs): pair only images of the same part and distractor group. crop (pose_pairs
    only): (h, w) px; instead of resizing, both images of a pair are cropped at full resolution
    to the window of image A's box (:func:`percept.models.preprocess.crop_pair`); the network
    input is then ``crop`` (image_size must be unset). train_crop (obb_keypoints only): (h, w) px;
    each training image (after resizing to the input size) is cut to a random window of this
    size holding the receptacle's centre (:func:`percept.models.training.data.object_crop`);
    validation and test see the whole input. The detector is fully convolutional, so it trains
    on the crop and runs on the whole frame: 3-4x fewer pixels per training step."""

    root: str = ""
    image_size: tuple[int, int] | None = None
    crop: tuple[int, int] | None = None
    train_crop: tuple[int, int] | None = None
    batch_size: int = 8
    num_workers: int = 0
    val_fraction: float = 0.1
    test_fraction: float = 0.1
    split_seed: int = 0
    pairs_per_epoch: int = 4096
    eval_pairs: int = 1024
    masked: bool = True
    by_group: bool = True
    augment: AugmentConfig = field(default_factory=AugmentConfig)

    def __post_init__(self) -> None:
        check_types(self, "data")
        if not self.root:
            raise ValueError("data.root is required: the dataset folder, e.g. data.root=datasets/ring_seg")
        if self.batch_size < 1 or self.num_workers < 0 or self.pairs_per_epoch < 1 or self.eval_pairs < 0:
            raise ValueError("data.batch_size and pairs_per_epoch must be >= 1, num_workers and eval_pairs >= 0")
        if not (0 <= self.val_fraction < 1 and 0 <= self.test_fraction < 1 and self.val_fraction + self.test_fraction < 1):
            raise ValueError("data.val_fraction and test_fraction must be >= 0 with a sum < 1")
        if self.image_size is not None:
            self.image_size = (int(self.image_size[0]), int(self.image_size[1]))
        if self.crop is not None:
            if self.image_size is not None:
                raise ValueError("data.crop and data.image_size: set one (a crop is not resized)")
            if len(self.crop) != 2 or min(self.crop) < 1:
                raise ValueError(f"data.crop must be [h, w] > 0 px, got {self.crop}")
            self.crop = (int(self.crop[0]), int(self.crop[1]))
        if self.train_crop is not None:
            if len(self.train_crop) != 2 or min(self.train_crop) < 1:
                raise ValueError(f"data.train_crop must be [h, w] > 0 px, got {self.train_crop}")
            self.train_crop = (int(self.train_crop[0]), int(self.train_crop[1]))


@dataclass
class TrainerConfig:
    """Lightning Trainer settings (``trainer=cpu|gpu|ddp`` picks a preset file). accelerator,
    devices, strategy, num_nodes, precision: passed to ``lightning.Trainer`` as they are
    (``strategy=ddp`` is Lightning's own DistributedDataParallel). max_epochs; max_time
    ("DD:HH:MM:SS" or None); limit_*_batches: a fraction or a batch count per epoch.
    threads: torch CPU threads (None: torch's default). progress_bar: tqdm bar.
    logger: "csv", "tensorboard" (needs the tensorboard package), or "auto" (CSV, plus
    TensorBoard when installed). gradient_clip_val: None = off."""

    accelerator: str = "cpu"
    devices: Any = 1
    strategy: str = "auto"
    num_nodes: int = 1
    precision: str = "32-true"
    max_epochs: int = 10
    max_time: str | None = None
    limit_train_batches: Any = 1.0
    limit_val_batches: Any = 1.0
    limit_test_batches: Any = 1.0
    log_every_n_steps: int = 10
    threads: int | None = None
    progress_bar: bool = True
    logger: str = "auto"
    gradient_clip_val: float | None = None
    deterministic: bool = False

    def __post_init__(self) -> None:
        check_types(self, "trainer")
        if self.logger not in ("csv", "tensorboard", "auto"):
            raise ValueError(f"trainer.logger must be csv, tensorboard or auto, got {self.logger!r}")
        if self.max_epochs < 1:
            raise ValueError("trainer.max_epochs must be >= 1")


@dataclass
class OptimConfig:
    """AdamW with step size lr and weight_decay; scheduler
    "cosine" (to 1 % of lr over max_epochs) or "none"."""

    lr: float = 1e-3
    weight_decay: float = 1e-4
    scheduler: str = "cosine"

    def __post_init__(self) -> None:
        check_types(self, "optim")
        if self.scheduler not in ("cosine", "none"):
            raise ValueError(f"optim.scheduler must be cosine or none, got {self.scheduler!r}")


@dataclass
class TrainConfig:
    """One training run. experiment: its name (the default out folder). model_name / model:
    the registered model and its Config. out: run folder (None: outputs/train/<experiment>).
    resume: "auto" (continue from out/checkpoints/last.ckpt when it exists), true (it must
    exist), false (start afresh; an existing last.ckpt is an error, so nothing is overwritten
    by accident). seed: ``seed_everything``. command: the exact command line (recorded in the
    checkpoint). init: a percept checkpoint (model.pt) of the same model and constructor
    arguments whose weights start the run (a warm start: the optimiser and schedule start
    afresh; a resumed run continues from its Lightning checkpoint and ignores init)."""

    model_name: str
    model: Any
    data: DataConfig
    experiment: str = "train"
    trainer: TrainerConfig = field(default_factory=TrainerConfig)
    optim: OptimConfig = field(default_factory=OptimConfig)
    out: str | None = None
    resume: Any = "auto"
    seed: int = 0
    command: str = ""
    init: str | None = None

    def __post_init__(self) -> None:
        if self.resume not in ("auto", True, False):
            raise ConfigError(f"resume must be auto, true or false, got {self.resume!r}")
        if self.out is None:
            self.out = f"outputs/train/{self.experiment}"

    @property
    def data_kind(self) -> str:
        return DATA_KIND[self.model_name]


_TOP = {"experiment", "model", "data", "trainer", "optim", "out", "resume", "seed", "command", "init"}


def train_config_from_dict(values: Mapping[str, Any]) -> TrainConfig:
    """Build :class:`TrainConfig` from a mapping; ``None`` values mean the dataclass default
    (so YAML files can list keys as null). Raises ConfigError naming any unknown key."""
    values = {k: v for k, v in dict(to_plain(values)).items() if v is not None}
    values.pop("hydra", None)
    unknown = sorted(set(values) - _TOP)
    if unknown:
        raise ConfigError(f"unknown key(s) {unknown} in train config; valid keys: {sorted(_TOP)}")
    model = dict(values.pop("model", None) or {})
    name = model.pop("name", None)
    _load_all()
    if name not in MODELS:
        raise ConfigError(f"model.name must be one of {MODELS.names()}, got {name!r}")
    model_cfg = from_dict(MODELS.get(name).Config, {k: v for k, v in model.items() if v is not None}, "model")
    sections = {"data": DataConfig, "trainer": TrainerConfig, "optim": OptimConfig}
    built = {k: from_dict(cls, _drop_none(values.pop(k, None) or {}), k) for k, cls in sections.items()}
    try:
        return TrainConfig(model_name=name, model=model_cfg, **built, **values)
    except TypeError as exc:
        raise ConfigError(f"invalid train config: {exc}") from exc


def _drop_none(d: Mapping) -> dict:
    """Drop None values (None in YAML = the dataclass default), recursively."""
    return {k: (_drop_none(v) if isinstance(v, Mapping) else v) for k, v in d.items() if v is not None}


def train_config_to_dict(cfg: TrainConfig) -> dict:
    """Plain nested dict of a TrainConfig (the model section as ``{name, ...}``)."""
    out = to_plain(cfg)
    out["model"] = {"name": out.pop("model_name"), **out["model"]}
    return out


__all__ = ["AugmentConfig", "DATA_KIND", "DataConfig", "OptimConfig", "TrainConfig", "TrainerConfig",
           "train_config_from_dict", "train_config_to_dict"]
