"""Direct control: a scripted open-loop baseline (Insert-One's "Direct Control", without search).

It uses only what an integrator would have without closed-loop perception: the
measured end-effector pose (``obs.T_BE``), the nominal grasp from CAD
(``part.grasp.T_OG``: the object is assumed to sit exactly where it was meant to be
grasped) and the receptacle pose it was told (``obs.T_BH_prior``; when the task sets
``prior_camera`` that pose was located through the camera's *believed* calibration,
so T_BC noise reaches it). It moves above the believed hole, descends along the
believed hole axis and pushes down with a force limit; past the believed depth it keeps
pressing compliantly until the stop is felt (axial wrist force, TCP at rest), holds and is
done; it also ends when the descent stalls, or on timeout (see ScriptConfig).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.base import Action, ScriptConfig, ScriptedInsertion, TaskKnowledge, register_controller
from percept.sim.observation import Command, Observation


@dataclass
class DirectConfig(ScriptConfig):
    """The shared approach / descend / push / press settings (see ScriptConfig)."""


@register_controller("direct")
class DirectController:
    requires_oracle = False
    Config = DirectConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: DirectConfig):
        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.script = ScriptedInsertion(cfg, self.part.insertion_depth, knowledge.dt, knowledge.impedance.K_t)
        self.T_goal = np.eye(4)
        self.up = np.array([0.0, 0.0, 1.0])
        self._trace: dict[str, list[float]] = {"believed_lateral_error_mm": [], "believed_depth_mm": []}

    def reset(self, obs: Observation) -> None:
        T_BH = obs.T_BH_prior
        # Seated object pose in the believed receptacle, held with the nominal grasp.
        self.T_goal = T_BH @ self.part.T_HO_seated @ self.part.grasp.T_OG
        self.up = T_BH[:3, 2].copy()
        self.script.reset(obs)
        for v in self._trace.values():
            v.clear()

    def act(self, obs: Observation) -> Action:
        delta = obs.T_BE[:3, 3] - self.T_goal[:3, 3]
        remaining = float(self.up @ delta)
        lateral = float(np.linalg.norm(delta - remaining * self.up))
        self._trace["believed_lateral_error_mm"].append(1e3 * lateral)
        self._trace["believed_depth_mm"].append(1e3 * remaining)
        T, phase, done = self.script.step(obs, self.T_goal, self.up, remaining)
        return Action(Command(T, 0.0), phase, done)

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}
