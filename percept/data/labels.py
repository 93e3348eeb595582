"""Labels computed from a part's declared 3-D geometry and the true camera pose.

Nothing here is tuned by hand: keypoints, boxes, ellipses and groove points are the part's
keypoints / visual meshes in frame H mapped through ``T_CH`` and the pinhole intrinsics
(continuous pixel coordinates, pixel (row v, col u) covers [u, u+1) x [v, v+1)).
"""
from __future__ import annotations

import cv2
import numpy as np

from percept.geometry.camera import Intrinsics, project
from percept.geometry.fitting import fit_ellipse
from percept.geometry.se3 import transform_points
from percept.sim.parts import PartPair

#: Depth is stored as uint16 in units of 0.1 mm (max 6.5534 m); 0 means no return.
DEPTH_SCALE = 1e-4
VIS_OUTSIDE, VIS_OCCLUDED, VIS_VISIBLE = 0, 1, 2
from percept.sim.parts.keypoints import CORNER_NAMES, KEYPOINT_NAMES  # noqa: F401  (re-exported)


def depth_to_u16(depth_m: np.ndarray, max_m: float = 6.5534) -> np.ndarray:
    """Metric depth (m) -> uint16 in 0.1 mm units; no return / beyond ``max_m`` -> 0."""
    d = np.asarray(depth_m, np.float64)
    ok = np.isfinite(d) & (d > 0) & (d <= max_m)
    return np.where(ok, np.rint(d / DEPTH_SCALE), 0).astype(np.uint16)


def u16_to_depth(depth_u16: np.ndarray) -> np.ndarray:
    """uint16 0.1 mm units -> float32 metres (0 stays 0 = no return)."""
    return np.asarray(depth_u16, np.float32) * np.float32(DEPTH_SCALE)


from percept.sim.parts.keypoints import part_keypoints  # noqa: E402,F401  (moved to percept.sim.parts)


def project_H(points_H: np.ndarray, T_CH: np.ndarray, K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """Points in H -> (uv (N, 2) continuous pixels, z (N,) depth along the optical axis, m)."""
    P_C = transform_points(T_CH, np.asarray(points_H, float).reshape(-1, 3))
    return project(P_C, K), P_C[:, 2]


def visibility(uv: np.ndarray, z: np.ndarray, depth: np.ndarray, tol: float) -> np.ndarray:
    """Per point: 0 outside the image (or behind the camera), 1 occluded (the rendered depth
    at its pixel is more than ``tol`` m in front of it), 2 visible (COCO convention)."""
    H, W = depth.shape
    out = np.zeros(len(uv), np.uint8)
    for i, ((u, v), zi) in enumerate(zip(uv, z)):
        if not (zi > 0 and 0 <= u < W and 0 <= v < H):
            continue
        d = float(depth[int(v), int(u)])
        out[i] = VIS_OCCLUDED if 0 < d < zi - tol else VIS_VISIBLE
    return out


def polygon_mask(uv: np.ndarray, height: int, width: int) -> np.ndarray:
    """uint8 (H, W) mask, 1 on pixels whose centre lies inside the polygon ``uv`` (N, 2)."""
    mask = np.zeros((height, width), np.uint8)
    if np.all(np.isfinite(uv)):
        pts = np.rint((np.asarray(uv, float) - 0.5) * 16).astype(np.int32)  # 4 fractional bits
        cv2.fillPoly(mask, [pts], 1, lineType=cv2.LINE_8, shift=4)
    return mask


from percept.sim.parts.keypoints import ring_geometry  # noqa: E402,F401  (moved to percept.sim.parts)


def circle_ellipse(radius: float, z: float, T_CH: np.ndarray, K: Intrinsics, n: int = 72) -> np.ndarray:
    """Image ellipse (cx, cy, a, b, angle) of the circle of ``radius`` at height z in H's
    xy plane (the projection of a circle is an ellipse; fitted to n projected points)."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    P = np.stack([radius * np.cos(t), radius * np.sin(t), np.full(n, z)], axis=1)
    uv, zc = project_H(P, T_CH, K)
    if not np.all(zc > 0):
        return np.full(5, np.nan)
    e = fit_ellipse(uv)
    return np.array([e.cx, e.cy, e.a, e.b, e.angle_rad])
