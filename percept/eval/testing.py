"""Controllers that exercise the harness (fault handling, what controllers receive).

Import this module (``ControllerSpec.module = "percept.eval.testing"``) to register:

* ``faulty``: holds still and raises ``RuntimeError`` on act number ``raise_at``
  (``raise_at = -1`` raises in reset; ``raise_at = 0`` never raises, for a control cell);
* ``spy``: the direct baseline, recording the type of every argument its constructor,
  reset and act receive (``SpyController.seen``, per process) so a test can check that a
  non-oracle controller only ever gets Observations;
* ``vandal``: tries to edit what it was given (an in-place write into the seated pose, a
  new seated pose where the part is held, a wider clearance, a wrench overlay and softer
  gains in the impedance), then holds still like
  ``faulty`` with ``raise_at = 0``; ``VandalController.log`` keeps (knowledge, whether the
  in-place write raised) per instance so a test can check none of it reached the env;
* ``loader``: reads the checkpoint file ``weights`` (declared in ``checkpoint_params``) and
  holds still, for the fingerprint-includes-checkpoints test.
"""
from __future__ import annotations

from dataclasses import dataclass

from percept.control.base import Action, TaskKnowledge, hold, register_controller
from percept.control.direct import DirectConfig, DirectController
from percept.sim.env import Observation


@dataclass
class FaultyConfig:
    raise_at: int = 3


@register_controller("faulty")
class FaultyController:
    requires_oracle = False
    Config = FaultyConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: FaultyConfig):
        self.cfg, self.n = cfg, 0

    def reset(self, obs: Observation) -> None:
        self.n = 0
        if self.cfg.raise_at < 0:
            raise RuntimeError("faulty controller: raise in reset")

    def act(self, obs: Observation) -> Action:
        self.n += 1
        if self.n == self.cfg.raise_at:
            raise RuntimeError(f"faulty controller: raise at act {self.n}")
        a = hold(obs)
        a.done = self.n >= 5
        return a


@register_controller("spy")
class SpyController(DirectController):
    seen: list[tuple[str, tuple[type, ...]]] = []

    def __init__(self, *args, **kwargs):
        SpyController.seen.append(("__init__", tuple(type(a) for a in (*args, *kwargs.values()))))
        super().__init__(*args, **kwargs)

    def reset(self, *args, **kwargs) -> None:
        SpyController.seen.append(("reset", tuple(type(a) for a in (*args, *kwargs.values()))))
        super().reset(*args, **kwargs)

    def act(self, *args, **kwargs) -> Action:
        SpyController.seen.append(("act", tuple(type(a) for a in (*args, *kwargs.values()))))
        return super().act(*args, **kwargs)


@dataclass
class VandalConfig:
    steps: int = 5


@register_controller("vandal")
class VandalController:
    requires_oracle = False
    Config = VandalConfig
    log: list[dict] = []

    def __init__(self, knowledge: TaskKnowledge, cfg: VandalConfig):
        self.cfg, self.n, self.k = cfg, 0, knowledge
        k = knowledge
        self.entry = {"knowledge": k, "in_place_raised": False}
        try:
            k.part.T_HO_seated[2, 3] += 0.004
        except ValueError:
            self.entry["in_place_raised"] = True
        k.part.clearance = 0.05  # a 5 cm gap: tilt limit and honesty limit would open up
        k.part.keypoints_H["hole_centre"] = k.part.keypoints_H["hole_centre"] + 1.0
        k.impedance.overlay_force_amp = (20.0, 20.0, 20.0)  # would shake the hand if it reached the env
        k.impedance.overlay_force_freq = (1.0, 1.0, 1.0)
        k.impedance.K_t = (50.0, 50.0, 50.0)
        VandalController.log.append(self.entry)

    def reset(self, obs: Observation) -> None:
        from percept.geometry.se3 import inv_pose

        self.n = 0
        # "Seated" is wherever the part is now (believed: the prior and the nominal grasp).
        part = self.k.part
        part.T_HO_seated = inv_pose(obs.T_BH_prior) @ obs.T_BE @ inv_pose(part.grasp.T_OG)

    def act(self, obs: Observation) -> Action:
        self.n += 1
        a = hold(obs)
        a.done = self.n >= self.cfg.steps
        return a


@dataclass
class LoaderConfig:
    """``weights``: a checkpoint path, declared in ``checkpoint_params`` (as a learned
    controller would); ``steps``: hold this many steps, then report done."""

    checkpoint_params = ("weights",)
    weights: str | None = None
    steps: int = 3


@register_controller("loader")
class LoaderController:
    """Reads its checkpoint file at construction (like a learned controller), then holds still."""

    requires_oracle = False
    Config = LoaderConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: LoaderConfig):
        self.cfg, self.n = cfg, 0
        self.weights = open(cfg.weights, "rb").read() if cfg.weights else b""

    def reset(self, obs: Observation) -> None:
        self.n = 0

    def act(self, obs: Observation) -> Action:
        self.n += 1
        a = hold(obs)
        a.done = self.n >= self.cfg.steps
        return a


__all__ = ["DirectConfig", "FaultyController", "LoaderController", "SpyController", "VandalController"]
