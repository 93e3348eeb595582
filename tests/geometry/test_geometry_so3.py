"""Tests for percept.geometry.so3."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from percept.geometry import (
    euler_xyz_to_mat,
    mat_to_euler_xyz,
    mat_to_quat,
    orthonormalize,
    phi_scale,
    quat_conj,
    quat_mul,
    quat_to_mat,
    rot_x,
    rot_y,
    rot_z,
    rotation_angle,
    skew,
    so3_exp,
    so3_log,
    vee,
)


def _random_axis(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _random_rotations(rng, n):
    q = rng.normal(size=(n, 4))
    return [quat_to_mat(qi) for qi in q]


def _is_rotation(R, tol=1e-12):
    return np.allclose(R.T @ R, np.eye(3), atol=tol) and abs(np.linalg.det(R) - 1.0) < tol


def test_skew_vee():
    rng = np.random.default_rng(0)
    w, v = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(skew(w) @ v, np.cross(w, v), atol=1e-15)
    np.testing.assert_allclose(vee(skew(w)), w, atol=0)
    np.testing.assert_allclose(skew(w), -skew(w).T)


def test_exp_matches_scipy():
    rng = np.random.default_rng(1)
    for _ in range(50):
        w = rng.normal(size=3) * rng.uniform(0, 3)
        np.testing.assert_allclose(so3_exp(w), Rotation.from_rotvec(w).as_matrix(), atol=1e-13)


def test_exp_log_round_trip_random():
    rng = np.random.default_rng(2)
    for R in _random_rotations(rng, 200):
        w = so3_log(R)
        assert np.linalg.norm(w) <= np.pi + 1e-12
        np.testing.assert_allclose(so3_exp(w), R, atol=1e-12)
    for _ in range(200):
        w = _random_axis(rng) * rng.uniform(0.0, np.pi - 1e-6)
        R = so3_exp(w)
        assert _is_rotation(R)
        np.testing.assert_allclose(so3_log(R), w, atol=1e-11)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-9, 1e-6, 1e-4, 1e-2])
def test_exp_log_near_zero(angle):
    rng = np.random.default_rng(3)
    w = _random_axis(rng) * angle
    R = so3_exp(w)
    assert _is_rotation(R)
    np.testing.assert_allclose(so3_log(R), w, rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(R, np.eye(3) + skew(w), atol=angle**2)


@pytest.mark.parametrize("eps", [1e-9, 1e-7, 1e-5, 1e-3, 5e-3, 1e-2, 2e-2])
def test_exp_log_near_pi(eps):
    rng = np.random.default_rng(4)
    for _ in range(20):
        w = _random_axis(rng) * (np.pi - eps)
        np.testing.assert_allclose(so3_log(so3_exp(w)), w, atol=1e-9)


def test_log_at_pi_exactly():
    for R in (rot_x(np.pi), rot_y(np.pi), rot_z(np.pi), so3_exp(np.pi * np.array([0.6, 0.0, 0.8]))):
        w = so3_log(R)
        assert abs(np.linalg.norm(w) - np.pi) < 1e-12
        np.testing.assert_allclose(so3_exp(w), R, atol=1e-12)


def test_rotation_angle():
    for a in (0.0, 1e-10, 0.3, np.pi / 2, 3.0, np.pi):
        assert abs(rotation_angle(so3_exp([0.0, a, 0.0])) - a) < 1e-12
    assert abs(rotation_angle(rot_z(-0.4)) - 0.4) < 1e-14


def test_phi_scale():
    rng = np.random.default_rng(5)
    for _ in range(20):
        R = so3_exp(_random_axis(rng) * rng.uniform(0.0, 3.0))
        np.testing.assert_allclose(phi_scale(R, 1.0), R, atol=1e-12)
        np.testing.assert_allclose(phi_scale(R, 0.0), np.eye(3), atol=0)
        half = phi_scale(R, 0.5)
        np.testing.assert_allclose(half @ half, R, atol=1e-12)
        assert abs(rotation_angle(phi_scale(R, 0.3)) - 0.3 * rotation_angle(R)) < 1e-12
    np.testing.assert_allclose(phi_scale(rot_x(1.0), 0.3), rot_x(0.3), atol=1e-14)


def test_quat_mat_round_trip():
    rng = np.random.default_rng(6)
    qs = list(rng.normal(size=(100, 4)))
    # w ~ 0 (rotations near 180 deg) exercises every branch of the matrix->quaternion method
    qs += [np.array([0.0, 1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0, 0.0]),
           np.array([0.0, 0.0, 0.0, 1.0]), np.array([1e-9, 0.3, -0.4, 0.5])]
    for q in qs:
        q = q / np.linalg.norm(q)
        q_canon = q if q[0] >= 0 else -q
        R = quat_to_mat(q)
        assert _is_rotation(R)
        q2 = mat_to_quat(R)
        assert q2[0] >= 0.0
        if q_canon[0] > 1e-6:
            np.testing.assert_allclose(q2, q_canon, atol=1e-12)
        else:  # sign ambiguous at w = 0
            assert min(np.abs(q2 - q).max(), np.abs(q2 + q).max()) < 1e-12
        np.testing.assert_allclose(quat_to_mat(q2), R, atol=1e-12)
    for R in _random_rotations(rng, 50):
        np.testing.assert_allclose(quat_to_mat(mat_to_quat(R)), R, atol=1e-12)


def test_quat_matches_scipy_wxyz():
    rng = np.random.default_rng(7)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    xyzw = np.roll(q, -1)
    np.testing.assert_allclose(quat_to_mat(q), Rotation.from_quat(xyzw).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(mat_to_quat(rot_z(np.pi / 2)), [np.sqrt(0.5), 0, 0, np.sqrt(0.5)])


def test_quat_mul_matches_matrix_product():
    rng = np.random.default_rng(8)
    for _ in range(50):
        q1, q2 = rng.normal(size=4), rng.normal(size=4)
        q1, q2 = q1 / np.linalg.norm(q1), q2 / np.linalg.norm(q2)
        np.testing.assert_allclose(
            quat_to_mat(quat_mul(q1, q2)), quat_to_mat(q1) @ quat_to_mat(q2), atol=1e-12
        )
        np.testing.assert_allclose(quat_mul(q1, quat_conj(q1)), [1, 0, 0, 0], atol=1e-14)
        np.testing.assert_allclose(quat_to_mat(quat_conj(q1)), quat_to_mat(q1).T, atol=1e-14)


def test_elementary_rotations():
    np.testing.assert_allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(rot_z(0.7), so3_exp([0, 0, 0.7]), atol=1e-15)


def test_euler_xyz():
    rng = np.random.default_rng(9)
    for _ in range(100):
        rx, rz = rng.uniform(-np.pi, np.pi, size=2)
        ry = rng.uniform(-np.pi / 2, np.pi / 2)
        R = euler_xyz_to_mat(rx, ry, rz)
        np.testing.assert_allclose(R, rot_z(rz) @ rot_y(ry) @ rot_x(rx), atol=0)
        # extrinsic x-y-z, as scipy's lowercase "xyz"
        np.testing.assert_allclose(
            R, Rotation.from_euler("xyz", [rx, ry, rz]).as_matrix(), atol=1e-13
        )
        np.testing.assert_allclose(mat_to_euler_xyz(R), (rx, ry, rz), atol=1e-9)


@pytest.mark.parametrize("ry", [np.pi / 2, -np.pi / 2])
def test_euler_gimbal_lock(ry):
    R = euler_xyz_to_mat(0.4, ry, -0.3)
    rx2, ry2, rz2 = mat_to_euler_xyz(R)
    assert rz2 == 0.0 and abs(ry2 - ry) < 1e-7
    np.testing.assert_allclose(euler_xyz_to_mat(rx2, ry2, rz2), R, atol=1e-12)


def test_orthonormalize():
    rng = np.random.default_rng(10)
    R = so3_exp([0.3, -1.0, 2.0])
    M = R + 1e-3 * rng.normal(size=(3, 3))
    Rn = orthonormalize(M)
    assert _is_rotation(Rn)
    assert rotation_angle(Rn @ R.T) < 5e-3
    np.testing.assert_allclose(orthonormalize(R), R, atol=1e-14)
    assert _is_rotation(orthonormalize(np.diag([1.0, 1.0, -1.0])))  # reflection in, rotation out


def test_shape_errors():
    with pytest.raises(ValueError, match=r"shape \(3,\)"):
        skew([1.0, 2.0])
    with pytest.raises(ValueError, match="shape"):
        vee(np.eye(4))
    with pytest.raises(ValueError, match="shape"):
        so3_exp(np.zeros((3, 1)))
    with pytest.raises(ValueError, match="shape"):
        so3_log(np.eye(4))
    with pytest.raises(ValueError, match="shape"):
        quat_to_mat([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="nonzero"):
        quat_to_mat([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="shape"):
        quat_mul([1, 0, 0, 0], [1, 0, 0])
    with pytest.raises(ValueError, match="shape"):
        mat_to_quat(np.eye(2))
    with pytest.raises(ValueError, match="shape"):
        orthonormalize(np.eye(4))


def test_rotation_onto_takes_a_onto_b_about_their_normal():
    from percept.geometry.so3 import rotation_onto

    rng = np.random.default_rng(7)
    for _ in range(20):
        a, b = rng.normal(size=3), rng.normal(size=3)
        a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
        R = rotation_onto(a, b)
        n = np.cross(a, b)
        assert np.allclose(R @ a, b) and np.allclose(R @ n, n) and np.allclose(R.T @ R, np.eye(3))
    assert np.allclose(rotation_onto([0, 0, 1.0], [0, 0, 1.0]), np.eye(3))
