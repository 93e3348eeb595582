"""Plain dataclasses describing what an evaluation runs: tasks, controllers, perturbations,
cells (task x controller x perturbation x episodes), seed tables and suites.

They hold only plain values (dicts, lists, numbers, strings) so they pickle to worker
processes and serialise to ``suite.json`` next to the results.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class TaskSpec:
    """A task: an EnvConfig as a plain dict (built strictly by ``env_config_from_dict``) and
    per-episode limits: simulated seconds and wall-clock seconds."""

    name: str
    env: dict = field(default_factory=dict)
    max_sim_s: float = 30.0
    max_wall_s: float = 300.0
    description: str = ""


@dataclass
class ControllerSpec:
    """``name``: label used in results (the config file name); ``kind``: registry name
    (:func:`percept.control.controller_names`); ``params``: its Config fields; ``env``:
    EnvConfig overrides the controller needs (e.g. ``obs_cameras``); ``module``: a module to
    import first (it registers ``kind``; for controllers outside ``percept.control``).
    ``checkpoints``: ``{param: sha256}`` of every file the controller loads (see
    :func:`checkpoint_hashes`), so a retrained model gives a new cell fingerprint."""

    name: str
    kind: str
    params: dict = field(default_factory=dict)
    env: dict = field(default_factory=dict)
    description: str = ""
    module: str = ""
    checkpoints: dict = field(default_factory=dict)


def checkpoint_names(config_cls: type) -> list[str]:
    """The fields of a controller's Config that are checkpoint paths: those it declares in
    the class attribute ``checkpoint_params`` and every field whose name ends in ``checkpoint``."""
    import dataclasses

    names = [f.name for f in dataclasses.fields(config_cls)]
    declared = list(getattr(config_cls, "checkpoint_params", ()))
    unknown = [n for n in declared if n not in names]
    if unknown:
        raise ValueError(f"{config_cls.__name__}.checkpoint_params names {unknown}, not fields of the config")
    return sorted(set(declared) | {n for n in names if n.endswith("checkpoint")})


def checkpoint_hashes(config, where: str = "controller") -> dict[str, str]:
    """``{param: sha256 of the file}`` for every checkpoint path set in ``config`` (a
    controller Config instance; unset = None or ""). A missing file is a
    ``FileNotFoundError`` naming the param and the path."""
    from pathlib import Path

    out = {}
    for name in checkpoint_names(type(config)):
        path = getattr(config, name)
        if path in (None, ""):
            continue
        p = Path(str(path)).expanduser()
        if not p.is_file():
            raise FileNotFoundError(f"{where}.params.{name}: checkpoint file {str(p)!r} does not exist")
        h = hashlib.sha256()
        with open(p, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        out[name] = h.hexdigest()
    return out


@dataclass
class PerturbSpec:
    """``name``: label, ``a+b`` for compositions, ``none`` when empty. ``effects``: ordered
    ``[kind, params]`` pairs (see :mod:`percept.eval.perturb`)."""

    name: str = "none"
    effects: list = field(default_factory=list)


@dataclass
class Cell:
    task: TaskSpec
    controller: ControllerSpec
    perturb: PerturbSpec
    episodes: int = 1

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.task.name, self.controller.name, self.perturb.name)

    @property
    def fingerprint(self) -> str:
        """Hash of everything that defines the cell's episodes (not the episode count),
        including the sha256 of every checkpoint file its controller loads: a record is
        reused on a rerun only if its fingerprint matches."""
        payload = {
            "task": self.task.max_sim_s,
            "env": _resolved_env(self.task.env, self.controller.env),  # task env + controller overrides
            "controller": [self.controller.kind, self.controller.params, self.controller.module],
            "checkpoints": self.controller.checkpoints,
            "perturb": self.perturb.effects,
            "labels": list(self.key),
        }
        blob = json.dumps(payload, sort_keys=True, default=str).encode()
        return hashlib.sha1(blob).hexdigest()[:12]


def _resolved_env(task_env: dict, controller_env: dict) -> Any:
    """The full EnvConfig (defaults filled in) the cell's episodes start from, as plain values,
    so that a changed default changes the fingerprint; the raw dicts if they do not build."""
    from percept.eval.runner import deep_merge
    from percept.sim.config import env_config_from_dict
    from percept.strict import to_plain

    merged = deep_merge(task_env, controller_env)
    try:
        return to_plain(env_config_from_dict(merged))
    except Exception:  # noqa: BLE001 - an unbuildable task is reported by the harness, not here
        return merged


@dataclass
class TableSpec:
    """A seed table reproduced by a suite.

    rows / columns: lists of ``{label, task?, controller?, perturb?}`` selectors (values a
    name or a list of names pooled together). An entry selects the cells matching its row,
    its column and, if ``split`` is given, each split selector in turn (entries then read
    ``a/b`` as in EA-CTFVS Table 2). ``metric``: ``count`` (k/n), ``rate`` (0.00-1.00) or
    ``median_sim_s`` (seconds over successful episodes). ``published``: the paper's entries,
    one list per row, aligned with ``columns``. ``row_header``: titles of the label columns.
    A ``perturb`` named by both the row and the column (or split) is their composition, row
    first (``a+b``): a grid of two effects, such as EA-CTFVS's Table 1 (tilt x shift); any other
    key set twice must agree.
    """

    title: str
    rows: list = field(default_factory=list)
    columns: list = field(default_factory=list)
    published: list = field(default_factory=list)
    metric: str = "count"
    split: list = field(default_factory=list)
    row_header: list = field(default_factory=lambda: [""])
    episodes: int | None = None
    source: str = ""
    note: str = ""


@dataclass
class Suite:
    name: str
    cells: list[Cell] = field(default_factory=list)
    tables: list[TableSpec] = field(default_factory=list)
    description: str = ""
    skipped: list[str] = field(default_factory=list)  # cells not run (pending names), why
    # {module, params}: a numerical study run instead of env episodes (then no cells), e.g.
    # Insert-One's Fig. 4; ``module.run_numerical(params, out, seed)`` does the work.
    numerical: dict = field(default_factory=dict)

    def effect_kinds(self) -> dict[str, list[str]]:
        """Perturbation name -> its effect kinds, over the suite's cells (for the report)."""
        return {c.perturb.name: [k for k, _ in c.perturb.effects] for c in self.cells}

    def to_plain(self) -> dict[str, Any]:
        d = asdict(self)
        for c, cell in zip(d["cells"], self.cells):
            c["fingerprint"] = cell.fingerprint
        return d

    @staticmethod
    def from_plain(d: dict[str, Any]) -> "Suite":
        cells = [Cell(TaskSpec(**c["task"]), ControllerSpec(**c["controller"]), PerturbSpec(**c["perturb"]),
                      c["episodes"]) for c in d.get("cells", [])]
        tables = [TableSpec(**t) for t in d.get("tables", [])]
        return Suite(d["name"], cells, tables, d.get("description", ""), list(d.get("skipped", [])),
                     dict(d.get("numerical") or {}))
