"""The evaluation config: one dataclass, built once from what Hydra composed (or a dict).

Defaults live here only; ``configs/eval.yaml`` lists the keys with ``null`` (= the default
below) so that Hydra accepts them on the command line. Unknown keys and values of the
wrong type are :class:`~percept.strict.ConfigError` naming the key.

>>> cfg = eval_config_from_dict({"suite": "smoke", "episodes": 3, "jobs": None})
>>> cfg.suite, cfg.episodes, cfg.videos, cfg.shard
('smoke', 3, 2, None)
>>> eval_config_from_dict({"episodes": "three"})  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
ConfigError: eval config.episodes must be an integer, got 'three'
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

from percept.strict import ConfigError, check_keys, check_types, from_dict, to_plain
from percept.util.shard import parse_shard

#: Keys of ``cell`` (the one cell of ``suite=adhoc``).
CELL_KEYS = ("task", "controller", "perturb", "episodes")


@dataclass
class EvalConfig:
    """One ``eval.py`` run.

    suite: a suite name (``configs/suite/<name>.yaml``) or its body as Hydra composed it;
    its cells are changed on the command line like any key (``suite.cells.0.perturb=[none]``,
    ``suite.episodes=3``). cell: the one cell of ``suite=adhoc`` (``{task, controller,
    perturb, episodes}``, unset keys from the adhoc suite); an error with any other suite.
    episodes: override every cell's count (>= 1). jobs: worker processes (None: all cores;
    1: in this process). seed: base seed (episode i of task t gets a seed derived from
    (seed, t, i)). videos: film episode 0 of the first ``videos`` cells. out: result folder
    (None: ``outputs/eval/<suite>``, stable so that a rerun resumes). shard: ``"i/n"`` runs
    every n-th episode from i (merge with :mod:`percept.eval.merge`). fresh: discard earlier
    results in ``out``. progress: draw a progress bar. config_root: where the config groups
    live (None: this repository's ``configs/``).
    """

    suite: Any = "default"
    cell: dict = field(default_factory=dict)
    episodes: int | None = None
    jobs: int | None = None
    seed: int = 0
    videos: int = 2
    out: str | None = None
    shard: str | None = None
    fresh: bool = False
    progress: bool = True
    config_root: str | None = None

    def __post_init__(self) -> None:
        check_types(self, "eval config")
        if self.episodes is not None and self.episodes < 1:
            raise ConfigError(f"eval config.episodes must be >= 1, got {self.episodes}")
        if self.jobs is not None and self.jobs < 1:
            raise ConfigError(f"eval config.jobs must be >= 1 (or null: all cores), got {self.jobs}")
        if self.videos < 0:
            raise ConfigError(f"eval config.videos must be >= 0, got {self.videos}")
        if not isinstance(self.suite, (str, Mapping)):
            raise ConfigError(f"eval config.suite must be a name or a suite body, got {self.suite!r}")
        if not isinstance(self.cell, Mapping):
            raise ConfigError(f"eval config.cell must be a mapping with keys {list(CELL_KEYS)}, got {self.cell!r}")
        check_keys(self.cell, CELL_KEYS, "eval config.cell")
        self.cell = {k: v for k, v in self.cell.items() if v is not None}
        if self.shard is not None:
            self.shard = str(self.shard)
            try:
                parse_shard(self.shard)
            except ValueError as exc:
                raise ConfigError(f"eval config.{exc}") from None


def eval_config_from_dict(values: Mapping[str, Any] | None) -> EvalConfig:
    """Build :class:`EvalConfig` from a mapping (a DictConfig from Hydra or a dict); a
    ``None`` value means the dataclass default, so the YAML can list every key as null."""
    plain = {k: v for k, v in (to_plain(values) or {}).items() if v is not None}
    if "hydra" in plain:  # composed by Hydra with its own node (compose(..., return_hydra_config=True))
        plain.pop("hydra")
    return from_dict(EvalConfig, plain, "eval config")
