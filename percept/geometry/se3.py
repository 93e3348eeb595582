"""Rigid transforms: 4x4 poses, SE(3) exp/log, Insert-One's pose distance (eq. 1).

Conventions (see docs/conventions.md): a pose ``T_ab`` is a (4, 4) float64 homogeneous matrix giving
frame b expressed in frame a, so ``p_a = T_ab @ [p_b, 1]``; translations are in metres,
rotations in radians; quaternions are (w, x, y, z). Twists are ``xi = [v, w]`` (6,):
translational part v (m) first, rotation vector w (rad) second.

Example:

>>> import numpy as np
>>> from percept.geometry.so3 import rot_z
>>> T_ab = make_pose(rot_z(np.pi / 2), [1.0, 0.0, 0.0])
>>> transform_points(T_ab, [[1.0, 0.0, 0.0]]).round(12).tolist()
[[1.0, 1.0, 0.0]]
>>> np.allclose(compose(T_ab, inv_pose(T_ab)), np.eye(4))
True
"""

from __future__ import annotations

import numpy as np

from percept.geometry._checks import as_array
from percept.geometry.so3 import (
    mat_to_quat,
    quat_to_mat,
    rotation_angle,
    skew,
    so3_exp,
    so3_log,
)

__all__ = [
    "error_in_frame",
    "make_pose",
    "pose_from_pos_quat",
    "pose_to_pos_quat",
    "inv_pose",
    "compose",
    "transform_points",
    "se3_exp",
    "se3_log",
    "pose_distance",
    "pose_error",
    "interpolate_pose",
    "random_pose_perturbation",
]


def _pose(T: object, name: str = "T") -> np.ndarray:
    return as_array(T, (4, 4), name)


def make_pose(R: np.ndarray | None = None, t: np.ndarray | None = None) -> np.ndarray:
    """Build a (4, 4) homogeneous pose from a rotation and a translation.

    Args:
        R: (3, 3) rotation matrix; identity if None.
        t: (3,) translation in metres; zero if None.

    Returns:
        (4, 4) float64 pose ``[[R, t], [0, 0, 0, 1]]``.
    """
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = as_array(R, (3, 3), "R")
    if t is not None:
        T[:3, 3] = as_array(t, (3,), "t")
    return T


def pose_from_pos_quat(p: np.ndarray, q_wxyz: np.ndarray) -> np.ndarray:
    """Pose from a position (3,) in metres and a (w, x, y, z) quaternion (normalized here).

    Returns:
        (4, 4) pose.
    """
    return make_pose(quat_to_mat(q_wxyz), p)


def pose_to_pos_quat(T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split a pose into position (3,) in metres and unit quaternion (4,) (w, x, y, z), w >= 0."""
    T = _pose(T)
    return T[:3, 3].copy(), mat_to_quat(T[:3, :3])


def inv_pose(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid pose: ``inv_pose(T_ab) == T_ba`` = ``[[R^T, -R^T t], [0, 1]]``.

    Args:
        T: (4, 4) rigid pose.

    Returns:
        (4, 4) inverse pose (uses the transpose, so T must be rigid).
    """
    T = _pose(T)
    R, t = T[:3, :3], T[:3, 3]
    return make_pose(R.T, -R.T @ t)


def compose(*Ts: np.ndarray) -> np.ndarray:
    """Product of poses from left to right: ``compose(T_ab, T_bc, T_cd) == T_ad``.

    Args:
        *Ts: any number of (4, 4) poses; no argument gives the identity.

    Returns:
        (4, 4) pose ``Ts[0] @ Ts[1] @ ...``.
    """
    out = np.eye(4)
    for i, T in enumerate(Ts):
        out = out @ _pose(T, f"Ts[{i}]")
    return out


def transform_points(T: np.ndarray, P: np.ndarray) -> np.ndarray:
    """Apply a pose to points: ``P_a = R_ab P_b + t_ab``.

    Args:
        T: (4, 4) pose ``T_ab``.
        P: (N, 3) points in frame b (any leading shape (..., 3) is accepted), metres.

    Returns:
        Points in frame a, same shape as ``P``.
    """
    T = _pose(T)
    P = np.asarray(P, dtype=np.float64)
    if P.ndim < 1 or P.shape[-1] != 3:
        raise ValueError(f"P must have shape (N, 3), got {P.shape}")
    return P @ T[:3, :3].T + T[:3, 3]


def _v_coeffs(theta: float) -> tuple[float, float]:
    """(1 - cos t) / t^2 and (t - sin t) / t^3, with Taylor series for small t."""
    b = 0.5 * float(np.sinc(theta / (2.0 * np.pi))) ** 2
    if theta < 1e-2:
        t2 = theta * theta
        c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        c = (theta - np.sin(theta)) / theta**3
    return b, c


def _v_matrix(w: np.ndarray) -> np.ndarray:
    """Left Jacobian V of SO(3): ``t = V v`` in ``se3_exp``."""
    K = skew(w)
    b, c = _v_coeffs(float(np.linalg.norm(w)))
    return np.eye(3) + b * K + c * (K @ K)


def se3_exp(xi: np.ndarray) -> np.ndarray:
    """Exponential map of a twist ``xi = [v, w]`` onto SE(3).

    Args:
        xi: (6,) twist: v (3,) metres, then rotation vector w (3,) radians.

    Returns:
        (4, 4) pose ``[[so3_exp(w), V(w) v], [0, 1]]`` with the SO(3) left Jacobian
        ``V = I + (1 - cos t)/t^2 K + (t - sin t)/t^3 K^2``, ``K = skew(w)``, ``t = |w|``.

    >>> import numpy as np
    >>> xi = np.array([0.1, -0.2, 0.3, 0.4, 0.5, -0.6])
    >>> np.allclose(se3_log(se3_exp(xi)), xi)
    True
    """
    xi = as_array(xi, (6,), "xi")
    v, w = xi[:3], xi[3:]
    return make_pose(so3_exp(w), _v_matrix(w) @ v)


def se3_log(T: np.ndarray) -> np.ndarray:
    """Logarithm of a pose: the twist ``[v, w]`` (6,) with ``se3_exp(se3_log(T)) == T``.

    Args:
        T: (4, 4) rigid pose.

    Returns:
        (6,) twist: v (3,) metres, then rotation vector w (3,) radians, ``|w|`` in [0, pi].
    """
    T = _pose(T)
    w = so3_log(T[:3, :3])
    v = np.linalg.solve(_v_matrix(w), T[:3, 3])
    return np.concatenate([v, w])


def pose_distance(TA: np.ndarray, TB: np.ndarray) -> float:
    """Insert-One eq. 1, exactly as printed: ``(Tr(R_A R_B^T) - 1) / 2 + ||t_A - t_B||_2``.

    The paper calls this "the sum of their rotation and translation distances". Note what
    the printed formula computes: the rotation term ``(Tr(R_A R_B^T) - 1) / 2`` is
    ``cos(theta)`` of the relative angle theta (dimensionless), which is 1 for equal
    rotations, 0 at 90 degrees and -1 at 180 degrees -- it *decreases* as the rotations move
    apart. The translation term is in metres. So two identical poses give 1.0, and a pure
    3 cm translation gives 1.03. For a monotone error use :func:`pose_error`.

    Args:
        TA: (4, 4) pose.
        TB: (4, 4) pose (same reference frame as TA).

    Returns:
        cos(theta) + translation distance in metres (a float; mixed units, as in the paper).

    >>> import numpy as np
    >>> round(pose_distance(np.eye(4), make_pose(t=[0.03, 0.0, 0.0])), 12)
    1.03
    """
    TA, TB = _pose(TA, "TA"), _pose(TB, "TB")
    rot = 0.5 * (float(np.trace(TA[:3, :3] @ TB[:3, :3].T)) - 1.0)
    return rot + float(np.linalg.norm(TA[:3, 3] - TB[:3, 3]))


def pose_error(TA: np.ndarray, TB: np.ndarray) -> tuple[float, float]:
    """Translation and rotation error between two poses in the same reference frame.

    Args:
        TA: (4, 4) pose.
        TB: (4, 4) pose.

    Returns:
        (trans_m, rot_rad): ``||t_A - t_B||`` in metres and the angle of ``R_A R_B^T`` in
        [0, pi] radians (``rot_rad = arccos`` of the rotation term of :func:`pose_distance`).
    """
    TA, TB = _pose(TA, "TA"), _pose(TB, "TB")
    trans = float(np.linalg.norm(TA[:3, 3] - TB[:3, 3]))
    return trans, rotation_angle(TA[:3, :3] @ TB[:3, :3].T)


def error_in_frame(T: np.ndarray, T_ref: np.ndarray, point: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Error of pose ``T`` against ``T_ref`` (same world frame), expressed in T_ref's axes:
    (d (3,) m, the displacement of ``point`` (3,), fixed in the moving frame, given in its
    coordinates, default the frame's origin; w (3,) rad, the rotation vector of inv(T_ref) T)."""
    D = inv_pose(_pose(T_ref, "T_ref")) @ _pose(T, "T")
    p = np.zeros(3) if point is None else np.asarray(point, float)
    return D[:3, :3] @ p + D[:3, 3] - p, so3_log(D[:3, :3])


def interpolate_pose(TA: np.ndarray, TB: np.ndarray, s: float) -> np.ndarray:
    """Interpolate between poses: slerp on rotation, linear on translation.

    ``R(s) = R_A exp(s log(R_A^T R_B))`` and ``t(s) = (1 - s) t_A + s t_B``; s = 0 gives TA,
    s = 1 gives TB, values outside [0, 1] extrapolate.

    Args:
        TA: (4, 4) pose at s = 0.
        TB: (4, 4) pose at s = 1.
        s: interpolation parameter (dimensionless).

    Returns:
        (4, 4) pose.
    """
    TA, TB = _pose(TA, "TA"), _pose(TB, "TB")
    s = float(s)
    RA, RB = TA[:3, :3], TB[:3, :3]
    R = RA @ so3_exp(s * so3_log(RA.T @ RB))
    return make_pose(R, (1.0 - s) * TA[:3, 3] + s * TB[:3, 3])


def random_pose_perturbation(
    rng: np.random.Generator, sigma_t_m: float, sigma_r_rad: float
) -> np.ndarray:
    """Random pose offset: Gaussian translation and ``so3_exp`` of a Gaussian rotation vector.

    Draws translation ~ N(0, sigma_t_m^2 I_3) first, then rotation vector
    ~ N(0, sigma_r_rad^2 I_3), so a given generator state always gives the same pose.
    (Insert-One's noise study uses sigma = 8 mm and 8 degrees.)

    Args:
        rng: numpy Generator (the randomness source; seeded by the caller).
        sigma_t_m: per-axis translation standard deviation, metres (>= 0).
        sigma_r_rad: per-axis rotation-vector standard deviation, radians (>= 0).

    Returns:
        (4, 4) pose.
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if not (sigma_t_m >= 0.0 and sigma_r_rad >= 0.0):
        raise ValueError(f"sigmas must be >= 0, got sigma_t_m={sigma_t_m}, sigma_r_rad={sigma_r_rad}")
    t = rng.normal(0.0, sigma_t_m, size=3)
    w = rng.normal(0.0, sigma_r_rad, size=3)
    return make_pose(so3_exp(w), t)
