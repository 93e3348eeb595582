"""The one success criterion: is the object seated in its receptacle?"""
from __future__ import annotations

import numpy as np

from percept.geometry.se3 import inv_pose
from percept.sim.parts import PartPair


#: Contacts are rated rigid to this much penetration (m) under a 40 N press (tests/sim).
RATED_PENETRATION = 0.05e-3


def penetration_limit(part: PartPair) -> float:
    """Honesty limit (m): an episode whose object-receptacle penetration ever exceeds this
    fails as a physics violation. Twice the rated rigidity (0.1 mm), and never more than half
    the clearance: past that a rigid part could not be where the soft contact let it go."""
    return min(2 * RATED_PENETRATION, 0.5 * part.clearance)


def seat_errors(part: PartPair, T_HO: np.ndarray) -> tuple[float, float, float, float]:
    """(depth_remaining m, lateral m, tilt rad, yaw rad) of ``T_HO`` against the seated pose."""
    T_err = inv_pose(part.T_HO_seated) @ T_HO  # object pose in the seated-object frame
    depth_remaining = float(T_err[2, 3])
    lateral = float(np.hypot(T_err[0, 3], T_err[1, 3]))
    R = T_err[:3, :3]
    tilt = float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    yaw = float(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1]))
    if part.symmetry == 0:
        yaw = 0.0
    elif part.symmetry > 1:
        period = 2 * np.pi / part.symmetry
        yaw = float((yaw + period / 2) % period - period / 2)
    return depth_remaining, lateral, tilt, yaw


def is_seated(part: PartPair, T_HO: np.ndarray) -> bool:
    """The one success criterion: seated within the part's depth, lateral and angle tolerances."""
    depth, lateral, tilt, yaw = seat_errors(part, T_HO)
    return (abs(depth) <= part.depth_tol and lateral <= part.lateral_tol
            and tilt <= part.angle_tol and abs(yaw) <= part.angle_tol)
