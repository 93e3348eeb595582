"""Settings and step report of the DLR particle filter (:mod:`percept.perception.particle_filter`;
SI units: m, m/s, N, Nm, px)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
    min_ess: likelihood tempering, beyond the seed (None: off). When a step's weights would
    leave an effective sample size below ``min_ess * n_samples``, its log-likelihood is scaled
    by the largest beta in (0, 1] that keeps it there (bisection; :func:`tempered_weights`), so
    one step moves the samples only part of the way to what that measurement alone says. Why:
    after seconds with the hole hidden by the peg the samples spread 10-20 mm laterally, and the
    first wall contacts then leave one sample with all the weight (n_eff 1.0), a different one
    at each step, so the estimate jumped 10-18 mm between steps while the peg stood at the hole.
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
    min_ess: float | None = None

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
        if self.min_ess is not None and not 0 < self.min_ess <= 1:
            raise ConfigError(f"FilterParams.min_ess must be in (0, 1] or None, got {self.min_ess}")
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
    n_eff: effective sample size before resampling. ms: wall time of the step. beta: the
    exponent the step's log-likelihood was tempered with (1: none; ``FilterParams.min_ess``).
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
    beta: float = 1.0


__all__ = ["LIKELIHOODS", "TOUCH_MIN_FORCE_N", "FilterParams", "StepReport"]
