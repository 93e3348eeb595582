"""The simulated world: sensors, impedance end-effector, env interface, determinism."""
from __future__ import annotations

import dataclasses
import os

import mujoco
import numpy as np
import pytest

from percept.geometry.camera import depth_to_points, project_points_world  # noqa: E402
from percept.geometry.so3 import rot_y
from percept.geometry.se3 import make_pose, inv_pose, pose_error  # noqa: E402
from percept.sim.env import (  # noqa: E402
    CameraCalib, CameraImage, Command, EnvConfig, InsertionEnv, Observation, ReceptacleMotion, SimulationError,
)
from percept.sim.parts import PartError, make_part  # noqa: E402
from percept.sim.render import DepthNoise  # noqa: E402
from percept.sim.scene import CameraSpec, SceneConfig, build_scene, default_cameras  # noqa: E402

TOP = CameraSpec("top", "world", pos=(0.25, 0.15, 0.5), lookat=(0.25, 0.15, 0.0), up=(0, 1, 0), fovy=40,
                 width=320, height=320)


def _env(**kw) -> InsertionEnv:
    scene_kw = kw.pop("scene", {})
    return InsertionEnv(EnvConfig(scene=SceneConfig(**scene_kw), **kw))


@pytest.fixture(scope="module")
def top_env():
    env = _env(scene={"cameras": [*default_cameras(), TOP], "distractors": 1})
    env.reset(0)
    yield env
    env.close()


def test_depth_deprojects_onto_table_plane(top_env):
    env = top_env
    f = env.renderer.render(env.data, "top", rgb=False, depth=True, seg=True)
    K = env.renderer.intrinsics("top")
    P = depth_to_points(f.depth, K, env.true_camera_pose("top"))
    table = f.seg == 1
    assert table.sum() > 1000
    assert np.nanmax(np.abs(P[table][:, 2])) < 0.5e-3  # table top is z = 0


def test_projected_point_matches_rendered_marker(top_env):
    env = top_env
    mid = env.model.body_mocapid[env.model.body("distractor0").id]
    env.data.mocap_pos[mid] = [0.25, 0.15, 0.015]  # box half height 0.015: top face at z = 0.03
    env.data.mocap_quat[mid] = [1, 0, 0, 0]
    mujoco.mj_forward(env.model, env.data)
    f = env.renderer.render(env.data, "top", rgb=False, seg=True)
    K = env.renderer.intrinsics("top")
    uv = project_points_world(np.array([[0.25, 0.15, 0.03]]), env.true_camera_pose("top"), K)[0]
    v, u = np.nonzero(f.seg == 5)
    centroid = np.array([u.mean() + 0.5, v.mean() + 0.5])  # pixel centres
    assert np.linalg.norm(centroid - uv) < 0.5


def test_observation_has_no_path_to_ground_truth():
    env = _env(obs_cameras={"hand": "rgbd"})
    obs = env.reset(0)
    allowed = (np.ndarray, float, int, str, bool, type(None))

    def walk(x, path="obs"):
        if dataclasses.is_dataclass(x):
            assert type(x) in (Observation, CameraImage, CameraCalib) or type(x).__name__ == "Intrinsics", path
            for fld in dataclasses.fields(x):
                walk(getattr(x, fld.name), f"{path}.{fld.name}")
        elif isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{path}[{k!r}]")
        else:
            assert isinstance(x, allowed), f"{path} is {type(x)}"
            if isinstance(x, np.ndarray):
                for arr in (env.data.qpos, env.data.mocap_pos, env.data.xpos, env.model.qpos_spring):
                    assert not np.shares_memory(x, arr), path

    walk(obs)
    names = {f.name for f in dataclasses.fields(Observation)}
    assert not names & {"T_BO", "T_BH", "T_HO", "seated", "info"}
    env.close()


def test_grasp_holds_a_push_and_a_knock_moves_the_part_in_hand():
    env = _env()
    obs = env.reset(0)
    T_EO0 = inv_pose(env.ee.pose()) @ env.object_pose()
    for _ in range(2):  # 0.1 s push of 30 N sideways: the coupled grasp holds it
        env.data.xfrc_applied[env.obj_body] = [30.0, 0, 0, 0, 0, 0]
        env.step(Command(obs.T_BE, 0.0))
    env.data.xfrc_applied[env.obj_body] = 0
    for _ in range(4):
        env.step(Command(obs.T_BE, 0.0))
    dt, dr = pose_error(T_EO0, inv_pose(env.ee.pose()) @ env.object_pose())
    assert dt < 0.2e-3 and dr < np.deg2rad(0.2), (dt, dr)
    # a knock (the perturbation's in-hand displacement) moves it and it stays held there
    env.displace_object_in_hand(make_pose(rot_y(np.deg2rad(8.0)), [0.004, 0.0, 0.003]))
    for _ in range(10):
        env.step(Command(obs.T_BE, 0.0))
    dt, dr = pose_error(T_EO0, inv_pose(env.ee.pose()) @ env.object_pose())
    assert dt > 3e-3 and dr > np.deg2rad(6.0), (dt, dr)
    assert env.info().finger_contact  # still held, just moved


def test_grasped_object_does_not_creep():
    env = _env()
    obs = env.reset(0)
    T_EO0 = inv_pose(env.ee.pose()) @ env.object_pose()
    for _ in range(40):  # 2 s holding still
        obs = env.step(Command(obs.T_BE, 0.0))
    T_EO1 = inv_pose(env.ee.pose()) @ env.object_pose()
    assert pose_error(T_EO0, T_EO1)[0] < 0.5e-3


def test_impedance_stiffness_and_wrench():
    env = _env()
    obs = env.reset(0)
    # Free space, object held: wrench is the object's weight (hand weight is tared).
    assert obs.wrench[2] == pytest.approx(env.part.obj.mass * 9.81, abs=0.2)
    # A constant external force F on the hand displaces it by F / K.
    target = obs.T_BE.copy()
    hand = env.model.body("hand").id
    env.data.xfrc_applied[hand, :3] = [5.0, 0, 0]
    for _ in range(40):
        obs = env.step(Command(target, 0.0))
    dx = obs.T_BE[0, 3] - target[0, 3]
    assert dx == pytest.approx(5.0 / 500.0, rel=0.1)


def test_same_seed_same_result_and_calibration_noise():
    cfg = dict(calib_sigma=(0.008, np.deg2rad(8)), in_hand_sigma=(0.002, 0.02))
    a, b = _env(**cfg), _env(**cfg)
    oa, ob = a.reset(7), b.reset(7)
    for _ in range(5):
        oa, ob = a.step(Command(oa.T_BE, 0.0)), b.step(Command(ob.T_BE, 0.0))
    assert np.array_equal(a.data.qpos, b.data.qpos)
    true = a.true_camera_pose("front")
    assert np.array_equal(oa.calib["front"].T_BC, ob.calib["front"].T_BC)
    assert pose_error(oa.calib["front"].T_BC, true)[0] > 1e-4
    exact = _env().reset(7).calib["front"].T_BC
    assert pose_error(exact, true)[0] < 1e-9


def test_moving_receptacle_follows_path():
    env = _env(receptacle_motion=ReceptacleMotion(start_s=0.5, velocity=(0.002, 0, 0), distance=0.1))
    obs = env.reset(0)
    x0 = env.receptacle_pose()[0, 3]
    for _ in range(30):  # 1.5 s: 0.5 s still, then 1 s at 2 mm/s
        obs = env.step(Command(obs.T_BE, 0.0))
    assert env.receptacle_pose()[0, 3] - x0 == pytest.approx(0.002, abs=1e-4)


def test_depth_noise_min_range():
    rng = np.random.default_rng(0)
    depth = np.array([[0.05, 0.11, 0.13, 0.5]], np.float32)
    out = DepthNoise(min_range_m=0.12).apply(depth, rng)
    assert out.tolist() == [[0.0, 0.0, pytest.approx(0.13), pytest.approx(0.5)]]


def test_scene_exports_loadable_xml():
    scene = build_scene(SceneConfig(distractors=2))
    model = mujoco.MjModel.from_xml_string(scene.to_xml())
    assert model.ngeom == scene.model.ngeom


def test_bad_input_errors_name_the_culprit():
    with pytest.raises(KeyError, match="valid part names"):
        make_part("round_peg_round_holee")
    with pytest.raises(PartError, match="peg_diametr"):
        make_part("round_peg_round_hole", peg_diametr=0.01)
    with pytest.raises(PartError, match="hole_diameter"):
        make_part("round_peg_round_hole", hole_diameter=-1.0)
    with pytest.raises(PartError, match="smaller than hole"):
        make_part("round_peg_round_hole", peg_diameter=0.08, hole_diameter=0.079)
    with pytest.raises(KeyError, match="cameras in this scene"):
        _env().renderer.intrinsics("nope")


def test_divergence_raises_simulation_error():
    env = _env()
    obs = env.reset(0)
    env.data.qvel[:] = np.nan
    with pytest.raises(SimulationError, match="diverged"):
        env.step(Command(obs.T_BE, 0.0))


def test_appearance_randomization_is_seeded():
    from percept.sim.randomize import Appearance

    env = _env(scene={"distractors": 3}, appearance=Appearance(), obs_cameras={"front": "rgb"})
    a0 = env.reset(0).images["front"].rgb
    a1 = env.reset(1).images["front"].rgb
    again = env.reset(0).images["front"].rgb
    assert np.array_equal(a0, again)
    assert np.abs(a0.astype(int) - a1.astype(int)).mean() > 5
    env.close()


def test_yaw_start_offset_turns_about_the_hole_axis():
    env = _env(scene={"receptacle_pos": (0.1, 0.05, 0.0)}, start_offset=(0.0, 0.0, 0.0, np.deg2rad(30)))
    obs = env.reset(0)
    hole = env.receptacle_pose()[:3, 3]
    assert np.linalg.norm(obs.T_BE[:2, 3] - hole[:2]) < 1e-3
    yaw = np.arctan2(obs.T_BE[1, 0], obs.T_BE[0, 0])
    assert yaw == pytest.approx(np.deg2rad(30), abs=1e-2)


def test_insertion_contact_force_excludes_the_grip():
    env = _env()
    env.reset(0)
    info = env.info()
    assert info.finger_contact and info.object_contact_force == 0.0  # held in free air


def test_random_factors_draw_from_independent_streams():
    base = dict(calib_sigma=(0.005, 0.05), in_hand_sigma=(0.002, 0.05))
    a = _env(**base).reset(3)
    b = _env(scene={"distractors": 4}, **base).reset(3)  # one more factor switched on
    assert np.array_equal(a.calib["front"].T_BC, b.calib["front"].T_BC)


def test_in_hand_noise_stays_in_the_grasp_plane():
    env = _env(in_hand_sigma=(0.003, 0.1))
    env.reset(5)
    T_EO = inv_pose(env.ee.pose()) @ env.object_pose()
    T_EO_nominal = inv_pose(env.part.grasp.T_OG)
    d = T_EO[:3, 3] - T_EO_nominal[:3, 3]
    assert abs(d[1]) < 0.6e-3  # no push into the pads (pad compliance only)
    assert np.hypot(d[0], d[2]) > 1e-4


def test_sinusoidal_force_overlay_moves_the_hand_by_F_over_K():
    from percept.sim.robot import ImpedanceParams

    imp = ImpedanceParams(overlay_force_amp=(3.0, 0.0, 0.0), overlay_force_freq=(0.25, 0.0, 0.0))
    env = _env(scene={"impedance": imp})
    obs = env.reset(0)
    target = obs.T_BE.copy()
    xs = []
    for _ in range(80):  # 4 s = one period at 0.25 Hz
        obs = env.step(Command(target, 0.0))
        xs.append(obs.T_BE[0, 3] - target[0, 3])
    assert max(np.abs(xs)) == pytest.approx(3.0 / 500.0, rel=0.15)
    assert max(xs) > 0 > min(xs)


def test_a_command_can_skip_the_next_frames_rendering():
    env = _env(obs_cameras={"front": "rgbd"})
    try:
        obs = env.reset(0)
        assert "front" in obs.images
        blind = env.step(Command(obs.T_BE, 0.0, images=False))
        assert blind.images == {} and blind.T_BE.shape == (4, 4)  # the robot's own readings still come
        assert "front" in env.step(Command(obs.T_BE, 0.0)).images
    finally:
        env.close()
