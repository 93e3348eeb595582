"""What crosses the controller boundary: commands in, observations out, ground truth aside.

An :class:`Observation` holds only what a real robot measures; :class:`Info`
holds ground truth for metrics and for baselines explicitly named "oracle".
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics


@dataclass
class Command:
    """Target end-effector pose T_BE (4, 4, world frame) and finger opening (m; 0 = close)."""

    T_BE: np.ndarray
    gripper: float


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
