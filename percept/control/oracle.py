"""Oracle: inserts using the true object and receptacle poses (upper bound, harness check).

Every control period it reads ground truth through ``oracle_info`` (the only path by
which :class:`~percept.sim.observation.Info` reaches a controller), computes the end-effector
pose that puts the object *as actually held* at the seated pose in the receptacle
*where it actually is* (so it tracks a moving receptacle and corrects in-hand slips
and knocks), then runs the shared approach / descend / push / press script. A lateral
integral term removes the impedance lag (D v / K) when the hole moves.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from percept.control.base import Action, ScriptConfig, ScriptedInsertion, TaskKnowledge, register_controller
from percept.geometry.se3 import inv_pose
from percept.sim.observation import Command, Info, Observation


@dataclass
class OracleConfig(ScriptConfig):
    """The shared script settings plus lateral_gain: integral gain (1/s) on the true lateral
    object error while descending and pressing (0 disables it)."""

    lateral_gain: float = 2.0


@register_controller("oracle")
class OracleController:
    requires_oracle = True
    Config = OracleConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: OracleConfig, oracle_info: Callable[[], Info]):
        self.k, self.cfg, self._info = knowledge, cfg, oracle_info
        self.part = knowledge.part
        self.script = ScriptedInsertion(cfg, self.part.insertion_depth, knowledge.dt, knowledge.impedance.K_t)
        self._bias = np.zeros(3)
        self._trace: dict[str, list[float]] = {"alignment_error_mm": [], "depth_remaining_mm": []}

    def reset(self, obs: Observation) -> None:
        self.script.reset(obs)
        self._bias[:] = 0
        for v in self._trace.values():
            v.clear()

    def act(self, obs: Observation) -> Action:
        info = self._info()
        T_EO = inv_pose(info.T_BE) @ info.T_BO  # the object as actually held
        T_goal_O = info.T_BH @ self.part.T_HO_seated
        T_goal = T_goal_O @ inv_pose(T_EO)
        up = info.T_BH[:3, 2]
        self._trace["alignment_error_mm"].append(1e3 * info.lateral_error)
        self._trace["depth_remaining_mm"].append(1e3 * info.depth_remaining)
        if self.script.phase in ("descend", "push", "press", "hold") and self.cfg.lateral_gain > 0:
            err = T_goal_O[:3, 3] - info.T_BO[:3, 3]
            err -= up * float(up @ err)
            self._bias += self.cfg.lateral_gain * self.k.dt * err
        T_goal = T_goal.copy()
        T_goal[:3, 3] += self._bias
        T, phase, done = self.script.step(obs, T_goal, up, info.depth_remaining)
        return Action(Command(T, 0.0), phase, done)

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}
