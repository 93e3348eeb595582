"""The tracker's in-hand bias on Insert-One's demonstration frame (amp15 held at the
pre-insertion pose over the grey receptacle, the fingers hiding part of it, the two fixed
320 x 320 cameras): the region term's edges pull the estimate ~1 deg off in yaw, the depth
term alone does not, and ``depth_only_final`` keeps the region term's coarse steering while
the final pose comes from depth. Also: the committed demo file was recorded with the
controllers' own tracker config (so T_CO_p carries the same estimator's bias as the
episodes' T_CO). Ground truth from the simulator, for the assertions only."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from percept.geometry.se3 import inv_pose, pose_error
from percept.geometry.so3 import so3_log
from percept.perception.tracker import Tracker, TrackerCamera, TrackerConfig
from percept.perception.tracker_testing import perturb

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def demo_frame():
    """(env, obs, hand masks, true T_BO) of amp15's demonstration frame."""
    from percept.control.insert_one import _view_model
    from percept.eval.insert_one_demo import demo_env_dict
    from percept.eval.runner import _make_env
    from percept.perception.hand_mask import hand_mask

    env = _make_env(demo_env_dict("amp15"))
    obs = env.reset(0)
    masks = {n: hand_mask(obs.calib[n].K, obs.calib[n].T_BC, obs.T_BE, obs.gripper_width) for n in ("front", "side")}
    yield env, obs, masks, env.object_pose(), _view_model(env.part)
    env.close()


def _track(demo_frame, cfg: TrackerConfig, T_start: np.ndarray | None = None, updates: int = 10):
    """(mm, deg, yaw deg about the part's axis) error after ``updates`` on the frame."""
    env, obs, masks, T_true, model = demo_frame
    tr = Tracker(model, [TrackerCamera(n, obs.calib[n].K, obs.calib[n].T_BC) for n in ("front", "side")], cfg)
    tr.set_pose(T_true if T_start is None else T_start)
    for _ in range(updates):
        res = tr.update(obs.images, masks)
    assert res.status == "ok"
    d, a = pose_error(res.T_BO, T_true)
    yaw = np.rad2deg(so3_log((inv_pose(T_true) @ res.T_BO)[:3, :3])[2])
    return 1e3 * d, float(np.rad2deg(a)), float(yaw)


def test_region_term_biases_the_held_part_and_the_final_depth_searches_remove_it(demo_frame):
    # Witness: with the region term in every search the estimate leaves the truth it started at.
    _, deg_icg, yaw_icg = _track(demo_frame, TrackerConfig())
    assert abs(yaw_icg) > 0.5, (deg_icg, yaw_icg)
    mm, deg, yaw = _track(demo_frame, TrackerConfig(depth_only_final=2))
    assert mm < 0.1 and deg < 0.1, (mm, deg)


def test_depth_only_final_converges_from_a_perturbed_start(demo_frame):
    rng = np.random.default_rng(3)
    T_true = demo_frame[3]
    for _ in range(3):
        mm, deg, _ = _track(demo_frame, TrackerConfig(depth_only_final=2),
                            perturb(T_true, 0.003, np.deg2rad(3.0), rng), updates=10)
        assert mm < 0.2 and deg < 0.2, (mm, deg)


def test_depth_only_final_is_validated():
    with pytest.raises(ValueError, match="depth_only_final"):
        TrackerConfig(depth_only_final=-1)
    assert TrackerConfig().depth_only_final == 0  # ICG's schedule stays the default


def test_the_demo_file_was_recorded_with_the_controllers_tracker_config(demo_frame):
    from percept.control.insert_one_align import load_demo
    from percept.eval.insert_one_demo import controller_tracker, demo_env_dict, record_demo

    cfgs = [controller_tracker(c) for c in ("insert_one", "insert_one_wo_ics", "insert_one_dc")]
    assert cfgs[0] == cfgs[1] == cfgs[2]  # one demo file serves all three
    assert cfgs[0].get("depth_only_final", 0) > 0
    fresh = record_demo(demo_env_dict("amp15"), tracker=cfgs[0])
    stored = load_demo(REPO / "demos" / "insert_one.json", "amp15")
    d, a = pose_error(fresh.T_CO_p, stored.T_CO_p)
    assert d < 2e-5 and np.rad2deg(a) < 0.02, (d, np.rad2deg(a))
