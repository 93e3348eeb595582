"""Siamese regression frame: conversions invert each other, remove the lever arm, and the loss
treats q and -q alike."""
import numpy as np
import pytest
import torch

from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import euler_xyz_to_mat, mat_to_quat as np_mat_to_quat, quat_to_mat as np_quat_to_mat
from percept.models.siamese import (label_to_net, mat_to_quat, net_to_label, pose_loss, pose_to_tq,
                                    prediction_to_label, targets_from_labels, tq_to_pose)

RNG = np.random.default_rng(0)
# a bottleneck pose like pose_pairs': tool pointing down, 12 cm above the opening, yawed
T_STAR = make_pose(euler_xyz_to_mat(np.pi, 0.0, 0.3), [0.002, -0.001, 0.135])


def _perturb(rng):
    t = rng.uniform(-1, 1, 3) * [0.005, 0.005, 0.010]
    r = np.deg2rad(rng.uniform(-1, 1, 3) * [10.0, 5.0, 5.0])
    return make_pose(euler_xyz_to_mat(*r), t)


def test_label_net_conversions_invert_each_other():
    for _ in range(20):
        T = make_pose(euler_xyz_to_mat(*RNG.uniform(-0.3, 0.3, 3)), RNG.uniform(-0.05, 0.05, 3))
        D = label_to_net(T, T_STAR)
        assert isinstance(D, np.ndarray)
        np.testing.assert_allclose(net_to_label(D, T_STAR), T, atol=1e-12)
        np.testing.assert_allclose(label_to_net(net_to_label(T, T_STAR), T_STAR), T, atol=1e-12)
    # batched torch, one T* per sample
    Ts = torch.as_tensor(np.stack([_perturb(RNG) for _ in range(5)]))
    Ss = torch.as_tensor(np.stack([T_STAR, inv_pose(T_STAR), T_STAR, np.eye(4), T_STAR]))
    assert torch.allclose(net_to_label(label_to_net(Ts, Ss), Ss), Ts, atol=1e-12)


def test_regression_frame_removes_the_lever_arm():
    lab, net = [], []
    for _ in range(200):
        PA, PB = _perturb(RNG), _perturb(RNG)
        T_delta = (T_STAR @ PA) @ inv_pose(T_STAR @ PB)  # the pose_pairs label, frame H
        D = label_to_net(T_delta, T_STAR)
        np.testing.assert_allclose(D, PA @ inv_pose(PB), atol=1e-12)  # = the perturbation difference
        lab.append(np.linalg.norm(T_delta[:3, 3]))
        net.append(np.linalg.norm(D[:3, 3]))
    bound = 2 * np.linalg.norm([0.005, 0.005, 0.010])  # |t_A| + |t_B| <= 24.5 mm
    assert max(net) <= bound + 1e-12
    assert np.median(lab) > 1.3 * np.median(net)  # the label's translation carries the lever arm
    # at the servo's use (A = bottleneck, P_A = I): D moves the live end-effector onto T*
    PB = _perturb(RNG)
    D = label_to_net(T_STAR @ inv_pose(T_STAR @ PB), T_STAR)
    np.testing.assert_allclose((T_STAR @ PB) @ D, T_STAR, atol=1e-12)


def test_quaternion_conversions_match_geometry():
    for _ in range(50):
        R = euler_xyz_to_mat(*RNG.uniform(-np.pi, np.pi, 3))
        q = mat_to_quat(torch.as_tensor(R)).numpy()
        ref = np_mat_to_quat(R)
        ref = -ref if ref[0] < 0 else ref
        np.testing.assert_allclose(q, ref, atol=1e-9)
        assert q[0] >= 0
    for R in (np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])):  # 0 and 180 deg
        np.testing.assert_allclose(np_quat_to_mat(mat_to_quat(torch.as_tensor(R)).numpy()), R, atol=1e-12)
    D = torch.as_tensor(_perturb(RNG))
    t, q = pose_to_tq(D)
    assert torch.allclose(tq_to_pose(t, q), D, atol=1e-12)


def test_targets_and_prediction_round_trip():
    PA, PB = _perturb(RNG), _perturb(RNG)
    T_delta = torch.as_tensor(((T_STAR @ PA) @ inv_pose(T_STAR @ PB))[None])
    S = torch.as_tensor(T_STAR[None])
    t, q = targets_from_labels(T_delta, S)
    assert t.dtype == torch.float32 and q.shape == (1, 4)
    assert torch.allclose(prediction_to_label(t, q, S), T_delta, atol=1e-6)


def test_pose_loss_sign_invariant_and_weighted():
    t_true = torch.tensor([[0.003, -0.002, 0.004]])
    q_true = torch.nn.functional.normalize(torch.tensor([[0.99, 0.05, -0.02, 0.1]]), dim=1)
    assert float(pose_loss(t_true, q_true, t_true, q_true)) < 1e-5
    assert float(pose_loss(t_true, -q_true, t_true, q_true)) < 1e-5  # -q is the same rotation
    # hand value: t off by 3 mm on one axis -> RMSE(t) = 0.003 / sqrt(3); q exact
    t = t_true + torch.tensor([[0.003, 0.0, 0.0]])
    assert float(pose_loss(t, q_true, t_true, q_true, 0.99)) == pytest.approx(0.99 * 0.003 / 3 ** 0.5, rel=1e-4, abs=1e-7)
    # q off: RMSE(q) = |dq| / 2 (four components), weighted 1 - w
    q = torch.tensor([[1.0, 0.0, 0.0, 0.0]])
    q0 = torch.nn.functional.normalize(torch.tensor([[1.0, 0.1, 0.0, 0.0]]), dim=1)
    expect = 0.01 * float((q - q0).norm()) / 2
    assert float(pose_loss(t_true, q, t_true, q0, 0.99)) == pytest.approx(expect, rel=1e-4, abs=1e-7)


def test_pivot_frame_keeps_a_tilt_about_the_receptacle_out_of_the_translation():
    from percept.models import make_model
    from percept.models.siamese import receptacle_pivot, regression_frame

    pivot = receptacle_pivot(T_STAR[None])
    np.testing.assert_allclose(T_STAR[:3, :3] @ pivot + T_STAR[:3, 3], 0, atol=1e-12)  # the H origin
    P = regression_frame(T_STAR, pivot)
    # image B seen after tilting the hand 3 deg about the receptacle point: the same part position
    Tp = make_pose(np.eye(3), pivot)
    PB = Tp @ make_pose(euler_xyz_to_mat(np.deg2rad(3.0), np.deg2rad(-2.0), 0.0), [0, 0, 0]) @ inv_pose(Tp)
    T_delta = T_STAR @ inv_pose(T_STAR @ PB)
    t, q = targets_from_labels(torch.as_tensor(T_delta[None]), torch.as_tensor(P[None]))
    assert float(t.abs().max()) < 1e-7  # no translation in the pivot frame
    t_ee, _ = targets_from_labels(torch.as_tensor(T_delta[None]), torch.as_tensor(T_STAR[None]))
    assert float(t_ee.abs().max()) > 0.005  # but several mm in E* (the lever arm)
    # the model maps its pivot-frame output back to the motion in E that reaches the bottleneck
    net = make_model("siamese", input_size=[32, 32], channels=[4, 4], fc_hidden=[8], pivot=list(pivot))
    D = net.to_ee(t.double(), q.double())[0].numpy()
    np.testing.assert_allclose((T_STAR @ PB) @ D, T_STAR, atol=1e-6)
    # and the label back from the prediction
    assert torch.allclose(prediction_to_label(t, q, torch.as_tensor(P[None])), torch.as_tensor(T_delta[None]), atol=1e-6)


def test_pivot_must_be_three_coordinates():
    from percept.models import make_model

    with pytest.raises(ValueError, match="pivot"):
        make_model("siamese", input_size=[32, 32], channels=[4], fc_hidden=[8], pivot=[0.0, 0.1])
