"""EA-CTFVS final alignment from the refined box (our addition to seed 004's Algorithm 2).

Once the Siamese servo has ended and the hand has turned onto the taught bottleneck's tool
axis (so the live view differs from the stored bottleneck image by a shift across that axis
and a turn about it, nothing else), one look measures both against the bottleneck image:

- **shift** (:func:`box_shift_E`): the live box centre and the stored box centre are both
  cast onto the face plane fitted to the live depth (:func:`keypoint_frame`), and their
  difference, in E through the believed hand-eye rotation, is how far the receptacle sits
  from where the bottleneck saw it; the hand moves by it (a point that appears displaced by
  ``d`` in the camera is reached by moving the camera by ``d``). Only the believed rotation
  of T_EC enters, and only to turn the correction, so a calibration error slows the loop but
  does not bias its end. Along the axis, the face plane's distance against the stored
  keypoint frame's (through the believed T_EC; the press does not need it, the alignment
  figure does).
- **turn** (:func:`ecc_turn_deg`): the image rotation that maps the stored image onto the live
  one over the receptacle (OpenCV's ECC, Euclidean motion), with the held plug's pixels (much
  nearer than the receptacle in the live depth) masked out, since they stand still in both.

Why: near the bottleneck the Siamese net's z and rotation outputs are no better than predicting
zero and its lateral error is about 0.5 mm (``benchmarks/control.py``), while the refiner's box
centre at 640 x 480 is about 0.1 mm across the box. Probe at the true bottleneck with known
offsets of +-1 mm and +-1 deg (12 views of dsub_a1): box shift error 0.12 / 0.06 mm (E's x /
y, median), ECC turn 0.13 deg, box-angle turn 0.26 deg; on dsub_a3 the held plug hides one end
of the receptacle and the shift along the box's long side is 0.55 mm off (0.09 mm across).
"""
from __future__ import annotations

import numpy as np

from percept.control.ea_ctfvs_coarse import CoarseFailure, _rays, keypoint_frame
from percept.geometry.so3 import mat_to_quat, phi_scale, quat_to_mat
from percept.sim.observation import CameraCalib


def box_shift_E(live_corners: np.ndarray, ref_corners: np.ndarray, depth: np.ndarray, calib: CameraCalib,
                axis_E: np.ndarray = np.array([0.0, 0.0, 1.0]), ref_origin_E: np.ndarray | None = None,
                stride: int = 1) -> np.ndarray:
    """(3,) m in E: the move of the end-effector that brings the receptacle back to where the
    bottleneck image saw it, across ``axis_E``; along it, the live keypoint frame's origin in
    E against ``ref_origin_E`` (the stored one, ``inv(T_KE)``'s translation; this part goes
    through the believed T_EC in full, as the coarse stage does), or nothing when None.

    live_corners, ref_corners: (4, 2) px of the live box and the stored bottleneck box, same
    camera; depth: (H, W) m, the live depth; stride: the plane's pixel stride
    (:func:`~percept.control.ea_ctfvs_coarse.keypoint_frame`). Raises CoarseFailure when no plane fits."""
    kf = keypoint_frame(live_corners, depth, calib.K, stride=stride)
    # the live frame's origin is the mean of its corners cast onto the face plane; the stored
    # corners are cast onto the same plane, so the two centres are the same construction
    P_ref = _plane_centre(ref_corners, kf.normal_C, kf.T_CK[:3, 3], calib)
    d_E = calib.T_EC[:3, :3] @ (kf.T_CK[:3, 3] - P_ref)
    a = np.asarray(axis_E, float) / np.linalg.norm(axis_E)
    across = d_E - (d_E @ a) * a
    if ref_origin_E is None:
        return across
    live_E = calib.T_EC[:3, :3] @ kf.T_CK[:3, 3] + calib.T_EC[:3, 3]
    return across + float((live_E - np.asarray(ref_origin_E, float)) @ a) * a


def _plane_centre(corners: np.ndarray, n: np.ndarray, P0: np.ndarray, calib: CameraCalib) -> np.ndarray:
    """(3,) m in C: the mean of the corners' rays cast onto the plane through P0 with normal n."""
    rays = _rays(np.asarray(corners, float).reshape(4, 2), calib.K)
    denom = rays @ n
    if np.any(np.abs(denom) < 1e-6):
        raise CoarseFailure("a stored corner's ray is parallel to the live face plane")
    return (rays * (float(n @ P0) / denom)[:, None]).mean(0)


def ecc_turn_deg(live_rgb: np.ndarray, ref_rgb: np.ndarray, ref_corners: np.ndarray, depth: np.ndarray,
                 grow: float = 1.4, near_m: float = 0.03, iterations: int = 100, margin: int = 20) -> float | None:
    """The image rotation (deg, + = counter-clockwise in pixel axes u right / v down, as
    :func:`numpy.arctan2` of (dv, du)) of the receptacle from the stored image ``ref_rgb`` to
    ``live_rgb`` ((H, W, 3) uint8), over the stored box grown by ``grow`` about its centre,
    leaving out the pixels nearer than the box's median live depth minus ``near_m`` (the held
    plug), in the region's bounding window grown by ``margin`` px. None when ECC does not converge."""
    import cv2

    grey = lambda im: cv2.cvtColor(np.ascontiguousarray(im[..., :3]), cv2.COLOR_RGB2GRAY).astype(np.float32)  # noqa: E731
    c = np.asarray(ref_corners, float).reshape(4, 2)
    centre = c.mean(0)
    mask = np.zeros(depth.shape, np.uint8)
    cv2.fillConvexPoly(mask, np.round(centre + grow * (c - centre)).astype(np.int32), 1)
    inside = depth[mask > 0]
    inside = inside[inside > 0]
    if inside.size < 50:
        return None
    mask[(depth > 0) & (depth < float(np.median(inside)) - near_m)] = 0
    # ECC on the region's bounding window (a rotation is the same in any window's pixels): a
    # tenth of the full frame's work
    vs, us = np.nonzero(mask)
    if vs.size < 50:  # the plug hides the receptacle
        return None
    v0, v1 = max(int(vs.min()) - margin, 0), min(int(vs.max()) + margin + 1, mask.shape[0])
    u0, u1 = max(int(us.min()) - margin, 0), min(int(us.max()) + margin + 1, mask.shape[1])
    win = (slice(v0, v1), slice(u0, u1))
    warp = np.eye(2, 3, dtype=np.float32)
    try:
        _, warp = cv2.findTransformECC(grey(ref_rgb[win]), grey(live_rgb[win]), warp, cv2.MOTION_EUCLIDEAN,
                                       (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, iterations, 1e-6),
                                       np.ascontiguousarray(mask[win]), 5)
    except cv2.error:
        return None
    return float(np.rad2deg(np.arctan2(warp[1, 0], warp[0, 0])))


def damp_tilt(D: np.ndarray, pivot_E: np.ndarray, gain: float) -> np.ndarray:
    """(4, 4) a servo move D (in E) with the tilt of its rotation (the swing off E's z axis,
    the tool axis) scaled by ``gain`` in [0, 1] and its turn about that axis kept, and with
    the pivot point ``pivot_E`` (E, m) moved exactly as D moves it. gain 1 returns D; gain 0
    keeps only the net's translation of the pivot and its yaw."""
    if gain == 1.0:
        return np.asarray(D, float).copy()
    R = np.asarray(D, float)[:3, :3]
    q = mat_to_quat(R)  # (w, x, y, z)
    tw = np.array([q[0], 0.0, 0.0, q[3]])
    n = float(np.linalg.norm(tw))
    tw = np.array([1.0, 0.0, 0.0, 0.0]) if n < 1e-12 else tw / n  # a half-turn tilt: no twist defined
    R_twist = quat_to_mat(tw)
    R_swing = R @ R_twist.T  # R = R_swing R_twist
    R_new = phi_scale(R_swing, gain) @ R_twist
    p = np.asarray(pivot_E, float)
    out = np.eye(4)
    out[:3, :3] = R_new
    out[:3, 3] = R @ p + np.asarray(D, float)[:3, 3] - R_new @ p  # the pivot lands where D puts it
    return out


__all__ = ["box_shift_E", "damp_tilt", "ecc_turn_deg"]
