"""Point-to-point ICP of a receptacle template against the hand camera's depth cloud (EA-CTFVS's
``icp`` and ``icp_kpts`` baselines, seed 004 Sec. 4.3).

Ours, vectorised with numpy and scipy's k-d tree, rather than Open3D: Open3D's CPU wheel is a
~400 MB dependency the two README commands would have to install for two baselines, and
point-to-point ICP with a k-d tree is a few lines.

* Template (:func:`template_points`): points sampled (area-weighted, seeded) on the faces of
  the receptacle's visual meshes that look up (normal z > ``min_normal_z`` in H): what a camera
  above it can see. Frame H, metres.
* Scene (:func:`scene_points`): the depth image back-projected through the believed hand-eye
  calibration into the world frame B, the dominant plane (the table, found by RANSAC) removed,
  subsampled.
* :func:`icp`: from an initial ``T_BH``, alternately match each template point to its nearest
  scene point (pairs farther than ``max_dist`` dropped) and solve the rigid fit (Kabsch), until
  the update is below 1e-6 m / rad or ``iterations``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.fitting import ransac_plane
from percept.geometry.se3 import make_pose


@dataclass
class IcpResult:
    """T_BH (4, 4): the registered receptacle pose; rmse (m) of the final matches; inliers:
    fraction of template points matched within max_dist; iterations run."""

    T_BH: np.ndarray
    rmse: float
    inliers: float
    iterations: int


def template_points(meshes, n: int = 1500, min_normal_z: float = 0.5, seed: int = 0) -> np.ndarray:
    """(n, 3) points on the upward faces of ``meshes`` (objects with ``vertices`` (V, 3) and
    ``faces`` (F, 3), in frame H), area-weighted, seeded."""
    tris = []
    for m in meshes:
        V, Fc = np.asarray(m.vertices, float), np.asarray(m.faces, int)
        tris.append(V[Fc])
    T = np.concatenate(tris)  # (F, 3, 3)
    nrm = np.cross(T[:, 1] - T[:, 0], T[:, 2] - T[:, 0])
    area = 0.5 * np.linalg.norm(nrm, axis=1)
    up = nrm[:, 2] / np.maximum(2 * area, 1e-18) > min_normal_z
    if not up.any():
        raise ValueError("the receptacle meshes have no upward faces to register")
    T, area = T[up], area[up]
    rng = np.random.default_rng(seed)
    k = rng.choice(len(T), n, p=area / area.sum())
    a, b = rng.random((2, n))
    flip = a + b > 1
    a[flip], b[flip] = 1 - a[flip], 1 - b[flip]
    tri = T[k]
    return tri[:, 0] + a[:, None] * (tri[:, 1] - tri[:, 0]) + b[:, None] * (tri[:, 2] - tri[:, 0])


def scene_points(depth: np.ndarray, K, T_BC: np.ndarray, stride: int = 2, plane_tol: float = 0.003,
                 max_points: int = 20000, seed: int = 0) -> np.ndarray:
    """(M, 3) world points of ``depth`` (H, W) m (0 = no return) seen through intrinsics ``K``
    and the believed camera pose ``T_BC``, every ``stride``-th pixel, without the dominant
    plane's points (within ``plane_tol``), at most ``max_points`` (seeded subsample)."""
    v, u = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
    z = depth[v, u].astype(float)
    ok = z > 0
    u, v, z = u[ok] + 0.5, v[ok] + 0.5, z[ok]
    P = np.stack([(u - K.cx) / K.fx * z, (v - K.cy) / K.fy * z, z], 1)
    n, d, _ = ransac_plane(P, plane_tol, rng=np.random.default_rng(seed))
    P = P[np.abs(P @ n + d) > plane_tol]
    if len(P) > max_points:
        P = P[np.random.default_rng(seed).choice(len(P), max_points, replace=False)]
    return P @ T_BC[:3, :3].T + T_BC[:3, 3]


def kabsch(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """The rigid T (4, 4) minimising sum |T a_i - b_i|^2 for matched (N, 3) point sets."""
    ca, cb = A.mean(0), B.mean(0)
    U, _, Vt = np.linalg.svd((A - ca).T @ (B - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T))])
    R = Vt.T @ D @ U.T
    return make_pose(R, cb - R @ ca)


def icp(template_H: np.ndarray, scene_B: np.ndarray, T_BH0: np.ndarray, iterations: int = 40,
        max_dist: float = 0.02) -> IcpResult:
    """Register ``template_H`` (N, 3) onto ``scene_B`` (M, 3) from ``T_BH0`` (see the module text)."""
    from scipy.spatial import cKDTree

    if len(scene_B) < 3:
        return IcpResult(np.asarray(T_BH0, float).copy(), float("inf"), 0.0, 0)
    tree = cKDTree(scene_B)
    T = np.asarray(T_BH0, float).copy()
    rmse, frac, it = float("inf"), 0.0, 0
    for it in range(1, iterations + 1):
        P = template_H @ T[:3, :3].T + T[:3, 3]
        dist, idx = tree.query(P, distance_upper_bound=max_dist)
        ok = np.isfinite(dist)
        frac = float(ok.mean())
        if ok.sum() < 3:
            break
        rmse = float(np.sqrt(np.mean(dist[ok] ** 2)))
        dT = kabsch(P[ok], scene_B[idx[ok]])
        T = dT @ T
        if np.linalg.norm(dT[:3, 3]) < 1e-6 and np.arccos(np.clip((np.trace(dT[:3, :3]) - 1) / 2, -1, 1)) < 1e-6:
            break
    return IcpResult(T, rmse, frac, it)


__all__ = ["IcpResult", "icp", "kabsch", "scene_points", "template_points"]
