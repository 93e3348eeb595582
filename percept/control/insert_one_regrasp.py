"""Insert-One, our addition: put a part held too deep between the fingers down and pick it again.

Why: under Table II's T_EO noise (8 mm / 8 deg in the grasp plane, E's x and z) a third of the
draws sit the part 3.4-8.2 mm deeper between the fingers than the demonstration held it; with
the demonstrated grasp the pads clear the receptacle by only ~3.5 mm at full insertion, so
those parts, however well aligned, stop short with a pad on the receptacle (README,
Insert-One, "What limits T_EO"). No alignment can fix a grasp; a new one can: the part is
set down upright on the table and picked again by eq. 3 (the table start's own pick,
:mod:`percept.control.insert_one_grasp`), which restores the demonstrated in-hand pose.

Frames as in :mod:`percept.control.insert_one_align` (B world, E end-effector, O object);
metres, radians, newtons. What it uses: the tracked in-hand pose (eq. 2, with the hand
placed in the camera by the robot's own motion since the demo, so a wrong T_BC does not
fake a deep grasp), the demo, the measured T_BE and wrist wrench; no ground truth.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.motion import reached, step_toward
from percept.geometry.se3 import inv_pose, make_pose
from percept.sim.observation import Command, Observation


@dataclass
class RegraspConfig:
    """depth_m: put the part down and pick it again (once an episode) when eq. 2 finds it
    more than this deeper between the fingers than demonstrated (along its own axis, m;
    0 = never). site_xy_m: where to set it down (world x, y, m): a free, seen spot of the
    table (the table start's area). v_move / v_descend: set-point speeds to above the site
    and down onto the table (m/s); w_move: rotational limit (rad/s). contact_N: a change of
    the wrist force by this much (N, from its value when the descent began) is the table.
    max_descent_m: give up descending after this (and release anyway). release_s: time the
    fingers get to open (s). open_margin_m: open this much wider than the grasp width (m).
    retreat_m: straight up after releasing (m)."""

    depth_m: float = 0.0
    site_xy_m: tuple[float, float] = (0.12, -0.07)
    v_move: float = 0.1
    v_descend: float = 0.02
    w_move: float = 1.0
    contact_N: float = 2.0
    max_descent_m: float = 0.2
    release_s: float = 0.4
    open_margin_m: float = 0.03
    retreat_m: float = 0.06

    def __post_init__(self) -> None:
        if self.depth_m < 0:
            raise ValueError(f"RegraspConfig.depth_m must be >= 0, got {self.depth_m}")
        if min(self.v_move, self.v_descend, self.w_move, self.contact_N, self.max_descent_m,
               self.release_s, self.retreat_m) <= 0:
            raise ValueError("RegraspConfig: speeds, contact_N, max_descent_m, release_s and retreat_m must be > 0")


def in_hand_depth(T_EO: np.ndarray, T_EO_p: np.ndarray) -> float:
    """How much deeper between the fingers (m) the part sits at ``T_EO`` than at the
    demonstrated ``T_EO_p``: the offset along the part's own z axis (pointing out of the
    receptacle, towards the palm), in the demonstrated part frame.

    >>> round(in_hand_depth(make_pose(t=[0.0, 0.0, 0.004]), np.eye(4)), 6)
    0.004
    """
    return float((inv_pose(T_EO_p) @ T_EO)[2, 3])


class PutDown:
    """Carry the held part over ``site_xy_m`` upright as demonstrated, lower it until the
    wrist feels the table, open, retreat; one control period per :meth:`step`.

    T_BE0: the measured end-effector pose now; T_EO: the in-hand pose (eq. 2); R_BO_up: the
    part's demonstrated orientation in the world (R_BE_p R_EO_p); width: the grasp width."""

    def __init__(self, cfg: RegraspConfig, T_BE0: np.ndarray, T_EO: np.ndarray, R_BO_up: np.ndarray,
                 width: float, dt: float):
        self.cfg, self.dt = cfg, dt
        T_BO = np.asarray(T_BE0, float) @ T_EO
        # Above the site at the current height (it already clears the receptacle), upright.
        T_BO_above = make_pose(R_BO_up, [cfg.site_xy_m[0], cfg.site_xy_m[1], T_BO[2, 3]])
        self.T_above = T_BO_above @ inv_pose(T_EO)
        self.setpoint = np.asarray(T_BE0, float).copy()
        self.open = width + cfg.open_margin_m
        self.phase = "carry"
        self._f0: np.ndarray | None = None
        self._z0 = 0.0
        self._t_release: float | None = None
        self.T_retreat: np.ndarray | None = None

    @property
    def held(self) -> bool:
        """Whether the part still moves with the hand."""
        return self.phase in ("carry", "put_down")

    def step(self, obs: Observation) -> tuple[Command, bool]:
        """The command of this period and whether the part is down and the hand clear."""
        c = self.cfg
        if self.phase == "carry":
            self.setpoint = step_toward(self.setpoint, self.T_above, self.dt, c.v_move, c.w_move)
            if reached(self.setpoint, self.T_above, 1e-9, 1e-9):
                self.phase, self._z0 = "put_down", float(self.setpoint[2, 3])
            return Command(self.setpoint, 0.0), False
        if self.phase == "put_down":
            f = obs.T_BE[:3, :3] @ np.asarray(obs.wrench[:3], float)  # the wrist force in the world
            if self._f0 is None:
                self._f0 = f
            touched = float(np.linalg.norm(f - self._f0)) > c.contact_N
            if touched or self._z0 - self.setpoint[2, 3] > c.max_descent_m:
                self.phase, self._t_release = "release", obs.t
                self.setpoint = obs.T_BE.copy()  # stop pressing: hold where it rests
            else:
                self.setpoint = self.setpoint.copy()
                self.setpoint[2, 3] -= c.v_descend * self.dt
            return Command(self.setpoint, 0.0), False
        if self.phase == "release":
            if obs.t - self._t_release >= c.release_s:
                self.phase = "retreat"
                self.T_retreat = self.setpoint.copy()
                self.T_retreat[2, 3] += c.retreat_m
            return Command(self.setpoint, self.open), False
        self.setpoint = step_toward(self.setpoint, self.T_retreat, self.dt, c.v_move, c.w_move)
        return Command(self.setpoint, self.open), reached(self.setpoint, self.T_retreat, 1e-9, 1e-9)
