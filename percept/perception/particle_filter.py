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
``miss_likelihood`` and ``clip_z_band``.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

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
from percept.strict import ConfigError

LIKELIHOODS = ("visual_tactile", "tactile", "visual")

@dataclass
class FilterParams:
    """Filter settings (SI). Defaults are the seed's Table 1 where it gives one.

    n_samples: 320. sigma_x: (6,) per-step std of the CV noise on [x, x', y, y', z, z']
    (m, m/s). sigma_pb / sigma_pp: (3,) std of the bridge-test neighbourhood (6/6/3 mm)
    and of the fallback jitter (0.1 mm). l_max: bridge-test tries (5). sigma_v_px: blob
    noise (10 px). occlusion_px: occlusion radius around the projected peg (100 px).
    sigma_d: penetration softness of eq. 4 (0.5 mm). sigma_force / sigma_torque: wrench
    noise (see module docstring). init_z_band: width of the uniform z band of the
    initialisation (10 mm). likelihood: "visual_tactile" | "tactile" | "visual".
    miss_likelihood: in (0, 1], the likelihood of "no detection" for a sample the camera would
    see (in the image, farther than occlusion_px from the projected peg): the detector misses a
    visible hole with this probability, so a lost blob is evidence against such samples (1 =
    no information, the seed's rule; occluded samples always get 1).
    clip_z_band: keep every sample's z inside the initial band (z_centre +- init_z_band / 2):
    the hole moves in the table plane, and without it the bridge test's 3 mm z steps let the
    z estimate drift (15 mm seen with a round peg jammed in the square hole).
    stiffness / d_t: of the contact model (25000 N/m, 2 mm), used by :meth:`ParticleFilter.for_part`.
    feature_H: (3,) m, the point in the hole frame whose projection the blob detector reports
    (the seed: H itself, (0, 0, 0); our detector measures the far inner wall,
    :func:`percept.perception.blob.far_wall_point_H`).
    clear_blob: a detection farther than ``occlusion_px`` from the projected peg is a hole the
    peg does not hide, so the occlusion rule (likelihood 1 near the peg) is not applied to it
    (the seed applies it always; then a filter whose samples all sit under the peg can never
    be corrected by a blob seen elsewhere).
    max_speed: bound on each sample's speed in the table plane, m/s (None: none; the
    constant-velocity random walk is otherwise unbounded while vision is occluded).
    reinit_px: when a clear blob (as above) lies farther than this from every sample's
    projection, the samples are drawn anew along its ray (z band as at the start, velocity the
    current weighted mean): sensor resetting, beyond the seed (None: off).
    friction_mu: Coulomb friction coefficient of the parts' contact (None: the seed's frictionless
    comparison). When set, the measured force may carry, beside each sample's virtual (normal)
    force, a tangential part up to ``friction_mu`` times its normal part, acting at the sample's
    contact centroid (its torque added to the virtual one): :func:`friction_cone_residual`.
    Without it a peg sliding down a wall or pressed into a jam (friction 0.3 in our world) shows
    forces no frictionless sample explains, and the weights chase the few samples whose virtual
    penetration happens to point that way. The magnitude of the normal force is then compared
    with sigma_normal (N) instead of sigma_force: a pressed contact's force is set by the
    robot's push, which the penalty stiffness predicts only loosely (1 mm of virtual penetration
    is 25 N), while whether there is a contact and which way it pushes is what the wrist
    sensor tells reliably (sigma_force, also the no-contact residual).
    """

    n_samples: int = 320
    sigma_x: tuple[float, float, float, float, float, float] = (0.0, 1e-4, 0.0, 1e-4, 0.0, 0.0)
    sigma_pb: tuple[float, float, float] = (6e-3, 6e-3, 3e-3)
    sigma_pp: tuple[float, float, float] = (1e-4, 1e-4, 1e-4)
    l_max: int = 5
    sigma_v_px: float = 10.0
    occlusion_px: float = 100.0
    sigma_d: float = 0.5e-3
    sigma_force: float = 5.0
    sigma_torque: float = 0.5
    init_z_band: float = 10e-3
    likelihood: str = "visual_tactile"
    miss_likelihood: float = 1.0
    clip_z_band: bool = False
    stiffness: float = 25000.0
    d_t: float = 2e-3
    feature_H: tuple[float, float, float] = (0.0, 0.0, 0.0)
    clear_blob: bool = False
    max_speed: float | None = None
    reinit_px: float | None = None
    friction_mu: float | None = None
    sigma_normal: float = 5.0

    def __post_init__(self) -> None:
        if self.likelihood not in LIKELIHOODS:
            raise ConfigError(f"FilterParams.likelihood must be one of {LIKELIHOODS}, got {self.likelihood!r}")
        if int(self.n_samples) != self.n_samples or self.n_samples < 1:
            raise ConfigError(f"FilterParams.n_samples must be a positive integer, got {self.n_samples}")
        if int(self.l_max) != self.l_max or self.l_max < 0:
            raise ConfigError(f"FilterParams.l_max must be a non-negative integer, got {self.l_max}")
        if self.max_speed is not None and not self.max_speed > 0:
            raise ConfigError(f"FilterParams.max_speed must be > 0 or None, got {self.max_speed}")
        if self.reinit_px is not None and not self.reinit_px > 0:
            raise ConfigError(f"FilterParams.reinit_px must be > 0 or None, got {self.reinit_px}")
        if self.friction_mu is not None and not self.friction_mu >= 0:
            raise ConfigError(f"FilterParams.friction_mu must be >= 0 or None, got {self.friction_mu}")
        if np.asarray(self.feature_H, float).shape != (3,):
            raise ConfigError(f"FilterParams.feature_H must be 3 numbers (m), got {self.feature_H}")
        if not 0 < self.miss_likelihood <= 1:
            raise ConfigError(f"FilterParams.miss_likelihood must be in (0, 1], got {self.miss_likelihood}")
        for name in ("sigma_v_px", "sigma_d", "sigma_force", "sigma_normal", "sigma_torque", "init_z_band"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"FilterParams.{name} must be > 0, got {getattr(self, name)}")
        for name, n in (("sigma_x", 6), ("sigma_pb", 3), ("sigma_pp", 3)):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (n,) or np.any(v < 0):
                raise ConfigError(f"FilterParams.{name} must be {n} non-negative numbers, got {getattr(self, name)}")

    @property
    def uses_visual(self) -> bool:
        return self.likelihood in ("visual_tactile", "visual")

    @property
    def uses_tactile(self) -> bool:
        return self.likelihood in ("visual_tactile", "tactile")


#: Smallest measured contact force (N) that :attr:`StepReport.estimate_rigid` moves the
#: estimate along (the wrist reads +-0.3 N in free motion).
TOUCH_MIN_FORCE_N = 1.0


@dataclass
class StepReport:
    """What one filter step did (SI; spread is the weighted std per axis before resampling).

    visual_used: the visual term entered the weights. blob_lost: the visual term was
    wanted but there was no detection. reinitialised: the samples were drawn anew from the
    blob (``FilterParams.reinit_px``). n_occluded: samples whose visual likelihood was 1.
    n_bridge: samples moved to a bridge point. n_invalid: samples in the invalid class.
    n_eff: effective sample size before resampling. ms: wall time of the step.
    estimate_rigid: (3,) the estimate of a rigid contact, beyond the seed: when the measured
    contact force pushes the peg mostly up the hole axis (within 60 deg, at least
    ``TOUCH_MIN_FORCE_N``), the weighted mean moved along that axis until the peg's end face
    just touches the floor (:meth:`ContactModel.touching`; laterally the mean is kept): the
    penalty model explains a force by a virtual penetration (18 N on the floor: 0.7 mm at k =
    25000 N/m if only floor points penetrate, deeper when shallow wall points dilute the
    mean), rigid parts have none. Otherwise, or where no such shift exists within 5 mm, the
    mean minus ``R_BO f_O / k``; = estimate without a wrench. Reported only: followed by a
    path it would feed back (the set-point moves into the contact by K_t / k of the force).
    """

    t: float
    estimate: np.ndarray
    velocity: np.ndarray
    spread: np.ndarray
    n_eff: float
    visual_used: bool
    tactile_used: bool
    blob_lost: bool
    n_occluded: int
    n_bridge: int
    n_invalid: int
    ms: float
    reinitialised: bool = False
    estimate_rigid: np.ndarray | None = None


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(N,) indices drawn by systematic resampling of normalised ``weights`` (N,): one
    uniform offset, N evenly spaced pointers; sample i is copied ~N w_i times (unbiased)."""
    w = np.asarray(weights, float)
    n = len(w)
    cdf = np.cumsum(w)
    cdf[-1] = 1.0
    u = (rng.random() + np.arange(n)) / n
    return np.minimum(np.searchsorted(cdf, u, side="right"), n - 1)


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
        w = normalise_log_weights(log_w)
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
                          spread=np.sqrt(var[0::2]), n_eff=float(1.0 / np.sum(w ** 2)),
                          visual_used=visual_used, tactile_used=tactile_used, blob_lost=blob_lost,
                          n_occluded=n_occ, n_bridge=n_bridge, n_invalid=n_invalid,
                          ms=(time.perf_counter() - t0) * 1e3, reinitialised=bool(reinit))

    def _far_from_all(self, uv: np.ndarray, radius_px: float) -> bool:
        """No sample's feature point projects within ``radius_px`` of ``uv``."""
        proj = self.camera.project(self.positions + self.feature_offset[None])
        d = np.linalg.norm(proj - np.asarray(uv, float)[None], axis=1)
        return bool(np.all(~(d < radius_px)))
