"""Tiny datasets for tests and 1-batch trainings, made in a few seconds.

>>> from percept.data.testing import tiny_dataset            # doctest: +SKIP
>>> root = tiny_dataset("pose_pairs", tmp_path)               # doctest: +SKIP
>>> PosePairDataset(root)[0]["image_a"].shape                 # doctest: +SKIP
torch.Size([3, 64, 64])

Each kind uses its default parts (ring_connector; D-sub A1-A3) at 64x64 pixels, 8
samples in shards of 4. Calling again with the same arguments reuses the dataset.
"""
from __future__ import annotations

from pathlib import Path

from percept.data.config import GenerateConfig, KINDS, generate_config_from_dict
from percept.data.generate import generate

TINY_SIZE = 64


def tiny_config(kind: str, root: str | Path, n: int = 8, shard_size: int = 4, size: int = TINY_SIZE,
                seed: int = 0, **dataset: object) -> GenerateConfig:
    """GenerateConfig of a tiny ``kind`` dataset in ``root/<kind>`` (dataset overrides as kwargs)."""
    KINDS.get(kind)  # an unknown kind raises, listing the valid ones
    ds = {"kind": kind, **dataset}
    cam = dict(ds.pop("camera", {}) or {})  # the kind's own camera preset (kept by the config builder)
    cam.setdefault("width", size)
    cam.setdefault("height", size)
    ds["camera"] = cam
    return generate_config_from_dict({"dataset": ds, "n": n, "shard_size": shard_size, "seed": seed,
                                      "out": str(Path(root) / kind), "progress": False})


def tiny_dataset(kind: str, root: str | Path, **kw) -> Path:
    """Generate (or reuse) a tiny ``kind`` dataset under ``root``; returns its folder."""
    cfg = tiny_config(kind, root, **kw)
    report = generate(cfg)
    if not report.complete:
        raise RuntimeError(f"tiny {kind} dataset in {cfg.out} did not complete")
    return Path(cfg.out)
