"""``evaluate(cfg)``: the plain function behind ``eval.py`` (a DictConfig or a dict).

Keys (configs/eval.yaml): ``suite`` (a suite body as composed by Hydra, or a name),
``task`` / ``controller`` / ``perturb`` (if any is set: one ad-hoc cell instead of the
suite; Hydra composes them as ``{name: body}``, a plain string also works), ``episodes``
(override every cell's count), ``jobs`` (None: all cores), ``seed``, ``videos``
(episodes filmed), ``out`` (None: ``outputs/eval/<suite>``, stable so that a rerun
resumes), ``shard`` (``"i/n"``), ``fresh`` (discard earlier results), ``progress``,
``config_root`` (None: the repository's ``configs/``).

A task that cannot be built (a missing or corrupt mesh, an invalid dimension or env key)
raises :class:`TaskBuildError` before any episode runs, and so does a run in which every
episode of a cell failed at setup (after the report is written); ``eval.py`` prints its
one-line reason and exits with :attr:`TaskBuildError.exit_code` (2).
"""
from __future__ import annotations

import datetime as _dt
import json
import os
import time
from pathlib import Path
from typing import Any, Mapping

from percept.eval.catalog import Catalog, check_keys, plain
from percept.eval.specs import Cell, Suite


class TaskBuildError(RuntimeError):
    """A task of the suite cannot be built; the message is one line naming the task and the
    reason (e.g. the mesh file). ``eval.py`` exits with ``exit_code``."""

    exit_code = 2


def _one_line(exc: BaseException) -> str:
    text = exc.args[0] if isinstance(exc, KeyError) and exc.args else str(exc)
    return " ".join(str(text).split())


def check_tasks(suite: Suite) -> None:
    """Build each distinct env config (a cell's task env with its controller's overrides) and
    part of ``suite`` once; raise :class:`TaskBuildError` for the first that fails."""
    from percept.eval.runner import cached_part, deep_merge, part_key
    from percept.sim.config import env_config_from_dict

    envs = set()
    for cell in suite.cells:
        env = deep_merge(cell.task.env, cell.controller.env)
        key = json.dumps(env, sort_keys=True, default=str)
        if key in envs:
            continue
        envs.add(key)
        try:
            cfg = env_config_from_dict(env)
            cached_part(cfg.scene.part, part_key(cfg.scene.part_dims))  # the build episodes reuse (jobs=1)
        except Exception as exc:  # noqa: BLE001 - any failure to build is the task's
            raise TaskBuildError(f"task {cell.task.name!r} cannot be built: {type(exc).__name__}: "
                                 f"{_one_line(exc)}") from exc


def check_setups(suite: Suite, records: list[dict]) -> None:
    """Raise :class:`TaskBuildError` if every episode of some cell failed at setup."""
    for cell in suite.cells:
        recs = [r for r in records if r.get("fingerprint") == cell.fingerprint]
        if recs and all(str(r.get("failure") or "").startswith("setup failed") for r in recs):
            raise TaskBuildError(f"every episode of {' x '.join(cell.key)} ({len(recs)}) failed at setup: "
                                 f"{' '.join(str(recs[0]['failure']).split())}")


KEYS = {"suite", "task", "controller", "perturb", "episodes", "jobs", "seed", "videos", "out", "shard",
        "fresh", "progress", "config_root"}


def _single(group: str, value: Any) -> tuple[str, dict | None]:
    """Hydra gives ``{name: body}``; Python callers may pass a name."""
    if isinstance(value, str):
        return value, None
    if isinstance(value, Mapping) and len(value) == 1:
        (name, body), = value.items()
        return str(name), body
    raise ValueError(f"{group} must be one name, got {value!r}")


def resolve_suite(cfg: Mapping[str, Any], catalog: Catalog) -> Suite:
    episodes = cfg.get("episodes")
    if any(cfg.get(k) for k in ("task", "controller", "perturb")):
        tname, tbody = _single("task", cfg.get("task") or "default")
        cname, cbody = _single("controller", cfg.get("controller") or "oracle")
        p = cfg.get("perturb") or "none"
        if isinstance(p, Mapping):
            names = list(p)
            cat = Catalog(catalog.root, {**catalog.local_perturb, **p})
            pert = cat.perturb(names)
        else:
            pert = catalog.perturb(p)
        cell = Cell(catalog.task(tname, tbody), catalog.controller(cname, cbody), pert, int(episodes or 1))
        return Suite("adhoc", [cell], [], f"{tname} x {cname} x {pert.name}")
    spec = cfg.get("suite") or "default"
    return catalog.suite(spec, episodes=episodes)


def default_out(suite: Suite, shard: str | None) -> Path:
    root = Path("outputs") / "eval" / suite.name
    if suite.name == "adhoc":
        root = root / "_".join(suite.cells[0].key).replace("+", "-")
    if shard:
        i, n = str(shard).split("/")
        root = root / f"shard-{i}of{n}"
    return root


def evaluate(cfg: Mapping[str, Any], config_root: str | Path | None = None) -> dict:
    """Run the configured suite; write results.jsonl, summary.json, report.md, config.yaml and
    suite.json into the output folder; print the tables; return the summary. ``config_root``:
    where the config groups live when ``cfg.config_root`` is unset (eval.py passes its own)."""
    from percept.eval.report import write_report
    from percept.eval.results import summarize, write_json
    from percept.eval.runner import run_suite

    cfg = plain(cfg)
    check_keys(cfg, KEYS, "eval config")
    os.environ.setdefault("MUJOCO_GL", "egl")
    catalog = Catalog(cfg.get("config_root") or config_root)
    suite = resolve_suite(cfg, catalog)
    check_tasks(suite)
    out = Path(cfg.get("out") or default_out(suite, cfg.get("shard")))
    out.mkdir(parents=True, exist_ok=True)
    _write_config(out, cfg, suite)
    t0 = time.perf_counter()
    records = run_suite(suite, out, jobs=cfg.get("jobs"), seed=int(cfg.get("seed") or 0),
                        videos=int(cfg.get("videos") or 0), progress=bool(cfg.get("progress", True)),
                        shard=cfg.get("shard"), fresh=bool(cfg.get("fresh", False)))
    wall = time.perf_counter() - t0
    cells = summarize(records, [c.key for c in suite.cells])
    meta = {"suite": suite.name, "description": suite.description, "out": str(out),
            "created": _dt.datetime.now().isoformat(timespec="seconds"), "wall_time_s": round(wall, 2),
            "jobs": cfg.get("jobs") or os.cpu_count(), "seed": int(cfg.get("seed") or 0),
            "shard": cfg.get("shard"), "episodes": len(records)}
    text, tables = write_report(out, suite.name, cells, records, suite.tables, meta, suite.skipped)
    summary = {**meta, "cells": cells, "tables": tables, "skipped": suite.skipped}
    write_json(out / "summary.json", summary)
    print(text)
    print(f"\n{len(records)} episodes in {wall:.1f} s -> {out}/report.md")
    check_setups(suite, records)
    return summary


def _write_config(out: Path, cfg: dict, suite: Suite) -> None:
    from percept.eval.results import write_json

    try:
        from omegaconf import OmegaConf

        text = OmegaConf.to_yaml(OmegaConf.create(cfg))
    except Exception:  # noqa: BLE001
        text = json.dumps(cfg, indent=2, default=str)
    tmp = out / "config.yaml.tmp"
    tmp.write_text(text)
    os.replace(tmp, out / "config.yaml")
    write_json(out / "suite.json", suite.to_plain())
