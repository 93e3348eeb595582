"""EA-CTFVS's predefined insertion move, and the controller that runs it alone (Table 1).

The seed ends every episode with a fixed move: from the bottleneck pose the servo reached,
straight down by the bottleneck height. :func:`fixed_move` computes that move's goal for the
three descents ``ea_ctfvs`` offers (see :mod:`percept.control.ea_ctfvs`); the full
controller and ``ea_ctfvs_fixed`` share it.

``ea_ctfvs_fixed`` is the move and nothing else: no camera, no network, no correction. Its
episodes start wherever the task puts the hand; with the ``bottleneck_start`` and
``start_tilt`` perturbations (the true bottleneck plus a known offset, an experimental setup
like the seed's, not something the controller reads) its success rate per offset is the
tolerance map of the seed's Table 1: how well the servo must end for the move to insert.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.base import Action, ScriptConfig, ScriptedInsertion, TaskKnowledge, register_controller
from percept.control.ea_ctfvs_bottleneck import load_bottleneck
from percept.geometry.so3 import rotation_onto
from percept.sim.observation import Command, Observation

DESCENDS = ("taught", "tool", "world")


def turn_axis_about(T_BE: np.ndarray, axis: np.ndarray, pivot_E: np.ndarray) -> np.ndarray:
    """T_BE turned by the smallest rotation that takes its z axis onto the unit world ``axis``,
    about the point ``pivot_E`` (m, in E): that point stays where it is in the world."""
    R = rotation_onto(T_BE[:3, 2], axis)
    p = T_BE[:3, :3] @ pivot_E + T_BE[:3, 3]
    out = T_BE.copy()
    out[:3, :3] = R @ T_BE[:3, :3]
    out[:3, 3] = p + R @ (T_BE[:3, 3] - p)
    return out


def fixed_move(T_BE: np.ndarray, height: float, descend: str, taught_T_BE: np.ndarray | None = None,
               pivot_E: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The predefined move's goal from the end-effector pose ``T_BE`` (world): ``(T_seated,
    up)``, the believed seated pose ``height`` (m) down the unit world axis ``up``.

    descend: "world" (the seed's: world z), "tool" (E's z as it is) or "taught" (first turn
    about ``pivot_E``, m in E, so that E's z is ``taught_T_BE``'s, then down it)."""
    T = np.array(T_BE, float)
    if descend == "taught":
        if taught_T_BE is None or pivot_E is None:
            raise ValueError("descend='taught' needs the taught pose and the pivot")
        up = taught_T_BE[:3, 2] / np.linalg.norm(taught_T_BE[:3, 2])
        T = turn_axis_about(T, up, np.asarray(pivot_E, float))
    elif descend in ("tool", "world"):
        up = T[:3, 2].copy() if descend == "tool" else np.array([0.0, 0.0, 1.0])
    else:
        raise ValueError(f"descend must be one of {DESCENDS}, got {descend!r}")
    T[:3, 3] -= float(height) * up
    return T, up


@dataclass
class EaCtfvsFixedConfig(ScriptConfig):
    """bottleneck: the bottleneck file (its height, m, and taught pose; hashed into the cell
    fingerprint). descend: the move's axis, "world" (the seed's, the default here), "tool"
    or "taught" (turn about ``pivot_height`` below the tool, m, onto the taught tool axis
    first; the full controller turns about the Siamese net's pivot instead)."""

    checkpoint_params = ("bottleneck",)

    bottleneck: str = "demos/ea_ctfvs.npz"
    descend: str = "world"
    pivot_height: float = 0.12

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.descend not in DESCENDS:
            raise ValueError(f"descend must be one of {DESCENDS}, got {self.descend!r}")


@register_controller("ea_ctfvs_fixed")
class EaCtfvsFixedController:
    """EA-CTFVS's fixed move alone, from the start pose (Table 1's tolerance map)."""

    requires_oracle = False
    Config = EaCtfvsFixedConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: EaCtfvsFixedConfig):
        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.bn = load_bottleneck(cfg.bottleneck, self.part.name)
        self.script = ScriptedInsertion(cfg, self.part.insertion_depth, knowledge.dt, knowledge.impedance.K_t)

    def reset(self, obs: Observation) -> None:
        self.T_seated, self.up = fixed_move(obs.T_BE, self.bn.height, self.cfg.descend, self.bn.T_BE,
                                            (0.0, 0.0, -self.cfg.pivot_height))
        self.script.reset(obs)

    def act(self, obs: Observation) -> Action:
        remaining = float(self.up @ (obs.T_BE[:3, 3] - self.T_seated[:3, 3]))
        T, phase, done = self.script.step(obs, self.T_seated, self.up, remaining)
        return Action(Command(T, 0.0), phase, done)

    def trace(self) -> dict[str, list[float]]:
        return {}


__all__ = ["DESCENDS", "EaCtfvsFixedController", "fixed_move", "turn_axis_about"]
