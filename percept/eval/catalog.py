"""Names -> specs: the config groups ``configs/{task,controller,perturb,suite}/*.yaml``.

Hydra composes ``configs/eval.yaml`` and the chosen suite (so every suite key, its cells
included, can be overridden on the command line); the cells name tasks, controllers and
perturbations, and this catalog is the one place that reads those files and builds the
specs. Every unknown name raises ``KeyError`` listing the valid ones and every unknown key
a ``ConfigError``.

* task: ``{description, env, max_sim_s, max_wall_s}`` (defaults: :class:`TaskSpec`). Every
  registered part pair is also a task of the same name (``env.scene.part``, described by its
  builder's docstring), so task files exist only where they add something (an alias such as
  ``default``, limits, part dimensions); ``"*"`` in a suite means every part pair.
* controller: ``{description, controller (registry name; default the file name), params, env,
  module (imported first, for plug-in controllers)}``.
* perturb: ``{description, effects: {kind: params}}``; ``"a+b"`` composes; ``none`` is empty.
* suite: :class:`SuiteBody`; see :func:`Catalog.suite`. A suite's ``tasks``, ``controllers``
  and ``perturbations`` map names to bodies that are deep-merged over the files of those
  names (or define new names), e.g. ``+suite.tasks.user_mesh.env.scene.part_dims.object_mesh=/p.stl``.
"""
from __future__ import annotations

import copy
import itertools
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

from percept.eval.perturb import build_effect, validate_effects
from percept.eval.runner import deep_merge as _deep_merge
from percept.eval.specs import Cell, ControllerSpec, PerturbSpec, Suite, TableSpec, TaskSpec, checkpoint_hashes
from percept.strict import ConfigError, check_keys, check_types, from_dict, to_plain

CONFIG_ROOT = Path(__file__).resolve().parents[2] / "configs"
GROUPS = ("task", "controller", "perturb", "suite")
_KEYS = {
    "task": {"description", "env", "max_sim_s", "max_wall_s"},
    "controller": {"description", "controller", "params", "env", "module"},
    "perturb": {"description", "effects"},
}
_CELL_KEYS = {"task", "controller", "perturb", "episodes"}
_TABLE_KEYS = {"title", "rows", "columns", "published", "metric", "split", "row_header", "episodes", "source", "note"}
_SELECT_KEYS = ("task", "controller", "perturb")


#: OmegaConf containers / tuples -> plain dicts and lists (kept importable under this name).
plain = to_plain


@dataclass
class SuiteBody:
    """A suite file (or the body Hydra composed). ``episodes``: every cell's count unless the
    cell sets its own (>= 1). ``cells``: ``{task, controller, perturb, episodes}`` selectors
    (each value a name or a list: the product is taken). ``tables``: seed tables
    (:class:`TableSpec`). ``pending``: names later issues add (cells using them are skipped
    with a note). ``tasks`` / ``controllers`` / ``perturbations``: inline bodies by name.
    ``numerical``: ``{module, params}``, a study that runs no env episodes (no cells or tables
    then): ``module.check_params(params)`` validates it here, ``module.run_numerical(params,
    out, seed)`` runs it (:func:`percept.eval.cli.evaluate`)."""

    name: str = ""
    description: str = ""
    episodes: int = 1
    cells: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    pending: list = field(default_factory=list)
    tasks: dict = field(default_factory=dict)
    controllers: dict = field(default_factory=dict)
    perturbations: dict = field(default_factory=dict)
    numerical: dict = field(default_factory=dict)


_NUMERICAL_KEYS = {"module", "params"}


def _numerical(body: SuiteBody, name: str) -> dict:
    """A numerical suite's ``{module, params}``, checked: the module imports and accepts the params."""
    import importlib

    check_keys(body.numerical, _NUMERICAL_KEYS, f"suite {name} numerical")
    if body.cells or body.tables:
        raise ConfigError(f"suite {name}: a numerical suite has no cells or tables")
    module = importlib.import_module(str(body.numerical.get("module") or ""))
    params = to_plain(body.numerical.get("params") or {})
    module.check_params(params)
    return {"module": module.__name__, "params": params}


def _episodes(n: Any, where: str) -> int:
    """A cell's episode count: an int >= 1, else a ConfigError naming the cell."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"{where}: episodes must be an integer >= 1, got {n!r}")
    return n


def load_yaml(path: Path) -> dict:
    from omegaconf import OmegaConf

    return plain(OmegaConf.load(path)) or {}


def _as_list(v) -> list:
    return list(v) if isinstance(v, (list, tuple)) else [v]


class Catalog:
    """Resolve names in ``root`` (default: the repository's ``configs/``). ``tasks``,
    ``controllers``, ``perturbations``: inline bodies by name, deep-merged over the files."""

    def __init__(self, root: str | Path | None = None, perturbations: Mapping[str, Any] | None = None,
                 tasks: Mapping[str, Any] | None = None, controllers: Mapping[str, Any] | None = None):
        if root is None:
            root = CONFIG_ROOT if CONFIG_ROOT.is_dir() else Path.cwd() / "configs"
        self.root = Path(root)
        self.local_perturb = dict(perturbations or {})
        self.local = {"task": dict(tasks or {}), "controller": dict(controllers or {})}

    # --- listing ---------------------------------------------------------------
    def files(self, group: str) -> dict[str, Path]:
        d = self.root / group
        return {p.stem: p for p in sorted(d.glob("*.yaml"))} if d.is_dir() else {}

    def names(self, group: str) -> list[str]:
        names = set(self.files(group)) | set(self.local.get(group, {}))
        if group == "task":
            names |= set(self.part_names())
        if group == "perturb":
            names |= set(self.local_perturb) | {"none"}
        return sorted(names)

    @staticmethod
    def part_names() -> list[str]:
        from percept.sim.parts import part_names

        return part_names()

    def raw(self, group: str, name: str) -> dict:
        files = self.files(group)
        if name not in files:
            raise KeyError(f"unknown {group} {name!r}; valid {group} names: {', '.join(self.names(group))}")
        d = load_yaml(files[name])
        check_keys(d, _KEYS[group] if group in _KEYS else [f.name for f in fields(SuiteBody)], str(files[name]))
        return d

    # --- resolution ---------------------------------------------------------------
    def task(self, name: str, values: Mapping | None = None) -> TaskSpec:
        if values is None:
            if name in self.files("task"):
                values = self.raw("task", name)
            elif name in self.part_names():
                values = {"description": _part_description(name), "env": {"scene": {"part": name}}}
            elif name not in self.local["task"]:
                raise KeyError(f"unknown task {name!r}; valid task names: {', '.join(self.names('task'))}")
            else:
                values = {}
            values = _deep_merge(values, to_plain(self.local["task"].get(name) or {}))
        values = to_plain(values)
        check_keys(values, _KEYS["task"], f"task {name}")
        from percept.sim.config import env_config_from_dict

        env_config_from_dict(values.get("env") or {})  # unknown keys fail here, naming the key
        spec = from_dict(TaskSpec, {**values, "name": name, "env": values.get("env") or {}}, f"task {name}")
        check_types(spec, f"task {name}")
        spec.max_sim_s, spec.max_wall_s = float(spec.max_sim_s), float(spec.max_wall_s)
        if not (spec.max_sim_s > 0 and spec.max_wall_s > 0):
            raise ConfigError(f"task {name}: max_sim_s and max_wall_s must be > 0")
        return spec

    def controller(self, name: str, values: Mapping | None = None) -> ControllerSpec:
        from percept.control import controller_class

        if values is None:
            values = self.raw("controller", name) if name in self.files("controller") else {"controller": name}
            values = _deep_merge(values, to_plain(self.local["controller"].get(name) or {}))
        values = to_plain(values)
        check_keys(values, _KEYS["controller"], f"controller {name}")
        kind = values.get("controller") or name
        if values.get("module"):
            import importlib

            importlib.import_module(values["module"])
        try:
            cls = controller_class(kind)
        except KeyError:
            raise KeyError(f"unknown controller {name!r}; valid controller names: "
                           f"{', '.join(sorted(set(self.names('controller')) | set(_registered())))}") from None
        config = from_dict(cls.Config, values.get("params") or {}, f"controller.{name}.params")
        params = to_plain(config)  # every value, defaults included: a changed default changes the fingerprint
        try:
            checkpoints = checkpoint_hashes(config, f"controller {name}")
        except FileNotFoundError as exc:
            raise ConfigError(str(exc)) from None
        return ControllerSpec(name, kind, params, values.get("env") or {}, values.get("description", ""),
                              values.get("module") or "", checkpoints)

    def perturb(self, label: str | list, values: Mapping | None = None) -> PerturbSpec:
        """``label``: a name, ``a+b`` or a list of names; ``values``: an inline body for one name."""
        parts = [p for item in _as_list(label) for p in str(item).split("+")]
        parts = [p.strip() for p in parts if p.strip() and p.strip() != "none"]
        effects = []
        for p in parts:
            if values is not None and len(parts) == 1:
                body = to_plain(values)
            elif p in self.files("perturb") or p in self.local_perturb:
                body = self.raw("perturb", p) if p in self.files("perturb") else {}
                body = _deep_merge(body, to_plain(self.local_perturb.get(p) or {}))
            else:
                raise KeyError(f"unknown perturbation {p!r} in {label!r}; valid perturbation names: "
                               f"{', '.join(self.names('perturb'))}")
            check_keys(body, _KEYS["perturb"], f"perturb {p}")
            effects += [[k, dict(v or {})] for k, v in (body.get("effects") or {}).items()]
        name = "+".join(parts) or "none"
        validate_effects(effects, f"perturbation {name!r}")
        # every parameter, defaults included: a changed default changes the cell fingerprint
        effects = [[k, to_plain(build_effect(k, v))] for k, v in effects]
        return PerturbSpec(name, effects)

    # --- suites --------------------------------------------------------------------
    def suite(self, spec: str | Mapping, episodes: int | None = None) -> Suite:
        """Resolve a suite (a name or its body, :class:`SuiteBody`). Cells come from ``cells``
        (each value a name or a list: the product is taken) and from every table entry.
        Names listed in ``pending`` (controllers, tasks or perturbations that later issues
        add) are skipped with a note; any other unknown name is an error. ``episodes``
        overrides all counts. A cell or suite with fewer than one episode is an error naming
        it, and so is a suite without cells."""
        raw = self.raw("suite", spec) if isinstance(spec, str) else to_plain(spec)
        label = raw.get("name") or (spec if isinstance(spec, str) else "suite")
        body = from_dict(SuiteBody, raw, f"suite {label}")
        name = body.name or label
        if body.numerical:
            return Suite(name, description=body.description, numerical=_numerical(body, name))
        _episodes(body.episodes, f"suite {name}")
        if episodes is not None:
            _episodes(episodes, f"suite {name} (episodes override)")
        cat = Catalog(self.root, {**self.local_perturb, **body.perturbations},
                      {**self.local["task"], **body.tasks}, {**self.local["controller"], **body.controllers})
        pending = set(body.pending)
        wanted: list[tuple[dict, int, str]] = []
        for i, c in enumerate(body.cells):
            where = f"suite {name} cells[{i}]"
            check_keys(c, _CELL_KEYS, where)
            wanted.append((c, _episodes(c.get("episodes", body.episodes), where), where))
        tables = []
        for i, t in enumerate(body.tables):
            check_keys(t, _TABLE_KEYS, f"suite {name} tables[{i}]")
            table = TableSpec(**t)
            if table.metric not in ("count", "rate", "median_sim_s"):
                raise ConfigError(f"suite {name} tables[{i}].metric must be count, rate or median_sim_s")
            tables.append(table)
            for sel, n in table_selectors(table, with_episodes=True):
                wild = any("*" in _as_list(sel.get(k, "")) for k in ("controller", "perturb"))
                if "task" in sel and "controller" in sel and not wild:
                    where = f"suite {name} table {table.title!r}"
                    wanted.append((sel, _episodes(n or table.episodes or body.episodes, where), where))
        cells: dict[tuple, Cell] = {}
        skipped = []
        for c, n, where in wanted:
            for task, ctrl, pert in itertools.product(*(_as_list(c.get(k, "none" if k == "perturb" else None))
                                                         for k in _SELECT_KEYS)):
                if task is None or ctrl is None:
                    raise ConfigError(f"{where}: a cell needs task and controller, got {c}")
                tasks = cat.part_names() if task == "*" else [task]
                for tname in tasks:
                    missing = cat._missing(tname, ctrl, pert)
                    if missing and missing <= pending:
                        skipped.append(f"{tname} x {ctrl} x {pert}: pending {', '.join(sorted(missing))}")
                        continue
                    cell = Cell(cat.task(tname), cat.controller(ctrl), cat.perturb(pert),
                                int(episodes) if episodes is not None else n)
                    if cell.key in cells:
                        cells[cell.key].episodes = max(cells[cell.key].episodes, cell.episodes)
                    else:
                        cells[cell.key] = cell
        if not cells and not skipped:
            raise ConfigError(f"suite {name} has no cells")
        return Suite(name, list(cells.values()), tables, body.description, sorted(set(skipped)))

    def _missing(self, task: str, ctrl: str, pert: str) -> set[str]:
        out = set()
        if task not in self.names("task"):
            out.add(task)
        local = self.local["controller"]
        if ctrl not in self.files("controller") and ctrl not in local and ctrl not in _registered():
            out.add(ctrl)
        elif ctrl in self.files("controller") or ctrl in local:
            body = self.raw("controller", ctrl) if ctrl in self.files("controller") else {}
            body = _deep_merge(body, to_plain(local.get(ctrl) or {}))
            kind = body.get("controller") or ctrl
            if body.get("module"):
                import importlib

                try:
                    importlib.import_module(body["module"])
                except ImportError:
                    out.add(kind)
            if kind not in _registered():
                out.add(kind)
        for p in str(pert).split("+"):
            if p.strip() and p.strip() not in self.names("perturb"):
                out.add(p.strip())
        return out


def _part_description(name: str) -> str:
    """The first line of the part builder's docstring (what a task file would repeat)."""
    from percept.sim.parts import PARTS

    doc = (PARTS.get(name).__doc__ or "").strip().splitlines()
    return f"{doc[0] if doc else 'part pair ' + name} Grasped in hand above the opening."


def _registered() -> list[str]:
    from percept.control import controller_names

    return controller_names()


def table_selectors(table: TableSpec, with_episodes: bool = False) -> list:
    """Every (row x column x split) selector of a table, merged (a key set twice must agree).
    With ``with_episodes``: ``(selector, episodes)`` pairs, ``episodes`` from the row or column."""
    out = []
    for r, c in itertools.product(table.rows, table.columns):
        for s in (table.split or [{}]):
            sel = merge_selectors(r, c, s, where=table.title)
            out.append((sel, r.get("episodes") or c.get("episodes")) if with_episodes else sel)
    return out


def merge_selectors(*sels: Mapping, where: str = "") -> dict:
    out: dict = {}
    for s in sels:
        for k, v in s.items():
            if k in ("label", "episodes"):
                continue
            if k not in _SELECT_KEYS:
                raise ConfigError(f"table {where!r}: selector key {k!r} must be one of {list(_SELECT_KEYS)}, label "
                                  "or episodes")
            if k == "perturb" and k in out and out[k] != v:
                # a row's and a column's perturbations compose (a grid such as EA-CTFVS's Table 1)
                if isinstance(out[k], list) or isinstance(v, list) or "*" in str(out[k]) + str(v):
                    raise ConfigError(f"table {where!r}: perturb set to both {out[k]!r} and {v!r}; only single "
                                      "names compose (row first: a+b)")
                out[k] = f"{out[k]}+{v}"
                continue
            if k in out and out[k] != v:
                raise ConfigError(f"table {where!r}: {k} set to both {out[k]!r} and {v!r}")
            out[k] = copy.deepcopy(v)
    return out
