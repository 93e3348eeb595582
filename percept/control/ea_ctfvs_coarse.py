"""EA-CTFVS coarse stage (seed 004, Sec. 3.1): oriented box -> three keypoints -> 3-D -> pose.

From the detector's four box corners (pixels of the hand camera's image, the projected top
face of the receptacle, corner0..3 as the ``obb_keypoints`` labels order them) the three
keypoints of the seed's Fig. 3 are formed: k1 the box centre (mean of the corners; the
frame origin), k2 the midpoint of the corner1-corner2 edge (the receptacle's +x side) and k3
the midpoint of the corner2-corner3 edge (its +y side). Their 3-D positions come from the
depth image: a plane is fitted by RANSAC (:func:`percept.geometry.fitting.ransac_plane`) to
the depth points inside the box shrunk to ``shrink`` of its size, and each keypoint's ray is
intersected with it. (Sampling the depth at the keypoint pixels themselves, as a literal
reading of the seed would, puts two of the three on the box's edges, where a pixel's depth is
the table's or a mixed return: several millimetres of error. The plane uses hundreds of
pixels of the top face, which the 1 mm depth noise and 2 % dropout barely move.) The four
corners' rays are intersected with the plane and the keypoints formed in 3-D: under
perspective the midpoint of a projected edge is not the projection of the edge's midpoint
(on a 40 x 16 mm face 8 deg tilted at 22 cm, that alone tilts the frame by ~2 deg). Exact on
noise-free depth; with the D435-like 1 mm noise the face's narrow side (13 mm after
shrinking) limits the tilt to about 1 deg (tests/control/test_ea_ctfvs_parts.py), well inside
the fine stage's +-5 deg.
Algorithm 1 (:func:`percept.geometry.fitting.rotation_from_keypoints`) then gives the
keypoint frame K in the camera: ``T_CK`` (origin k1, x towards k2, y towards k3).

The bottleneck file stores ``T_KE`` = the bottleneck end-effector pose in K, measured once
with the same pipeline; the coarse target is ``T_BE = T_BC T_CK T_KE`` with the believed
hand-eye calibration (``T_BC = T_BE_now T_EC``), so a bias of the keypoint frame (the box
centre is not the hole centre, the face plane sits on the shell's rim) cancels between
capture and deployment, as in the seed's pipeline.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.fitting import ransac_plane, rotation_from_keypoints
from percept.geometry.se3 import make_pose


class CoarseFailure(RuntimeError):
    """The coarse pipeline could not give a pose (no box, too few depth returns, a bad plane)."""


@dataclass
class KeypointFrame:
    """T_CK (4, 4): the keypoint frame in the camera's optical frame; keypoints_C (3, 3):
    k1, k2, k3 in C (m); normal_C (3,): the fitted face normal (towards the camera);
    inliers: depth points on the plane."""

    T_CK: np.ndarray
    keypoints_C: np.ndarray
    normal_C: np.ndarray
    inliers: int


def image_keypoints(corners: np.ndarray) -> np.ndarray:
    """(4, D) box corners (pixels, or 3-D points) -> (3, D) keypoints k1 (centre), k2 (mid
    corner1-2), k3 (mid corner2-3)."""
    c = np.asarray(corners, float)
    return np.stack([c.mean(0), (c[1] + c[2]) / 2, (c[2] + c[3]) / 2])


def quad_pixels(corners: np.ndarray, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows v, cols u) of the pixels whose centre lies inside the convex quadrilateral
    ``corners`` (4, 2) px (either winding), clipped to the image (H, W)."""
    c = np.asarray(corners, float).reshape(4, 2)
    lo = np.clip(np.floor(c.min(0) - 0.5).astype(int), 0, [width - 1, height - 1])
    hi = np.clip(np.ceil(c.max(0) + 0.5).astype(int), 0, [width - 1, height - 1])
    vv, uu = np.mgrid[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
    px = np.stack([uu.ravel() + 0.5, vv.ravel() + 0.5], 1)
    e = np.roll(c, -1, 0) - c  # edges k -> k+1
    cross = e[None, :, 0] * (px[:, None, 1] - c[None, :, 1]) - e[None, :, 1] * (px[:, None, 0] - c[None, :, 0])
    inside = np.all(cross >= 0, 1) | np.all(cross <= 0, 1)
    return vv.ravel()[inside], uu.ravel()[inside]


def _rays(uv: np.ndarray, K: Intrinsics) -> np.ndarray:
    """(N, 2) continuous pixels -> (N, 3) rays (z = 1) in the optical frame."""
    uv = np.asarray(uv, float)
    return np.stack([(uv[:, 0] - K.cx) / K.fx, (uv[:, 1] - K.cy) / K.fy, np.ones(len(uv))], 1)


def keypoint_frame(corners: np.ndarray, depth: np.ndarray, K: Intrinsics, shrink: float = 0.8,
                   threshold_m: float = 0.002, min_points: int = 30,
                   rng: np.random.Generator | None = None, stride: int = 1) -> KeypointFrame:
    """The keypoint frame of a detected box (see the module text).

    corners: (4, 2) px in the image of ``depth`` (H, W) metres (0 = no return), whose
    intrinsics are ``K``. shrink: the plane is fitted to the box scaled by this about its
    centre (its edges mix the face with the table). stride: only the pixels on every
    ``stride``-th row and column take part (1: all). Raises :class:`CoarseFailure`."""
    c = np.asarray(corners, float).reshape(4, 2)
    if not np.all(np.isfinite(c)):
        raise CoarseFailure("box corners are not finite")
    H, W = depth.shape
    centre = c.mean(0)
    v, u = quad_pixels(centre + shrink * (c - centre), H, W)
    if stride > 1:
        on = (v % stride == 0) & (u % stride == 0)
        v, u = v[on], u[on]
    keep = depth[v, u] > 0
    v, u = v[keep], u[keep]
    if len(u) < min_points:
        raise CoarseFailure(f"{len(u)} depth returns inside the box (need {min_points})")
    z = depth[v, u].astype(float)
    P = _rays(np.stack([u + 0.5, v + 0.5], 1), K) * z[:, None]
    n, d, inl = ransac_plane(P, threshold_m, rng=rng, refits=3)  # refits: unbiased tilt (see ransac_plane)
    if inl.sum() < min_points:
        raise CoarseFailure(f"{int(inl.sum())} depth points on the face plane (need {min_points})")
    # the corners' rays meet the plane (a corner projects exactly; an image midpoint is not
    # the projection of the 3-D midpoint under perspective), then the keypoints in 3-D
    rays = _rays(c, K)
    denom = rays @ n
    if np.any(np.abs(denom) < 1e-6):
        raise CoarseFailure("a corner ray is parallel to the face plane")
    P4 = rays * (-d / denom)[:, None]  # n . (s r) + d = 0
    if np.any(P4[:, 2] <= 0):
        raise CoarseFailure("the face plane lies behind the camera")
    kps = image_keypoints(P4)
    R = rotation_from_keypoints(kps[0], kps[1], kps[2])
    return KeypointFrame(make_pose(R, kps[0]), kps, n, int(inl.sum()))


def _box_crop(rgb: np.ndarray, corners: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Grey (h, w) float crop centred on the box centre (whole pixels), zero outside the box."""
    h, w = size
    H, W = rgb.shape[:2]
    c = np.asarray(corners, float).reshape(4, 2)
    cu, cv = np.floor(c.mean(0)).astype(int)
    grey = rgb[..., :3].astype(np.float32) @ np.array([0.299, 0.587, 0.114], np.float32)
    m = np.zeros((H, W), bool)
    v, u = quad_pixels(c, H, W)
    m[v, u] = True
    out = np.zeros((h, w), np.float32)
    r0, c0 = cv - h // 2, cu - w // 2
    rs, cs = slice(max(r0, 0), min(r0 + h, H)), slice(max(c0, 0), min(c0 + w, W))
    out[rs.start - r0:rs.stop - r0, cs.start - c0:cs.stop - c0] = np.where(m[rs, cs], grey[rs, cs], 0.0)
    return out


def _ncc(a: np.ndarray, b: np.ndarray) -> float:
    keep = (a != 0) & (b != 0)
    if keep.sum() < 20:
        return float("nan")
    x, y = a[keep] - a[keep].mean(), b[keep] - b[keep].mean()
    return float((x @ y) / max(np.sqrt((x @ x) * (y @ y)), 1e-9))


def polarity_check(live_rgb: np.ndarray, live_corners: np.ndarray, ref_rgb: np.ndarray, ref_corners: np.ndarray,
                   size: tuple[int, int] = (160, 96)) -> tuple[bool, float, float]:
    """Is the live box the reference's turned by 180 deg? (turned, ncc, ncc_turned).

    The detector's polarity (which end of the box is corner0) is its weakest output at its
    input size (a D-sub shell is a trapezoid only a pixel or two from its turned self there),
    and a wrong polarity puts the coarse pose half a turn off, outside anything the fine net was
    trained on. At the coarse bottleneck the full-resolution frame shows the shell at ~0.4 mm
    per pixel: the OBB-masked grey crops of the live and the bottleneck image, each centred on
    its box, are compared by normalised cross-correlation with the reference as it is and turned
    by 180 deg about its box centre; the better match decides."""
    live = _box_crop(live_rgb, live_corners, size)
    ref = _box_crop(ref_rgb, ref_corners, size)
    ncc, ncc_t = _ncc(live, ref), _ncc(live, ref[::-1, ::-1])
    return bool(np.isfinite(ncc_t) and (not np.isfinite(ncc) or ncc_t > ncc)), ncc, ncc_t


def bin2(image: np.ndarray) -> np.ndarray:
    """Halve an image's resolution by 2 x 2 box averaging ((H, W[, C]) -> (H/2, W/2[, C]),
    uint8 kept uint8): the hand camera's 640 x 480 frame as the 320 x 240 the detector was
    trained on (the same optics; a box filter is what a sensor's 2 x 2 binning does)."""
    a = np.asarray(image)
    H, W = a.shape[:2]
    if H % 2 or W % 2:
        raise ValueError(f"bin2 needs an even image size, got {H}x{W}")
    if a.dtype == np.uint8:
        # integer sums: 7x faster than a float mean (7.6 ms -> 1.0 ms at 640 x 480, one core),
        # rounded half to even exactly as np.rint of the mean
        s = a[0::2, 0::2].astype(np.uint16)
        s += a[1::2, 0::2]
        s += a[0::2, 1::2]
        s += a[1::2, 1::2]
        q, r = s >> 2, s & 3
        q += (r > 2) | ((r == 2) & (q & 1).astype(bool))
        return q.astype(np.uint8)
    b = a.reshape(H // 2, 2, W // 2, 2, *a.shape[2:]).astype(np.float32).mean((1, 3))
    return b.astype(a.dtype)


__all__ = ["CoarseFailure", "KeypointFrame", "bin2", "image_keypoints", "keypoint_frame", "polarity_check", "quad_pixels"]
