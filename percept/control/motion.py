"""Speed-limited straight-line motion between end-effector poses.

Controllers command a target pose per control period; stepping a target toward a
goal with translational and rotational speed limits keeps the impedance
controller's spring forces moderate (K_t times the tracking lag; e.g. ~10 mm/s when
approaching contact).
"""
from __future__ import annotations

import numpy as np

from percept.geometry.se3 import interpolate_pose, pose_error


def step_toward(T_from: np.ndarray, T_goal: np.ndarray, dt: float, v_max: float, w_max: float) -> np.ndarray:
    """Next target on the line ``T_from -> T_goal`` after ``dt`` s at most ``v_max`` m/s, ``w_max`` rad/s.

    >>> import numpy as np
    >>> T1 = np.eye(4); T1[0, 3] = 0.1
    >>> round(float(step_toward(np.eye(4), T1, 0.05, 0.2, 1.0)[0, 3]), 12)  # 0.2 m/s for 0.05 s
    0.01
    >>> bool(np.allclose(step_toward(np.eye(4), T1, 1.0, 0.2, 1.0), T1))  # close enough: the goal itself
    True
    """
    dist, ang = pose_error(T_from, T_goal)
    frac = 1.0
    if dist > 0:
        frac = min(frac, v_max * dt / dist)
    if ang > 0:
        frac = min(frac, w_max * dt / ang)
    return T_goal.copy() if frac >= 1.0 else interpolate_pose(T_from, T_goal, frac)


def reached(T_a: np.ndarray, T_b: np.ndarray, tol_m: float = 1e-4, tol_rad: float = 1e-3) -> bool:
    """Whether two poses agree within ``tol_m`` metres and ``tol_rad`` radians."""
    dist, ang = pose_error(T_a, T_b)
    return dist <= tol_m and ang <= tol_rad
