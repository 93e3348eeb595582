"""DLR visual-tactile particle filter (percept/perception/particle_filter.py) on synthetic
measurements: wrenches from the contact model at the true hole, blob centres from the
true hole's projection, both with noise."""
import numpy as np
import pytest

from percept.geometry.camera import Intrinsics
from percept.perception.blob import BlobDetector, BlobParams
from percept.perception.contact_model import INVALID, ContactModel
from percept.perception.particle_filter import (
    FilterParams,
    ParticleFilter,
    PinholeCamera,
    contact_wrench_in_peg,
    effective_size,
    normalise_log_weights,
    systematic_resample,
    tempered_weights,
)
from percept.sim.parts import dlr
from percept.strict import ConfigError

HOLE0 = np.array([0.52, 0.03, 0.0])


@pytest.fixture(scope="module")
def pf_part():
    return dlr.round_peg_round_hole()


@pytest.fixture(scope="module")
def pf_camera():
    """A fixed camera 1 m above the table looking straight down (the seed's 1620 x 1220)."""
    T_BC = np.eye(4)
    T_BC[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T_BC[:3, 3] = [0.5, 0.0, 1.0]
    return PinholeCamera(Intrinsics.from_fovy(40, 1620, 1220), T_BC)


def _peg(tip):
    T = np.eye(4)
    T[:3, 3] = tip
    return T


def test_systematic_resampling_is_normalised_and_unbiased():
    rng = np.random.default_rng(0)
    w = normalise_log_weights(np.log(rng.random(50)) * 3)
    assert w.sum() == pytest.approx(1.0) and np.all(w >= 0)
    counts = np.zeros(50)
    for _ in range(2000):
        idx = systematic_resample(w, rng)
        c = np.bincount(idx, minlength=50)
        # systematic: each sample is copied floor(N w) or ceil(N w) times
        assert np.all(c >= np.floor(50 * w) - 1e-9) and np.all(c <= np.ceil(50 * w) + 1e-9)
        counts += c
    assert np.allclose(counts / 2000, 50 * w, atol=0.05)
    # all -inf (every sample impossible) falls back to uniform instead of NaN
    assert np.allclose(normalise_log_weights(np.full(4, -np.inf)), 0.25)


def test_tempered_weights_keep_the_effective_size_and_the_order():
    rng = np.random.default_rng(1)
    log_w = -0.5 * ((rng.normal(0, 1, 320) - 1.5) / 0.05) ** 2  # a measurement far sharper than the spread
    assert effective_size(normalise_log_weights(log_w)) < 8
    w, beta = tempered_weights(log_w, 32.0)
    assert 0 < beta < 1 and effective_size(w) == pytest.approx(32.0, rel=1e-3) and w.sum() == pytest.approx(1.0)
    assert np.array_equal(np.argsort(w, kind="stable"), np.argsort(log_w, kind="stable"))  # same ranking, milder
    assert np.allclose(w, normalise_log_weights(beta * log_w))
    # a step that already keeps enough samples is not touched
    mild = -0.5 * rng.normal(0, 0.5, 320) ** 2
    w2, b2 = tempered_weights(mild, 32.0)
    assert b2 == 1.0 and np.array_equal(w2, normalise_log_weights(mild))
    # impossible samples stay impossible, however far the tempering goes
    hard = np.r_[0.0, -1.0, np.full(318, -np.inf)]
    w3, b3 = tempered_weights(hard, 32.0)
    assert np.all(w3[2:] == 0) and w3[:2].sum() == pytest.approx(1.0) and b3 < 1e-6


def test_min_ess_tempers_a_filter_step(pf_part, pf_camera):
    """With min_ess the step keeps at least that share of the samples effective (beta < 1 is
    reported); without it the same step collapses onto a few samples."""
    hole = HOLE0
    uv = pf_camera.project(hole[None])[0]
    out = {}
    for m in (None, 0.2):
        pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(min_ess=m, sigma_force=0.5), seed=2)
        pf.initialise_from_detection(uv + 40.0, 0.0)  # 40 px off: the samples spread around the wrong place
        tip = hole + [0.0, 0.0, -0.002]  # 2 mm into the hole: a contact only samples near the truth explain
        w = np.zeros(6)
        out[m] = pf.step(0.2, _peg(tip), w, uv)
    assert out[None].n_eff < 0.2 * 320 and out[None].beta == 1.0
    assert out[0.2].n_eff == pytest.approx(0.2 * 320, rel=1e-3) and out[0.2].beta < 1.0
    with pytest.raises(ConfigError, match="min_ess"):
        FilterParams(min_ess=0.0)


def test_bridge_test_draws_samples_into_the_narrow_passage(pf_part):
    """Peg 20 mm into the (true) hole; samples spread +-6 mm around it. The hole's valid
    set is a passage of about +-2 mm (d_t) laterally: the bridge test moves samples into it."""
    rng = np.random.default_rng(1)
    start = HOLE0 + rng.uniform(-6e-3, 6e-3, (320, 3))
    T = _peg(HOLE0 + [0.0, 0.0, -0.02])
    fractions = {}
    for l_max in (0, 5):
        pf = ParticleFilter.for_part(pf_part, None, FilterParams(likelihood="tactile", l_max=l_max), seed=2)
        pf.initialise(start)
        n_bridge = pf.propagate(0.0, T)
        cls = pf.model.evaluate(T, pf.positions).cls
        fractions[l_max] = np.mean(cls != INVALID)
        if l_max:
            assert n_bridge > 40
    assert fractions[0] < 0.3  # jitter alone leaves most samples where they were
    assert fractions[5] > 2 * fractions[0]


def _run(pf, cam, rng, steps, hole_at, tip_at, dt=0.2, drop_blob=lambda k: False):
    reports = []
    for k in range(1, steps + 1):
        t = k * dt
        hole, tip = hole_at(t), tip_at(k, hole_at(t))
        T = _peg(tip)
        w = pf.model.evaluate(T, hole[None]).wrench[0] + rng.normal(0, [0.5] * 3 + [0.02] * 3)
        uv = cam.project(hole[None])[0] + rng.normal(0, 2.0, 2)
        if np.linalg.norm(uv - cam.project(tip[None])[0]) < 100 or drop_blob(k):
            uv = None  # the peg hides the hole / the detector lost it
        reports.append((hole, pf.step(t, T, w, uv)))
    return reports


def test_filter_converges_on_a_static_hole(pf_part, pf_camera):
    rng = np.random.default_rng(3)
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(), seed=4)
    pf.initialise_from_detection(pf_camera.project(HOLE0[None])[0] + rng.normal(0, 2.0, 2), 0.0)
    depth = pf_part.insertion_depth

    def tip(k, hole):  # off to the side for 5 steps, then straight down into the hole, then press
        if k <= 5:
            return hole + [0.15, 0.0, 0.1]
        return hole + [0.0, 0.0, max(0.006 - 0.003 * (k - 5), -depth - 0.4e-3)]

    reports = _run(pf, pf_camera, rng, 34, lambda t: HOLE0, tip)
    first = reports[0][1]
    hole, last = reports[-1]
    err = np.abs(last.estimate - hole)
    assert np.all(err[:2] < 0.5e-3), err
    assert err[2] < 1.5e-3, err
    assert np.all(last.spread < 1.5e-3)
    assert np.all(last.spread < 0.3 * first.spread)  # it narrowed from the camera ray's spread
    assert all(r.tactile_used for _, r in reports)


def test_filter_tracks_a_hole_moving_at_2_mm_per_s(pf_part, pf_camera):
    rng = np.random.default_rng(5)
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(), seed=6)
    pf.initialise_from_detection(pf_camera.project(HOLE0[None])[0], 0.0)
    v = np.array([2e-3, -1e-3, 0.0]) / np.sqrt(1.25) * 1.0  # 2 mm/s along a line in the table plane
    v = v / np.linalg.norm(v) * 2e-3
    reports = _run(pf, pf_camera, rng, 100, lambda t: HOLE0 + v * t, lambda k, h: h + [0.2, 0.0, 0.15])
    hole, last = reports[-1]
    assert np.linalg.norm(hole - HOLE0) > 0.035  # it really moved 40 mm
    assert np.linalg.norm((last.estimate - hole)[:2]) < 2.5e-3
    assert np.linalg.norm(last.velocity[:2] - v[:2]) < 1e-3


def test_lost_blob_keeps_the_filter_running_and_is_reported(pf_part, pf_camera):
    rng = np.random.default_rng(7)
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(), seed=8)
    pf.initialise_from_detection(pf_camera.project(HOLE0[None])[0], 0.0)
    reports = _run(pf, pf_camera, rng, 12, lambda t: HOLE0, lambda k, h: h + [0.2, 0.0, 0.15],
                   drop_blob=lambda k: 4 <= k <= 8)
    lost = [r.blob_lost for _, r in reports]
    assert lost == [4 <= k <= 8 for k in range(1, 13)]
    assert not any(r.visual_used for _, r in reports[3:8])
    assert pf.lost_blobs == 5
    assert all(np.all(np.isfinite(r.estimate)) for _, r in reports)
    assert np.linalg.norm(reports[-1][1].estimate[:2] - HOLE0[:2]) < 5e-3


def test_likelihood_option(pf_part, pf_camera):
    from percept.strict import from_dict

    with pytest.raises(ConfigError, match="likelihood"):
        FilterParams(likelihood="haptic")
    with pytest.raises(ConfigError, match="likelyhood"):
        from_dict(FilterParams, {"likelyhood": "visual"})
    assert from_dict(FilterParams, {"likelihood": "visual", "l_max": 3}).l_max == 3
    with pytest.raises(ConfigError, match="camera"):
        ParticleFilter.for_part(pf_part, None, FilterParams(likelihood="visual"))
    pf = ParticleFilter.for_part(pf_part, None, FilterParams(likelihood="tactile", n_samples=50))
    pf.initialise(np.tile(HOLE0, (50, 1)))
    r = pf.step(0.2, _peg(HOLE0 + [0, 0, 0.05]), np.zeros(6), uv=np.array([10.0, 10.0]))
    assert r.tactile_used and not r.visual_used and not r.blob_lost
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(likelihood="visual", n_samples=50))
    pf.initialise(np.tile(HOLE0, (50, 1)))
    r = pf.step(0.2, _peg(HOLE0 + [0, 0, 0.05]), np.zeros(6), uv=None)
    assert not r.tactile_used and r.blob_lost and r.n_invalid == 0


def test_camera_from_calib_needs_a_world_camera(pf_camera):
    from percept.sim.observation import CameraCalib

    cam = PinholeCamera.from_calib(CameraCalib(pf_camera.K, "world", T_BC=pf_camera.T_BC))
    assert np.allclose(cam.project(HOLE0[None]), pf_camera.project(HOLE0[None]))
    o, d = cam.ray(cam.project(HOLE0[None]))
    assert np.allclose(np.cross(HOLE0 - o, d[0]), 0.0, atol=1e-9)  # the ray passes through the point
    with pytest.raises(ConfigError, match="world"):
        PinholeCamera.from_calib(CameraCalib(pf_camera.K, "hand", T_EC=np.eye(4)))


def test_contact_wrench_in_peg_undoes_weight_and_sensor_frame():
    rng = np.random.default_rng(9)
    from percept.geometry.se3 import se3_exp

    T_BE = se3_exp(np.array([0.5, 0.1, 0.3, 0.2, -0.15, 0.4]))
    T_EO = se3_exp(np.array([0.0, 0.0, -0.08, 0.05, 0.0, 0.1]))
    mass, com_O = 0.3, np.array([0.0, 0.0, 0.05])
    T_BO = T_BE @ T_EO
    site_B = T_BE[:3, :3] @ np.array([0.0, 0.0, 0.06]) + T_BE[:3, 3]
    com_B = T_BO[:3, :3] @ com_O + T_BO[:3, 3]
    g = mass * np.array([0.0, 0.0, -9.81])
    F_B = rng.normal(0, 10, 3)  # contact force on the peg, applied at its tip O
    R_EB = T_BE[:3, :3].T
    load_E = R_EB @ (F_B + g)
    moment_E = R_EB @ (np.cross(T_BO[:3, 3] - site_B, F_B) + np.cross(com_B - site_B, g))
    reading = -np.concatenate([load_E, moment_E])  # what the wrist sensor reports
    w = contact_wrench_in_peg(reading, T_BE, T_EO, mass, com_O)
    assert np.allclose(w[:3], T_BO[:3, :3].T @ F_B, atol=1e-9)
    assert np.allclose(w[3:], 0.0, atol=1e-9)  # applied at O: no torque about O
    free = -np.concatenate([R_EB @ g, R_EB @ np.cross(com_B - site_B, g)])
    assert np.allclose(contact_wrench_in_peg(free, T_BE, T_EO, mass, com_O), 0.0, atol=1e-9)


def test_blob_detector_finds_a_dark_disc_and_reports_none_without_one():
    import cv2

    img = np.full((480, 640, 3), 200, np.uint8)
    cv2.circle(img, (400, 150), 40, (20, 20, 20), -1)
    uv = BlobDetector(BlobParams(method="simple")).detect(img)  # the grey-image method
    assert uv is not None and np.allclose(uv, (400.5, 150.5), atol=1.0)
    assert BlobDetector(BlobParams(method="simple")).detect(np.full((480, 640, 3), 200, np.uint8)) is None


def test_sim_wrist_reading_and_virtual_wrench_agree_on_a_top_contact():
    """End to end with the world: the peg held 30 mm off the hole axis pressed with 10 N
    on the block's top face. The wrist reading turned into the peg-frame contact wrench is
    +z in O, like the virtual wrench of a slightly deeper peg (the model needs virtual
    penetration to produce force; the simulated contact has almost none)."""
    from percept.geometry.se3 import inv_pose
    from percept.sim.env import Command, EnvConfig, InsertionEnv
    from percept.sim.scene import SceneConfig

    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="round_peg_round_hole", cameras=[])))
    try:
        obs = env.reset(0)
        part = env.part
        T_EO = inv_pose(part.grasp.T_OG)  # the nominal grasp: what a controller knows
        com_O = part.obj.visuals[0].mesh.center_mass
        free = contact_wrench_in_peg(obs.wrench, obs.T_BE, T_EO, part.obj.mass, com_O)
        assert np.all(np.abs(free[:3]) < 0.05) and np.all(np.abs(free[3:]) < 0.01)
        T = obs.T_BE.copy()
        T[0, 3] += 0.03
        for _ in range(10):
            obs = env.step(Command(T.copy(), 0.0))
        gap = (inv_pose(env.info().T_BH) @ env.info().T_BO)[2, 3]
        target = T[2, 3] - gap - 10.0 / env.cfg.scene.impedance.K_t[2]
        while T[2, 3] > target + 1e-9:
            T[2, 3] = max(T[2, 3] - 0.0005, target)
            obs = env.step(Command(T.copy(), 0.0))
        for _ in range(10):
            obs = env.step(Command(T.copy(), 0.0))
        info = env.info()
        w = contact_wrench_in_peg(obs.wrench, obs.T_BE, T_EO, part.obj.mass, com_O)
        assert w[2] == pytest.approx(info.object_contact_force, rel=0.05) and w[2] > 5.0
        assert np.linalg.norm(w[:2]) < 0.05 * w[2]
        model = ContactModel.from_part(part)
        T_BO = obs.T_BE @ T_EO
        T_BO[2, 3] -= 0.5e-3
        virt = model.evaluate(T_BO, info.T_BH[:3, 3][None], info.T_BH[:3, :3]).wrench[0]
        assert virt[2] > 0 and virt[:3] @ w[:3] / np.linalg.norm(virt[:3]) / np.linalg.norm(w[:3]) > 0.99
    finally:
        env.close()


def test_lost_blob_with_a_miss_likelihood_penalises_only_visible_samples(pf_part, pf_camera):
    """miss_likelihood < 1: no detection is evidence against samples the camera would see
    (farther than occlusion_px from the projected peg), none against occluded ones; the
    seed's rule (1) leaves the weights alone."""
    near = HOLE0 + [0.0, 0.0, 0.0]
    far = HOLE0 + [0.25, 0.0, 0.0]  # 250 mm away: about 300 px from the peg in this camera
    peg = _peg(HOLE0 + [0.0, 0.0, 0.3])
    P = np.array([near] * 10 + [far] * 10)
    for miss, expect_far in ((0.2, 0.2), (1.0, 1.0)):
        pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(n_samples=20, likelihood="visual",
                                                                      miss_likelihood=miss, sigma_pp=(0.0, 0.0, 0.0),
                                                                      l_max=0), seed=0)
        pf.initialise(P)
        assert pf.visible(peg).tolist() == [False] * 10 + [True] * 10
        r = pf.step(0.2, peg, None, uv=None)
        w_near, w_far = pf.weights[:10].sum(), pf.weights[10:].sum()
        assert r.blob_lost and w_far / w_near == pytest.approx(expect_far)
    with pytest.raises(ConfigError, match="miss_likelihood"):
        FilterParams(miss_likelihood=0.0)


def test_clip_z_band_keeps_samples_in_the_initial_band(pf_part, pf_camera):
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(n_samples=200, clip_z_band=True,
                                                                  likelihood="visual"), seed=3)
    pf.initialise_from_detection(pf_camera.project(HOLE0[None])[0], 0.0)
    pf.x[:, 5] = 0.05  # a wild z velocity: 10 mm per 0.2 s step
    for k in range(5):
        pf.step(0.2 * (k + 1), _peg(HOLE0 + [0.2, 0.0, 0.15]), None, uv=pf_camera.project(HOLE0[None])[0])
        assert np.all(np.abs(pf.positions[:, 2]) <= 5e-3 + 1e-12)


def _two_clusters(pf_part, pf_camera, **kw):
    """Half the samples under a peg hovering over A, half at B 120 mm away; blob at B."""
    A, B = HOLE0, HOLE0 + [0.12, 0.0, 0.0]
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(n_samples=20, likelihood="visual", l_max=0,
                                                                  sigma_pp=(0.0, 0.0, 0.0), **kw), seed=0)
    pf.initialise(np.array([A] * 10 + [B] * 10))
    return pf, _peg(A + [0.0, 0.0, 0.2]), pf_camera.project(B[None])[0]


def test_clear_blob_is_not_explained_away_by_the_occlusion_rule(pf_part, pf_camera):
    """The seed's rule gives samples under the peg likelihood 1 even when the hole is seen
    elsewhere; with clear_blob a blob away from the peg counts against them."""
    pf, peg, uv = _two_clusters(pf_part, pf_camera)
    pf.step(0.2, peg, None, uv)
    assert pf.weights[:10].sum() == pytest.approx(0.5, abs=0.01)  # seed: no information
    pf, peg, uv = _two_clusters(pf_part, pf_camera, clear_blob=True)
    assert pf.blob_clear(uv, peg)
    pf.step(0.2, peg, None, uv)
    assert pf.weights[:10].sum() < 1e-6
    # a blob next to the projected peg is not clear: the occlusion rule still applies
    assert not pf.blob_clear(pf_camera.project(HOLE0[None])[0], peg)


def test_reinit_draws_the_samples_from_a_blob_none_of_them_explains(pf_part, pf_camera):
    A, B = HOLE0, HOLE0 + [0.12, 0.0, 0.0]
    peg = _peg(A + [0.0, 0.0, 0.2])
    for reinit, expect, tol in ((None, A, 0.03), (50.0, B, 5e-3)):  # without: the tail of the cloud nearest B
        pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(likelihood="visual", clear_blob=True,
                                                                      reinit_px=reinit), seed=1)
        pf.initialise_from_detection(pf_camera.project(A[None])[0], 0.0)
        pf.x[:, 1] = 2e-3  # a velocity estimate the reset keeps
        r = pf.step(0.2, peg, None, pf_camera.project(B[None])[0])
        assert r.reinitialised == (reinit is not None)
        assert np.linalg.norm(r.estimate[:2] - expect[:2]) < tol, (reinit, r.estimate)
    assert np.allclose(pf.x[:, 1].mean(), 2e-3, atol=0.3e-3)


def test_max_speed_bounds_the_sample_velocities(pf_part, pf_camera):
    pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(likelihood="visual", max_speed=0.01), seed=2)
    pf.initialise_from_detection(pf_camera.project(HOLE0[None])[0], 0.0)
    pf.x[:, 1], pf.x[:, 3] = 0.05, -0.02
    pf.step(0.2, _peg(HOLE0 + [0.2, 0.0, 0.15]), None, None)
    assert np.all(np.hypot(pf.x[:, 1], pf.x[:, 3]) <= 0.01 + 1e-12)
    with pytest.raises(ConfigError, match="max_speed"):
        FilterParams(max_speed=0.0)


def test_feature_point_shifts_the_projection_the_blob_is_compared_with(pf_part, pf_camera):
    """A detector that reports a point 30 mm behind and below H: initialising from its blob
    puts the samples at H only when the filter knows that offset."""
    f = np.array([0.0, 0.03, -0.03])
    uv = pf_camera.project((HOLE0 + f)[None])[0]
    errs = {}
    for feature in ((0.0, 0.0, 0.0), tuple(f)):
        pf = ParticleFilter.for_part(pf_part, pf_camera, FilterParams(likelihood="visual", feature_H=feature), seed=3)
        pf.initialise_from_detection(uv, 0.0)
        errs[feature] = np.linalg.norm(pf.positions.mean(axis=0)[:2] - HOLE0[:2])
    assert errs[tuple(f)] < 2e-3 < 0.02 < errs[(0.0, 0.0, 0.0)]



def test_rigid_estimate_removes_the_virtual_penetration_of_the_measured_force(pf_part):
    """StepReport.estimate_rigid: where no shift along the force touches (the peg far above the
    hole) the weighted mean minus R_BO f_O / k (the depth a flat contact pressed with f sits in
    the penalty model); in contact the touching hole; the estimate and the samples stay."""
    hole = HOLE0 + [0.0, 0.0, 0.07]
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # peg turned 90 deg about z
    T_BO = np.eye(4)
    T_BO[:3, :3] = R
    T_BO[:3, 3] = hole + [0.0, 0.0, 0.05]
    f_O = np.array([2.0, 0.0, 20.0, 0.0, 0.0, 0.0])
    pf = ParticleFilter.for_part(pf_part, None, FilterParams(n_samples=8, likelihood="tactile", l_max=0,
                                                             sigma_pp=(0.0, 0.0, 0.0)), seed=0)
    pf.initialise(np.array([hole] * 8))
    rep = pf.step(0.2, T_BO, f_O)
    assert np.allclose(pf.positions, hole) and np.allclose(rep.estimate, hole)
    assert np.allclose(rep.estimate_rigid, hole - R @ f_O[:3] / 25000.0)  # 0.8 mm down, 0.08 mm along -y
    rep = pf.step(0.4, T_BO, None)  # no wrench: nothing to remove
    assert np.allclose(rep.estimate_rigid, rep.estimate)
    # seated and pressed on the floor with the samples 1 mm too high and 0.2 mm aside (wall
    # points penetrate too): moved back until the peg's floor-side points touch, the true floor
    # within 0.05 mm (f / k leaves 0.5 mm: the wall points dilute the penalty force)
    T_seat = T_BO.copy()
    T_seat[:3, 3] = hole + np.asarray(pf_part.T_HO_seated, float)[:3, 3]
    high = hole + [2e-4, 0.0, 1e-3]
    pf.initialise(np.array([high] * 8))
    f_seat = pf.model.evaluate(T_seat, high[None]).wrench[0]
    rep = pf.step(0.6, T_seat, f_seat)
    assert abs(rep.estimate[2] - high[2]) < 1e-9 and abs(rep.estimate_rigid[2] - hole[2]) < 0.05e-3
    assert (high - T_seat[:3, :3] @ f_seat[:3] / 25000.0)[2] - hole[2] > 0.4e-3


def test_friction_cone_residual_explains_friction_and_nothing_more():
    from percept.perception.particle_filter import friction_cone_residual

    wv = np.array([[0.0, 0.0, 10.0, 0.0, 0.0, 0.0], [0.0] * 6])  # pressed along +z; apart
    c = np.array([[0.04, 0.0, 0.0], [0.0, 0.0, 0.0]])
    # 14 N along the normal and 3 N of friction (inside the 0.3 cone): only the magnitude error
    r_f, r_n, r_t = friction_cone_residual(wv, c, np.array([3.0, 0.0, 14.0, 0.0, 0.0, 0.0]), 0.3)
    assert np.allclose(r_f[0], 0) and r_n[0] == pytest.approx(4.0)
    # the friction force at the centroid (0.04, 0, 0) adds c x t_e = (0, 0, 0) for t_e along x; along y it twists
    r_f, r_n, r_t = friction_cone_residual(wv, c, np.array([0.0, 3.0, 10.0, 0.0, 0.0, 0.12]), 0.3)
    assert np.allclose(r_f[0], 0) and np.allclose(r_t[0], 0)  # tau = 0.04 x 3 about z: predicted
    # beyond the cone: the excess stays
    r_f, _, _ = friction_cone_residual(wv, c, np.array([5.0, 0.0, 10.0, 0.0, 0.0, 0.0]), 0.3)
    assert r_f[0] == pytest.approx([2.0, 0.0, 0.0])
    # a pull (negative normal force) is no contact force at all: all of it is residual
    r_f, r_n, _ = friction_cone_residual(wv, c, np.array([0.0, 0.0, -4.0, 0.0, 0.0, 0.0]), 0.3)
    assert r_f[0] == pytest.approx([0.0, 0.0, -4.0]) and r_n[0] == pytest.approx(-10.0)
    # a sample out of contact explains nothing, and with mu = 0 only the normal part is explained
    r_f, r_n, r_t = friction_cone_residual(wv, c, np.array([5.0, 0.0, 10.0, 1.0, 0.0, 0.0]), 0.0)
    assert r_f[1] == pytest.approx([5.0, 0.0, 10.0]) and r_n[1] == 0 and r_t[1] == pytest.approx([1.0, 0.0, 0.0])
    assert r_f[0] == pytest.approx([5.0, 0.0, 0.0])
