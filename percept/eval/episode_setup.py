"""The world of one episode, built exactly as :func:`percept.eval.runner.run_episode` builds it.

:func:`start_episode` is the runner's own set-up (the perturbation's draws from the episode
seed, its env overrides, the hooks' ``before_reset``, the reset); :func:`open_episode` wraps it
for benchmarks and tests that step an episode themselves to read ground truth between steps
(``env`` is the real environment: a controller must still see only ``obs``). Only the hooks'
``before_reset`` runs here; a caller that steps the episode and needs the perturbation's
per-step effects (a moving receptacle, a knock) calls the hooks itself, as the runner does.
"""
from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from percept.eval.specs import ControllerSpec, PerturbSpec, TaskSpec


@dataclass
class StartedEpisode:
    """env: the environment after reset; obs: its first Observation; hooks: the perturbation's
    hooks; rng: the perturbation's generator (seeded [seed, 1]); knowledge: what the controller
    is told; controller: its spec (params merged)."""

    env: object
    obs: object
    hooks: list
    rng: np.random.Generator
    knowledge: object
    controller: ControllerSpec

    def make_controller(self, oracle_info=None):
        from percept.control import make_controller

        return make_controller(self.controller.kind, self.knowledge, self.controller.params, oracle_info=oracle_info)


def start_episode(task: TaskSpec, controller: ControllerSpec, perturb: PerturbSpec, seed: int) -> StartedEpisode:
    """Build and reset the env of one episode (closed again if the reset raises)."""
    from percept.control import TaskKnowledge
    from percept.eval.perturb import apply_effects
    from percept.eval.runner import _make_env, deep_merge

    rng = np.random.default_rng([seed, 1])  # perturbation draws; the env uses ``seed`` itself
    env_dict, hooks = apply_effects(perturb.effects, deep_merge(task.env, controller.env), rng)
    if controller.module:
        import importlib

        importlib.import_module(controller.module)
    env = _make_env(env_dict)
    try:
        for h in hooks:
            h.before_reset(env, rng)
        obs = env.reset(seed)
    except BaseException:
        env.close()
        raise
    knowledge = TaskKnowledge(env.part, env.cfg.control_hz, env.cfg.scene.impedance)
    return StartedEpisode(env, obs, hooks, rng, knowledge, controller)


@contextlib.contextmanager
def open_episode(task: str, controller: str, perturb: str | PerturbSpec, episode: int = 0,
                 params: dict | None = None, base_seed: int = 0) -> Iterator[StartedEpisode]:
    """Episode ``episode`` of catalog task / controller / perturbation (``params`` override the
    controller's), seeded as eval.py seeds it; the env is closed on leaving the block."""
    from percept.eval.catalog import Catalog
    from percept.eval.runner import episode_seed

    cat = Catalog()
    spec = cat.controller(controller)
    spec.params = {**spec.params, **(params or {})}
    p_spec = perturb if isinstance(perturb, PerturbSpec) else cat.perturb(perturb)
    started = start_episode(cat.task(task), spec, p_spec, episode_seed(base_seed, task, episode))
    try:
        yield started
    finally:
        started.env.close()


__all__ = ["StartedEpisode", "open_episode", "start_episode"]
