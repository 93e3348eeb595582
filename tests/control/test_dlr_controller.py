"""The dlr_pf controller at its boundary: config errors, a lost blob ends the episode with a
reason (not a crash), and the trace has one entry per act call."""
from __future__ import annotations

import numpy as np
import pytest

from percept.control import TaskKnowledge, controller_names, make_controller
from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import make_pose
from percept.sim.observation import CameraCalib, CameraImage, Observation
from percept.sim.parts import make_part
from percept.strict import ConfigError


@pytest.fixture(scope="module")
def knowledge():
    return TaskKnowledge(make_part("round_peg_round_hole"), 20.0)


def _obs(t: float, rgb: np.ndarray) -> Observation:
    T_BC = make_pose(np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 1.0])
    return Observation(t=t, T_BE=make_pose(t=[-0.12, 0.0, 0.26]), wrench=np.zeros(6), gripper_width=0.079,
                       images={"dlr": CameraImage(rgb, None)},
                       calib={"dlr": CameraCalib(Intrinsics.from_fovy(30, 160, 120), "world", T_BC=T_BC)},
                       T_BH_prior=make_pose(t=[0.0, 0.0, 0.07]))


def test_registered_and_config_errors_name_the_key(knowledge):
    assert "dlr_pf" in controller_names()
    with pytest.raises(ConfigError, match="likelihood"):
        make_controller("dlr_pf", knowledge, {"likelihood": "haptic"})
    with pytest.raises(ConfigError, match="likelyhood"):
        make_controller("dlr_pf", knowledge, {"likelyhood": "visual"})
    with pytest.raises(ConfigError, match="blob"):
        make_controller("dlr_pf", knowledge, {"blob": {"hue": 3}})
    with pytest.raises(ConfigError, match="blob_feature"):
        make_controller("dlr_pf", knowledge, {"blob_feature": "rim"})
    with pytest.raises(ConfigError, match="max_speed_mm_s"):
        make_controller("dlr_pf", knowledge, {"max_speed_mm_s": -1.0})
    with pytest.raises(ConfigError, match="reinit_px"):
        make_controller("dlr_pf", knowledge, {"reinit_px": 0.0})
    with pytest.raises(ConfigError, match="friction_mu"):
        make_controller("dlr_pf", knowledge, {"friction_mu": -0.1})
    with pytest.raises(ConfigError, match="sigma_normal"):
        make_controller("dlr_pf", knowledge, {"sigma_normal": 0.0})


def test_lost_blob_is_a_failed_episode_with_a_reason(knowledge):
    ctrl = make_controller("dlr_pf", knowledge, {"likelihood": "visual_tactile", "init_timeout_s": 1.0})
    blank = np.full((120, 160, 3), 140, np.uint8)  # no receptacle in view
    ctrl.reset(_obs(0.0, blank))
    n, action = 0, None
    for k in range(100):
        action = ctrl.act(_obs(0.05 * k, blank))
        n += 1
        assert not action.command.T_BE[:3, 3] @ [0, 0, 1] < 0.2  # it does not move before a detection
        if action.done:
            break
    assert action.done and action.phase == "blob_lost" and 1.0 < 0.05 * (n - 1) <= 1.3
    tr = ctrl.trace()
    assert all(len(v) == n for v in tr.values()) and np.isnan(tr["est_x_mm"]).all()


def test_missing_camera_is_a_clear_error(knowledge):
    ctrl = make_controller("dlr_pf", knowledge, {"camera": "top"})
    with pytest.raises(ConfigError, match="top"):
        ctrl.reset(_obs(0.0, np.zeros((120, 160, 3), np.uint8)))


def test_lateral_release_keeps_the_axial_set_point_and_orientation(knowledge):
    """_release_lateral (on the floor, and from release_in_hole_mm below the opening on): the
    set-point's position across the hole axis becomes the measured TCP's, nothing else moves."""
    ctrl = make_controller("dlr_pf", knowledge, {})
    ctrl.reset(_obs(0.0, np.zeros((120, 160, 3), np.uint8)))
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    ctrl.target = make_pose(R, [0.010, -0.004, 0.030])
    obs = _obs(0.0, np.zeros((120, 160, 3), np.uint8))
    obs.T_BE = make_pose(np.eye(3), [0.012, -0.001, 0.045])
    ctrl._release_lateral(obs)
    assert np.allclose(ctrl.target[:3, 3], [0.012, -0.001, 0.030])
    assert np.allclose(ctrl.target[:3, :3], R)


def test_commands_carry_the_compliance_centre_at_the_peg_tip(knowledge):
    """compliance_centre "tip" (default): every Command puts the translational stiffness at the
    held peg's tip (O's origin in E, nominal grasp); "tcp" leaves it at the TCP (None)."""
    from percept.geometry.se3 import inv_pose

    blank = np.full((120, 160, 3), 140, np.uint8)
    tip_E = inv_pose(np.asarray(knowledge.part.grasp.T_OG, float))[:3, 3]
    ctrl = make_controller("dlr_pf", knowledge, {})
    ctrl.reset(_obs(0.0, blank))
    c = ctrl.act(_obs(0.0, blank)).command.compliance_centre
    assert np.allclose(c, tip_E) and tip_E[2] < -0.05  # the tip lies well below the TCP
    ctrl = make_controller("dlr_pf", knowledge, {"compliance_centre": "tcp"})
    ctrl.reset(_obs(0.0, blank))
    assert ctrl.act(_obs(0.0, blank)).command.compliance_centre is None
    with pytest.raises(ConfigError, match="compliance_centre"):
        make_controller("dlr_pf", knowledge, {"compliance_centre": "wrist"})


@pytest.mark.parametrize("yaw, axis", [(0.0, 1), (90.0, 0)])
def test_peg_yaw_turns_the_path_tilt_onto_the_hand_x_axis(knowledge, yaw, axis):
    """The path tilts the peg 10 deg about H's y; with peg_yaw_deg 0 that is the finger axis
    (E's y, where only the pads' torsional friction holds the peg), with 90 the hand's x axis."""
    from percept.geometry.so3 import so3_log

    ctrl = make_controller("dlr_pf", knowledge, {"peg_yaw_deg": yaw})
    T_OE = np.asarray(knowledge.part.grasp.T_OG, float)
    R_tilted = (ctrl.frames[0] @ T_OE)[:3, :3]  # row 0: tilted 10 deg
    R_upright = (ctrl.frames[-1] @ T_OE)[:3, :3]  # last row: upright
    w = so3_log(R_upright.T @ R_tilted)  # the tilt as a rotation vector in the upright E
    assert np.linalg.norm(w) == pytest.approx(np.deg2rad(10.0), abs=1e-9)
    assert abs(w[axis]) == pytest.approx(np.linalg.norm(w), rel=1e-6)


def test_the_filter_gets_the_friction_cone_comparison(knowledge):
    """dlr_pf's tactile comparison (friction_mu 0.3, sigma_force 2 N, sigma_normal 8 N) reaches
    the filter; friction_mu null restores the seed's frictionless one."""
    blank = np.zeros((120, 160, 3), np.uint8)
    for params, mu in (({"blob_feature": "origin"}, 0.3), ({"blob_feature": "origin", "friction_mu": None}, None)):
        ctrl = make_controller("dlr_pf", knowledge, params)
        ctrl.reset(_obs(0.0, blank))
        p = ctrl._filter(_obs(0.0, blank)).params
        assert p.friction_mu == mu and p.sigma_force == 2.0 and p.sigma_normal == 8.0


@pytest.mark.parametrize("keep", [False, True])
def test_settling_on_the_floor_stops_the_overlay_and_softens_the_tilt(knowledge, keep, monkeypatch):
    """At rest on the last segment within depth_tol_mm of the estimated floor the Command
    carries no oscillation force or torque (settle_overlay off, the default) and the tilting
    stiffness settle_tilt_stiffness (10 Nm/rad about tool x, y; z keeps its 50); on the way
    there (tip 10 mm higher) the overlay and Table 1's 300/300/50 hold. settle_overlay true and
    settle_tilt_stiffness null keep both on the floor too."""
    blank = np.zeros((120, 160, 3), np.uint8)
    params = {"settle_overlay": keep} if not keep else {"settle_overlay": True, "settle_tilt_stiffness": None}
    ctrl = make_controller("dlr_pf", knowledge, params)
    ctrl.reset(_obs(0.0, blank))
    monkeypatch.setattr(ctrl, "_filter_step", lambda obs: None)  # the filter and path are not the question
    ctrl.n_filter, ctrl.goal = ctrl.cfg.start_step, ctrl.target.copy()
    ctrl.executor.index = ctrl.final_start
    depth = knowledge.part.insertion_depth
    for tip_z, wiggles in ((-depth + 0.010, True), (-depth + 0.001, keep)):
        monkeypatch.setattr(ctrl, "_tip_H", lambda obs, z=tip_z: np.array([0.0, 0.0, z]))
        peak = 0.0
        for k in range(12):  # 0.6 s: the overlay's 1.4-2 Hz waves are well away from zero
            obs = _obs(0.3 + 0.05 * k, blank)
            ctrl._z_prev = float(ctrl.up @ obs.T_BE[:3, 3])  # at rest
            cmd = ctrl.act(obs).command
            peak = max(peak, np.abs(cmd.force).max(), np.abs(cmd.torque).max())
        assert (peak > 0.2) == wiggles, (tip_z, peak)
        assert np.allclose(cmd.stiffness_r, (300.0, 300.0, 50.0) if wiggles else (10.0, 10.0, 50.0))
    with pytest.raises(ConfigError, match="settle_tilt_stiffness"):
        make_controller("dlr_pf", knowledge, {"settle_tilt_stiffness": 0.0})


def test_lateral_force_clamp_shortens_only_the_offset_across_the_axis(knowledge):
    """lateral_force_max: the set-point's offset across the hole axis from the measured peg tip
    is cut so that stiffness_t x offset <= the limit; its axial part and its orientation stay."""
    ctrl = make_controller("dlr_pf", knowledge, {"lateral_force_max": 10.0})
    ctrl.reset(_obs(0.0, np.zeros((120, 160, 3), np.uint8)))
    obs = _obs(0.0, np.zeros((120, 160, 3), np.uint8))
    obs.T_BE = make_pose(np.eye(3), [0.012, -0.001, 0.045])
    R = obs.T_BE[:3, :3]
    ctrl.target = make_pose(R, [0.012 + 0.004, -0.001 - 0.003, 0.030])  # 5 mm across = 25 N at 5000 N/m
    ctrl._clamp_lateral(obs, 10.0)
    assert np.allclose(ctrl.target[:3, 3], [0.012 + 0.0016, -0.001 - 0.0012, 0.030])  # 2 mm = 10 N
    assert np.allclose(ctrl.target[:3, :3], R)
    before = make_pose(R, [0.012 + 0.0012, -0.001 - 0.0009, 0.030])  # 1.5 mm = 7.5 N: left alone
    ctrl.target = before.copy()
    ctrl._clamp_lateral(obs, 10.0)
    assert np.allclose(ctrl.target, before)
    with pytest.raises(ConfigError, match="lateral_force_max"):
        make_controller("dlr_pf", knowledge, {"lateral_force_max": 0.0})
