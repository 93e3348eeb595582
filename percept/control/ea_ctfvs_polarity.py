"""EA-CTFVS polarity test from two views (our addition to seed 004's coarse stage).

The detector's box is nearly symmetric under a half turn (a D-sub shell is a trapezoid only a
pixel or two from its turned self at the detector's 320 x 240), so its polarity (which end of
the box is corner0) can be wrong, and then the coarse pose is half a turn off, outside anything
the fine net was trained on. Comparing the live view with the bottleneck image turned by 180
deg (:func:`percept.control.ea_ctfvs_coarse.polarity_check`) fails on rendered views: the hand
camera sits 6 cm off the tool axis, so the pocket's inner walls show on the same image side
whatever the receptacle's yaw, and that perspective cue outweighs the D shape's own asymmetry.

Two views remove it. The hand looks from the coarse pose (hypothesis A) and from the same pose
turned half a turn about the receptacle's face normal through the box centre (hypothesis B).
The camera then sees the receptacle from the same side in both, so the walls, the held plug's
silhouette and the perspective agree with the bottleneck image in both, and only the part's own
asymmetry tells them apart. Each live view is aligned to the bottleneck image by the similarity
transform that maps its box onto the bottleneck image's box (centre, long-axis angle folded into
+-90 deg, so the alignment itself does not prefer a polarity, and size), and scored by the
normalised cross-correlation of the grey levels inside the bottleneck box
(:func:`box_aligned_ncc`). The higher score wins.

Measured (a throwaway probe: true boxes, coarse errors of up to 3 mm, 2 deg tilt and 4 deg yaw,
6 poses per part): right on every pose for dsub_a1 and dsub_a2 (scores 0.46-0.87 against
0.24-0.40); dsub_a3 (DB-25, whose 39 mm shell makes the same 2.8 mm trapezoid relatively
smaller, and whose far end the held plug hides) right on 5 of 6, by margins of 0.002-0.14, and
wrong by 0.03 on the sixth. The unaligned box-centred crops of the single-view test gave the
same verdicts for dsub_a1 / a2 with smaller margins and 4 of 6 for dsub_a3.
"""
from __future__ import annotations

import numpy as np


def _grey(rgb: np.ndarray) -> np.ndarray:
    return np.asarray(rgb)[..., :3].astype(np.float32) @ np.array([0.299, 0.587, 0.114], np.float32)


def _ncc(x: np.ndarray, y: np.ndarray) -> float:
    """Normalised cross-correlation of two equal-length grey-level vectors."""
    x, y = x - x.mean(), y - y.mean()
    return float((x @ y) / max(np.sqrt((x @ x) * (y @ y)), 1e-9))


def box_axis(corners: np.ndarray) -> tuple[float, float]:
    """(angle rad, length px) of a box's long axis: the direction of its longest edge, as the
    mean of that edge and the one opposite."""
    c = np.asarray(corners, np.float64).reshape(4, 2)
    edges = np.roll(c, -1, axis=0) - c
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    k = int(np.argmax(lengths))
    v = edges[k]
    return float(np.arctan2(v[1], v[0])), float(0.5 * (lengths[k] + lengths[(k + 2) % 4]))


def box_aligned_ncc(live_rgb: np.ndarray, live_corners: np.ndarray, ref_rgb: np.ndarray,
                    ref_corners: np.ndarray) -> float:
    """NCC (in [-1, 1]; nan when the box holds under 20 pixels) of the live image warped onto the
    reference by the similarity that maps the live box onto the reference box, over the pixels
    inside the reference box. The rotation is the long axes' difference folded into (-90, 90]
    deg: a box and its half-turned self align the same way. Images (H, W, 3); corners (4, 2) px
    (u, v) of each image's own box."""
    import cv2

    from percept.control.ea_ctfvs_coarse import quad_pixels

    lc = np.asarray(live_corners, np.float64).reshape(4, 2)
    rc = np.asarray(ref_corners, np.float64).reshape(4, 2)
    (a_live, l_live), (a_ref, l_ref) = box_axis(lc), box_axis(rc)
    d = (a_ref - a_live + np.pi / 2) % np.pi - np.pi / 2
    s = l_ref / max(l_live, 1e-9)
    R = s * np.array([[np.cos(d), -np.sin(d)], [np.sin(d), np.cos(d)]])
    M = np.hstack([R, (rc.mean(0) - R @ lc.mean(0))[:, None]])
    H, W = np.asarray(ref_rgb).shape[:2]
    warped = cv2.warpAffine(_grey(live_rgb), M, (W, H), flags=cv2.INTER_LINEAR, borderValue=0.0)
    v, u = quad_pixels(rc, H, W)
    if len(v) < 20:
        return float("nan")
    return _ncc(warped[v, u], _grey(ref_rgb)[v, u])





def image_rotation(live_rgb: np.ndarray, ref_rgb: np.ndarray, ref_corners: np.ndarray,
                   span_deg: float = 3.0, step_deg: float = 0.05) -> tuple[float, float]:
    """(angle deg, NCC): the rotation of the live image about the reference box's centre, in
    [-span, span], that best matches the reference inside its box (grey NCC). Used by the
    yaw refinement after the servo (``EaCtfvsConfig.yaw_refine``). Image angles follow
    OpenCV (positive = counter-clockwise on the screen)."""
    import cv2

    from percept.control.ea_ctfvs_coarse import quad_pixels

    rc = np.asarray(ref_corners, np.float64).reshape(4, 2)
    H, W = np.asarray(ref_rgb).shape[:2]
    v, u = quad_pixels(rc, H, W)
    r = _grey(ref_rgb)[v, u]
    live, centre = _grey(live_rgb), (float(rc[:, 0].mean()), float(rc[:, 1].mean()))
    best = (0.0, -np.inf)
    for a in np.arange(-span_deg, span_deg + 1e-9, step_deg):
        w = cv2.warpAffine(live, cv2.getRotationMatrix2D(centre, float(a), 1.0), (W, H), flags=cv2.INTER_LINEAR)
        n = _ncc(w[v, u], r)
        if n > best[1]:
            best = (float(a), n)
    return best
__all__ = ["box_aligned_ncc", "box_axis", "image_rotation"]
