"""Model checkpoint files that load without Hydra (or Lightning, or the training code).

A checkpoint is one ``torch.save`` file of plain values and tensors only, read back with
``torch.load(weights_only=True)`` (no pickled classes; safetensors is not installed here)::

    {"format": "percept-model",
     "schema_version": 1,
     "kind": "unet" | "obb_keypoint" | "siamese",   # registry name
     "config": {...},                              # the model's constructor arguments
     "meta": {"camera_preset", "input_size" [H, W], "in_channels", "dataset_checksum",
              "training_command", "test_metrics" {name: float}, "extra" {...}},
     "state_dict": {name: tensor},
     "state_sha256": hex digest of the state_dict tensors (names, dtypes, shapes, bytes)}

:func:`save_checkpoint` writes it atomically (a reader sees the old file or the whole new
one). :func:`load_model` rebuilds the module in eval mode with ``model.meta`` set to the
:class:`CheckpointMeta`; every problem -- unreadable, truncated or corrupt bytes, another
format, a newer schema, a missing key, the wrong kind or camera preset, weights that do
not fit the config -- raises :class:`CheckpointError` naming the file and what is wrong.
:func:`check_input` refuses images of another camera preset, size or channel count.
"""
from __future__ import annotations

import hashlib
import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from percept.models.base import MODELS, _load_all, model_config
from percept.strict import ConfigError, from_dict, to_plain
from percept.util.io import write_bytes_atomic

FORMAT = "percept-model"
SCHEMA_VERSION = 1
TOP_KEYS = ("format", "schema_version", "kind", "config", "meta", "state_dict", "state_sha256")


class CheckpointError(ValueError):
    """A checkpoint file cannot be used; the message names the file and the reason."""


@dataclass
class CheckpointMeta:
    """What a model was trained on and how. camera_preset: the named camera preset of its
    training images; input_size: (H, W) px of the network input; in_channels: 3 RGB, 4 RGB-D;
    dataset_checksum: a digest identifying the training dataset (e.g. its meta.json
    sha256); training_command: the exact command line; test_metrics: name -> value;
    extra: anything else (plain JSON values)."""

    camera_preset: str
    input_size: tuple[int, int]
    in_channels: int = 3
    dataset_checksum: str = ""
    training_command: str = ""
    test_metrics: dict[str, float] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if len(self.input_size) != 2 or min(self.input_size) < 1:
            raise ValueError(f"input_size must be (H, W) > 0, got {self.input_size}")
        self.input_size = (int(self.input_size[0]), int(self.input_size[1]))


def _short(exc: BaseException, limit: int = 240) -> str:
    """The first lines of an exception message, at most ``limit`` characters."""
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit] + " ..."


def state_digest(state: dict[str, torch.Tensor]) -> str:
    """sha256 over the names, dtypes, shapes and bytes of ``state`` (in sorted name order)."""
    h = hashlib.sha256()
    for k in sorted(state):
        v = state[k].detach().cpu().contiguous()
        h.update(f"{k}|{v.dtype}|{tuple(v.shape)}|".encode())
        h.update(v.reshape(-1).view(torch.uint8).numpy().tobytes() if v.numel() else b"")
    return h.hexdigest()


def save_checkpoint(path: str | Path, model: nn.Module, meta: CheckpointMeta | dict) -> Path:
    """Write ``model`` (a registered model) and ``meta`` to ``path`` atomically; returns the path."""
    path = Path(path)
    kind = getattr(type(model), "kind", None)
    if kind is None or kind not in MODELS:
        raise CheckpointError(f"{path}: {type(model).__name__} is not a registered model")
    if not isinstance(meta, CheckpointMeta):
        try:
            meta = from_dict(CheckpointMeta, meta)
        except (ConfigError, TypeError) as exc:
            raise CheckpointError(f"{path}: invalid meta: {exc}") from None
    cfg_channels = getattr(model.config, "in_channels", meta.in_channels)
    if cfg_channels != meta.in_channels:
        raise CheckpointError(f"{path}: meta.in_channels={meta.in_channels} but the model takes {cfg_channels}")
    state = {k: v.detach().cpu().clone() for k, v in model.state_dict().items()}
    obj = {"format": FORMAT, "schema_version": SCHEMA_VERSION, "kind": kind,
           "config": model_config(model), "meta": to_plain(meta), "state_dict": state,
           "state_sha256": state_digest(state)}
    buf = io.BytesIO()
    torch.save(obj, buf)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(path, buf.getvalue())
    return path


def read_checkpoint(path: str | Path) -> dict:
    """The checked contents of a checkpoint file (see the module docstring); no module built."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises several types for truncated / corrupt zips
        raise CheckpointError(f"{path}: not a readable checkpoint (corrupt or truncated file?): "
                              f"{type(exc).__name__}: {_short(exc)}") from None
    if not isinstance(obj, dict) or obj.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a {FORMAT} checkpoint (format={obj.get('format') if isinstance(obj, dict) else type(obj).__name__!r})")
    missing = [k for k in TOP_KEYS if k not in obj]
    if missing:
        raise CheckpointError(f"{path}: missing key(s) {missing}")
    ver = obj["schema_version"]
    if not isinstance(ver, int) or ver > SCHEMA_VERSION:
        raise CheckpointError(f"{path}: schema_version {ver!r} is newer than this code reads ({SCHEMA_VERSION}); update percept")
    if ver < 1:
        raise CheckpointError(f"{path}: invalid schema_version {ver!r}")
    state = obj["state_dict"]
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise CheckpointError(f"{path}: state_dict is not a mapping of tensors")
    if state_digest(state) != obj["state_sha256"]:
        raise CheckpointError(f"{path}: weights do not match their recorded sha256 (corrupt file)")
    try:
        obj["meta"] = from_dict(CheckpointMeta, obj["meta"], "checkpoint meta")
    except (ConfigError, TypeError) as exc:
        raise CheckpointError(f"{path}: invalid meta: {exc}") from None
    return obj


def load_model(path: str | Path, expect_kind: str | None = None, camera_preset: str | None = None) -> nn.Module:
    """Rebuild the model stored at ``path`` in eval mode (on CPU), ``model.meta`` its
    :class:`CheckpointMeta`. expect_kind / camera_preset: refuse a file of another model
    kind / trained on another camera preset."""
    path = Path(path)
    obj = read_checkpoint(path)
    kind = obj["kind"]
    if expect_kind is not None and kind != expect_kind:
        raise CheckpointError(f"{path}: holds a {kind!r} model, expected {expect_kind!r}")
    meta: CheckpointMeta = obj["meta"]
    if camera_preset is not None and meta.camera_preset != camera_preset:
        raise CheckpointError(f"{path}: trained on camera preset {meta.camera_preset!r}, not {camera_preset!r}")
    _load_all()
    if kind not in MODELS:
        raise CheckpointError(f"{path}: unknown model kind {kind!r}; valid: {', '.join(MODELS.names())}")
    cls = MODELS.get(kind)
    try:
        model = cls(from_dict(cls.Config, obj["config"]))
        model.load_state_dict(obj["state_dict"], strict=True)
    except (ConfigError, RuntimeError, ValueError, TypeError, KeyError) as exc:
        raise CheckpointError(f"{path}: cannot rebuild {kind!r} from its config and weights: {_short(exc)}") from None
    model.meta = meta
    return model.eval()


def check_input(image: torch.Tensor | np.ndarray, meta: CheckpointMeta, camera_preset: str | None = None) -> None:
    """Refuse an image a model was not trained for. image: (H, W, C) numpy (an Observation's
    layout), or (C, H, W) / (N, C, H, W) torch; camera_preset: the preset the image came from
    (checked when given). Raises ValueError naming what differs."""
    if camera_preset is not None and camera_preset != meta.camera_preset:
        raise ValueError(f"image from camera preset {camera_preset!r}, model trained on {meta.camera_preset!r}")
    shape = tuple(image.shape)
    if isinstance(image, np.ndarray):
        hw, c = (shape[:2], shape[2] if len(shape) == 3 else 1)
    else:
        if len(shape) not in (3, 4):
            raise ValueError(f"image tensor of shape {shape}: expected (C, H, W) or (N, C, H, W)")
        hw, c = shape[-2:], shape[-3]
    if tuple(hw) != tuple(meta.input_size):
        raise ValueError(f"image of {hw[0]}x{hw[1]} px (HxW), model input is {meta.input_size[0]}x{meta.input_size[1]}"
                         f" (camera preset {meta.camera_preset!r})")
    if c != meta.in_channels:
        raise ValueError(f"image with {c} channels, model takes {meta.in_channels}")


def meta_of(model: nn.Module) -> CheckpointMeta:
    """The :class:`CheckpointMeta` of a model built by :func:`load_model`."""
    meta = getattr(model, "meta", None)
    if not isinstance(meta, CheckpointMeta):
        raise AttributeError(f"{type(model).__name__} carries no checkpoint meta (not built by load_model)")
    return meta


__all__ = ["CheckpointError", "CheckpointMeta", "SCHEMA_VERSION", "check_input", "load_model", "meta_of",
           "read_checkpoint", "save_checkpoint", "state_digest"]
