"""Sharded, resumable, deterministic dataset generation.

``generate(cfg)`` makes the shards this process owns (``cfg.shard = "i/n"``: ``s % n == i``)
that are not already present and valid, in ``cfg.jobs`` local processes
(:mod:`percept.util.pool`: 'spawn', since EGL contexts do not survive fork; one scene set +
renderer per worker; the workers die with the parent), then writes ``meta.json`` if every
shard of the dataset is present. The generator is built (and so the config validated:
camera size, parts, renderer) before anything is written. Shard s is made from
``np.random.default_rng([seed, s])`` alone, so a shard's bytes do not depend on which
process made it, in which order, or how often generation was interrupted.

Resume rule: a shard counts as done when its record ``shard_XXXXX.json`` exists, belongs
to this config (``config_hash``) and the shard's size and sha256 match it; anything else
is (re)generated. The record is written after the shard's rename, so a crash between the
two just regenerates that shard.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from percept.data.config import (
    GenerateConfig,
    build_generator,
    generate_config_from_dict,
    generate_config_to_dict,
    make_generator,
)
from percept.data.format import (
    CONFIG_NAME,
    META_NAME,
    SCHEMA_VERSION,
    DatasetError,
    read_json,
    record_name,
    sha256_file,
    shard_name,
    write_json_atomic,
    write_shard,
)
from percept.data.schema_docs import LABEL_DOCS
from percept.util.pool import imap_unordered
from percept.util.progress import progress


@dataclass
class GenerateReport:
    """What one ``generate`` call did. timings: (shard, start, end, cpu): wall-clock start and
    end (s, ``time.time``) and the CPU seconds its process spent on the shard."""

    out: Path
    generated: list[int] = field(default_factory=list)
    skipped: list[int] = field(default_factory=list)
    complete: bool = False
    seconds: float = 0.0
    timings: list[tuple[int, float, float, float]] = field(default_factory=list)


def shard_count(cfg: GenerateConfig, index: int) -> int:
    return min(cfg.shard_size, cfg.n - index * cfg.shard_size)


def make_shard(gen, cfg: GenerateConfig, index: int, out: Path, on_sample=None) -> dict:
    """Generate, write and record shard ``index``; returns its record."""
    schema = gen.arrays()
    n = shard_count(cfg, index)
    bufs = {k: np.zeros((n, *shape), dtype) for k, (dtype, shape) in schema.items()}
    rng = np.random.default_rng([cfg.seed, index])
    counts: dict[str, int] = {}
    for j in range(n):
        s = gen.sample(rng, index * cfg.shard_size + j)
        for k in schema:
            bufs[k][j] = s[k]
        counts[str(s["class_id"])] = counts.get(str(s["class_id"]), 0) + 1
        if on_sample is not None:
            on_sample()
    sha, size = write_shard(out / shard_name(index), bufs, compress=cfg.compress)
    record = {"index": index, "file": shard_name(index), "n": n, "sha256": sha, "bytes": size,
              "config_hash": cfg.content_hash(), "class_counts": counts}
    write_json_atomic(out / record_name(index), record)
    return record


def shard_is_valid(out: Path, index: int, cfg: GenerateConfig, expected_n: int) -> dict | None:
    """The shard's record if the shard is complete and matches it, else None."""
    rec_path, path = out / record_name(index), out / shard_name(index)
    if not rec_path.is_file() or not path.is_file():
        return None
    try:
        rec = read_json(rec_path, "shard record")
    except DatasetError:
        return None
    if rec.get("config_hash") != cfg.content_hash() or rec.get("n") != expected_n:
        return None
    if path.stat().st_size != rec.get("bytes") or sha256_file(path) != rec.get("sha256"):
        return None
    return rec


def _prepare_out(cfg: GenerateConfig, out: Path) -> None:
    """Create ``out`` and its config.json, or check that the one there is this config's."""
    out.mkdir(parents=True, exist_ok=True)
    header = {"schema_version": SCHEMA_VERSION, "config_hash": cfg.content_hash(), "content": cfg.content()}
    path = out / CONFIG_NAME
    if path.is_file():
        old = read_json(path, "config.json")
        if old.get("config_hash") != header["config_hash"]:
            raise DatasetError(
                f"{path}: this folder holds a dataset made with a different config "
                f"(hash {old.get('config_hash')} != {header['config_hash']}); use another out= or delete the folder")
    else:
        write_json_atomic(path, header)


def _clean_tmp(out: Path, index: int) -> None:
    for stem in (shard_name(index), record_name(index)):
        for p in out.glob(f"{stem}.tmp-*"):
            p.unlink(missing_ok=True)


# --- worker processes -----------------------------------------------------------------
_WORKER: dict = {}


def _init_worker(cfg_dict: dict) -> None:
    cfg = generate_config_from_dict(cfg_dict)
    _WORKER["cfg"] = cfg
    _WORKER["gen"] = make_generator(cfg)


def _run_shard(job: tuple[int, str]) -> tuple[dict, float, float, float]:
    index, out = job
    t0, c0 = time.time(), time.process_time()
    rec = make_shard(_WORKER["gen"], _WORKER["cfg"], index, Path(out))
    return rec, t0, time.time(), time.process_time() - c0


def finalize(cfg: GenerateConfig, out: Path, gen=None, gen_meta: tuple[dict, dict] | None = None) -> bool:
    """Write meta.json if every shard is present and valid; returns whether it did.

    The scene-dependent part of the metadata comes from ``gen`` or ``gen_meta`` (``(meta(),
    arrays())`` of a generator), else from a generator built here (no rendering)."""
    records = []
    for s in range(cfg.total_shards):
        rec = shard_is_valid(out, s, cfg, shard_count(cfg, s))
        if rec is None:
            return False
        records.append(rec)
    own = gen is None and gen_meta is None
    if own:
        gen = make_generator(cfg)
    try:
        extra, schema = gen_meta if gen_meta is not None else (gen.meta(), gen.arrays())
        per_class: dict[str, int] = {}
        for r in records:
            for k, v in r["class_counts"].items():
                per_class[k] = per_class.get(k, 0) + v
        arrays = {k: {"dtype": d, "shape": list(s)} for k, (d, s) in schema.items()}
        meta = {
            "schema_version": SCHEMA_VERSION, "kind": cfg.kind, "seed": cfg.seed,
            "generator": {"config": cfg.content(), "config_hash": cfg.content_hash()},
            "arrays": arrays,
            "labels": {k: LABEL_DOCS[cfg.kind].get(k, LABEL_DOCS["common"].get(k, "")) for k in arrays},
            "frames": LABEL_DOCS["frames"],
            "shards": [{"file": r["file"], "n": r["n"], "sha256": r["sha256"], "bytes": r["bytes"]} for r in records],
            "counts": {"samples": cfg.n, "shards": cfg.total_shards, "shard_size": cfg.shard_size,
                       "per_class": per_class},
            **extra,
        }
    finally:
        if own:
            gen.close()
    write_json_atomic(out / META_NAME, meta)
    return True


def generate(cfg: GenerateConfig, on_progress=None) -> GenerateReport:
    """Make this process's missing shards, then meta.json when the dataset is complete.
    Nothing is written before the generator is built (a config that cannot be built is a
    ConfigError and leaves ``cfg.out`` untouched)."""
    t_start = time.time()
    out = Path(cfg.out)
    gen = build_generator(cfg)  # validates camera, parts and renderer before any file exists
    try:
        report = _generate(cfg, out, gen, on_progress)
    finally:
        gen.close()
    report.seconds = time.time() - t_start
    return report


def _generate(cfg: GenerateConfig, out: Path, gen, on_progress) -> GenerateReport:
    _prepare_out(cfg, out)
    mine = [s for s in range(cfg.total_shards) if s % cfg.num_shards == cfg.shard_index]
    report = GenerateReport(out=out)
    todo = []
    for s in mine:
        (report.skipped if shard_is_valid(out, s, cfg, shard_count(cfg, s)) else todo).append(s)
    if todo:
        (out / META_NAME).unlink(missing_ok=True)
    for s in todo:
        (out / record_name(s)).unlink(missing_ok=True)
        _clean_tmp(out, s)
    bar = progress(sum(shard_count(cfg, s) for s in todo), f"{cfg.kind} shard {cfg.shard}", unit="sample",
                   enabled=cfg.progress)
    if cfg.jobs == 1 or len(todo) <= 1:  # in this process, with the generator built above
        for s in todo:
            t0, c0 = time.time(), time.process_time()
            make_shard(gen, cfg, s, out, on_sample=lambda: bar.update(1))
            report.generated.append(s)
            report.timings.append((s, t0, time.time(), time.process_time() - c0))
            if on_progress:
                on_progress(s)
    else:
        # Workers die with this process (a killed generate.py leaves no worker writing shards);
        # an error terminates them at once, and the shards already finished stay valid.
        for rec, t0, t1, cpu in imap_unordered(_run_shard, [(s, str(out)) for s in todo], cfg.jobs,
                                               initializer=_init_worker,
                                               initargs=(generate_config_to_dict(cfg),)):
            s = rec["index"]
            report.generated.append(s)
            report.timings.append((s, t0, t1, cpu))
            bar.update(rec["n"])
            if on_progress:
                on_progress(s)
    bar.close()
    report.complete = finalize(cfg, out, gen)
    report.generated.sort()
    return report
