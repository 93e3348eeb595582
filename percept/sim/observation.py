"""What crosses the controller boundary: commands in, observations out, ground truth aside.

A :class:`Command` is what a controller sends each control period (pose set-point,
gripper, optional stiffness and wrench overlay); an :class:`Observation` holds only what
a real robot measures; :class:`Info` holds ground truth for metrics and for baselines
explicitly named "oracle". :class:`ImpedanceParams` are the robot's configured gains,
which a controller is told (``TaskKnowledge``) and may override per Command.

This module imports neither mujoco nor trimesh, so :mod:`percept.control` can use it
without loading the simulator.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics


@dataclass
class ImpedanceParams:
    """Task-space impedance gains (Insert-One: K_t = 500 N/m, K_R = 100 Nm/rad, D = 2 sqrt(K)).

    K_t: (3,) translational stiffness along world x, y, z, N/m.
    K_r: rotational stiffness, Nm/rad: one value (isotropic) or (3,) about the tool axes
      x, y, z (the DLR seed's 300/300/50; percept/sim/robot.py adds the extra torque term).
    D_t, D_r: damping (N s/m, Nm s/rad); ``None`` means 2 sqrt(K).
    overlay_force_amp / _freq: (3,) sinusoidal force overlay (N, Hz) as in the
      DLR seed's Table 1 (3/3/0 N at 1.5/2/- Hz); overlay_torque_amp/_freq likewise (Nm, Hz).
    payload_kg: load the controller compensates for while the gripper is closed
      (a real arm is configured with its tool load), kg; None = the part's nominal mass.
    grip_force: maximum squeeze of each finger pad, N (the coupled fingers share one servo).
    """

    K_t: tuple[float, float, float] = (500.0, 500.0, 500.0)
    K_r: float | tuple[float, float, float] = 100.0
    D_t: tuple[float, float, float] | None = None
    D_r: float | None = None
    overlay_force_amp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    overlay_force_freq: tuple[float, float, float] = (0.0, 0.0, 0.0)
    overlay_torque_amp: tuple[float, float, float] = (0.0, 0.0, 0.0)
    overlay_torque_freq: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_kg: float | None = None
    grip_force: float = 30.0

    def damping(self) -> tuple[np.ndarray, float | np.ndarray]:
        """(D_t (3,) N s/m, D_r Nm s/rad): the configured damping, 2 sqrt(K) where None
        (D_r has K_r's shape, or D_r's own when given)."""
        K_t = np.asarray(self.K_t, float)
        K_r = np.asarray(self.K_r, float)
        if K_t.shape != (3,) or np.any(K_t <= 0) or K_r.shape not in ((), (3,)) or np.any(K_r <= 0):
            raise ValueError(f"impedance stiffness must be positive: K_t={self.K_t}, K_r={self.K_r}")
        D_t = 2 * np.sqrt(K_t) if self.D_t is None else np.asarray(self.D_t, float)
        D_r = 2 * np.sqrt(K_r) if self.D_r is None else np.asarray(self.D_r, float)
        return D_t, (float(D_r) if D_r.ndim == 0 else D_r)

    @property
    def has_overlay(self) -> bool:
        return bool(np.any(self.overlay_force_amp) or np.any(self.overlay_torque_amp))


def _field(value, name: str, shape: tuple, what: str) -> np.ndarray | None:
    """``value`` as a finite float array of ``shape``, or None; errors name the Command field."""
    if value is None:
        return None
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != shape or not np.all(np.isfinite(a)):
        raise ValueError(f"Command.{name} must be {what}, got {value!r}")
    return a


def _vec3(value, name: str) -> np.ndarray | None:
    return _field(value, name, (3,), "three finite numbers (world x, y, z)")


def _scalar(value, name: str, what: str = "one finite number") -> float | None:
    a = _field(value, name, (), what)
    return None if a is None else float(a)


def _rot(value, name: str) -> float | np.ndarray | None:
    """A rotational gain: one number (isotropic) or (3,) about the tool axes x, y, z."""
    if value is None:
        return None
    what = "one finite number (isotropic) or three (about the tool axes x, y, z)"
    a = np.asarray(value, dtype=float) if not isinstance(value, str) else None
    if a is not None and a.shape == (3,):
        return _field(value, name, (3,), what)
    return _scalar(value, name, what)


@dataclass
class Command:
    """What a controller commands for one control period (SI units, world frame B).

    T_BE: (4, 4) end-effector pose set-point. gripper: finger opening (m; 0 = close with
    full force).

    Optional, each ``None`` = the robot's configured :class:`ImpedanceParams` for this
    period (today's behaviour); a Command holds for one control period only, so a
    controller that wants other gains keeps sending them:

    stiffness_t: (3,) translational stiffness along world x, y, z (N/m, > 0).
    stiffness_r: rotational stiffness (Nm/rad, > 0): one value (isotropic) or (3,) about the
      tool axes x, y, z of the commanded frame (anisotropic, the DLR seed's 300/300/50).
    damping_t: (3,) translational damping (N s/m, >= 0); None = 2 sqrt(K_t) of the
      stiffness in force (commanded or configured; Insert-One eq. 11).
    damping_r: rotational damping (Nm s/rad, >= 0; scalar or (3,) likewise); None = 2 sqrt(K_r)
      likewise (per axis).
    force: (3,) force overlay (N, world frame) applied at the TCP, added to the impedance
      law ``F = K_t (x_d - x) - D_t xdot + force`` (on top of any configured sinusoidal
      overlay and the payload compensation). A constant push (Insert-One's press, the
      DLR path's push against the hole contour) or one sample of an oscillation.
    torque: (3,) torque overlay (Nm, world frame) about the TCP, added to
      ``tau = K_r log(R_d R^T) - D_r omega``.
    compliance_centre: (3,) point of the hand frame E (m) where the translational stiffness and
      damping act (e.g. the held peg's tip, a task-frame compliance centred on the part); None =
      the TCP (E's origin, the default law). The rotational law and the overlay's point of
      application (the TCP) stay as they are.
    images: False when the controller will not look at the cameras in the next
      Observation (e.g. a force-guided search): it then comes with ``images == {}``, which
      only saves the simulator's rendering (a real cell's cameras would stream anyway).

    Shapes and finiteness are checked on construction; errors name the field."""

    T_BE: np.ndarray
    gripper: float
    stiffness_t: np.ndarray | None = None
    stiffness_r: float | np.ndarray | None = None
    damping_t: np.ndarray | None = None
    damping_r: float | np.ndarray | None = None
    force: np.ndarray | None = None
    torque: np.ndarray | None = None
    compliance_centre: np.ndarray | None = None
    images: bool = True

    def __post_init__(self) -> None:
        T = np.asarray(self.T_BE, dtype=float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError("Command.T_BE must be a finite (4, 4) pose")
        self.T_BE = T
        g = _scalar(self.gripper, "gripper", "one finite opening in metres")
        if g is None:
            raise ValueError("Command.gripper must be one finite opening in metres, got None")
        self.gripper = g
        self.stiffness_t = _vec3(self.stiffness_t, "stiffness_t")
        self.damping_t = _vec3(self.damping_t, "damping_t")
        self.stiffness_r = _rot(self.stiffness_r, "stiffness_r")
        self.damping_r = _rot(self.damping_r, "damping_r")
        self.force = _vec3(self.force, "force")
        self.torque = _vec3(self.torque, "torque")
        self.compliance_centre = _field(self.compliance_centre, "compliance_centre", (3,),
                                        "three finite numbers (a point of the hand frame E, m)")
        for name in ("stiffness_t", "stiffness_r"):
            v = getattr(self, name)
            if v is not None and np.any(np.asarray(v) <= 0):
                raise ValueError(f"Command.{name} must be > 0, got {v}")
        for name in ("damping_t", "damping_r"):
            v = getattr(self, name)
            if v is not None and np.any(np.asarray(v) < 0):
                raise ValueError(f"Command.{name} must be >= 0, got {v}")

    @property
    def sets_gains(self) -> bool:
        """Whether this command overrides any stiffness or damping."""
        return any(v is not None for v in (self.stiffness_t, self.stiffness_r, self.damping_t, self.damping_r))

    def gains(self, K_t: np.ndarray, K_r, D_t: np.ndarray, D_r) -> tuple:
        """(K_t (3,) N/m, K_r Nm/rad, D_t (3,) N s/m, D_r Nm s/rad) in force for this period,
        given the robot's configured ones: the commanded values, the configured ones where
        None; a damping left None follows 2 sqrt(K) of a commanded stiffness, else it is the
        configured damping."""
        K_t1 = np.asarray(K_t, float) if self.stiffness_t is None else self.stiffness_t
        K_r1 = (float(K_r) if np.ndim(K_r) == 0 else np.asarray(K_r, float)) if self.stiffness_r is None \
            else self.stiffness_r
        if self.damping_t is not None:
            D_t1 = self.damping_t
        else:
            D_t1 = np.asarray(D_t, float) if self.stiffness_t is None else 2 * np.sqrt(K_t1)
        if self.damping_r is not None:
            D_r1 = self.damping_r
        else:
            D_r1 = (float(D_r) if np.ndim(D_r) == 0 else np.asarray(D_r, float)) if self.stiffness_r is None \
                else 2 * np.sqrt(K_r1)
        return K_t1, K_r1, D_t1, D_r1


@dataclass
class CameraImage:
    """rgb: (H, W, 3) uint8 or None; depth: (H, W) float32 metres along the optical axis or None."""

    rgb: np.ndarray | None
    depth: np.ndarray | None


@dataclass
class CameraCalib:
    """What the robot believes about a camera (may be noisy).

    K: intrinsics. mount: "world" or "hand". T_BC: (4, 4) optical frame in the world
    (world cameras). T_EC: (4, 4) optical frame in the end-effector frame (hand
    cameras; then T_BC = T_BE @ T_EC).
    """

    K: Intrinsics
    mount: str
    T_BC: np.ndarray | None = None
    T_EC: np.ndarray | None = None


@dataclass
class Observation:
    """Everything a controller may see. Arrays are copies; nothing links back to the simulator."""

    t: float
    T_BE: np.ndarray
    wrench: np.ndarray  # (6,) force N, torque Nm in frame E
    gripper_width: float
    images: dict[str, CameraImage]
    calib: dict[str, CameraCalib]
    T_BH_prior: np.ndarray  # the receptacle pose the robot was told (task knowledge), (4, 4)


@dataclass
class Info:
    """Ground truth, for metrics and oracle baselines only."""

    t: float
    T_BO: np.ndarray
    T_BH: np.ndarray
    T_BE: np.ndarray
    T_HO: np.ndarray
    depth_remaining: float  # m still to go to the seated depth (negative: deeper)
    lateral_error: float  # m, object origin vs seated, in H's xy plane
    tilt_error: float  # rad between object and seated z axes
    yaw_error: float  # rad about H's z, modulo the part's symmetry
    seated: bool
    n_contacts: int
    max_penetration: float  # m, deepest object-receptacle contact now
    peak_penetration: float  # m, deepest object-receptacle contact over the episode so far
    physics_violation: bool  # peak_penetration above the part's honesty limit (see percept.sim.success)
    object_contact_force: float  # N, sum of normal forces on the object except the grip
    peak_contact_force: float  # N, max over the episode so far
    finger_contact: bool  # both pads touch the object
