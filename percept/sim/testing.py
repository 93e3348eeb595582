"""Test helpers for the world: press a part straight down and report what happened.

>>> r = press_down("round_peg_round_hole")  # doctest: +SKIP
>>> r.seated, r.max_penetration < 1e-4  # doctest: +SKIP
(True, True)
"""
from __future__ import annotations

#: One part of each contact family (box-box pegs, a keyed D-sub, a round keyed ring with
#: cylinders): the per-part physics tests run these by default and the whole library under
#: ``-m slow`` (``make test-all``; CI runs both).
CORE_PARTS = ("square_peg_square_hole", "dsub_a3", "ring_connector")

from dataclasses import dataclass

import numpy as np

from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.scene import SceneConfig


@dataclass
class PressResult:
    """Outcome of :func:`press_down` (SI units). max_penetration: deepest object-receptacle
    contact over the whole press; warnings: MuJoCo warning counters summed at the end."""

    part: str
    seated: bool
    depth_remaining: float
    lateral_error: float
    tilt_error: float
    yaw_error: float
    max_penetration: float
    finger_contact: bool
    steps: int
    warnings: int
    peak_force: float = 0.0

    def __str__(self) -> str:
        return (f"{self.part}: seated={self.seated} depth_remaining={self.depth_remaining * 1e3:.2f} mm "
                f"lateral={self.lateral_error * 1e3:.2f} mm tilt={np.rad2deg(self.tilt_error):.2f} deg "
                f"yaw={np.rad2deg(self.yaw_error):.2f} deg max_pen={self.max_penetration * 1e3:.3f} mm "
                f"fingers={self.finger_contact} steps={self.steps} peak_force={self.peak_force:.1f} N")


def press_down(
    part: str,
    start_offset: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0),
    part_dims: dict | None = None,
    step: float = 0.0005,
    overtravel: float = 0.001,
    hold_steps: int = 5,
    max_force: float | None = 5.0,
    in_hand: np.ndarray | None = None,
) -> PressResult:
    """Grasp ``part`` at its in-hand pre-insertion pose (plus ``start_offset`` = (dx, dy, dz,
    yaw), as :class:`EnvConfig`), then lower the commanded T_BE by ``step`` per control
    step (0.5 mm at 20 Hz = 10 mm/s) until it is ``overtravel`` below the seated height,
    and hold for ``hold_steps``. The commanded pose starts at the measured T_BE.
    in_hand: optional (4, 4) displacement of the held part in frame E after the grasp
    (:meth:`InsertionEnv.displace_object_in_hand`), e.g. a tilt the wrist cannot see.

    max_force: a guarded move, as on a real cell: the command stops descending once the
    wrist measures more than this contact force (N, change of the wrench since the start)
    and holds there; None presses on regardless (the impedance spring then pushes with
    K_z times the remaining travel)."""
    cfg = EnvConfig(scene=SceneConfig(part=part, part_dims=dict(part_dims or {})), start_offset=start_offset)
    env = InsertionEnv(cfg)
    try:
        obs = env.reset(0)
        if in_hand is not None:
            env.displace_object_in_hand(np.asarray(in_hand, float))
            for _ in range(2):
                obs = env.step(Command(obs.T_BE.copy(), 0.0))
        T = obs.T_BE.copy()
        f0 = obs.wrench[:3].copy()
        z_end = T[2, 3] - cfg.approach_height - env.part.insertion_depth - overtravel
        max_pen, steps = 0.0, 0
        while T[2, 3] > z_end + 1e-12 or steps < 1:
            T[2, 3] = max(T[2, 3] - step, z_end)
            obs = env.step(Command(T.copy(), 0.0))
            max_pen = max(max_pen, env.info().max_penetration)
            steps += 1
            if max_force is not None and np.linalg.norm(obs.wrench[:3] - f0) > max_force:
                break
        for _ in range(hold_steps):
            env.step(Command(T.copy(), 0.0))
            max_pen = max(max_pen, env.info().max_penetration)
        info = env.info()
        max_pen = max(max_pen, info.peak_penetration)
        return PressResult(part, info.seated, info.depth_remaining, info.lateral_error, info.tilt_error,
                           info.yaw_error, max_pen, info.finger_contact, steps, int(env.data.warning.number.sum()),
                           float(info.peak_contact_force))
    finally:
        env.close()
