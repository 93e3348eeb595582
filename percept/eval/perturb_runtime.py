"""Perturbation effects that act on the running env, through hooks the runner calls after each
control step: the knock of the held part after the grasp and the part falling out of the hand.

Their parameter dataclasses are registered as effect kinds ``knock`` and ``drop`` by
:mod:`percept.eval.perturb` (units as in the reports: mm, deg, s)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_y, rot_z
from percept.strict import ConfigError


@dataclass
class Knock:
    """External knock after the grasp (Insert-One Fig. 6: about +-1 cm, +-10 deg): at the
    first control step at or after ``at_s`` at which the object is held (both finger pads
    touch it and it is at least ``lift_mm`` above its resting height on the table, so from a
    table start only once it has been picked up) it is displaced in the grasp plane: along
    the end-effector's x and z and about the finger-closing axis y, uniformly within
    +-``trans_mm`` / +-``rot_deg`` (``distribution``: "uniform"), or Gaussian with those as
    sigmas ("normal": Insert-One Table II's T_EO noise from a table start); then the
    physics carries on (the fingers keep it in its new pose). A displacement that would
    put the part into anything (the table under a part lifted 10 mm, when the draw moves
    it 9 mm down and tilts it 7 deg) deeper than ``max_penetration_mm`` waits: the same
    draw is tried again at each control step (the lift goes on) until the part is clear.

    A force pulse through ``xfrc_applied`` over one control period does not give a
    controllable displacement: the friction grasp either absorbs it (<0.3 mm at 30 N) or
    throws the part out (> 5 cm at 40 N), so the knock is applied as a displacement."""

    trans_mm: float = 10.0
    rot_deg: float = 10.0
    at_s: float = 0.2
    lift_mm: float = 10.0
    distribution: str = "uniform"
    max_penetration_mm: float = 0.2

    def __post_init__(self) -> None:
        if self.max_penetration_mm < 0:
            raise ConfigError(f"knock.max_penetration_mm must be >= 0, got {self.max_penetration_mm}")
        if self.distribution not in ("uniform", "normal"):
            raise ConfigError(f"knock.distribution must be 'uniform' or 'normal', got {self.distribution!r}")

    def hook(self) -> "KnockHook":
        return KnockHook(self)


def _rest_height(env) -> float:
    """Height (m) of the object's origin when it stands upright on the table."""
    return -float(env.part.obj.bounds()[0, 2])


def _held_and_lifted(env, t: float, at_s: float, lift_mm: float) -> bool:
    """At time ``t`` >= ``at_s`` (s), both finger pads touch the object and it is at least
    ``lift_mm`` above its resting height on the table (so, from a table start, picked up)."""
    if t < at_s:
        return False
    info = env.info()
    return bool(info.finger_contact) and info.T_BO[2, 3] - _rest_height(env) >= lift_mm * 1e-3


class KnockHook:
    def __init__(self, p: Knock):
        self.p, self.done = p, False
        self.draw: tuple[float, float, float] | None = None
        self.first_t: float | None = None

    def before_reset(self, env, rng: np.random.Generator) -> None:
        pass

    def after_step(self, env, obs, rng: np.random.Generator) -> dict | None:
        if self.done or not _held_and_lifted(env, obs.t, self.p.at_s, self.p.lift_mm):
            return None
        if self.draw is None:  # drawn once, at the first chance (the episode's draws stay put)
            u = rng.uniform(-1, 1, 3) if self.p.distribution == "uniform" else rng.normal(0.0, 1.0, 3)
            self.draw = (float(u[0] * self.p.trans_mm * 1e-3), float(u[1] * self.p.trans_mm * 1e-3),
                         float(u[2] * np.deg2rad(self.p.rot_deg)))
            self.first_t = obs.t
        dx, dz, ang = self.draw
        # Rotate about the finger axis through the TCP, then slide in the grasp plane.
        if not env.displace_object_in_hand(make_pose(rot_y(ang), [dx, 0.0, dz]), 1e-3 * self.p.max_penetration_mm):
            return None
        self.done = True
        return {"knock": {"t": obs.t, "dx_mm": 1e3 * dx, "dz_mm": 1e3 * dz, "rot_deg": float(np.rad2deg(ang)),
                          "waited_s": obs.t - self.first_t}}


@dataclass
class Drop:
    """The held part falls out of the hand: at the first control step at or after ``at_s`` at
    which the object is held (both pads touch it) and at least ``lift_mm`` above its resting
    height on the table, it is put down at rest on the table at ``xy_mm`` (world, mm), upright
    and turned by ``yaw_deg`` about the vertical, and stopped; the fingers then close on
    nothing. A deterministic stand-in for a part slipping out of the grasp (where a real one
    lands is chaotic), for the re-pick's tests; the default spot is in view of Insert-One's
    two cameras, clear of the table start's area and the receptacle."""

    xy_mm: tuple[float, float] = (168.0, -6.0)
    yaw_deg: float = 0.0
    at_s: float = 0.2
    lift_mm: float = 10.0

    def hook(self) -> "DropHook":
        return DropHook(self)


class DropHook:
    def __init__(self, p: Drop):
        self.p, self.done = p, False

    def before_reset(self, env, rng: np.random.Generator) -> None:
        pass

    def after_step(self, env, obs, rng: np.random.Generator) -> dict | None:
        if self.done or not _held_and_lifted(env, obs.t, self.p.at_s, self.p.lift_mm):
            return None
        self.done = True
        x, y = (1e-3 * float(v) for v in self.p.xy_mm)
        env.place_object(make_pose(rot_z(np.deg2rad(self.p.yaw_deg)), [x, y, _rest_height(env) + 0.0005]))
        return {"drop": {"t": obs.t, "x_mm": 1e3 * x, "y_mm": 1e3 * y, "yaw_deg": float(self.p.yaw_deg)}}


__all__ = ["Drop", "DropHook", "Knock", "KnockHook"]
