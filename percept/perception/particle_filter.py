"""Visual-tactile particle filter for a moving hole (DLR seed Sec. 4, Algorithms 1-2, Table 1).

State per sample: ``x = [x, x', y, y', z, z']`` of the hole origin H in the world B
(m, m/s); the hole orientation R_BH is known (the told receptacle pose) and shared.
Each step (:meth:`ParticleFilter.step`):

1. **propagation** (Algorithm 1): constant velocity (eq. 3) with Gaussian noise
   ``Sigma_x`` (Table 1 gives standard deviations per step: 0.1 mm/s on x' and y'), then
   the bridge test: up to ``l_max`` times draw ``p_II ~ N(p_I, Sigma_p,b)``; when p_II is
   invalid (eq. 2) and the midpoint ``p_III`` is not, the sample moves to p_III; if no
   bridge point is found it gets ``N(p_I, Sigma_p,p)``. (The seed's line 9 reads
   "C_III = invalid" in the extracted text; a bridge point is by definition a *valid*
   midpoint between an invalid pair, so we take it as "not invalid".) This pulls samples
   into the narrow passage of the configuration space (the hole). The class question goes to
   :meth:`ContactModel.invalid` (coarse shell, nearest voxel, pruned: the seed's voxmap query).
2. **weights** (Algorithm 2), in logs: tactile ``ln s_d + ln s_F`` (eqs. 4-6) and/or visual
   (eqs. 7-8), per the ``likelihood`` option.
3. **estimate** = weighted mean (before resampling), then **systematic resampling**.

Tactile substitution: the seed compares joint torques ``tau = J^T w`` with ``Sigma_tau =
5 Nm`` per joint. Our end-effector has a wrist force/torque sensor instead, so we compare
the *contact wrench on the peg in frame O* (force N, torque about O's origin Nm; the sensor
reading with the held peg's weight removed, :func:`contact_wrench_in_peg`) with the
virtual wrench of :class:`~percept.perception.contact_model.ContactModel`, with standard
deviations ``sigma_force`` (5 N, the seed's per-joint figure read as newtons) and
``sigma_torque`` (0.5 Nm: 5 N at the peg's 0.1 m lever).

Visual: the blob centre (u, v) against the pinhole projection of each sample, Gaussian
with ``sigma_v`` = 10 px and no normalisation, so that occluded samples (projection within
``occlusion_px`` of the projected peg tip D = O) get likelihood 1 and vision cannot lower
them. No detection (a lost blob) skips the visual term and is reported in the step.

Options beyond the seed (``FilterParams``; off by default, on in ``dlr_pf``): ``feature_H``
(the point the detector actually measures, the far wall, instead of H), ``clear_blob`` (a
blob away from the peg is not explained away by the occlusion rule), ``max_speed`` (a bound on
the sample velocities), ``reinit_px`` (sensor resetting from a blob no sample explains),
``miss_likelihood``, ``clip_z_band`` and ``min_ess`` (likelihood tempering).
"""
from __future__ import annotations

import time

import numpy as np

from percept.perception.contact_model import INVALID, ContactModel
# the sensors (re-exported: callers import them from here)
from percept.perception.pf_sensors import (  # noqa: F401
    FT_SITE_E,
    GRAVITY_B,
    PinholeCamera,
    contact_wrench_in_peg,
    friction_cone_residual,
)
# the settings and the step report (re-exported: callers import them from here)
from percept.perception.particle_filter_config import (  # noqa: F401
    LIKELIHOODS,
    TOUCH_MIN_FORCE_N,
    FilterParams,
    StepReport,
)
from percept.strict import ConfigError


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(N,) indices drawn by systematic resampling of normalised ``weights`` (N,): one
    uniform offset, N evenly spaced pointers; sample i is copied ~N w_i times (unbiased)."""
    w = np.asarray(weights, float)
    n = len(w)
    cdf = np.cumsum(w)
    cdf[-1] = 1.0
    u = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(cdf, u, side="right"), n - 1)


def effective_size(w: np.ndarray) -> float:
    """Effective sample size 1 / sum(w^2) of normalised weights ``w`` (N,)."""
    return float(1.0 / np.sum(w ** 2))


def tempered_weights(log_w: np.ndarray, min_ess: float, iters: int = 30) -> tuple[np.ndarray, float]:
    """(normalised weights (N,), beta): ``normalise(beta * log_w)`` with beta = 1 when that
    keeps an effective sample size of at least ``min_ess`` samples, else the largest beta in
    (0, 1) that does, by bisection (the size grows as beta falls: at beta -> 0 every sample
    with a finite log weight counts equally). Samples at -inf stay at zero weight."""
    w = normalise_log_weights(log_w)
    if effective_size(w) >= min_ess:
        return w, 1.0
    finite = np.isfinite(log_w)
    if finite.sum() <= min_ess:  # not even equal weights over the finite ones reach it
        lo = 0.0
    else:
        lo, hi = 0.0, 1.0
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            if effective_size(normalise_log_weights(mid * log_w)) >= min_ess:
                lo = mid
            else:
                hi = mid
    beta = max(lo, 1e-12)  # > 0, so -inf log weights stay -inf
    return normalise_log_weights(beta * log_w), beta


def normalise_log_weights(log_w: np.ndarray) -> np.ndarray:
    """Normalised weights (N,) from log weights; all -inf gives uniform weights."""
    m = np.max(log_w)
    if not np.isfinite(m):
        return np.full(len(log_w), 1.0 / len(log_w))
    w = np.exp(log_w - m)
    return w / w.sum()


class ParticleFilter:
    """Samples (N, 6) ``[x, x', y, y', z, z']`` of the hole origin in B with log weights.

    model: the virtual contact model (receptacle in H, peg in O). camera: the fixed camera
    (needed for the visual likelihood and the initialisation). R_BH: (3, 3) known hole
    orientation (identity if None). seed: the filter's own random stream.
    """

    def __init__(self, model: ContactModel, camera: PinholeCamera | None, params: FilterParams | None = None,
                 R_BH: np.ndarray | None = None, seed: int = 0):
        self.model = model
        self.camera = camera
        self.params = params or FilterParams()
        if self.params.uses_visual and camera is None:
            raise ConfigError(f"likelihood {self.params.likelihood!r} needs a camera")
        self.R_BH = np.eye(3) if R_BH is None else np.asarray(R_BH, float)
        self.rng = np.random.default_rng(seed)
        self.x: np.ndarray | None = None
        self.log_w: np.ndarray | None = None
        self.weights: np.ndarray | None = None
        self.t: float | None = None
        self.lost_blobs = 0
        self.z_band: tuple[float, float] | None = None

    @classmethod
    def for_part(cls, part, camera: PinholeCamera | None, params: FilterParams | None = None,
                 R_BH: np.ndarray | None = None, seed: int = 0) -> "ParticleFilter":
        """A filter with the contact model of ``part`` (a PartPair) at ``params``' stiffness/d_t."""
        params = params or FilterParams()
        return cls(ContactModel.from_part(part, stiffness=params.stiffness, d_t=params.d_t), camera, params,
                   R_BH, seed)

    # ----------------------------------------------------------------- state
    @property
    def positions(self) -> np.ndarray:
        """(N, 3) sample positions, m (a view)."""
        return self.x[:, 0::2]

    def initialise_from_detection(self, uv: np.ndarray, z_centre: float, t: float = 0.0) -> None:
        """Samples along the camera ray through the first detection ``uv`` (2,) px (each with
        the detector's ``sigma_v`` pixel noise), z uniform in ``z_centre`` +- init_z_band / 2
        (m, world), velocity zero (the seed assumes the hole still at start)."""
        if self.camera is None:
            raise ConfigError("initialisation from a detection needs a camera")
        p = self.params
        n = p.n_samples
        self.initialise(self._along_ray(uv, z_centre, n), t)
        self.z_band = (z_centre - p.init_z_band / 2, z_centre + p.init_z_band / 2)

    @property
    def feature_offset(self) -> np.ndarray:
        """(3,) the detector's feature point relative to H, in B (m): R_BH feature_H."""
        return self.R_BH @ np.asarray(self.params.feature_H, float)

    def _along_ray(self, uv: np.ndarray, z_centre: float, n: int) -> np.ndarray:
        """(n, 3) hole positions whose feature point lies on the camera rays through ``uv``
        (+ sigma_v pixel noise), H's z uniform in z_centre +- init_z_band / 2."""
        p = self.params
        uvs = np.asarray(uv, float)[None] + self.rng.normal(0, p.sigma_v_px, (n, 2))
        o, d = self.camera.ray(uvs)
        f = self.feature_offset
        z = z_centre + f[2] + self.rng.uniform(-p.init_z_band / 2, p.init_z_band / 2, n)
        if np.any(np.abs(d[:, 2]) < 1e-9):
            raise ValueError("camera rays parallel to the z band: cannot initialise")
        s = (z - o[2]) / d[:, 2]
        return o[None] + s[:, None] * d - f[None]

    def initialise(self, positions: np.ndarray, t: float = 0.0) -> None:
        """Start from given sample positions (N, 3) m, zero velocity, equal weights."""
        P = np.asarray(positions, float)
        self.x = np.zeros((len(P), 6))
        self.x[:, 0::2] = P
        self.log_w = np.zeros(len(P))
        self.t = float(t)

    # ----------------------------------------------------------------- steps
    def propagate(self, dt: float, T_BO: np.ndarray) -> int:
        """Algorithm 1 for all samples at once; returns how many moved to a bridge point."""
        p = self.params
        n = len(self.x)
        # eq. 3: positions advance by velocity * dt; Gaussian noise on every component
        self.x[:, 0::2] += self.x[:, 1::2] * dt
        self.x += self.rng.normal(0, 1, self.x.shape) * np.asarray(p.sigma_x)
        if p.max_speed is not None:
            v = self.x[:, [1, 3]]
            speed = np.linalg.norm(v, axis=1)
            self.x[:, [1, 3]] = v * np.minimum(1.0, p.max_speed / np.maximum(speed, 1e-12))[:, None]
        p_I = self.x[:, 0::2].copy()
        out = p_I + self.rng.normal(0, 1, (n, 3)) * np.asarray(p.sigma_pp)
        active = np.arange(n)
        n_bridge = 0
        for _ in range(p.l_max):
            if len(active) == 0:
                break
            p_II = p_I[active] + self.rng.normal(0, 1, (len(active), 3)) * np.asarray(p.sigma_pb)
            inv = self.model.invalid(T_BO, p_II, self.R_BH)
            if not inv.any():
                continue
            cand = active[inv]
            p_III = 0.5 * (p_I[cand] + p_II[inv])
            ok = ~self.model.invalid(T_BO, p_III, self.R_BH)
            out[cand[ok]] = p_III[ok]
            n_bridge += int(ok.sum())
            active = np.setdiff1d(active, cand[ok], assume_unique=True)
        self.x[:, 0::2] = out
        if p.clip_z_band and self.z_band is not None:
            self.x[:, 4] = np.clip(self.x[:, 4], *self.z_band)
        return n_bridge

    def tactile_log_likelihood(self, T_BO: np.ndarray, wrench_O: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(ln s_d + ln s_F (N,), classes (N,)): eq. 4 (penetration beyond d_t is penalised
        with sigma_d) and eq. 5 on the peg-frame wrench (skipped when ``wrench_O`` is None)."""
        p = self.params
        res = self.model.evaluate(T_BO, self.positions, self.R_BH, wrench=wrench_O is not None, prune=True)
        excess = np.maximum(res.distance - self.model.d_t, 0.0)
        ll = -0.5 * (excess / p.sigma_d) ** 2
        if wrench_O is not None:
            w = np.asarray(wrench_O, float)
            sig = np.array([p.sigma_force] * 3 + [p.sigma_torque] * 3)
            if p.friction_mu is None:
                ll = ll - 0.5 * np.sum(((w[None] - res.wrench) / sig) ** 2, axis=1)
            else:
                r_f, r_n, r_t = friction_cone_residual(res.wrench, res.centroid, w, p.friction_mu)
                ll = ll - 0.5 * (np.sum(r_f ** 2, axis=1) / p.sigma_force ** 2 + r_n ** 2 / p.sigma_normal ** 2
                                 + np.sum(r_t ** 2, axis=1) / p.sigma_torque ** 2)
        return ll, res.cls

    def visual_log_likelihood(self, uv: np.ndarray, T_BO: np.ndarray) -> tuple[np.ndarray, int]:
        """(eq. 8 in logs without normalisation (N,), number of occluded samples): samples
        projecting within ``occlusion_px`` of the projected peg tip get 0 (likelihood 1)."""
        p = self.params
        proj = self.camera.project(self.positions + self.feature_offset[None])
        ll = -0.5 * np.sum(((proj - np.asarray(uv, float)[None]) / p.sigma_v_px) ** 2, axis=1)
        if p.clear_blob and self.blob_clear(uv, T_BO):
            return np.where(np.isfinite(ll), ll, -np.inf), 0
        peg = self.camera.project(np.asarray(T_BO, float)[:3, 3][None])[0]
        occluded = np.linalg.norm(proj - peg[None], axis=1) < p.occlusion_px
        ll = np.where(np.isfinite(ll), ll, -np.inf)
        ll[occluded] = 0.0
        return ll, int(occluded.sum())

    def blob_clear(self, uv: np.ndarray, T_BO: np.ndarray) -> bool:
        """The detection ``uv`` (2,) px lies farther than occlusion_px from the projected peg tip."""
        peg = self.camera.project(np.asarray(T_BO, float)[:3, 3][None])[0]
        return bool(np.linalg.norm(np.asarray(uv, float) - peg) >= self.params.occlusion_px)

    def visible(self, T_BO: np.ndarray) -> np.ndarray:
        """(N,) bool: samples the camera would see (projection inside the image and at least
        ``occlusion_px`` from the projected peg tip)."""
        proj = self.camera.project(self.positions + self.feature_offset[None])
        peg = self.camera.project(np.asarray(T_BO, float)[:3, 3][None])[0]
        K = self.camera.K
        inside = np.isfinite(proj).all(axis=1) & (proj[:, 0] >= 0) & (proj[:, 0] < K.width) \
            & (proj[:, 1] >= 0) & (proj[:, 1] < K.height)
        return inside & ~(np.linalg.norm(proj - peg[None], axis=1) < self.params.occlusion_px)

    def step(self, t: float, T_BO: np.ndarray, wrench_O: np.ndarray | None = None,
             uv: np.ndarray | None = None) -> StepReport:
        """One propagate-weight-resample cycle at time ``t`` (s) for the measured peg pose
        T_BO (4, 4), the measured contact wrench on the peg in O (6,) (None: none) and the
        blob centre uv (2,) px (None: no detection)."""
        if self.x is None:
            raise RuntimeError("ParticleFilter.step before initialisation")
        t0 = time.perf_counter()
        p = self.params
        dt = max(float(t) - self.t, 0.0)
        self.t = float(t)
        reinit = uv is not None and p.uses_visual and p.reinit_px is not None and self.z_band is not None \
            and self.blob_clear(uv, T_BO) and self._far_from_all(uv, p.reinit_px)
        if reinit:  # sensor resetting: keep the velocity estimate, redraw the positions
            v = self.x[:, 1::2].mean(axis=0)  # the samples are equally weighted after resampling
            self.x[:, 0::2] = self._along_ray(uv, 0.5 * sum(self.z_band), len(self.x))
            self.x[:, 1::2] = v[None]
        n_bridge = self.propagate(dt, T_BO)
        log_w = np.zeros(len(self.x))
        n_invalid, n_occ = 0, 0
        tactile_used = p.uses_tactile
        if tactile_used:
            ll, cls = self.tactile_log_likelihood(T_BO, wrench_O)
            log_w += ll
            n_invalid = int(np.sum(cls == INVALID))
        visual_used = p.uses_visual and uv is not None
        blob_lost = p.uses_visual and uv is None
        if blob_lost:
            self.lost_blobs += 1
            if p.miss_likelihood < 1 and self.camera is not None:
                log_w += np.where(self.visible(T_BO), np.log(p.miss_likelihood), 0.0)
        if visual_used:
            ll, n_occ = self.visual_log_likelihood(uv, T_BO)
            log_w += ll
        # Bootstrap filter: resampled every step, so the prior weights are uniform.
        w, beta = (normalise_log_weights(log_w), 1.0) if p.min_ess is None \
            else tempered_weights(log_w, p.min_ess * len(log_w))
        P = self.x
        mean = w @ P
        var = w @ (P - mean) ** 2
        est = mean[0::2].copy()
        rigid = est.copy()
        if tactile_used and wrench_O is not None:
            f_B = np.asarray(T_BO, float)[:3, :3] @ np.asarray(wrench_O, float)[:3]
            f = np.linalg.norm(f_B)
            axial = f >= TOUCH_MIN_FORCE_N and f_B @ self.R_BH[:, 2] >= 0.5 * f  # within 60 deg of the axis
            touch = self.model.touching(T_BO, est, self.R_BH) if axial else None
            rigid = est - f_B / self.model.stiffness if touch is None else touch
        self.weights = w  # before resampling, for plots of the sample distribution
        idx = systematic_resample(w, self.rng)
        self.x = self.x[idx].copy()
        self.log_w = np.zeros(len(self.x))
        return StepReport(t=self.t, estimate=est, estimate_rigid=rigid, velocity=mean[1::2].copy(),
                          spread=np.sqrt(var[0::2]), n_eff=effective_size(w), beta=beta,
                          visual_used=visual_used, tactile_used=tactile_used, blob_lost=blob_lost,
                          n_occluded=n_occ, n_bridge=n_bridge, n_invalid=n_invalid,
                          ms=(time.perf_counter() - t0) * 1e3, reinitialised=bool(reinit))

    def _far_from_all(self, uv: np.ndarray, radius_px: float) -> bool:
        """No sample's feature point projects within ``radius_px`` of ``uv``."""
        proj = self.camera.project(self.positions + self.feature_offset[None])
        d = np.linalg.norm(proj - np.asarray(uv, float)[None], axis=1)
        return bool(np.all(~(d < radius_px)))
