"""Hybrid visual servoing (seed 002): law signs, the law closing the loop on synthetic views,
configuration errors, a frame without a ring, and (slow) one closed-loop episode in MuJoCo."""
from __future__ import annotations

import numpy as np
import pytest

from percept.control.hybrid_vs_law import camera_motion, hybrid_error, pbvs_error
from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, make_pose, pose_error
from percept.geometry.so3 import euler_xyz_to_mat, rot_z
from percept.perception.ring_features import match_grooves, ring_features, synthetic_ring

K = Intrinsics(321.3, 288.7, 96.0, 62.5, 192, 125)
GROOVES = (10.26, 39.06, 138.60, 174.96, 270.54)
T_BH = make_pose(euler_xyz_to_mat(0.1, -0.05, 0.4), [0.01, 0.02, 0.05])  # a tilted ring B
T_HC_DES = make_pose(np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 0.185])  # the desired view: facing, 185 mm


def _features(T_BC):
    T_CH = inv_pose(T_BC) @ T_BH
    prob, depth = synthetic_ring(K, 0.0, 0.017, 0.0215, GROOVES, groove_w_deg=10.0, R_CH=T_CH[:3, :3],
                                 t_C=T_CH[:3, 3], supersample=3)
    return ring_features(prob, depth, K)


def _hybrid(cur, des):
    return hybrid_error(cur, des, K, match_grooves(cur.groove_angles, des.groove_angles)[0])


def test_each_error_component_has_the_sign_that_undoes_the_displacement():
    """Displace the camera from the desired pose along / about each of its axes: the law's
    error (the motion it commands, before the gain) points back."""
    T_BC_d = T_BH @ T_HC_DES
    des = _features(T_BC_d)
    steps = [np.r_[0.004, 0, 0, 0, 0, 0], np.r_[0, 0.004, 0, 0, 0, 0], np.r_[0, 0, 0.01, 0, 0, 0],
             np.r_[0, 0, 0, 0.05, 0, 0], np.r_[0, 0, 0, 0, 0.05, 0], np.r_[0, 0, 0, 0, 0, 0.2]]
    for i, xi in enumerate(steps):
        T_BC = camera_motion(T_BC_d, np.eye(4), xi)  # the camera moved by xi in its own frame
        e = _hybrid(_features(T_BC), des)
        # the rotations also shift the ring in the image (about the camera centre); the
        # component that was displaced must point back and dominate its own kind
        assert np.sign(e[i]) == -np.sign(xi[i]), (i, e)
        assert abs(e[i]) > 0.5 * abs(xi[i]), (i, e)


def test_pbvs_error_is_current_minus_desired():
    class F:
        theta_x, theta_y = 0.02, -0.01

    class D:
        theta_x, theta_y = 0.0, 0.0

    e = pbvs_error([0.003, -0.002, 0.19], [0.0, 0.0, 0.18], F, D, 0.1)
    assert np.allclose(e, [0.003, -0.002, 0.01, 0.02, -0.01, 0.1])


def test_camera_motion_about_the_ring_keeps_the_pivot_in_place():
    T_EC = make_pose(t=[0.06, 0.0, 0.0])
    p = np.array([0.01, -0.005, 0.18])
    xi = np.r_[0.0, 0.0, 0.0, 0.03, -0.02, 0.3]
    T_BE = camera_motion(np.eye(4), T_EC, xi, pivot_C=p)
    p_B_before = (T_EC @ np.r_[p, 1])[:3]
    p_C_after = (inv_pose(T_BE @ T_EC) @ np.r_[p_B_before, 1])[:3]
    assert np.allclose(p_C_after, p, atol=1e-12)
    T_free = camera_motion(np.eye(4), T_EC, xi)  # about the camera centre: the camera stays put
    assert np.allclose((T_free @ T_EC)[:3, 3], T_EC[:3, 3], atol=1e-12)


def test_the_hybrid_law_drives_a_synthetic_view_to_the_desired_one():
    """Eq. 8 with k1 = k2 = 0.6 from 8 mm / 4 deg / 25 deg of yaw away, on synthetic images."""
    T_BC_d = T_BH @ T_HC_DES
    des = _features(T_BC_d)
    T_BC = camera_motion(T_BC_d, np.eye(4), np.r_[0.006, -0.005, 0.008, 0.05, -0.04, np.deg2rad(25.0)])
    gains = np.array([0.6, 0.6, 0.6, 0.6, 0.6, 0.6])
    errs = []
    for _ in range(12):
        e = _hybrid(_features(T_BC), des)
        errs.append(np.abs(e))
        T_BC = camera_motion(T_BC, np.eye(4), gains * e)
    d, a = pose_error(T_BC, T_BC_d)
    assert d < 3e-4 and np.rad2deg(a) < 0.3, (d, np.rad2deg(a))
    assert errs[-1][:3].max() < 1e-4 and errs[0][:3].max() > 3e-3


def test_bad_configs_are_errors():
    from percept.control import TaskKnowledge, make_controller
    from percept.eval.runner import cached_part  # built once per process (1.4 s), shared with the episodes
    from percept.strict import ConfigError

    kn = TaskKnowledge(cached_part("ring_connector", ()), 20.0)
    with pytest.raises(ConfigError):
        make_controller("hybrid_vs", kn, {"k3": 0.6})
    with pytest.raises((ValueError, ConfigError), match="segmenter"):
        make_controller("hybrid_vs", kn, {"segmenter": "sobel"})
    with pytest.raises(FileNotFoundError, match="hybrid_vs_demo"):
        make_controller("hybrid_vs", kn, {"demo": "demos/hybrid_vs/nope.json"})
    with pytest.raises(ValueError, match="part"):
        make_controller("hybrid_vs", TaskKnowledge(cached_part("square_peg_square_hole", ()), 20.0), {})
    assert make_controller("pbvs", kn, {}).cfg.law == "pbvs"
    assert make_controller("hybrid_vs_threshold", kn, {}).cfg.segmenter == "threshold"


def _episode(controller: str, task_env: dict | None = None, perturb: str = "hvs_start", episode: int = 0,
             params: dict | None = None) -> dict:
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, episode_seed, run_episode

    cat = Catalog(tasks={"ring_hvs": {"env": task_env}} if task_env else None,
                  controllers={controller: {"params": params}} if params else None)
    task = cat.task("ring_hvs")
    return run_episode(EpisodeJob(task, cat.controller(controller), cat.perturb(perturb), episode,
                                  episode_seed(0, task.name, episode), "test"))


def test_a_frame_without_the_ring_fails_the_episode_with_its_reason():
    # the camera shifted 20 cm away from B along E's x: it sees the table only
    rec = _episode("hybrid_vs", {"start_offset_E": [0.2, 0.0, 0.0, 0.0, 0.0, 0.0]}, perturb="none")
    assert not rec["success"]
    assert rec["failure"].startswith("controller raised: NoRing")


def test_mean_depth_averages_the_returns_only():
    from percept.control.hybrid_vs import mean_depth

    a = np.array([[0.20, 0.0], [0.0, 0.3]])
    b = np.array([[0.22, 0.0], [0.25, 0.0]])
    assert np.allclose(mean_depth([a, b]), [[0.21, 0.0], [0.25, 0.3]])


def test_an_episode_not_converged_beyond_the_insertion_tolerance_stops_with_its_reason():
    """At the capture pose (no perturbation), thresholds no frame can meet and one iteration:
    the episode does not insert, it fails naming NotConverged, and the trace says converged 0."""
    tiny = {"eps_mm": 1e-6, "eps_deg": 1e-6, "eps_tilt_deg": 1e-6, "max_iterations": 1,
            "insert_tol_mm": 1e-6, "insert_tol_deg": 1e-6}
    rec = _episode("hybrid_vs", perturb="none", params=tiny)
    assert not rec["success"]
    assert rec["failure"].startswith("controller raised: NotConverged: not converged after 1 iterations")
    assert rec["trace"]["converged"] == [0.0] and len(rec["trace"]["e_x_mm"]) == 2
    assert "transfer" not in [p for _, p in rec["phases"]]


@pytest.mark.slow
def test_one_closed_loop_hybrid_vs_episode_aligns_and_inserts():
    rec = _episode("hybrid_vs")
    assert rec["success"], rec["failure"]
    tr = rec["trace"]
    assert tr["e_pos_mm"][0] > 3.0 and tr["e_pos_mm"][-1] < 0.15
    assert tr["e_rot_deg"][-1] < 0.2 and len(tr["e_pos_mm"]) <= 21
    assert [p for _, p in rec["phases"]][:2] == ["align", "transfer"]
    assert rec["trace"]["converged"] == [1.0] and rec["trace"]["rz_refined"][-1] == 1.0
