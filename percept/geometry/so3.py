"""Rotations: SO(3) exp/log, quaternions, Euler angles, Insert-One's Phi scaling.

Conventions (see docs/conventions.md):

* Rotation matrices are (3, 3) float64 arrays acting on column vectors, ``p_a = R_ab @ p_b``.
* Rotation vectors ``w`` (3,) are axis * angle, in radians, with angle in [0, pi].
* Quaternions are (w, x, y, z) with unit norm (as in MuJoCo); ``mat_to_quat`` returns w >= 0.

Example:

>>> import numpy as np
>>> R = so3_exp([0.0, 0.0, np.pi / 2])
>>> np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
True
>>> np.allclose(so3_log(R), [0.0, 0.0, np.pi / 2])
True
"""

from __future__ import annotations

import numpy as np

from percept.geometry._checks import as_array

__all__ = [
    "skew",
    "vee",
    "so3_exp",
    "so3_log",
    "phi_scale",
    "quat_to_mat",
    "mat_to_quat",
    "quat_mul",
    "quat_conj",
    "rot_x",
    "rot_y",
    "rot_z",
    "euler_xyz_to_mat",
    "mat_to_euler_xyz",
    "rotation_angle",
    "rotation_onto",
    "orthonormalize",
]

# Above this angle (rad) so3_log recovers the axis from the symmetric part of R,
# because sin(angle) -> 0 makes the skew part lose precision near pi.
_NEAR_PI = np.pi - 1e-2


def skew(w: np.ndarray) -> np.ndarray:
    """Skew-symmetric (cross-product) matrix of a 3-vector: ``skew(w) @ v == cross(w, v)``.

    Args:
        w: (3,) vector.

    Returns:
        (3, 3) skew-symmetric matrix.

    >>> skew([1.0, 2.0, 3.0]).tolist()
    [[0.0, -3.0, 2.0], [3.0, 0.0, -1.0], [-2.0, 1.0, 0.0]]
    """
    x, y, z = as_array(w, (3,), "w")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(S: np.ndarray) -> np.ndarray:
    """Inverse of :func:`skew`: the 3-vector of a (3, 3) matrix's skew-symmetric part.

    Args:
        S: (3, 3) matrix (ideally skew-symmetric; only ``(S - S.T) / 2`` is used).

    Returns:
        (3,) vector ``w`` with ``skew(w) == (S - S.T) / 2``.
    """
    S = as_array(S, (3, 3), "S")
    return 0.5 * np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]])


def so3_exp(w: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues' formula), stable near zero.

    Args:
        w: (3,) rotation vector, axis * angle, radians.

    Returns:
        (3, 3) rotation matrix ``R = I + sin(t)/t K + (1 - cos t)/t^2 K^2`` with ``K = skew(w)``,
        ``t = |w|``; the coefficients use ``np.sinc`` so t = 0 needs no special case.
    """
    w = as_array(w, (3,), "w")
    theta = float(np.linalg.norm(w))
    K = skew(w)
    a = np.sinc(theta / np.pi)  # sin(t) / t
    b = 0.5 * np.sinc(theta / (2.0 * np.pi)) ** 2  # (1 - cos t) / t^2
    return np.eye(3) + a * K + b * (K @ K)


def so3_log(R: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix, stable near 0 and near pi.

    Args:
        R: (3, 3) rotation matrix (not re-orthonormalized; pass :func:`orthonormalize` output
            for noisy matrices).

    Returns:
        (3,) rotation vector ``w`` with ``|w|`` in [0, pi] radians and ``so3_exp(w) == R``.
        At exactly pi the sign of the axis is arbitrary (both are valid).
    """
    R = as_array(R, (3, 3), "R")
    s = vee(R)  # sin(t) * axis
    sin_t = float(np.linalg.norm(s))
    cos_t = 0.5 * (np.trace(R) - 1.0)
    theta = float(np.arctan2(sin_t, cos_t))
    if theta < _NEAR_PI:
        return s / np.sinc(theta / np.pi)  # s * t / sin(t)
    # Near pi: (R + R^T)/2 - cos(t) I = (1 - cos t) n n^T; take its largest column.
    B = 0.5 * (R + R.T) - cos_t * np.eye(3)
    i = int(np.argmax(np.diag(B)))
    n = B[:, i] / np.linalg.norm(B[:, i])
    if n @ s < 0.0:
        n = -n
    return theta * n


def phi_scale(R: np.ndarray, K: float) -> np.ndarray:
    """Scale a rotation by a gain on its geodesic: ``Phi(R, K) = exp(K log R)`` (Insert-One eq. 8).

    Args:
        R: (3, 3) rotation matrix.
        K: dimensionless gain (Insert-One uses K_R = 0.3); 0 gives I, 1 gives R.

    Returns:
        (3, 3) rotation about the same axis by K times the angle of R.

    >>> import numpy as np
    >>> R = rot_z(0.8)
    >>> np.allclose(phi_scale(R, 0.5) @ phi_scale(R, 0.5), R)
    True
    """
    return so3_exp(float(K) * so3_log(R))


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion (w, x, y, z); the quaternion is normalized first.

    Args:
        q: (4,) quaternion (w, x, y, z), nonzero.

    Returns:
        (3, 3) rotation matrix.
    """
    q = as_array(q, (4,), "q")
    norm = np.linalg.norm(q)
    if not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"q must be a finite nonzero quaternion, got {q}")
    w, x, y, z = q / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix, with w >= 0 (Shepperd's method).

    Args:
        R: (3, 3) rotation matrix.

    Returns:
        (4,) unit quaternion (w, x, y, z), w >= 0.

    >>> import numpy as np
    >>> np.allclose(mat_to_quat(rot_x(np.pi / 2)), [np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
    True
    """
    R = as_array(R, (3, 3), "R")
    tr = np.trace(R)
    # Pick the largest of 4w^2, 4x^2, 4y^2, 4z^2 (minus 1) to divide by.
    cands = np.array([tr, R[0, 0], R[1, 1], R[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        s = 2.0 * np.sqrt(max(1.0 + tr, 0.0))
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif k == 1:
        s = 2.0 * np.sqrt(max(1.0 + R[0, 0] - R[1, 1] - R[2, 2], 0.0))
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif k == 2:
        s = 2.0 * np.sqrt(max(1.0 + R[1, 1] - R[0, 0] - R[2, 2], 0.0))
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(max(1.0 + R[2, 2] - R[0, 0] - R[1, 1], 0.0))
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    q /= np.linalg.norm(q)
    return -q if q[0] < 0.0 else q


def quat_mul(q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Hamilton product ``q1 * q2`` of (w, x, y, z) quaternions.

    ``quat_to_mat(quat_mul(q1, q2)) == quat_to_mat(q1) @ quat_to_mat(q2)`` for unit quaternions.

    Args:
        q1: (4,) quaternion (w, x, y, z).
        q2: (4,) quaternion (w, x, y, z).

    Returns:
        (4,) quaternion (w, x, y, z), not re-normalized and sign not canonicalized.
    """
    w1, x1, y1, z1 = as_array(q1, (4,), "q1")
    w2, x2, y2, z2 = as_array(q2, (4,), "q2")
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (w, -x, -y, -z) of a quaternion; the inverse rotation for unit quaternions.

    Args:
        q: (4,) quaternion (w, x, y, z).

    Returns:
        (4,) quaternion (w, -x, -y, -z).
    """
    q = as_array(q, (4,), "q")
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rot_x(a: float) -> np.ndarray:
    """(3, 3) rotation by ``a`` radians about the x axis (right-handed)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """(3, 3) rotation by ``a`` radians about the y axis (right-handed)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """(3, 3) rotation by ``a`` radians about the z axis (right-handed)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def euler_xyz_to_mat(rx: float, ry: float, rz: float) -> np.ndarray:
    """Rotation from extrinsic x-y-z Euler angles: ``R = rot_z(rz) @ rot_y(ry) @ rot_x(rx)``.

    Rotate about the fixed x axis by ``rx`` first, then fixed y by ``ry``, then fixed z by
    ``rz`` (equivalently intrinsic z-y'-x'' -- roll/pitch/yaw). Angles in radians.

    Returns:
        (3, 3) rotation matrix.
    """
    return rot_z(rz) @ rot_y(ry) @ rot_x(rx)


def mat_to_euler_xyz(R: np.ndarray) -> tuple[float, float, float]:
    """Inverse of :func:`euler_xyz_to_mat`: (rx, ry, rz) radians with ry in [-pi/2, pi/2].

    rx and rz are in (-pi, pi]. At gimbal lock (|ry| = pi/2) only rx -/+ rz is determined;
    rz is then set to 0.

    Args:
        R: (3, 3) rotation matrix.

    Returns:
        (rx, ry, rz) as Python floats, radians.

    >>> import numpy as np
    >>> np.allclose(mat_to_euler_xyz(euler_xyz_to_mat(0.1, -0.2, 0.3)), (0.1, -0.2, 0.3))
    True
    """
    R = as_array(R, (3, 3), "R")
    cy = float(np.hypot(R[0, 0], R[1, 0]))
    ry = float(np.arctan2(-R[2, 0], cy))
    if cy > 1e-9:
        rx = float(np.arctan2(R[2, 1], R[2, 2]))
        rz = float(np.arctan2(R[1, 0], R[0, 0]))
    else:
        rx = float(np.arctan2(-R[1, 2], R[1, 1]))
        rz = 0.0
    return rx, ry, rz


def rotation_angle(R: np.ndarray) -> float:
    """Angle of a rotation in [0, pi] radians (accurate near 0 and pi, via atan2).

    Args:
        R: (3, 3) rotation matrix.

    Returns:
        The geodesic angle ``|so3_log(R)|`` in radians.
    """
    R = as_array(R, (3, 3), "R")
    sin_t = float(np.linalg.norm(vee(R)))
    cos_t = 0.5 * (float(np.trace(R)) - 1.0)
    return float(np.arctan2(sin_t, cos_t))


def rotation_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(3, 3) the smallest rotation taking the unit vector ``a`` onto the unit vector ``b``
    (about ``a x b``); the identity when they are parallel (also when antiparallel, where the
    axis is undefined)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    w = np.cross(a, b)
    s = float(np.linalg.norm(w))
    if s < 1e-12:
        return np.eye(3)
    return so3_exp(w / s * np.arctan2(s, float(np.clip(a @ b, -1.0, 1.0))))


def orthonormalize(M: np.ndarray) -> np.ndarray:
    """Nearest rotation matrix to ``M`` in the Frobenius norm (SVD projection, det = +1).

    Args:
        M: (3, 3) matrix, e.g. a noisy rotation or stacked, non-orthogonal axis vectors.

    Returns:
        (3, 3) proper rotation ``U diag(1, 1, det(U V^T)) V^T`` where ``M = U S V^T``.
    """
    M = as_array(M, (3, 3), "M")
    if not np.all(np.isfinite(M)):
        raise ValueError("M must be finite")
    U, _, Vt = np.linalg.svd(M)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt)) or 1.0])
    return U @ D @ Vt
