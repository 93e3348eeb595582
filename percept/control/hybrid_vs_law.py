"""The two alignment laws of Yan et al. (seed 002) and the camera motion they command.

Both laws return the camera-frame error ``e = [ex, ey, ez, e_theta_x, e_theta_y, e_theta_z]``
(m, m, m, rad, rad, rad); the commanded motion is the gain times ``e``, a translation along and
rotations about the axes of the camera frame C (x right, y down, z along the optical axis;
Yan's camera axes are "as parallel to the axes of the end-effector frame as possible"):

* hybrid, eq. 8: x, y and the rotation about z from image space -- the ellipse centre's pixel
  error turned into metres at the ring's depth (``(u_c - u_d) z_c / fx``; the seed leaves the
  pixel-to-metre scale inside k1) and the best match of the five groove angles; z and the
  rotations about x and y from Cartesian space -- the centre depth on the RANSAC plane and
  theta_x, theta_y of the plane normal. Gains k1 (image) and k2 (Cartesian), 0.6 in the seed.
* position-based, eq. 9: all six from Cartesian space -- x, y, z "obtained by directly reading
  the 3D coordinates" of the centre point in the depth image (the pixel under the fitted
  centre), the rotation about z from the grooves' 3-D points in the ring plane. Gains ka
  (translation) and kb (rotation), 0.6.

Signs: a feature that is larger now than in the desired image commands a positive motion
along / about that camera axis (the ring is to the camera's +x: move +x; the grooves are turned
+delta about +z_C: turn the camera +delta; ``ring_features`` defines theta_x, theta_y so that
the same holds for the tilts). ``camera_motion`` turns the commanded motion into the next
end-effector set-point, rotating either about the camera centre or about the ring centre
(which then stays put in the image: rotations and translations decouple).

This module is numpy only (no perception import): the features arrive as plain objects with
the attributes of :class:`percept.perception.ring_features.RingFeatures`.
"""
from __future__ import annotations

import numpy as np

from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import so3_exp

__all__ = ["camera_motion", "hybrid_error", "pbvs_error", "wrap"]


def wrap(a):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a, float) + np.pi) % (2 * np.pi) - np.pi


def hybrid_error(cur, des, K, d_theta_z: float) -> np.ndarray:
    """Eq. 8's error (6,), before the gains: image centre error in metres at the current depth,
    depth error, tilt errors and the groove rotation ``d_theta_z`` (rad; from
    :func:`percept.perception.ring_features.match_grooves`, current vs desired)."""
    z = float(cur.z)
    return np.array([(cur.centre_uv[0] - des.centre_uv[0]) * z / K.fx,
                     (cur.centre_uv[1] - des.centre_uv[1]) * z / K.fy,
                     z - float(des.z),
                     float(wrap(cur.theta_x - des.theta_x)),
                     float(wrap(cur.theta_y - des.theta_y)),
                     float(wrap(d_theta_z))])


def pbvs_error(P_cur: np.ndarray, P_des: np.ndarray, cur, des, d_theta_z: float) -> np.ndarray:
    """Eq. 9's error (6,), before the gains: the 3-D centre points read from depth (m, camera
    frame), the tilt errors and the rotation about z from 3-D groove points (rad)."""
    P_cur, P_des = np.asarray(P_cur, float), np.asarray(P_des, float)
    return np.r_[P_cur - P_des, float(wrap(cur.theta_x - des.theta_x)), float(wrap(cur.theta_y - des.theta_y)),
                 float(wrap(d_theta_z))]


def camera_motion(T_BE: np.ndarray, T_EC: np.ndarray, delta: np.ndarray, pivot_C: np.ndarray | None = None) -> np.ndarray:
    """The end-effector set-point after moving the camera by ``delta`` (6,): translation (m) and
    rotation vector (rad) in the current camera frame. The rotation turns about the camera
    centre, or about ``pivot_C`` (a point in C, m) if given. Returns T_BE' (4, 4) with
    ``T_BE' T_EC = T_BE T_EC D``, D the camera motion.

    >>> import numpy as np
    >>> T_EC = make_pose(t=[0.06, 0.0, 0.0])
    >>> T = camera_motion(np.eye(4), T_EC, np.array([0.01, 0, 0, 0, 0, 0]))
    >>> T[:3, 3].round(6).tolist()
    [0.01, 0.0, 0.0]
    """
    delta = np.asarray(delta, float)
    R = so3_exp(delta[3:])
    t = delta[:3].copy()
    if pivot_C is not None:
        p = np.asarray(pivot_C, float)
        t = t + p - R @ p
    D = make_pose(R, t)
    return T_BE @ T_EC @ D @ inv_pose(T_EC)
