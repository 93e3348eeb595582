"""The polarity check (percept/perception/tracker_polarity.py): its depth renderer against the
simulator's, a synthetic part with one small asymmetric feature, and the adversarial case of
Insert-One's Table I: a NEMA 1-15P plug held in the hand, tracked half a turned the wrong
way round, seen by the two fixed cameras of the Insert-One cell."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
import trimesh

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, make_pose, pose_error
from percept.geometry.so3 import rot_z, so3_exp
from percept.perception.hand_mask import hand_mask
from percept.perception.tracker import Tracker, TrackerCamera, TrackerConfig
from percept.perception.tracker_model import ViewModelConfig, build_view_model, concat_meshes
from percept.perception.tracker_polarity import PolarityConfig, check_polarity, render_depth, turned_pose
from percept.perception.tracker_testing import perturb, show, tracker_cameras


def _look_at(pos, target) -> np.ndarray:
    """T_BC of an optical frame (z forward, y down) at ``pos`` looking at ``target``."""
    z = np.asarray(target, float) - pos
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return make_pose(np.stack([x, np.cross(z, x), z], axis=1), pos)


# --- synthetic: a block with a small tab on one side ------------------------------------
def _tabbed_block(tab: bool = True):
    body = trimesh.creation.box(extents=(0.03, 0.02, 0.02))
    body.apply_translation([0, 0, 0.01])
    parts = [body]
    if tab:  # 3 x 4 x 6 mm on the +x face: the only thing a half turn changes
        t = trimesh.creation.box(extents=(0.003, 0.004, 0.006))
        t.apply_translation([0.0165, 0.0, 0.01])
        parts.append(t)
    return concat_meshes(parts)


def _synthetic_frames(V, F, T_BO):
    K = Intrinsics(fx=440.0, fy=440.0, cx=160.0, cy=160.0, width=320, height=320)
    cams = [TrackerCamera(f"c{i}", K, _look_at(np.asarray(p), T_BO[:3, 3])) for i, p in
            enumerate([(0.35, 0.05, 0.25), (0.05, -0.35, 0.25)])]
    images = {}
    for c in cams:
        Z = render_depth(V, F, inv_pose(c.T_BC) @ T_BO, K)
        images[c.name] = SimpleNamespace(rgb=None, depth=np.where(np.isfinite(Z), Z, 0.0).astype(np.float32))
    return cams, images


@pytest.mark.parametrize("yaw_deg", [0.0, 35.0, -120.0])
def test_a_half_turned_tabbed_block_is_turned_back(yaw_deg):
    V, F = _tabbed_block()
    model = build_view_model(V, F, ViewModelConfig(n_views=200))
    T_true = make_pose(rot_z(np.deg2rad(yaw_deg)), [0.0, 0.0, 0.05])
    cams, images = _synthetic_frames(V, F, T_true)
    tr = Tracker(model, cams, TrackerConfig(use_region=False))
    rng = np.random.default_rng(int(yaw_deg) % 7)
    for start, turned in ((T_true, False), (turned_pose(T_true, model.center, np.pi), True)):
        tr.set_pose(perturb(start, 0.001, np.deg2rad(1.0), rng))
        res = check_polarity(tr, V, F, images)
        assert res.decided and res.turned is turned, res
        dt, dr = pose_error(res.T_BO, T_true)
        assert dt < 1e-3 and np.rad2deg(dr) < 2.0, (dt, np.rad2deg(dr))
        assert tr.T_BO is not res.T_BO  # the check leaves the tracker alone


def test_a_truly_symmetric_part_gives_no_evidence_and_keeps_the_track():
    V, F = _tabbed_block(tab=False)
    model = build_view_model(V, F, ViewModelConfig(n_views=200))
    T_true = make_pose(rot_z(0.4), [0.0, 0.0, 0.05])
    cams, images = _synthetic_frames(V, F, T_true)
    tr = Tracker(model, cams, TrackerConfig(use_region=False))
    tr.set_pose(T_true)
    res = check_polarity(tr, V, F, images)
    assert not res.decided and not res.turned, res
    for seed in range(3):  # from a perturbed start too
        tr.set_pose(perturb(T_true, 0.001, np.deg2rad(1.0), np.random.default_rng(seed)))
        res = check_polarity(tr, V, F, images)
        assert not res.turned, res


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="PolarityConfig"):
        PolarityConfig(min_pixels=0)


# --- the Insert-One cell: nema_1_15 in the hand, front and side cameras -----------------------
@pytest.fixture(scope="module")
def nema():
    from percept.sim.env import EnvConfig, InsertionEnv
    from percept.sim.scene import CameraSpec, SceneConfig

    cams = [CameraSpec(preset="front", scale=0.5), CameraSpec(preset="side", scale=0.5)]
    scene = SceneConfig(part="nema_1_15", object_start="table", cameras=cams, backgrounds=0)
    env = InsertionEnv(EnvConfig(scene=scene, obs_cameras={"front": "rgbd", "side": "rgbd"}, settle_s=0.01))
    env.reset(0)
    V, F = concat_meshes(env.part.obj.visuals)
    yield env, build_view_model(V, F), V, F
    env.close()


def _held(env, yaw_deg: float, xy=(0.12, -0.07)):
    """The plug lifted 6 cm off the table in the closed hand, as after Insert-One's pick."""
    T_BO = make_pose(rot_z(np.deg2rad(yaw_deg)), [xy[0], xy[1], 0.06])
    T_BE = T_BO @ env.part.grasp.T_OG
    obs, T_true = show(env, T_BO, T_BE, env.part.grasp.width)
    cams = tracker_cameras(obs)
    masks = {c.name: hand_mask(c.K, c.T_BC, T_BE, obs.gripper_width) for c in cams}
    return obs, T_true, cams, masks


def test_render_depth_is_the_simulators_depth(nema):
    env, model, V, F = nema
    obs, T_true, cams, masks = _held(env, 20.0)
    for c in cams:
        Z = render_depth(V, F, inv_pose(c.T_BC) @ T_true, c.K)
        D = obs.images[c.name].depth
        part = np.isfinite(Z) & ~masks[c.name]
        seen = part & (np.abs(D - np.where(part, Z, 0.0)) < 0.5e-3)
        assert part.sum() > 50 and seen.sum() >= 0.97 * part.sum(), (c.name, part.sum(), seen.sum())


@pytest.mark.parametrize("yaw_deg,xy", [(0.0, (0.12, -0.07)), (0.0, (0.10, -0.09)), (30.0, (0.13, -0.05)),
                                         (-45.0, (0.11, -0.06))])
def test_a_half_turned_plug_adapter_is_detected(nema, yaw_deg, xy):
    """The adversarial case: the table initialisation picked the plug up thinking it half a
    turn round (its blades, 6.35 and 7.94 mm wide, were under its body); once lifted, the
    check must turn the track back, and must leave a right track alone."""
    env, model, V, F = nema
    obs, T_true, cams, masks = _held(env, yaw_deg, xy)
    rng = np.random.default_rng(int(1e3 * xy[0]) + int(yaw_deg))
    tr = Tracker(model, cams)
    for start, turned in ((T_true, False), (T_true @ make_pose(rot_z(np.pi)), True)):
        tr.set_pose(start @ make_pose(so3_exp(rng.normal(0, 0.01, 3)), rng.normal(0, 0.0007, 3)))
        res = check_polarity(tr, V, F, obs.images, masks)
        assert res.decided and res.turned is turned, (turned, res)
        assert res.n_pixels >= 10
        dt, dr = pose_error(res.T_BO, T_true)
        assert dt < 1.5e-3 and np.rad2deg(dr) < 3.0, (dt, np.rad2deg(dr))


def test_the_decision_survives_a_track_off_by_as_much_as_in_the_loop(nema):
    """Table I's plug adapter -30 deg episode 11: a right track 0.6 mm / 1.5 deg off the truth
    (the lifted part mostly hidden by the fingers) moved the silhouette's edges by as much as
    the blades differ, and the check turned it. Each hypothesis is now fitted to the depth
    before the vote: the right one explains it to the pixel, the turned one cannot."""
    env, model, V, F = nema
    obs, T_true, cams, masks = _held(env, -30.0, (0.125, -0.075))
    tr = Tracker(model, cams)
    rng = np.random.default_rng(11)
    for k in range(4):
        axis = rng.normal(size=3)
        off = make_pose(so3_exp(np.deg2rad(1.5) * axis / np.linalg.norm(axis)), rng.normal(0, 0.0004, 3))
        for start, turned in ((T_true, False), (T_true @ make_pose(rot_z(np.pi)), True)):
            tr.set_pose(start @ off)
            res = check_polarity(tr, V, F, obs.images, masks)
            right, wrong = (res.error_turned_m, res.error_kept_m) if turned else (res.error_kept_m, res.error_turned_m)
            assert res.decided and res.turned is turned, (k, turned, res)
            assert right < 0.1 * wrong, (k, turned, right, wrong)
            dt, dr = pose_error(res.T_BO, T_true)
            assert dt < 0.2e-3 and np.rad2deg(dr) < 0.2, (k, dt, np.rad2deg(dr))
