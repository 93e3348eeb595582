"""Insert-One controllers: the alignment law (numerical), the search stage (simulated, no
rendering), a lost track, honesty, and one closed-loop episode through the harness."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from percept.control import TaskKnowledge, controller_class, make_controller
from percept.control.base import ScriptConfig, ScriptedInsertion, shifted
from percept.control.insert_one_align import direct_target, feedback_target, pose_dist
from percept.control.insert_one_search import PATTERNS, ImpedanceSearch, SearchConfig, pattern_points
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import so3_exp

REPO = Path(__file__).resolve().parents[2]
DEMO = str(REPO / "demos" / "insert_one.json")
NAMES = ("insert_one", "insert_one_wo_ics", "insert_one_dc")


def _rand_pose(rng, t_sigma, r_sigma):
    return make_pose(so3_exp(rng.normal(0, r_sigma, 3)), rng.normal(0, t_sigma, 3))


def _align(T_BC_true, T_BC_bel, T_EO, T_BE, T_CO_p, n, feedback=True):
    """Run the law on the numerical model (perfect tracking, perfect robot); e_c per iteration."""
    errs = []
    for i in range(n):
        T_CO = inv_pose(T_BC_true) @ T_BE @ T_EO  # what the tracker sees
        errs.append(pose_dist(T_CO, T_CO_p))
        if i == 0:
            T_BE = direct_target(T_BC_bel, T_CO_p, T_CO, T_BE)
        elif feedback:
            T_BE = feedback_target(T_BC_bel, T_CO_p, T_CO, T_BE, 1.0, 0.3)
    return np.array(errs)


def test_feedback_alignment_drives_e_c_down_under_calibration_and_grasp_error():
    rng = np.random.default_rng(0)
    finals, dc = [], []
    for _ in range(20):
        T_BC = make_pose(so3_exp(np.array([2.2, 0.0, 0.0])), [0.45, 0.0, 0.3]) @ _rand_pose(rng, 0.01, 0.1)
        T_BC_bel = T_BC @ _rand_pose(rng, 0.008, np.deg2rad(8))  # 8 mm / 8 deg calibration error
        T_EO = make_pose(t=[0, 0, -0.026]) @ _rand_pose(rng, 0.008, np.deg2rad(8))
        T_BE_goal = make_pose(t=[0.0, 0.0, 0.06]) @ _rand_pose(rng, 0.01, 0.2)
        T_CO_p = inv_pose(T_BC) @ T_BE_goal @ T_EO
        T_BE0 = T_BE_goal @ _rand_pose(rng, 0.02, 0.3)
        e = _align(T_BC, T_BC_bel, T_EO, T_BE0, T_CO_p, 30)
        finals.append(e[-1])
        dc.append(_align(T_BC, T_BC_bel, T_EO, T_BE0, T_CO_p, 2, feedback=False)[-1])
        assert e[-1] < 1e-3 * e[0]
    assert max(finals) < 1e-4
    # Eq. 5 alone (Direct Control) keeps an error of the order of the calibration error.
    assert np.median(dc) > 100 * np.median(finals)


def test_feedback_rotation_gain_is_applied():
    """K_R = 0.3 closes 30 % of a pure rotation error per step (eq. 8), K_t = 1 all of a
    translation error (eq. 7)."""
    T_BC = np.eye(4)
    T_CO_p = np.eye(4)
    T_CO = make_pose(so3_exp(np.array([0.0, 0.0, 0.5])), [0.01, 0.0, 0.0])
    T = feedback_target(T_BC, T_CO_p, T_CO, np.eye(4), 1.0, 0.3)
    np.testing.assert_allclose(T[:3, :3], so3_exp(np.array([0.0, 0.0, -0.15])), atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], [-0.01, 0.0, 0.0], atol=1e-12)


def test_demo_predicts_the_object_in_the_camera_from_robot_motion_alone():
    """The tracker's first guess needs no calibration: T_CE_p (T_BE_p^-1 T_BE) T_EO_p is the
    true T_CO when the object sits in the hand as demonstrated."""
    from percept.control.insert_one_align import Demo

    rng = np.random.default_rng(1)
    T_BC = make_pose(so3_exp(np.array([2.2, 0.0, 0.0])), [0.45, 0.0, 0.3])
    T_EO = make_pose(t=[0, 0, -0.026]) @ _rand_pose(rng, 0.002, 0.05)
    T_BE_p = make_pose(t=[0.0, 0.0, 0.06])
    demo = Demo("p", "front", inv_pose(T_BC) @ T_BE_p @ T_EO, inv_pose(T_BC) @ T_BE_p, 0.01, T_BE_p)
    T_BE = T_BE_p @ _rand_pose(rng, 0.01, 0.3)
    np.testing.assert_allclose(demo.predicted_T_CO(T_BE), inv_pose(T_BC) @ T_BE @ T_EO, atol=1e-12)
    np.testing.assert_allclose(demo.T_EO_p, T_EO, atol=1e-12)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_patterns_start_at_centre_and_stay_within_radius(pattern):
    p = pattern_points(pattern, 0.0025, 0.0005, 8)
    assert np.allclose(p[0], 0) and len(p) > 8
    assert np.max(np.abs(p)) <= 0.0025 * np.sqrt(2) + 1e-12
    assert np.max(np.linalg.norm(p, axis=1)) > 0.002  # it does go out to the radius


def _offset_env(offset_m: float, angle: float):
    from percept.sim.config import env_config_from_dict
    from percept.sim.env import InsertionEnv

    dx, dy = offset_m * np.cos(angle), offset_m * np.sin(angle)
    env = InsertionEnv(env_config_from_dict({"scene": {"part": "amp15"}, "start_offset": [dx, dy, 0.0, 0.0]}))
    return env, env.reset(0)


def _run(env, obs, step, max_steps=800):
    for _ in range(max_steps):
        cmd, phase, done = step(obs)
        if done:
            return phase
        obs = env.step(cmd)
    return "max_steps"


def test_search_finds_the_hole_from_an_offset_the_plain_push_cannot():
    """amp15 held 1.5 mm off the opening (at 20 deg, between windmill blades): pushing
    straight down stalls on the surface; the search drops in and seats it. The controller
    believes it is aligned (the start pose) and that the surface is approach_height below."""
    from percept.sim.observation import Command

    off, ang = 0.0015, np.deg2rad(20)
    env, obs = _offset_env(off, ang)
    try:
        part, dt, h = env.part, env.cfg.control_hz ** -1, env.cfg.approach_height
        T0, up = obs.T_BE.copy(), np.array([0.0, 0.0, 1.0])
        script = ScriptedInsertion(ScriptConfig(approach_clearance=h), part.insertion_depth, dt)
        script.reset(obs)
        goal = shifted(T0, up, -(h + part.insertion_depth))

        def push(o):
            T, phase, done = script.step(o, goal, up, float(up @ (o.T_BE[:3, 3] - goal[:3, 3])))
            return Command(T, 0.0), phase, done

        end = _run(env, obs, push)
        assert not env.info().seated, f"the plain push seated a part {off * 1e3} mm off (ended {end})"
    finally:
        env.close()
    env, obs = _offset_env(off, ang)
    try:
        search = ImpedanceSearch(SearchConfig(), obs.T_BE.copy(), up, float(obs.T_BE[2, 3]) - h, dt, obs.t)
        end = _run(env, obs, search.step)
        assert end == "done" and search.drop_at is not None
        assert env.info().seated, f"search ended {end!r} without seating"
    finally:
        env.close()


def test_insert_one_controllers_read_only_the_observation():
    from percept.sim.parts import make_part

    for name in NAMES:
        cls = controller_class(name)
        assert cls.requires_oracle is False
        assert "demo" in getattr(cls.Config, "checkpoint_params", ())
    k = TaskKnowledge(make_part("amp15"), 20.0)
    ctrl = make_controller("insert_one", k, {"demo": DEMO}, oracle_info=lambda: pytest.fail("ground truth read"))
    assert not hasattr(ctrl, "oracle_info")


def test_demo_hashes_into_the_fingerprint(tmp_path):
    import shutil

    from percept.eval.catalog import Catalog

    other = tmp_path / "demo.json"
    shutil.copy(DEMO, other)
    a = Catalog(controllers={"insert_one": {"params": {"demo": DEMO}}}).controller("insert_one")
    b = Catalog(controllers={"insert_one": {"params": {"demo": str(other)}}}).controller("insert_one")
    assert a.checkpoints["demo"] == b.checkpoints["demo"]
    other.write_text(other.read_text().replace("0.", "0.1", 1))
    c = Catalog(controllers={"insert_one": {"params": {"demo": str(other)}}}).controller("insert_one")
    assert c.checkpoints["demo"] != a.checkpoints["demo"]


def _episode(params: dict, controller: str = "insert_one"):
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, run_episode

    cat = Catalog(controllers={controller: {"params": {"demo": DEMO, **params}}})
    return run_episode(EpisodeJob(cat.task("amp15"), cat.controller(controller), cat.perturb("none"), 0, 1, "fp"))


def test_lost_track_fails_the_episode_with_its_reason():
    rec = _episode({"tracker": {"lost_score": 1.01}})  # no frame can score above 1: lost at once
    assert rec["success"] is False
    assert rec["failure"].startswith("controller raised: TrackLost: tracker lost the object")


def test_closed_loop_episode_through_the_harness():
    """amp15, no perturbation, 1 episode: ~3 s (6 s with the view model not yet cached)."""
    rec = _episode({})
    assert rec["success"], rec["failure"]
    assert len(rec["trace"]["e_c"]) >= 2 and "drop_mm" in rec["trace"]


def _table_episode(effects: dict, controller: str = "insert_one", task: str = "amp15", seed: int = 0):
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, run_episode

    cat = Catalog(controllers={controller: {"params": {"demo": DEMO}}})
    pert = cat.perturb("table", {"effects": effects})
    return run_episode(EpisodeJob(cat.task(task), cat.controller(controller), pert, seed, 1, "fp"))


@pytest.mark.slow
def test_table_start_picks_a_part_turned_45_deg_and_inserts_it():
    """The seed's setting: found on the table, grasped by eq. 3 with the wrist turned 45 deg,
    re-estimated in the hand, carried over and inserted (~20 s)."""
    rec = _table_episode({"calibration_noise": {"sigma_mm": 1.0, "sigma_deg": 0.1}, "table_start": {"yaw_deg": 45}})
    assert rec["success"], rec["failure"]
    phases = [p for _, p in rec["phases"]]
    assert phases[:4] == ["approach_grasp", "descend_grasp", "close", "lift"] and "transfer" in phases
    tr = rec["trace"]
    assert tr["init_score"][0] > 0.5 and tr["grasp_shift_mm"][0] < 5.0
    assert tr["e_c"][0] > 0.1 and tr["e_c"][-1] < 0.03  # carried ~0.2 m and ~45 deg onto the demo pose


@pytest.mark.slow
def test_a_part_out_of_every_camera_fails_at_the_start_with_its_reason():
    """Standing behind the front camera, the part cannot be found: the episode fails at once,
    it does not grope about the table (~3 s)."""
    rec = _table_episode({"table_start": {"center_mm": [600.0, 0.0], "jitter_mm": 0.0}})
    assert rec["success"] is False
    assert rec["failure"].startswith("controller raised: TrackLost: the part was not found on the table")
    assert rec["control_steps"] == 0


def test_the_push_axis_comes_from_the_demonstration_not_the_camera():
    """The part's axis as demonstrated (robot kinematics at the demo), whatever the camera."""
    from percept.control.insert_one_align import Demo

    rng = np.random.default_rng(3)
    T_BC = make_pose(so3_exp(np.array([2.2, 0.0, 0.0])), [0.45, 0.0, 0.3])
    tilt = so3_exp(np.array([0.05, -0.03, 0.4]))  # the hole (and the part held in it) tilted
    T_BE_p = make_pose(tilt, [0.0, 0.0, 0.05])
    T_EO = make_pose(so3_exp(rng.normal(0, 0.05, 3)), [0.0, 0.0, -0.026])
    T_BO = T_BE_p @ T_EO
    demo = Demo("p", "front", inv_pose(T_BC) @ T_BO, inv_pose(T_BC) @ T_BE_p, 0.01, T_BE_p)
    np.testing.assert_allclose(demo.insertion_axis(), T_BO[:3, 2], atol=1e-12)
    # another camera pose stores other T_CO_p / T_CE_p, the same axis
    T_BC2 = T_BC @ make_pose(so3_exp(np.array([0.1, 0.1, 0.1])), [0.01, 0.0, 0.0])
    demo2 = Demo("p", "front", inv_pose(T_BC2) @ T_BO, inv_pose(T_BC2) @ T_BE_p, 0.01, T_BE_p)
    np.testing.assert_allclose(demo2.insertion_axis(), T_BO[:3, 2], atol=1e-12)
    assert abs(demo.insertion_axis() @ np.array([0.0, 0.0, 1.0])) < 1 - 1e-4  # not just world z


def _table1_episode(task: str, effects: dict, seed: int):
    """One insert_one episode with the env seed of an Insert-One Table I episode."""
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, run_episode

    cat = Catalog(controllers={"insert_one": {"params": {"demo": DEMO}}})
    pert = cat.perturb("table1", {"effects": effects})
    return run_episode(EpisodeJob(cat.task(task), cat.controller("insert_one"), pert, 0, seed, "fp"))


@pytest.mark.slow
def test_a_plug_adapter_picked_up_half_turned_is_turned_back_and_inserted():
    """Table I, plug adapter at 0 deg, the seed (episode 1 of the cell) whose table
    initialisation scores the half-turned pose best (the blades are under the body): the
    polarity check after the lift turns the track back and eq. 5 turns the wrist (~25 s)."""
    effects = {"calibration_noise": {"sigma_mm": 1.0, "sigma_deg": 0.1}, "table_start": {"yaw_deg": 0}}
    rec = _table1_episode("nema_1_15", effects, 414530695)
    assert rec["trace"]["polarity_turned"] == [1.0]
    assert rec["trace"]["grasp_shift_deg"][0] > 170.0  # held half a turn from the demo's way
    assert rec["success"], rec["failure"]


@pytest.mark.slow
def test_a_gear_seen_through_a_wrong_calibration_is_grasped_centred():
    """Table I's gear cell, the seed (episode 0) whose believed T_BC puts the gear 3.3 mm off:
    through the believed T_BC, with the fingers shut at once, they closed off centre and
    flicked it 8 cm (the centring itself is checked fast in test_insert_one_grasp.py; with the
    gradual close this seed's off-centre pick no longer flicks it). End to end without the
    cell's knock (which this seed's track does not survive, README), so the pick decides (~25 s)."""
    effects = {"calibration_noise": {"sigma_mm": 1.0, "sigma_deg": 0.1}, "table_start": {"yaw_jitter_deg": 180}}
    rec = _table1_episode("spur_gear_shaft", effects, 1096856063)
    assert rec["success"], rec["failure"]
    assert rec["trace"]["grasp_shift_mm"][0] < 5.0  # held as demonstrated, give or take the centring


@pytest.mark.slow
def test_a_part_held_off_the_demonstrated_grasp_is_aligned_to_the_truth():
    """Table II's T_EO cell, episode 4 (the part 12 mm / 7.4 deg off the demonstrated grasp):
    with the region term in every tracker search the demo's T_CO_p and the episode's T_CO
    carried different region biases and the part stood on the shroud with 1.3 deg of yaw; the
    final searches on depth alone (``depth_only_final``, the controllers' config) align it to
    well under 0.3 deg and it seats (~6 s)."""
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, episode_seed, run_episode

    cat = Catalog()
    rec = run_episode(EpisodeJob(cat.task("amp15"), cat.controller("insert_one"), cat.perturb("in_hand_noise"), 4,
                                 episode_seed(0, "amp15", 4), "fp"))
    assert rec["success"], rec["failure"]
    assert abs(rec["yaw_err_deg"]) < 0.3, rec["yaw_err_deg"]


@pytest.mark.slow
def test_a_part_held_too_deep_in_the_fingers_is_put_down_and_picked_again():
    """Table II's T_EO cell, episode 11: the part sits 8.1 mm deeper between the fingers than
    demonstrated; aligned to 0.05 mm / 0.07 deg it stopped 5.6 mm short with a pad on the
    receptacle. With the regrasp (the controllers' config) the in-hand depth is seen over the
    2 mm limit (3.1 mm at the first iteration with the tracker's depth fit; 8.1 mm one iteration
    later without it), it is set down on the table, picked again by eq. 3 and seats (~15 s)."""
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, episode_seed, run_episode

    cat = Catalog()
    rec = run_episode(EpisodeJob(cat.task("amp15"), cat.controller("insert_one"), cat.perturb("in_hand_noise"), 11,
                                 episode_seed(0, "amp15", 11), "fp"))
    tr = rec["trace"]
    assert tr["regrasp"] == [1.0] and max(tr["in_hand_depth_mm"]) > 2.0  # RegraspConfig.depth_m
    phases = [p for _, p in rec["phases"]]
    assert "put_down" in phases and "release" in phases and "descend_grasp" in phases
    assert tr["grasp_shift_mm"][0] < 1.0  # held as demonstrated again
    assert rec["success"], rec["failure"]
