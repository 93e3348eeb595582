"""``evaluate(cfg)``: the plain function behind ``eval.py`` (a DictConfig or a dict).

Keys: :class:`percept.eval.config.EvalConfig` (``configs/eval.yaml`` lists them). A suite's
cells are changed like any key (``suite.cells.0.perturb=[none]``); ``suite=adhoc`` with
``cell.task`` / ``cell.controller`` / ``cell.perturb`` / ``cell.episodes`` runs one cell.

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

from percept.eval.catalog import Catalog
from percept.eval.config import EvalConfig, eval_config_from_dict
from percept.eval.results import write_json
from percept.eval.specs import Suite
from percept.strict import ConfigError, to_plain
from percept.util.io import write_text_atomic
from percept.util.shard import shard_label

ADHOC = "adhoc"  # the suite whose one cell ``cell.*`` sets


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


def resolve_suite(cfg: EvalConfig | Mapping[str, Any], catalog: Catalog) -> Suite:
    """The suite ``cfg`` selects, with ``cfg.cell`` filled into the one cell of ``suite=adhoc``
    (a list of perturbations there composes: ``[a, b]`` is the cell ``a+b``)."""
    if not isinstance(cfg, EvalConfig):
        cfg = eval_config_from_dict(cfg)
    body = catalog.raw("suite", cfg.suite) if isinstance(cfg.suite, str) else to_plain(cfg.suite)
    name = body.get("name") or (cfg.suite if isinstance(cfg.suite, str) else "suite")
    if cfg.cell:
        if name != ADHOC:
            raise ConfigError(f"cell.{sorted(cfg.cell)[0]} is set but suite={name}: cell.* picks the one cell of "
                              f"suite={ADHOC}; change suite {name}'s cells with suite.cells.<i>.<key>=...")
        cell = dict((body.get("cells") or [{}])[0])
        for k, v in cfg.cell.items():
            cell[k] = "+".join(str(x) for x in v) if k == "perturb" and isinstance(v, list) else v
        body = {**body, "cells": [cell]}
    return catalog.suite(body, episodes=cfg.episodes)


def default_out(suite: Suite, shard: str | None) -> Path:
    root = Path("outputs") / "eval" / suite.name
    if suite.name == ADHOC:
        root = root / "_".join(suite.cells[0].key).replace("+", "-")
    label = shard_label(shard)
    return root / label if label else root


def evaluate(cfg: EvalConfig | Mapping[str, Any], config_root: str | Path | None = None) -> dict:
    """Run the configured suite; write results.jsonl, summary.json, report.md, config.yaml and
    suite.json into the output folder; print the tables; return the summary. ``cfg``: an
    :class:`EvalConfig` or a mapping for :func:`eval_config_from_dict`; ``config_root``:
    where the config groups live when ``cfg.config_root`` is unset (eval.py passes its own)."""
    from percept.eval.report import write_report
    from percept.eval.results import summarize
    from percept.eval.runner import run_suite

    if not isinstance(cfg, EvalConfig):
        cfg = eval_config_from_dict(cfg)
    catalog = Catalog(cfg.config_root or config_root)
    try:
        suite = resolve_suite(cfg, catalog)
    except KeyError as exc:  # an unknown name (the message lists the valid ones)
        raise ConfigError(_one_line(exc)) from exc
    if suite.numerical:
        return evaluate_numerical(suite, cfg)
    check_tasks(suite)
    out = Path(cfg.out or default_out(suite, cfg.shard))
    out.mkdir(parents=True, exist_ok=True)
    _write_config(out, cfg, suite)
    t0 = time.perf_counter()
    records = run_suite(suite, out, jobs=cfg.jobs, seed=cfg.seed, videos=cfg.videos, progress=cfg.progress,
                        shard=cfg.shard, fresh=cfg.fresh)
    wall = time.perf_counter() - t0
    cells = summarize(records, [c.key for c in suite.cells])
    meta = {"suite": suite.name, "description": suite.description, "out": str(out),
            "created": _dt.datetime.now().isoformat(timespec="seconds"), "wall_time_s": round(wall, 2),
            "jobs": cfg.jobs or os.cpu_count(), "seed": cfg.seed, "shard": cfg.shard, "episodes": len(records)}
    text, tables = write_report(out, suite.name, cells, records, suite.tables, meta, suite.skipped,
                                suite.effect_kinds())
    summary = {**meta, "cells": cells, "tables": tables, "skipped": suite.skipped}
    write_json(out / "summary.json", summary)
    print(text)
    print(f"\n{len(records)} episodes in {wall:.1f} s -> {out}/report.md")
    check_setups(suite, records)
    return summary


def _write_config(out: Path, cfg: EvalConfig, suite: Suite) -> None:
    """The resolved config (every default filled in) and the suite it selected."""
    from omegaconf import OmegaConf

    write_text_atomic(out / "config.yaml", OmegaConf.to_yaml(OmegaConf.create(to_plain(cfg))))
    write_json(out / "suite.json", suite.to_plain())


def evaluate_numerical(suite: Suite, cfg: EvalConfig) -> dict:
    """A suite with ``numerical`` (no env episodes): ``module.run_numerical(params, out, seed)``
    writes its files into ``out`` and returns (text, summary); summary.json, config.yaml and
    suite.json go beside them as for episode suites. episodes and shard do not apply."""
    import importlib

    for key in ("episodes", "shard"):
        if getattr(cfg, key) is not None:
            raise ConfigError(f"suite {suite.name} is a numerical study: {key}= does not apply "
                              f"(set suite.numerical.params.<key> instead)")
    out = Path(cfg.out or default_out(suite, None))
    out.mkdir(parents=True, exist_ok=True)
    _write_config(out, cfg, suite)
    t0 = time.perf_counter()
    text, summary = importlib.import_module(suite.numerical["module"]).run_numerical(
        dict(suite.numerical["params"]), out, cfg.seed)
    meta = {"suite": suite.name, "description": suite.description, "out": str(out),
            "created": _dt.datetime.now().isoformat(timespec="seconds"),
            "wall_time_s": round(time.perf_counter() - t0, 2), "seed": cfg.seed}
    summary = {**meta, **summary}
    write_json(out / "summary.json", summary)
    print(text)
    return summary
