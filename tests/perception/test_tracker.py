"""The model-based tracker on rendered frames: convergence from a perturbed start, with and
without the region term, under partial occlusion by the gripper, global initialisation on
the table, and a lost track (docs/conventions.md for frames; errors from pose_error)."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from percept.geometry.se3 import make_pose, pose_error
from percept.geometry.so3 import rot_z
from percept.perception.tracker import Tracker, TrackerConfig
from percept.perception.tracker_init import TableInitConfig, initialise_on_table
from percept.perception.tracker_model import ViewModelConfig, build_view_model, concat_meshes
from percept.perception.tracker_testing import LOOK_AT, perturb, show, tracker_cameras, tracking_env
from percept.sim.cameras import DepthNoise

#: D435-like depth: 1 mm noise, 2 % dropout.
NOISE = DepthNoise(sigma_m=0.001, dropout=0.02)


@pytest.fixture(scope="module")
def env():
    e = tracking_env("amp15", n_cameras=2, size=320, depth_noise=NOISE)
    yield e
    e.close()


@pytest.fixture(scope="module")
def model(env):
    return build_view_model(*concat_meshes(env.part.obj.visuals))


def table_pose(rng: np.random.Generator, spread: float = 0.02) -> np.ndarray:
    """The part upright on the table at a random yaw, near the cameras' look-at point."""
    x, y = np.array(LOOK_AT[:2]) + rng.uniform(-spread, spread, 2)
    return make_pose(rot_z(rng.uniform(-np.pi, np.pi)), [x, y, 0.0])


def track_errors(env, model, cfg: TrackerConfig, n: int, start_m: float, start_deg: float, seed: int,
                 occlude: bool = False, frames: int = 3) -> np.ndarray:
    """(n, 2) final (mm, deg) errors of ``n`` trials, each ``frames`` updates on one frame."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        T = table_pose(rng)
        obs, T_true = show(env, T, T @ env.part.grasp.T_OG if occlude else make_pose(t=[0, 0, 0.5]))
        tr = Tracker(model, tracker_cameras(obs), cfg)
        tr.set_pose(perturb(T_true, start_m, np.deg2rad(start_deg), rng))
        for _ in range(frames):
            res = tr.update(obs.images)
        assert res.status == "ok"
        dt, dr = pose_error(res.T_BO, T_true)
        out.append((dt * 1e3, np.rad2deg(dr)))
    return np.array(out)


def test_view_model_of_a_box():
    box = trimesh.creation.box(extents=(0.04, 0.02, 0.01))
    m = build_view_model(box.vertices, box.faces, ViewModelConfig(n_views=50, n_surface=100, n_contour=80))
    s = m.surface[m.surface_valid]
    assert np.all(np.abs(s) <= np.array([0.02, 0.01, 0.005]) + 1e-9)
    # Every surface point lies on a face of the box, with that face's outward normal.
    on_face = np.isclose(np.abs(s), [0.02, 0.01, 0.005], atol=1e-9)
    n = m.surface_normals[m.surface_valid]
    assert np.all(on_face.any(axis=1))
    assert np.allclose(np.abs(n)[on_face.argmax(axis=1)[:, None] == np.arange(3)], 1.0)
    # Surface points face their view; contour normals lie in the view plane, point outwards.
    for k in range(len(m.directions)):
        d = m.directions[k]
        assert np.all(m.surface_normals[k][m.surface_valid[k]] @ d > 0.2)
        cn = m.contour_normals[k][m.contour_valid[k]]
        cp = m.contour[k][m.contour_valid[k]] - m.center
        assert m.contour_valid[k].sum() >= 40
        assert np.allclose(cn @ d, 0.0, atol=1e-9)
        assert np.mean(np.einsum("ij,ij->i", cn, cp) > 0) > 0.9


def test_converges_from_a_perturbed_start(env, model):
    err = track_errors(env, model, TrackerConfig(), n=5, start_m=0.005, start_deg=5.0, seed=0)
    med = np.median(err, axis=0)
    assert med[0] <= 0.5 and med[1] <= 1.0, err
    assert err[:, 0].max() <= 1.0 and err[:, 1].max() <= 2.0, err


def test_depth_term_alone_converges(env, model):
    err = track_errors(env, model, TrackerConfig(use_region=False), n=5, start_m=0.005, start_deg=5.0, seed=0)
    med = np.median(err, axis=0)
    assert med[0] <= 1.0 and med[1] <= 1.5, err


def test_partial_occlusion_by_the_gripper(env, model):
    # The hand at the grasp pose hides about half of the part's pixels in both cameras.
    err = track_errors(env, model, TrackerConfig(), n=5, start_m=0.003, start_deg=3.0, seed=1, occlude=True, frames=4)
    med = np.median(err, axis=0)
    assert med[0] <= 1.0 and med[1] <= 1.5, err
    assert err[:, 0].max() <= 3.0 and err[:, 1].max() <= 5.0, err


def test_global_initialisation_on_the_table(env, model):
    rng = np.random.default_rng(5)
    for _ in range(2):
        obs, T_true = show(env, table_pose(rng, 0.03), make_pose(t=[0, 0, 0.5]))
        tr = Tracker(model, tracker_cameras(obs))
        res = initialise_on_table(tr, obs.images, TableInitConfig())
        assert res.status == "ok"
        dt, dr = pose_error(res.T_BO, T_true)
        assert dt <= 1e-3 and np.rad2deg(dr) <= 2.0, (dt, np.rad2deg(dr))
        # The winner beats the other yaw hypotheses, and tracking goes on from it.
        scores = sorted(s for _, s in res.hypotheses)
        assert res.score == scores[-1] and scores[0] < res.score - 0.1
        assert tr.update(obs.images).status == "ok"


def test_empty_view_is_lost_not_a_crash(env, model):
    obs, T_true = show(env, table_pose(np.random.default_rng(2)), make_pose(t=[0, 0, 0.5]))
    tr = Tracker(model, tracker_cameras(obs))
    tr.set_pose(T_true)
    assert tr.update(obs.images).status == "ok"
    # The part leaves the view: the track is lost and the last estimate is kept.
    empty, _ = show(env, make_pose(t=[-0.5, 0.4, 0.0]), make_pose(t=[0, 0, 0.5]))
    res = tr.update(empty.images)
    assert res.status == "lost" and tr.status == "lost"
    assert np.allclose(res.T_BO, tr.T_BO)
    assert pose_error(res.T_BO, T_true)[0] < 1e-3
    # It stays lost while the view is empty, and finds the part again once it is back.
    assert tr.update(empty.images).status == "lost"
    assert tr.update(obs.images).status == "ok"
    # The global search on the empty table finds nothing (no blob above the plane).
    assert initialise_on_table(Tracker(model, tracker_cameras(empty)), empty.images).status == "not_found"


def test_config_rejects_unknown_keys_and_no_modality():
    with pytest.raises(KeyError, match="depth_sigma"):
        TrackerConfig.from_dict({"depth_sigma": 0.001})
    assert TrackerConfig.from_dict({"depth_gate_m": [0.01, 0.005]}).depth_gate_m == (0.01, 0.005)
    with pytest.raises(ValueError, match="both"):
        TrackerConfig(use_depth=False, use_region=False)
