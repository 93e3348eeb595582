"""Evaluation harness: closed-loop episodes, suites, perturbations, results and reports.

    from percept.eval import Catalog, run_suite, summarize
    suite = Catalog().suite("default", episodes=2)
    records = run_suite(suite, "outputs/eval/mine", jobs=2)

``eval.py`` (Hydra) builds an :class:`EvalConfig` and calls :func:`percept.eval.cli.evaluate`; ``python -m
percept.eval.merge`` combines result folders.
"""
from percept.eval.catalog import Catalog
from percept.eval.config import EvalConfig, eval_config_from_dict
from percept.eval.results import summarize, wilson_interval
from percept.eval.runner import EpisodeJob, episode_seed, run_episode, run_suite
from percept.eval.specs import Cell, ControllerSpec, PerturbSpec, Suite, TableSpec, TaskSpec

__all__ = ["Catalog", "Cell", "ControllerSpec", "EpisodeJob", "EvalConfig", "eval_config_from_dict", "PerturbSpec", "Suite", "TableSpec", "TaskSpec",
           "episode_seed", "run_episode", "run_suite", "summarize", "wilson_interval"]
