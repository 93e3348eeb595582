"""Insert-One's table start: eq. 3 and the pick's phases (numerical, no rendering)."""
from __future__ import annotations

import numpy as np
import pytest

from percept.control.insert_one_grasp import GraspConfig, TableGrasp, grasp_pose
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_z, so3_exp
from percept.sim.observation import Observation


def _yaw(T):
    return float(np.degrees(np.arctan2(T[1, 0], T[0, 0])))


def test_grasp_pose_is_eq_3():
    rng = np.random.default_rng(0)
    T_BO = make_pose(so3_exp(rng.normal(0, 0.3, 3)), rng.normal(0, 0.1, 3))
    T_EO_p = make_pose(so3_exp(rng.normal(0, 0.1, 3)), [0.001, -0.002, -0.026])
    T = grasp_pose(T_BO, T_EO_p, np.eye(3), symmetry=1)
    # holding the object as demonstrated puts it exactly where it was found
    np.testing.assert_allclose(T @ T_EO_p, T_BO, atol=1e-12)


def test_a_polarised_part_keeps_its_yaw_and_a_round_one_turns_the_wrist_least():
    T_BO = make_pose(rot_z(np.deg2rad(170.0)), [0.15, -0.1, 0.0])
    T_EO_p = make_pose(t=[0, 0, -0.026])
    # polarised (order 1): the only grasp is the one turned with the part, 170 deg
    assert _yaw(grasp_pose(T_BO, T_EO_p, np.eye(3), symmetry=1)) == pytest.approx(170.0)
    # two-fold: the half-turned equivalent, -10 deg; round: the demo's own yaw
    assert _yaw(grasp_pose(T_BO, T_EO_p, np.eye(3), symmetry=2)) == pytest.approx(-10.0)
    assert abs(_yaw(grasp_pose(T_BO, T_EO_p, np.eye(3), symmetry=0))) <= 2.5 + 1e-9
    for sym in (0, 1, 2):  # every choice still holds the part at its found position
        T = grasp_pose(T_BO, T_EO_p, np.eye(3), symmetry=sym)
        np.testing.assert_allclose((T @ T_EO_p)[:3, 3], T_BO[:3, 3], atol=1e-12)


def _obs(t, T_BE, width):
    return Observation(t=t, T_BE=T_BE, wrench=np.zeros(6), gripper_width=width, images={}, calib={},
                       T_BH_prior=np.eye(4))


def test_pick_goes_over_the_part_open_closes_on_it_then_lifts():
    cfg = GraspConfig()
    T_g = make_pose(rot_z(0.5), [0.15, -0.1, 0.026])
    pick = TableGrasp(cfg, T_g, width=0.023, dt=0.05, T_BE0=make_pose(t=[0, 0, 0.3]))
    phases, t, done, T = [], 0.0, False, make_pose(t=[0, 0, 0.3])
    lowest_open = np.inf
    widths = []
    while not done and t < 60:
        before = pick.phase
        cmd, done = pick.step(_obs(t, T, 0.05))
        T = cmd.T_BE  # a perfect robot
        phases.append(pick.phase)
        if before in ("approach_grasp", "descend_grasp"):
            assert cmd.gripper == pytest.approx(0.023 + cfg.open_margin_m)
            lowest_open = min(lowest_open, T[2, 3])
        else:  # closing only at the grasp pose and above it
            assert np.linalg.norm(T[:2, 3] - T_g[:2, 3]) < 1e-9 and T[2, 3] >= T_g[2, 3] - 1e-9
            widths.append(cmd.gripper)
        t += 0.05
    # the fingers close gradually (v_close), not in one period, and squeeze fully before the lift
    assert widths[0] == pytest.approx(0.023 + cfg.open_margin_m - cfg.v_close * 0.05)
    assert np.all(np.diff(widths) <= 1e-12) and np.max(-np.diff(widths)) <= cfg.v_close * 0.05 + 1e-12
    assert widths[-1] == 0.0 and widths[phases.index("lift") - phases.index("close")] == 0.0
    assert done and pick.held
    assert [p for i, p in enumerate(phases) if i == 0 or p != phases[i - 1]] == \
        ["approach_grasp", "descend_grasp", "close", "lift"]
    assert lowest_open == pytest.approx(T_g[2, 3])  # opened all the way down to the grasp
    np.testing.assert_allclose(T, make_pose(rot_z(0.5), [0.15, -0.1, 0.026 + cfg.lift_m]), atol=1e-9)
    # the fingers had close_s to close before the lift began
    n_close = phases.count("close")
    assert n_close * 0.05 >= cfg.close_s - 1e-9


def test_grasp_config_rejects_non_positive_values():
    with pytest.raises(ValueError, match="GraspConfig"):
        GraspConfig(close_s=0.0)
    with pytest.raises(ValueError, match="v_close"):
        GraspConfig(v_close=-0.1)


def test_without_v_close_the_fingers_are_commanded_shut_at_once():
    pick = TableGrasp(GraspConfig(v_close=0.0), make_pose(t=[0, 0, 0.02]), 0.023, 0.05, make_pose(t=[0, 0, 0.02]))
    pick.phase, pick._closed_at = "close", 1.0
    assert pick.step(_obs(1.0, make_pose(t=[0, 0, 0.02]), 0.05))[0].gripper == 0.0


def test_only_a_symmetric_part_has_its_yaw_folded_onto_the_demo():
    from percept.control.insert_one_grasp import nearest_equivalent

    T_ref = make_pose(rot_z(0.2), [0.0, 0.0, 0.3])
    T = make_pose(rot_z(0.2 + np.deg2rad(100.0)), [0.01, 0.02, 0.3])
    # round: any yaw is the same part, the nearest (within the 5 deg sampling) is taken
    assert abs(_yaw(nearest_equivalent(T, T_ref, 0)) - np.degrees(0.2)) <= 2.5 + 1e-9
    # four-fold: 100 deg folds to 10 deg, never to 0
    assert _yaw(nearest_equivalent(T, T_ref, 4)) == pytest.approx(np.degrees(0.2) + 10.0)
    # polarised: a 100 deg error stays a 100 deg error
    np.testing.assert_allclose(nearest_equivalent(T, T_ref, 1), T)
    # the position is never touched
    for sym in (0, 1, 4):
        np.testing.assert_allclose(nearest_equivalent(T, T_ref, sym)[:3, 3], T[:3, 3])


def _table_reset(task: str, effects: dict, seed: int, params: dict):
    """An Insert-One env of ``task`` under ``effects`` and the controller after its reset
    (the part found on the table, the pick planned)."""
    from pathlib import Path

    from percept.control import TaskKnowledge, make_controller
    from percept.eval.catalog import Catalog
    from percept.eval.perturb import apply_effects
    from percept.eval.runner import _make_env, deep_merge

    demo = str(Path(__file__).resolve().parents[2] / "demos" / "insert_one.json")
    cat = Catalog()
    task_spec, ctrl_spec = cat.task(task), cat.controller("insert_one")
    env_dict, _ = apply_effects(cat.perturb("t", {"effects": effects}).effects,
                                deep_merge(task_spec.env, ctrl_spec.env), np.random.default_rng([seed, 1]))
    env = _make_env(env_dict)
    obs = env.reset(seed)
    ctrl = make_controller("insert_one", TaskKnowledge(env.part, env.cfg.control_hz, env.cfg.scene.impedance),
                           {"demo": demo, **params})
    ctrl.reset(obs)
    return env, ctrl


def test_the_fingers_close_on_the_part_whatever_the_believed_calibration():
    """Eq. 3 through the demonstration's hand-eye relation: with T_BC believed 3 mm / 0.3 deg
    off (sigma), the gear (round: any lateral miss flicks it) is still grasped within 1 mm
    of its centre; through the believed T_BC the same pick misses by the calibration error."""
    effects = {"calibration_noise": {"sigma_mm": 3.0, "sigma_deg": 0.3}, "table_start": {"jitter_mm": 0.0}}
    miss = {}
    for through_demo in (True, False):
        env, ctrl = _table_reset("spur_gear_shaft", effects, 4, {"grasp_through_demo": through_demo})
        held_at = ctrl.pick.T_grasp @ ctrl.demo.T_EO_p  # where the closed hand will hold the part
        miss[through_demo] = float(np.linalg.norm(held_at[:2, 3] - env.object_pose()[:2, 3]))
        env.close()
    assert miss[True] < 1e-3, miss
    assert miss[False] > 2e-3, miss  # this seed's calibration error is real
