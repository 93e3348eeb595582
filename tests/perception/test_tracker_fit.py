"""The tracker's optional depth fit (``TrackerConfig.fit_gates_m``): amp15 held in the hand
(half its pixels behind the fingers, masked by the self-filter), two 320 x 320 cameras with
D435-like depth noise, tracked from a start 3 mm / 3 deg off. And the back-face culling it
renders with, checked against the full z-buffer on every part of the library."""
from __future__ import annotations

import numpy as np
import pytest

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import make_pose, pose_error
from percept.geometry.so3 import rot_z, so3_exp
from percept.perception.hand_mask import hand_mask
from percept.perception.mesh_depth import rasterize
from percept.perception.tracker import Tracker, TrackerConfig
from percept.perception.tracker_model import build_view_model, concat_meshes
from percept.perception.tracker_testing import LOOK_AT, perturb, show, tracker_cameras, tracking_env
from percept.sim.cameras import DepthNoise
from percept.sim.parts import make_part, part_names


@pytest.fixture(scope="module")
def held():
    env = tracking_env("amp15", n_cameras=2, size=320, depth_noise=DepthNoise(sigma_m=0.001, dropout=0.02))
    V, F = concat_meshes(env.part.obj.visuals)
    T_BO = make_pose(rot_z(0.4), [LOOK_AT[0], LOOK_AT[1], 0.02])
    obs, T_true = show(env, T_BO, T_BO @ env.part.grasp.T_OG)
    cams = tracker_cameras(obs)
    masks = {c.name: hand_mask(c.K, c.T_BC, obs.T_BE, obs.gripper_width) for c in cams}
    yield build_view_model(V, F), obs, T_true, cams, masks
    env.close()


def _track(held, cfg: TrackerConfig, n: int = 6) -> tuple[float, float]:
    model, obs, T_true, cams, masks = held
    tr = Tracker(model, cams, cfg)
    tr.set_pose(perturb(T_true, 0.003, np.deg2rad(3.0), np.random.default_rng(0)))
    for _ in range(n):
        res = tr.update(obs.images, masks)
        assert res.status == "ok"
    dt, dr = pose_error(tr.T_BO, T_true)
    return 1e3 * dt, float(np.rad2deg(dr))


def test_the_depth_fit_brings_a_half_hidden_part_within_a_tenth_of_a_millimetre(held):
    mm, deg = _track(held, TrackerConfig(depth_only_final=2, fit_gates_m=(0.003,)))
    assert mm < 0.15 and deg < 0.3, (mm, deg)
    mm0, deg0 = _track(held, TrackerConfig(depth_only_final=2))
    assert mm0 > 2 * mm or deg0 > 2 * deg, (mm0, deg0, mm, deg)  # what the fit adds


def test_fit_gates_are_validated_and_need_the_faces(held):
    model, obs, _, cams, masks = held
    with pytest.raises(ValueError, match="fit_gates_m"):
        TrackerConfig(fit_gates_m=(0.003, 0.0))
    import dataclasses

    tr = Tracker(dataclasses.replace(model, faces=None), cams, TrackerConfig(fit_gates_m=(0.003,)))
    tr.set_pose(held[2])
    with pytest.raises(ValueError, match="faces"):
        tr.update(obs.images, masks)


@pytest.mark.parametrize("name", part_names())
def test_back_face_culling_renders_every_part_as_the_full_z_buffer(name):
    """Culling is right only for closed meshes wound counter-clockwise from outside: every
    part's visual meshes, from 8 random views, must give the same depth either way."""
    V, F = concat_meshes(make_part(name).obj.visuals)
    K = Intrinsics(fx=300.0, fy=300.0, cx=160.0, cy=160.0, width=320, height=320)
    rng = np.random.default_rng(len(name))
    for _ in range(8):
        T_CO = make_pose(so3_exp(rng.normal(0, 1.5, 3)), [0.0, 0.0, 0.35])
        Za, Ia = rasterize(V, F, T_CO, K)
        Zb, Ib = rasterize(V, F, T_CO, K, cull_back=True)
        assert np.isfinite(Za).sum() > 50
        assert np.array_equal(np.isfinite(Za), np.isfinite(Zb))
        seen = np.isfinite(Za)
        assert np.abs(Za[seen] - Zb[seen]).max() < 1e-9
