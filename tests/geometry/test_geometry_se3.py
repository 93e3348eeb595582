"""Tests for percept.geometry.se3."""

import numpy as np
import pytest
from scipy.linalg import expm

from percept.geometry import (
    compose,
    interpolate_pose,
    inv_pose,
    make_pose,
    pose_distance,
    pose_error,
    pose_from_pos_quat,
    pose_to_pos_quat,
    random_pose_perturbation,
    rot_x,
    rot_z,
    rotation_angle,
    se3_exp,
    se3_log,
    skew,
    so3_exp,
    transform_points,
)


def _random_pose(rng, max_angle=np.pi):
    w = rng.normal(size=3)
    w *= rng.uniform(0, max_angle) / np.linalg.norm(w)
    return make_pose(so3_exp(w), rng.normal(size=3))


def test_make_pose_defaults_and_pos_quat():
    np.testing.assert_array_equal(make_pose(), np.eye(4))
    T = make_pose(rot_x(0.2), [1.0, 2.0, 3.0])
    assert T.dtype == np.float64 and T.shape == (4, 4)
    np.testing.assert_array_equal(T[3], [0, 0, 0, 1])
    p, q = pose_to_pos_quat(T)
    np.testing.assert_allclose(p, [1, 2, 3])
    np.testing.assert_allclose(q, [np.cos(0.1), np.sin(0.1), 0, 0], atol=1e-15)
    np.testing.assert_allclose(pose_from_pos_quat(p, q), T, atol=1e-15)


def test_inverse_and_compose_identities():
    rng = np.random.default_rng(0)
    A, B, C = (_random_pose(rng) for _ in range(3))
    np.testing.assert_allclose(compose(A, inv_pose(A)), np.eye(4), atol=1e-14)
    np.testing.assert_allclose(compose(inv_pose(A), A), np.eye(4), atol=1e-14)
    np.testing.assert_allclose(inv_pose(A), np.linalg.inv(A), atol=1e-13)
    np.testing.assert_allclose(inv_pose(inv_pose(A)), A, atol=1e-15)
    np.testing.assert_allclose(compose(A, B, C), A @ B @ C, atol=1e-14)
    np.testing.assert_allclose(inv_pose(compose(A, B)), compose(inv_pose(B), inv_pose(A)), atol=1e-13)
    np.testing.assert_array_equal(compose(), np.eye(4))
    np.testing.assert_array_equal(compose(A), A)


def test_transform_points():
    rng = np.random.default_rng(1)
    A, B = _random_pose(rng), _random_pose(rng)
    P = rng.normal(size=(10, 3))
    np.testing.assert_allclose(
        transform_points(compose(A, B), P), transform_points(A, transform_points(B, P)), atol=1e-13
    )
    homog = (A @ np.c_[P, np.ones(10)].T).T[:, :3]
    np.testing.assert_allclose(transform_points(A, P), homog, atol=1e-14)
    assert transform_points(A, P.reshape(2, 5, 3)).shape == (2, 5, 3)
    np.testing.assert_allclose(transform_points(make_pose(rot_z(np.pi / 2), [1, 0, 0]), [[1, 0, 0]]),
                               [[1, 1, 0]], atol=1e-15)


def _hat(xi):
    X = np.zeros((4, 4))
    X[:3, :3] = skew(xi[3:])
    X[:3, 3] = xi[:3]
    return X


def test_se3_exp_matches_matrix_exponential():
    rng = np.random.default_rng(2)
    for scale in (1e-8, 1e-3, 0.5, 2.0):
        xi = rng.normal(size=6) * scale
        np.testing.assert_allclose(se3_exp(xi), expm(_hat(xi)), atol=1e-12)
    np.testing.assert_allclose(se3_exp([0.1, 0.2, 0.3, 0, 0, 0]), make_pose(t=[0.1, 0.2, 0.3]))


def test_se3_exp_log_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(100):
        T = _random_pose(rng)
        np.testing.assert_allclose(se3_exp(se3_log(T)), T, atol=1e-11)
    for angle in (0.0, 1e-10, 1e-5, 1e-2, 1.0, np.pi - 1e-4, np.pi - 1e-8):
        w = rng.normal(size=3)
        xi = np.concatenate([rng.normal(size=3), angle * w / np.linalg.norm(w)])
        np.testing.assert_allclose(se3_log(se3_exp(xi)), xi, atol=1e-9)


def test_pose_distance_known_values():
    # eq. 1: (Tr(R_A R_B^T) - 1)/2 + ||t_A - t_B||; the rotation term is cos(angle)
    I = np.eye(4)
    assert pose_distance(I, I) == pytest.approx(1.0, abs=1e-15)
    assert pose_distance(I, make_pose(t=[0.03, 0.0, 0.0])) == pytest.approx(1.03, abs=1e-15)
    assert pose_distance(I, make_pose(t=[0.0, 0.0, -0.03])) == pytest.approx(1.03, abs=1e-15)
    assert pose_distance(I, make_pose(rot_z(np.pi / 2))) == pytest.approx(0.0, abs=1e-15)
    assert pose_distance(I, make_pose(rot_x(np.pi))) == pytest.approx(-1.0, abs=1e-15)
    rng = np.random.default_rng(4)
    A, B = _random_pose(rng), _random_pose(rng)
    assert pose_distance(A, B) == pytest.approx(pose_distance(B, A), abs=1e-14)
    trans, rot = pose_error(A, B)
    assert pose_distance(A, B) == pytest.approx(np.cos(rot) + trans, abs=1e-12)


def test_pose_error_known_values():
    I = np.eye(4)
    assert pose_error(I, make_pose(t=[0.03, 0, 0])) == pytest.approx((0.03, 0.0), abs=1e-15)
    assert pose_error(I, make_pose(rot_z(np.pi / 2))) == pytest.approx((0.0, np.pi / 2), abs=1e-15)
    trans, rot = pose_error(make_pose(rot_x(0.1), [0, 0.01, 0]), make_pose(rot_x(-0.2), [0, 0, 0.01]))
    assert trans == pytest.approx(np.sqrt(2) * 0.01) and rot == pytest.approx(0.3)


def test_error_in_frame_gives_a_points_displacement_in_the_reference_axes():
    from percept.geometry.se3 import error_in_frame

    T_ref = make_pose(rot_z(np.pi / 2), [1.0, 2.0, 3.0])
    # turned 0.01 rad about the reference's x through a point 0.1 m down its z: that point stays
    pivot = np.array([0.0, 0.0, -0.1])
    T = T_ref @ make_pose(t=pivot) @ make_pose(rot_x(0.01)) @ make_pose(t=-pivot)
    d, w = error_in_frame(T, T_ref, pivot)
    np.testing.assert_allclose(d, 0.0, atol=1e-15)
    np.testing.assert_allclose(w, [0.01, 0.0, 0.0], atol=1e-15)
    d0, _ = error_in_frame(T, T_ref)  # the origin swings by 0.1 m x 0.01 rad along the reference's -y
    np.testing.assert_allclose(d0, [0.0, -0.001, 0.0], atol=5e-6)
    d, w = error_in_frame(T_ref @ make_pose(t=[0.002, 0, 0]), T_ref)
    np.testing.assert_allclose(d, [0.002, 0, 0], atol=1e-15)
    np.testing.assert_allclose(w, 0, atol=1e-15)


def test_interpolate_pose():
    rng = np.random.default_rng(5)
    A, B = _random_pose(rng, max_angle=2.5), _random_pose(rng, max_angle=2.5)
    np.testing.assert_allclose(interpolate_pose(A, B, 0.0), A, atol=1e-12)
    np.testing.assert_allclose(interpolate_pose(A, B, 1.0), B, atol=1e-12)
    M = interpolate_pose(A, B, 0.5)
    np.testing.assert_allclose(M[:3, 3], 0.5 * (A[:3, 3] + B[:3, 3]), atol=1e-14)
    half = rotation_angle(A[:3, :3].T @ B[:3, :3]) / 2
    assert rotation_angle(A[:3, :3].T @ M[:3, :3]) == pytest.approx(half, abs=1e-12)
    assert rotation_angle(M[:3, :3].T @ B[:3, :3]) == pytest.approx(half, abs=1e-12)


def test_random_pose_perturbation():
    T1 = random_pose_perturbation(np.random.default_rng(42), 0.008, np.deg2rad(8))
    T2 = random_pose_perturbation(np.random.default_rng(42), 0.008, np.deg2rad(8))
    np.testing.assert_array_equal(T1, T2)
    np.testing.assert_array_equal(random_pose_perturbation(np.random.default_rng(0), 0.0, 0.0), np.eye(4))
    rng = np.random.default_rng(7)
    Ts = [random_pose_perturbation(rng, 0.01, 0.05) for _ in range(2000)]
    t = np.array([T[:3, 3] for T in Ts])
    w = np.array([se3_log(T)[3:] for T in Ts])
    np.testing.assert_allclose(t.std(axis=0), 0.01, rtol=0.1)
    np.testing.assert_allclose(w.std(axis=0), 0.05, rtol=0.1)
    with pytest.raises(TypeError):
        random_pose_perturbation(42, 0.01, 0.01)
    with pytest.raises(ValueError):
        random_pose_perturbation(rng, -0.01, 0.01)


def test_shape_errors():
    with pytest.raises(ValueError, match=r"shape \(4, 4\)"):
        inv_pose(np.eye(3))
    with pytest.raises(ValueError, match="Ts\\[1\\]"):
        compose(np.eye(4), np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        transform_points(np.eye(4), np.zeros((5, 2)))
    with pytest.raises(ValueError, match="shape"):
        se3_exp(np.zeros(5))
    with pytest.raises(ValueError, match="shape"):
        se3_log(np.eye(3))
    with pytest.raises(ValueError, match="shape"):
        make_pose(t=[1.0, 2.0])
    with pytest.raises(ValueError, match="TB"):
        pose_distance(np.eye(4), np.eye(3))
