"""percept/perception/mesh_depth.py: the face index of the z-buffer and the projective depth fit."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, make_pose, pose_error
from percept.geometry.so3 import rot_z, so3_exp
from percept.perception.mesh_depth import DepthFitConfig, DepthView, fit_to_depth, rasterize

K = Intrinsics(fx=300.0, fy=300.0, cx=160.0, cy=120.0, width=320, height=240)


def _block():
    m = trimesh.creation.box(extents=(0.04, 0.02, 0.015))
    m = trimesh.util.concatenate([m, trimesh.creation.box(extents=(0.006, 0.03, 0.004)).apply_translation([0.01, 0, 0.0095])])
    return np.asarray(m.vertices), np.asarray(m.faces)


def _camera(target, pos):
    z = np.asarray(target, float) - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return make_pose(np.stack([x, np.cross(z, x), z], axis=1), np.asarray(pos, float))


def test_face_index_names_the_face_whose_plane_gives_the_depth():
    V, F = _block()
    T_CO = inv_pose(_camera([0, 0, 0], [0.2, 0.1, 0.25])) @ make_pose(rot_z(0.3))
    Z, I = rasterize(V, F, T_CO, K)
    seen = np.isfinite(Z)
    assert seen.sum() > 500 and np.array_equal(seen, I >= 0)
    row, col = np.nonzero(seen)
    ray = np.stack([(col + 0.5 - K.cx) / K.fx, (row + 0.5 - K.cy) / K.fy, np.ones(len(row))], axis=1)
    X = ray * Z[row, col][:, None]  # the seen point, camera frame
    P = V @ T_CO[:3, :3].T + T_CO[:3, 3]
    a, b, c = (P[F[I[row, col], j]] for j in range(3))
    n = np.cross(b - a, c - a)
    assert np.abs(np.einsum("ij,ij->i", n, X - a)).max() / np.linalg.norm(n, axis=1).min() < 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fit_recovers_the_pose_from_two_mm_and_two_degrees_with_most_of_it_hidden(seed):
    V, F = _block()
    T_true = make_pose(rot_z(0.5), [0.01, -0.02, 0.03])
    views = []
    for pos in ([0.25, 0.05, 0.2], [0.0, -0.3, 0.2]):
        T_BC = _camera(T_true[:3, 3], pos)
        Z = rasterize(V, F, inv_pose(T_BC) @ T_true, K)[0]
        hidden = np.zeros(Z.shape, bool)
        hidden[:, : int(K.cx)] = True  # half the image (and of the part) behind the hand
        views.append(DepthView(K, T_BC, np.where(np.isfinite(Z), Z, 0.0), hidden))
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=3)
    start = T_true @ make_pose(so3_exp(np.deg2rad(2.0) * axis / np.linalg.norm(axis)),
                               0.002 * rng.normal(size=3) / np.sqrt(3))
    T, n = fit_to_depth(start, views, V, F)
    dt, dr = pose_error(T, T_true)
    assert n > 100 and dt < 0.05e-3 and np.rad2deg(dr) < 0.05, (n, dt, np.rad2deg(dr))
    dt0, dr0 = pose_error(start, T_true)
    assert dt0 > 1e-3 or np.rad2deg(dr0) > 1.5  # the start really was off


def test_fit_without_depth_keeps_the_start():
    V, F = _block()
    T0 = make_pose(np.eye(3), [0, 0, 0.03])
    view = DepthView(K, _camera([0, 0, 0.03], [0.2, 0.0, 0.2]), np.zeros((K.height, K.width)))
    T, n = fit_to_depth(T0, [view], V, F)
    assert n == 0 and np.array_equal(T, T0)
    with pytest.raises(ValueError, match="DepthFitConfig"):
        DepthFitConfig(gates_m=())
