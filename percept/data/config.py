"""Dataset-generation config: strict dict -> dataclass construction and the kind registry.

``generate_config_from_dict`` turns a plain mapping (e.g. a resolved Hydra config) into a
:class:`GenerateConfig`; an unknown key anywhere raises :class:`ConfigError` naming it and
listing the valid ones. ``dataset.kind`` picks the kind's config class.

>>> cfg = generate_config_from_dict({"dataset": {"kind": "pose_pairs", "parts": ["square_peg_square_hole"]}, "n": 8})
>>> cfg.kind, cfg.n, cfg.dataset.trans_range, cfg.out, cfg.shard
('pose_pairs', 8, (0.005, 0.005, 0.01), 'datasets/pose_pairs', '0/1')
>>> generate_config_from_dict({"dataset": {"kind": "pose_pairs"}, "n": "abc"})  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
ConfigError: generate config.n must be an integer, got 'abc'
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from typing import Any, Mapping

from percept.data.base import KindConfig
from percept.data.format import SCHEMA_VERSION
from percept.data.obb_keypoints import ObbKeypointsConfig, ObbKeypointsGenerator
from percept.data.pose_pairs import PosePairsConfig, PosePairsGenerator
from percept.data.ring_seg import RingSegConfig, RingSegGenerator
from percept.strict import ConfigError, check_keys, check_types, drop_nulls, from_dict, to_plain
from percept.util.registry import Registry
from percept.util.shard import parse_shard

#: kind -> (config class, generator class)
KINDS: Registry[tuple[type, type]] = Registry("dataset kind")
KINDS.add("ring_seg", (RingSegConfig, RingSegGenerator))
KINDS.add("obb_keypoints", (ObbKeypointsConfig, ObbKeypointsGenerator))
KINDS.add("pose_pairs", (PosePairsConfig, PosePairsGenerator))

#: Keys of earlier versions, with what replaced them (named in the error).
_RENAMED = {"shard_index": "shard=i/n", "num_shards": "shard=i/n"}


@dataclass
class GenerateConfig:
    """One generation run.

    kind / dataset: the dataset kind and its config. n: number of samples. seed: dataset
    seed (shard s uses ``np.random.default_rng([seed, s])``). shard_size: samples per shard
    (the last shard may hold fewer). out: dataset folder (None: ``datasets/<dataset.name>``,
    or ``datasets/<kind>`` without a name). compress: deflate the shards (smaller, slower to
    write, no memory-mapped reads). shard: ``"i/n"``: this process makes the shards s with
    ``s % n == i`` (for multirun / cluster fan-out; the same syntax as ``eval.py``). jobs:
    local worker processes. progress: show a progress bar.
    """

    kind: str
    dataset: KindConfig
    n: int = 1000
    seed: int = 0
    shard_size: int = 100
    out: str | None = None
    compress: bool = False
    shard: str = "0/1"
    jobs: int = 1
    progress: bool = True

    def __post_init__(self) -> None:
        check_types(self, "generate config")
        if self.n < 1 or self.shard_size < 1:
            raise ConfigError(f"n and shard_size must be >= 1, got n={self.n}, shard_size={self.shard_size}")
        try:
            parse_shard(self.shard)
        except ValueError as exc:
            raise ConfigError(f"generate config.{exc}") from None
        if self.jobs < 1:
            raise ConfigError(f"jobs must be >= 1, got {self.jobs}")
        if self.out is None:
            self.out = f"datasets/{self.dataset.name or self.kind}"

    @property
    def shard_index(self) -> int:
        return parse_shard(self.shard)[0]

    @property
    def num_shards(self) -> int:
        return parse_shard(self.shard)[1]

    @property
    def total_shards(self) -> int:
        return -(-self.n // self.shard_size)

    def content(self) -> dict:
        """Everything that determines the dataset's bytes (not where or how fast it is made)."""
        ds = to_plain(self.dataset)
        ds.pop("name", None)
        return {"schema_version": SCHEMA_VERSION, "kind": self.kind, "dataset": ds,
                "n": self.n, "seed": self.seed, "shard_size": self.shard_size, "compress": self.compress}

    def content_hash(self) -> str:
        blob = json.dumps(self.content(), sort_keys=True).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


def dataset_config_from_dict(values: Mapping[str, Any]) -> tuple[str, KindConfig]:
    """(kind, its Config) from a mapping; ``None`` values mean the defaults (see
    ``configs/dataset/*.yaml``). A camera given in part keeps the kind's preset and, unless
    a size or scale is given, its scale: ``dataset.camera.width=64 dataset.camera.height=64``
    renders the kind's camera at 64 x 64."""
    values = drop_nulls(dict(to_plain(values)))
    kind = values.pop("kind", None)
    if kind not in KINDS:
        raise ConfigError(f"dataset.kind must be one of {KINDS.names()}, got {kind!r}")
    cls = KINDS.get(kind)[0]
    cam = values.get("camera")
    if isinstance(cam, Mapping):
        default = cls().camera
        cam = dict(cam)
        if default.preset and "preset" not in cam:
            cam["preset"] = default.preset
            if not {"scale", "width", "height"} & set(cam):
                cam["scale"] = default.scale
        values["camera"] = cam
    return kind, from_dict(cls, values, "dataset")


def generate_config_from_dict(values: Mapping[str, Any]) -> GenerateConfig:
    """Build :class:`GenerateConfig` from a mapping (a resolved Hydra config or a dict); a
    ``None`` value means the dataclass default, so the YAML can list every key as null."""
    values = {k: v for k, v in dict(to_plain(values)).items() if v is not None}
    values.pop("hydra", None)
    for old, new in _RENAMED.items():
        if old in values:
            raise ConfigError(f"unknown key {old!r} in generate config: use {new}")
    if "dataset" not in values:
        raise ConfigError("generate config needs a 'dataset' section (with 'kind')")
    kind, ds = dataset_config_from_dict(values.pop("dataset"))
    values.pop("kind", None)
    valid = {f.name for f in dataclasses.fields(GenerateConfig)} - {"kind"}
    check_keys(values, valid, "generate config")
    try:
        return GenerateConfig(kind=kind, dataset=ds, **values)
    except TypeError as exc:
        raise ConfigError(f"invalid generate config: {exc}") from exc


def build_generator(cfg: GenerateConfig):
    """The kind's generator, with any failure to build it (an invalid camera size, a part
    that does not build, no GL) as a ConfigError naming the problem, so that ``generate``
    can build it before writing anything."""
    try:
        return make_generator(cfg)
    except Exception as exc:  # noqa: BLE001 - any failure to build is the config's
        raise ConfigError(f"dataset {cfg.kind!r} cannot be built: {type(exc).__name__}: {exc}") from exc


def generate_config_to_dict(cfg: GenerateConfig) -> dict:
    out = to_plain(cfg)
    out["dataset"] = {"kind": out.pop("kind"), **out["dataset"]}
    return out


def make_generator(cfg: GenerateConfig):
    """The kind's generator (builds one scene per part)."""
    return KINDS.get(cfg.kind)[1](cfg.dataset, cfg.seed)
