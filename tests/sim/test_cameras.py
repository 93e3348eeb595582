"""Camera presets: non-square pixels render where Intrinsics project; strict preset configs."""
from __future__ import annotations

import percept  # noqa: F401  (first: it chooses the GL backend before mujoco loads)
import mujoco
import numpy as np
import pytest

from percept.geometry.camera import depth_to_points, project_points_world
from percept.geometry.se3 import make_pose
from percept.sim.cameras import PRESETS, DepthNoise
from percept.sim.config import scene_config_from_dict
from percept.sim.render import SceneRenderer
from percept.sim.robot import FloatingEndEffector, ImpedanceParams
from percept.sim.scene import CameraSpec, SceneConfig, build_scene, default_cameras
from percept.strict import ConfigError


@pytest.fixture(scope="module")
def posed():
    """A scene with the D435-like hand camera at 0.4 (256 x 192), the hand 30 cm over the table."""
    scene = build_scene(SceneConfig(cameras=[CameraSpec(preset="d435_wrist", scale=0.4)], distractors=1))
    data = mujoco.MjData(scene.model)
    ee = FloatingEndEffector(scene.model, data, ImpedanceParams(), 0.0)
    ee.place(make_pose(t=[0.0, 0.0, 0.30]), 0.02)
    r = SceneRenderer(scene)
    yield scene, data, r
    r.close()


def test_d435_preset_has_non_square_pixels():
    K = CameraSpec(preset="d435_wrist", scale=0.2).intrinsics()
    assert (K.width, K.height) == (128, 96)
    assert np.degrees(2 * np.arctan(K.width / 2 / K.fx)) == pytest.approx(87.0)
    assert np.degrees(2 * np.arctan(K.height / 2 / K.fy)) == pytest.approx(58.0)
    assert K.fy / K.fx == pytest.approx(1.284, abs=1e-3)


def test_projected_point_lands_on_the_rendered_marker(posed):
    scene, data, r = posed
    m = scene.model
    g = m.geom("distractor0:distractor").id
    m.geom_size[g] = [0.004, 0.004, 0.0005]  # a thin square marker, top face at z = 1 mm
    mid = m.body_mocapid[m.body("distractor0").id]
    T_BC = None
    mujoco.mj_kinematics(m, data)
    mujoco.mj_camlight(m, data)
    T_BC = r.extrinsics(data, "hand")
    K = r.intrinsics("hand")
    # Put the marker where the pixel (0.8 W, 0.25 H) meets the table: far off-centre in both axes,
    # so an fx or fy error of 1 % moves it by > 1 px.
    ray = T_BC[:3, :3] @ np.array([(0.8 * K.width - K.cx) / K.fx, (0.25 * K.height - K.cy) / K.fy, 1.0])
    p = T_BC[:3, 3] + ray * (0.001 - T_BC[2, 3]) / ray[2]
    data.mocap_pos[mid] = [p[0], p[1], 0.0005]
    data.mocap_quat[mid] = [1, 0, 0, 0]
    mujoco.mj_kinematics(m, data)
    f = r.render(data, "hand", rgb=False, seg=True)
    v, u = np.nonzero(f.geom == g)
    assert len(u) > 10
    centroid = np.array([u.mean() + 0.5, v.mean() + 0.5])
    uv = project_points_world(p[None], T_BC, K)[0]
    np.testing.assert_allclose(uv, [0.8 * K.width, 0.25 * K.height], atol=1e-6)
    assert np.linalg.norm(centroid - uv) < 0.5


def test_depth_deprojects_onto_the_table_with_non_square_pixels(posed):
    scene, data, r = posed
    mujoco.mj_kinematics(scene.model, data)
    f = r.render(data, "hand", rgb=False, depth=True, seg=True)
    P = depth_to_points(f.depth, r.intrinsics("hand"), r.extrinsics(data, "hand"))
    table = f.seg == 1
    assert table.sum() > 0.5 * table.size
    assert np.nanmax(np.abs(P[table][:, 2])) < 1e-3  # table top is z = 0


def test_default_cameras_come_from_presets():
    hand, front = default_cameras()
    assert (hand.preset, hand.name, hand.mount) == ("d435_wrist", "hand", "hand")
    assert (front.preset, front.name, front.mount) == ("front", "front", "world")
    p = PRESETS["d435_wrist"]
    assert hand.pos == p.pos and hand.fovx == p.hfov_deg and hand.depth_noise().min_range_m == 0.12


def test_preset_configs_are_strict_and_round_trip():
    from percept.strict import to_plain

    sc = scene_config_from_dict({"cameras": [{"preset": "yan_gocator", "scale": 0.1}]})
    cam = sc.cameras[0]
    assert (cam.width, cam.height) == (192, 125) and cam.mount == "hand"
    again = scene_config_from_dict({"cameras": [to_plain(cam)]}).cameras[0]
    assert again == cam
    with pytest.raises(ConfigError, match="valid presets: d435_wrist, front, side, yan_gocator"):
        scene_config_from_dict({"cameras": [{"preset": "d435"}]})
    with pytest.raises(ConfigError, match="fixes pos"):
        scene_config_from_dict({"cameras": [{"preset": "d435_wrist", "pos": [0, 0, 0]}]})
    with pytest.raises(ConfigError, match="scale needs a preset"):
        scene_config_from_dict({"cameras": [{"name": "c", "scale": 0.5}]})
    explicit = CameraSpec(preset="d435_wrist", width=64, height=64).intrinsics()
    assert explicit.fx != explicit.fy and explicit.width == 64


def test_depth_noise_keeps_no_return_pixels_empty():
    depth = np.array([[0.0, 0.3, 0.3]], np.float32)
    out = DepthNoise(sigma_m=0.01).apply(depth, np.random.default_rng(0))
    assert out[0, 0] == 0.0 and out[0, 1] != np.float32(0.3)


def test_in_view_candidates_are_where_their_pixels_meet_the_table():
    from percept.geometry.so3 import rot_x
    from percept.sim.distractors import in_view, table_point_at_pixel

    K = CameraSpec(preset="d435_wrist", scale=0.2).intrinsics()
    T_BC = make_pose(rot_x(np.pi + 0.3), [0.0, 0.0, 0.3])  # looking down, tilted
    xy = in_view(T_BC, K, margin=0.0)(np.random.default_rng(1))
    rng = np.random.default_rng(1)
    uv = rng.uniform([0, 0], [K.width, K.height], (len(xy), 2))
    for p, q in zip(xy, uv):
        ref = table_point_at_pixel(q, T_BC, K, 0.0)
        assert (ref is None and np.isnan(p).all()) or np.allclose(p, ref[:2], atol=1e-12)


def test_docstring_examples():
    import doctest

    import percept.sim.cameras
    import percept.sim.config
    import percept.sim.scene

    for module in (percept.sim.cameras, percept.sim.config, percept.sim.scene):
        assert doctest.testmod(module).failed == 0
