"""Exact depth renders of a mesh, and a pose fitted to a depth image by re-rendering it.

:func:`rasterize` is a vectorised z-buffer of a triangle mesh, sampled at pixel centres
((col + 0.5, row + 0.5)) as the simulator's renderer and
:func:`percept.perception.tracker_geometry.depth_points_at` read them; it also says which
face each pixel sees. :func:`fit_to_depth` refines an object pose against measured depth
by projective point-to-plane ICP: each iteration renders the mesh at the current pose and
pairs every pixel that sees the part with the measured point on the same pixel, so the
silhouette and self-occlusion are exact, unlike the tracker's sparse surface points of the
nearest precomputed view (which on Insert-One's lifted plug adapter, mostly hidden by the
fingers, left the pose 0.6 mm / 1.5 deg off on noise-free depth, where this fit reaches
0.03 mm / 0.0 deg: README, Insert-One, "Polarity check").

Frames: B the believed world frame, C a camera (optical: z forward, y down), O the object.
Metres, radians.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, se3_exp
from percept.perception.tracker_geometry import depth_points_at, robust_weights


def rasterize(vertices: np.ndarray, faces: np.ndarray, T_CO: np.ndarray, K: Intrinsics,
              cull_back: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(Z, face): (H, W) z-depth (m, camera z) of the mesh (vertices (V, 3) in O, faces (F, 3))
    at ``T_CO``, ``inf`` where the mesh is not seen, and (H, W) the index of the face seen
    there (-1: none). Triangles reaching behind the camera are left out; with ``cull_back``
    also those facing away from it (half the work; right only for closed meshes wound
    counter-clockwise seen from outside, whose back faces are always hidden)."""
    P = np.asarray(vertices, float) @ T_CO[:3, :3].T + T_CO[:3, 3]
    faces = np.asarray(faces, np.int64)
    tri = P[faces]
    front = (tri[:, :, 2] > 1e-3).all(axis=1)
    if cull_back:
        front &= np.einsum("ij,ij->i", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), tri[:, 0]) < 0
    face_id, tri = np.nonzero(front)[0], tri[front]
    Z = np.full((K.height, K.width), np.inf)
    I = np.full((K.height, K.width), -1, np.int64)
    if len(tri) == 0:
        return Z, I
    uv = np.stack([K.fx * tri[..., 0] / tri[..., 2] + K.cx, K.fy * tri[..., 1] / tri[..., 2] + K.cy], axis=-1)
    c0 = np.clip(np.ceil(uv[..., 0].min(1) - 0.5), 0, K.width).astype(np.int64)
    c1 = np.clip(np.floor(uv[..., 0].max(1) - 0.5), -1, K.width - 1).astype(np.int64)
    r0 = np.clip(np.ceil(uv[..., 1].min(1) - 0.5), 0, K.height).astype(np.int64)
    r1 = np.clip(np.floor(uv[..., 1].max(1) - 0.5), -1, K.height - 1).astype(np.int64)
    nw, nh = np.maximum(c1 - c0 + 1, 0), np.maximum(r1 - r0 + 1, 0)
    cnt = nw * nh
    if cnt.sum() == 0:
        return Z, I
    f = np.repeat(np.arange(len(tri)), cnt)  # one entry per (triangle, pixel in its box)
    k = np.arange(cnt.sum()) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    col, row = c0[f] + k % nw[f], r0[f] + k // nw[f]
    px, py = col + 0.5, row + 0.5
    a, b, c = uv[f, 0], uv[f, 1], uv[f, 2]

    def edge(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return (q[:, 0] - p[:, 0]) * (py - p[:, 1]) - (q[:, 1] - p[:, 1]) * (px - p[:, 0])

    e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
    inside = ((e0 >= 0) & (e1 >= 0) & (e2 >= 0)) | ((e0 <= 0) & (e1 <= 0) & (e2 <= 0))
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    ray = np.stack([(px - K.cx) / K.fx, (py - K.cy) / K.fy, np.ones_like(px)], axis=1)
    den = np.einsum("ij,ij->i", n[f], ray)
    good = inside & (np.abs(den) > 1e-12)
    z = np.einsum("ij,ij->i", n[f][good], tri[f[good], 0]) / den[good]  # ray meets the triangle's plane
    keep = z > 1e-3
    row, col, z, f = row[good][keep], col[good][keep], z[keep], f[good][keep]
    np.minimum.at(Z, (row, col), z)
    nearest = z == Z[row, col]
    I[row[nearest], col[nearest]] = face_id[f[nearest]]
    return Z, I


def render_depth(vertices: np.ndarray, faces: np.ndarray, T_CO: np.ndarray, K: Intrinsics) -> np.ndarray:
    """(H, W) z-depth (m) of the mesh at ``T_CO``, ``inf`` where it is not seen (:func:`rasterize`)."""
    return rasterize(vertices, faces, T_CO, K)[0]


@dataclass
class DepthFitConfig:
    """gates_m: one ICP iteration per entry; a pixel pairs with its measured point only when
    the render and the measurement there differ by less than the entry (m; coarse first, so
    a start 2 mm / 2 deg off is caught, fine last, so the fingers in front do not pull).
    sigma_m: residual scale (m) of the Huber weights, huber_k in sigmas. reg_translation /
    reg_rotation: Tikhonov damping on each step (in the normalised units of the residuals:
    1/m^2 and 1/rad^2 times sigma^2). min_pixels: fewer pairs than this over all views stops
    the fit where it is. cull_back: render without back faces (twice as fast; closed meshes
    wound counter-clockwise only, see :func:`rasterize`)."""

    gates_m: tuple[float, ...] = (0.006, 0.004, 0.003, 0.002, 0.0015, 0.001, 0.001, 0.001)
    sigma_m: float = 0.001
    huber_k: float = 1.5
    reg_translation: float = 1e-2
    reg_rotation: float = 1e-3
    min_pixels: int = 12
    cull_back: bool = False

    def __post_init__(self) -> None:
        if not self.gates_m or min(self.gates_m) <= 0 or self.sigma_m <= 0 or self.min_pixels < 6:
            raise ValueError("DepthFitConfig: gates_m must be non-empty and > 0, sigma_m > 0, min_pixels >= 6")


@dataclass
class DepthView:
    """One camera's measurement: K, its believed pose T_BC (4, 4), depth (H, W) m (0 = no
    return) and hidden (H, W) bool or None (pixels known to show something else: the hand)."""

    K: Intrinsics
    T_BC: np.ndarray
    depth: np.ndarray
    hidden: np.ndarray | None = None


def fit_to_depth(T_BO: np.ndarray, views: list[DepthView], vertices: np.ndarray, faces: np.ndarray,
                 cfg: DepthFitConfig | None = None) -> tuple[np.ndarray, int]:
    """Projective point-to-plane ICP of the mesh against ``views`` from ``T_BO`` (4, 4):
    (refined T_BO, pixels paired in the last iteration). The residual of a pixel is the
    distance along the seen face's normal between the rendered and the measured point;
    the step is applied in O (T <- T exp(xi)), the Jacobian as the tracker's depth term."""
    cfg = cfg or DepthFitConfig()
    V, F = np.asarray(vertices, float), np.asarray(faces, np.int64)
    nO = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    nO /= np.maximum(np.linalg.norm(nO, axis=1, keepdims=True), 1e-15)
    s = cfg.sigma_m
    T = np.asarray(T_BO, float).copy()
    n_pairs = 0
    for gate in cfg.gates_m:
        H = np.diag([cfg.reg_translation] * 3 + [cfg.reg_rotation] * 3)
        g = np.zeros(6)
        n_pairs = 0
        for v in views:
            T_CO = inv_pose(v.T_BC) @ T
            Z, I = rasterize(V, F, T_CO, v.K, cfg.cull_back)
            D = np.asarray(v.depth, float)
            with np.errstate(invalid="ignore"):
                pair = (I >= 0) & (D > 0) & (np.abs(D - Z) < gate)
            if v.hidden is not None:
                pair &= ~v.hidden
            row, col = np.nonzero(pair)
            if len(row) == 0:
                continue
            T_OC = inv_pose(T_CO)
            q = depth_points_at(D, v.K, col, row) @ T_OC[:3, :3].T + T_OC[:3, 3]  # measured, in O
            p = depth_points_at(Z, v.K, col, row) @ T_OC[:3, :3].T + T_OC[:3, 3]  # rendered, in O
            n = nO[I[row, col]]
            r = np.einsum("ij,ij->i", n, p - q) / s
            J = np.concatenate([n, np.cross(p, n)], axis=1) / s
            w = robust_weights(r, cfg.huber_k, "huber")
            H += (J * w[:, None]).T @ J
            g += J.T @ (w * r)
            n_pairs += len(r)
        if n_pairs < cfg.min_pixels:
            break
        T = T @ se3_exp(np.linalg.solve(H, -g))
    return T, n_pairs
