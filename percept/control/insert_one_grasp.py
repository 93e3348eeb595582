"""Insert-One's table start (seed 000, Sec. III-C): find the part on the table, grasp it by
eq. 3, lift it; the in-hand pose is then re-estimated by eq. 2 in the alignment stage.

Frames as in :mod:`percept.control.insert_one_align`: B world (robot base), C the demo's
camera, E end-effector (TCP), O object. Metres, radians.

* :func:`grasp_pose` is eq. 3, ``T_BE = T_BC T_CO T_EO_p^-1``, with ``T_BC T_CO`` the
  object in the robot's frame: the controller passes the tracked T_CO placed by the
  demonstration's hand-eye relation (:meth:`~percept.control.insert_one_align.Demo.T_BC_demo`),
  not by the believed T_BC (``InsertOneConfig.grasp_through_demo``). A part with a rotational symmetry (the
  ``symmetry`` order of its mating; 0 = round) looks the same under those turns, so of the
  equivalent object poses the one whose grasp turns the wrist least from the demonstrated
  end-effector orientation is taken (a gear found at any yaw needs no 180 deg wrist turn).
* :class:`TableGrasp` runs the pick: over the grasp pose (open), down onto it, close, lift.
  The tracker follows the part the whole time (it is what the robot sees; the fingers
  occlude it while closing); once the fingers have closed, each prediction is moved by the
  end-effector's own measured motion (:meth:`~percept.perception.tracker.Tracker.move`).

Nothing here reads ground truth: the first pose comes from
:func:`~percept.perception.tracker_init.initialise_on_table` on the first frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.motion import reached, step_toward
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_z, rotation_angle
from percept.sim.observation import Command, Observation


@dataclass
class GraspConfig:
    """approach_m: height of the pre-grasp pose above the grasp pose, along world z (m).
    open_margin_m: fingers open this much wider than the part's grasp width (m), at most
    ``max_open_m``. v_free / v_descend: set-point speeds towards the pre-grasp pose and
    down onto the part (m/s); w_free: rotational speed limit (rad/s). close_s: time the
    fingers get to close (s). v_close: the commanded opening falls from the open width at
    this speed (m/s) down to 0 (full squeeze) while closing; 0: command 0 at once (the
    force-limited finger servo then slams the pads shut in one control period, which threw
    a gear 5-10 mm up and lost it). lift_m: lift after closing (m). n_yaw: yaw hypotheses
    of the table initialisation (evenly spaced over 360 deg). hold_below_m: our addition;
    > 0: the close ends at, and the lift holds, an opening this far below the part's grasp
    width instead of 0 (fully shut). The finger servo saturates at its force limit either
    way while the part is between the pads (in this world 30 N at 10 mm of error), so the
    squeeze is the same; but when the part leaves the grasp the fingers stop there instead
    of slamming shut: in Table I's gear episode 0 they crossed each other (-16 mm) and
    locked, and no re-pick could open them. 0: fully shut (the old behaviour)."""

    approach_m: float = 0.06
    open_margin_m: float = 0.03
    max_open_m: float = 0.1
    v_free: float = 0.1
    v_descend: float = 0.03
    w_free: float = 1.0
    close_s: float = 0.6
    v_close: float = 0.1
    lift_m: float = 0.06
    n_yaw: int = 12
    hold_below_m: float = 0.0

    def __post_init__(self) -> None:
        if min(self.approach_m, self.v_free, self.v_descend, self.w_free, self.close_s, self.lift_m) <= 0:
            raise ValueError("GraspConfig: approach_m, speeds, close_s and lift_m must be > 0")
        if self.hold_below_m < 0:
            raise ValueError(f"GraspConfig: hold_below_m must be >= 0, got {self.hold_below_m}")
        if self.v_close < 0:
            raise ValueError(f"GraspConfig: v_close must be >= 0, got {self.v_close}")


def nearest_equivalent(T: np.ndarray, T_ref: np.ndarray, symmetry: int = 1) -> np.ndarray:
    """Of the poses ``T @ rot_z(2 pi k / symmetry)`` that a part with that rotational symmetry
    about its z axis cannot be told apart in (1 = none, 0 = continuous: 5 deg steps), the
    one whose orientation is closest to ``T_ref``'s.

    >>> T = nearest_equivalent(make_pose(rot_z(np.pi)), np.eye(4), symmetry=2)
    >>> bool(np.allclose(T, np.eye(4)))
    True
    """
    n = 72 if symmetry == 0 else max(1, int(symmetry))
    R_ref = np.asarray(T_ref, float)[:3, :3]
    cands = [T @ make_pose(rot_z(2.0 * np.pi * k / n)) for k in range(n)]
    angs = [rotation_angle(R_ref.T @ C[:3, :3]) for C in cands]
    return cands[int(np.argmin(angs))]


def grasp_pose(T_BO: np.ndarray, T_EO_p: np.ndarray, R_BE_ref: np.ndarray, symmetry: int = 1) -> np.ndarray:
    """Eq. 3: the end-effector pose that holds the object found at ``T_BO`` (world, believed)
    the way the demonstration held it (``T_EO_p``). ``symmetry``: the part's rotational
    symmetry order about O's z (1 = none, 0 = continuous); among the equivalent object poses,
    the grasp closest in orientation to ``R_BE_ref`` (the demonstrated end-effector
    orientation) is returned.

    >>> T = grasp_pose(make_pose(rot_z(np.pi)), np.eye(4), np.eye(3), symmetry=2)
    >>> bool(np.allclose(T, np.eye(4)))
    True
    """
    # T_BE = T_BO_k T_EO_p^-1 is closest to R_BE_ref exactly when T_BO_k is closest to
    # R_BE_ref T_EO_p (rotation distance is invariant under right multiplication).
    T_ref = make_pose(np.asarray(R_BE_ref, float)) @ T_EO_p
    return nearest_equivalent(T_BO, T_ref, symmetry) @ inv_pose(T_EO_p)


class TableGrasp:
    """The pick from the table, one control period per :meth:`step`.

    ``track(obs, held)`` is the owner's tracker update (it raises when the track is lost);
    ``T_BE_grasp`` the eq. 3 pose; ``width`` the part's grasp width (m)."""

    def __init__(self, cfg: GraspConfig, T_BE_grasp: np.ndarray, width: float, dt: float, T_BE0: np.ndarray):
        self.cfg, self.dt = cfg, dt
        self.T_grasp = np.asarray(T_BE_grasp, float)
        self.T_pre = self.T_grasp.copy()
        self.T_pre[2, 3] += cfg.approach_m
        self.T_lift = self.T_grasp.copy()
        self.T_lift[2, 3] += cfg.lift_m
        self.open = open_width(cfg, width)
        self.shut = max(0.0, width - cfg.hold_below_m) if cfg.hold_below_m > 0 else 0.0  # the closed command
        self.setpoint = np.asarray(T_BE0, float).copy()
        self.phase = "approach_grasp"
        self._closed_at: float | None = None

    @property
    def held(self) -> bool:
        """Whether the fingers have been commanded closed (the part moves with the hand)."""
        return self._closed_at is not None

    def step(self, obs: Observation) -> tuple[Command, bool]:
        """The command of this period and whether the pick is over (part lifted)."""
        c = self.cfg
        if self.phase == "approach_grasp":
            self.setpoint = step_toward(self.setpoint, self.T_pre, self.dt, c.v_free, c.w_free)
            if reached(self.setpoint, self.T_pre, 1e-9, 1e-9):
                self.phase = "descend_grasp"
            return Command(self.setpoint, self.open), False
        if self.phase == "descend_grasp":
            self.setpoint = step_toward(self.setpoint, self.T_grasp, self.dt, c.v_descend, c.w_free)
            if reached(self.setpoint, self.T_grasp, 1e-9, 1e-9):
                self.phase = "close"
                self._closed_at = obs.t
            return Command(self.setpoint, self.open), False
        if self.phase == "close":
            dt = obs.t - self._closed_at
            if dt >= c.close_s:
                self.phase = "lift"
            width = max(self.shut, self.open - c.v_close * dt) if c.v_close > 0 and dt < c.close_s else self.shut
            return Command(self.setpoint, width), False
        self.setpoint = step_toward(self.setpoint, self.T_lift, self.dt, c.v_descend, c.w_free)
        return Command(self.setpoint, self.shut), reached(self.setpoint, self.T_lift, 1e-9, 1e-9)



def open_width(cfg: GraspConfig, width: float) -> float:
    """The opening (m) the fingers open to before a pick: ``open_margin_m`` wider than the
    part's grasp ``width`` (m), at most ``max_open_m``."""
    return min(cfg.max_open_m, width + cfg.open_margin_m)


@dataclass
class RepickConfig:
    """Our addition: a part that fell out of the hand is found on the table and picked again.

    max_repicks: re-picks allowed per episode (0 = never: a part lost from the hand fails
    the episode, as before). width_margin_m: the part counts as dropped when its track is
    lost while the fingers are closed on it and the measured opening is more than this
    below the part's grasp width (m): the fingers closed on nothing. settle_s: after the
    hand is back at its start pose, wait this long (s) before looking for the part (it may
    still be rolling). v_move / w_move: set-point speed limits of that retreat (m/s, rad/s)."""

    max_repicks: int = 0
    width_margin_m: float = 0.005
    settle_s: float = 0.5
    v_move: float = 0.1
    w_move: float = 1.0

    def __post_init__(self) -> None:
        if self.max_repicks < 0 or self.width_margin_m <= 0 or self.settle_s < 0 or min(self.v_move, self.w_move) <= 0:
            raise ValueError("RepickConfig: need max_repicks >= 0, width_margin_m > 0, settle_s >= 0, speeds > 0")


def part_dropped(gripper_width: float, grasp_width: float, cfg: RepickConfig) -> bool:
    """Whether fingers commanded shut on a part of ``grasp_width`` (m) measure an opening
    ``gripper_width`` (m) so much narrower that nothing can be between them."""
    return gripper_width < grasp_width - cfg.width_margin_m


class Retreat:
    """After a drop: open the fingers to ``open_m`` and go back to ``T_BE_home`` (the start
    pose of the table start, from which the table initialisation looks), then wait
    ``cfg.settle_s``; one control period per :meth:`step`."""

    def __init__(self, cfg: RepickConfig, T_from: np.ndarray, T_BE_home: np.ndarray, open_m: float, dt: float):
        self.cfg, self.dt, self.open = cfg, dt, open_m
        self.setpoint = np.asarray(T_from, float).copy()
        self.home = np.asarray(T_BE_home, float).copy()
        self._reached_at: float | None = None

    def step(self, obs: Observation) -> tuple[Command, bool]:
        """The command of this period and whether the hand is home and the wait is over."""
        self.setpoint = step_toward(self.setpoint, self.home, self.dt, self.cfg.v_move, self.cfg.w_move)
        if reached(self.setpoint, self.home, 1e-9, 1e-9) and self._reached_at is None:
            self._reached_at = obs.t
        done = self._reached_at is not None and obs.t - self._reached_at >= self.cfg.settle_s
        return Command(self.setpoint, self.open), done
