"""Tests for percept.geometry.camera."""

import dataclasses

import numpy as np
import pytest

from percept.geometry import (
    R_MJCAM_OPTICAL,
    Intrinsics,
    deproject,
    depth_to_points,
    euler_xyz_to_mat,
    make_pose,
    mjcam_to_optical,
    project,
    project_points_world,
    ransac_plane,
    transform_points,
)

K = Intrinsics(fx=500.0, fy=400.0, cx=320.0, cy=240.0, width=640, height=480)


def test_intrinsics():
    np.testing.assert_array_equal(K.matrix, [[500, 0, 320], [0, 400, 240], [0, 0, 1]])
    K90 = Intrinsics.from_fovy(90.0, 640, 480)
    assert K90.fx == pytest.approx(240.0, abs=1e-12) and K90.fy == K90.fx
    assert (K90.cx, K90.cy, K90.width, K90.height) == (320.0, 240.0, 640, 480)
    K45 = Intrinsics.from_fovy(45.0, 128, 128)
    assert K45.fy == pytest.approx(64.0 / np.tan(np.deg2rad(22.5)), abs=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        K.fx = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        Intrinsics(0.0, 1.0, 0.0, 0.0, 10, 10)
    with pytest.raises(ValueError):
        Intrinsics(1.0, 1.0, 0.0, 0.0, 0, 10)
    with pytest.raises(ValueError):
        Intrinsics.from_fovy(180.0, 10, 10)


def test_project_known_values():
    P = np.array([[0.1, -0.2, 2.0], [0.0, 0.0, 1.0], [-0.32, 0.24, 0.5]])
    uv = project(P, K)
    np.testing.assert_allclose(uv, [[345.0, 200.0], [320.0, 240.0], [0.0, 432.0]], atol=1e-9)


def test_project_behind_camera_is_nan():
    uv = project(np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]]), K)
    assert np.isnan(uv[:2]).all() and np.isfinite(uv[2]).all()


def test_project_deproject_round_trip():
    rng = np.random.default_rng(0)
    uv = rng.uniform([0, 0], [640, 480], size=(100, 2))
    z = rng.uniform(0.1, 3.0, size=100)
    P = deproject(uv, z, K)
    np.testing.assert_allclose(P[:, 2], z)
    np.testing.assert_allclose(project(P, K), uv, atol=1e-9)
    P2 = rng.uniform([-1, -1, 0.2], [1, 1, 2], size=(50, 3))
    np.testing.assert_allclose(deproject(project(P2, K), P2[:, 2], K), P2, atol=1e-12)


def _plane_depth(n, d, K):
    """Depth image of the camera-frame plane n.X + d = 0, sampled at pixel centres."""
    u = np.arange(K.width) + 0.5
    v = np.arange(K.height) + 0.5
    rx = ((u[None, :] - K.cx) / K.fx) * np.ones((K.height, 1))
    ry = ((v[:, None] - K.cy) / K.fy) * np.ones((1, K.width))
    return -d / (n[0] * rx + n[1] * ry + n[2])  # X = z * (rx, ry, 1)


def test_depth_to_points_plane():
    Ks = Intrinsics.from_fovy(60.0, 64, 48)
    n = np.array([0.2, -0.3, -1.0])
    n /= np.linalg.norm(n)
    d = 0.5  # plane about 0.5 m in front of the camera, tilted
    depth = _plane_depth(n, d, Ks)
    assert (depth > 0).all()
    depth[3, 5] = 0.0  # invalid pixel
    P = depth_to_points(depth, Ks)
    assert P.shape == (48, 64, 3)
    assert np.isnan(P[3, 5]).all()
    ok = np.isfinite(P).all(axis=-1)
    assert ok.sum() == 48 * 64 - 1
    np.testing.assert_allclose(P[ok] @ n + d, 0.0, atol=1e-12)
    np.testing.assert_allclose(P[..., 2][ok], depth[ok])
    # pixel (row v, col u) back-projects onto the ray through its centre (u + 0.5, v + 0.5)
    np.testing.assert_allclose(project(P[10, 20][None], Ks), [[20.5, 10.5]], atol=1e-9)
    n_fit, d_fit, mask = ransac_plane(P.reshape(-1, 3), threshold_m=1e-4, rng=np.random.default_rng(0))
    assert mask.sum() == ok.sum()
    np.testing.assert_allclose(n_fit * np.sign(d_fit), n * np.sign(d), atol=1e-9)
    assert abs(abs(d_fit) - d) < 1e-9


def test_depth_to_points_world_frame():
    Ks = Intrinsics.from_fovy(45.0, 32, 24)
    rng = np.random.default_rng(1)
    depth = rng.uniform(0.2, 1.0, size=(24, 32))
    T_BC = make_pose(euler_xyz_to_mat(0.3, -0.2, 1.0), [0.5, -0.1, 0.8])
    P_C = depth_to_points(depth, Ks)
    P_B = depth_to_points(depth, Ks, T_BC)
    np.testing.assert_allclose(P_B, transform_points(T_BC, P_C), atol=1e-14)
    np.testing.assert_allclose(
        project_points_world(P_B.reshape(-1, 3), T_BC, Ks), project(P_C.reshape(-1, 3), Ks), atol=1e-9
    )


def test_mujoco_camera_convention():
    """Matches the MuJoCo deprojection stated in docs/conventions.md (camera looks down -Z, Y up)."""
    Ks = Intrinsics.from_fovy(45.0, 40, 30)
    rng = np.random.default_rng(2)
    depth = rng.uniform(0.3, 1.2, size=(30, 40))
    cam_xmat = euler_xyz_to_mat(0.7, 0.1, -0.5)
    cam_xpos = np.array([0.1, 0.4, 1.0])
    v, u = np.mgrid[0:30, 0:40]
    f = Ks.fy
    X = (u + 0.5 - Ks.cx) * depth / f
    Y = -(v + 0.5 - Ks.cy) * depth / f
    Z = -depth
    expected = cam_xpos + np.stack([X, Y, Z], axis=-1) @ cam_xmat.T
    T_BC = mjcam_to_optical(make_pose(cam_xmat, cam_xpos))
    np.testing.assert_allclose(depth_to_points(depth, Ks, T_BC), expected, atol=1e-13)
    np.testing.assert_array_equal(T_BC[:3, :3], cam_xmat @ R_MJCAM_OPTICAL)
    # the camera looks along MuJoCo's -Z: a point straight ahead lands at the image centre
    ahead = cam_xpos - 0.5 * cam_xmat[:, 2]
    np.testing.assert_allclose(project_points_world(ahead[None], T_BC, Ks), [[20.0, 15.0]], atol=1e-9)


def test_shape_errors():
    with pytest.raises(ValueError, match="P_C"):
        project(np.zeros((4, 2)), K)
    with pytest.raises(ValueError, match="z"):
        deproject(np.zeros((4, 2)), np.ones(3), K)
    with pytest.raises(ValueError, match=r"depth must have shape \(480, 640\)"):
        depth_to_points(np.ones((48, 64)), K)
    with pytest.raises(ValueError, match="T_BC"):
        depth_to_points(np.ones((480, 640)), K, np.eye(3))
    with pytest.raises(ValueError, match="T_B_mjcam"):
        mjcam_to_optical(np.eye(3))
