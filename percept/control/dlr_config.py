"""Settings of ``dlr_pf`` (:mod:`percept.control.dlr`): :class:`DlrConfig`, seed 001 Table 1
and our additions, each with the measurement that made it a default."""
from __future__ import annotations

from dataclasses import dataclass, field

from percept.control.path import TILT_AND_ALIGN_NO_YAW
from percept.strict import ConfigError


@dataclass
class DlrConfig:
    """Settings (SI unless the name says mm / deg / px / Hz). Defaults: seed Table 1.

    likelihood: "visual_tactile" | "tactile" | "visual". camera: the fixed world camera.
    n_samples, sigma_v_px, occlusion_px: filter (320, 10 px, 100 px). sigma_velocity_mm_s:
    per-step noise on x' and y' (Table 1: 0.1 mm/s; 0.25 here, see the README: with 0.1 the
    estimate lagged the 2 mm/s hole by 5-12 mm when the peg arrived). miss_likelihood: a lost
    blob's likelihood for samples the camera would see (FilterParams). clip_z_band: keep the
    samples in the initial 10 mm z band (FilterParams). filter_hz: filter and
    path-executor rate (5 Hz). start_step: filter steps before the peg moves (25).
    path: rows [x, y, z mm, alpha, beta, gamma deg] (percept/control/path.py; default Table 1 without
    its yaw rows, TILT_AND_ALIGN_NO_YAW, see there);
    points_per_mm / points_per_deg: its interpolation; scale_xyz: scales its translations.
    d_t_max_mm / d_r_max_deg: Algorithm 3's tolerances (5 mm, 5 deg).
    stiffness_t (N/m, world), stiffness_r (Nm/rad, tool axes); force_amp / force_freq (N, Hz,
    world), torque_amp / torque_freq (Nm, Hz, tool axes): the oscillation overlay.
    v_max (m/s), w_max_deg (deg/s): set-point speed limits. blob_size_tol: relative size
    change that drops a detection. init_timeout_s: give up without a first detection.
    settle_s, stop_speed (m/s), depth_tol_mm: end criterion (at rest within depth_tol_mm of the
    estimated floor); stall_s: at rest on the last segment this long but higher: ends as
    "stalled". release_lateral: while settling on the floor, the set-point's position across the
    hole axis follows the measured TCP (no lateral spring force, so no moment that keeps the peg
    standing tilted on its edge; the rotational spring uprights it). settle_tilt_stiffness: while
    settling on the floor, the rotational stiffness about the tool x and y axes, Nm/rad (None:
    stiffness_r's), so the floor's push can stand flat a peg that sits tilted in the fingers, as
    a compliant wrist would (our addition: with 300 Nm/rad a round peg in the square hole stood
    0.3-0.7 deg tilted on its edge, 0.2-0.4 mm short). Not zero: pushing down a lever L with
    force F buckles a wrist softer than F L (18 N x 0.1 m = 1.8 Nm/rad); the earlier release
    (the set-point's axis following the measured hand's, no tilting spring at all) let the hand
    turn about the held peg at 1.4 deg/s under the push, and with a 70 N grip it dragged a round
    peg in the square hole 2-3 deg over. 10 Nm/rad is five times F L, and the edge's 0.6 Nm
    (16 N at the 39 mm radius) still turns the hand 3 deg.
    settle_overlay: keep the oscillation overlay while settling on the floor (at rest within
    depth_tol_mm of it). Off (our addition): the wiggle is there to pass friction on the way
    in; on the floor its 0.5 Nm torque only rocks the peg the settling waits for.
    release_in_hole_mm: on the
    last path segment, once the tip is this far below the estimated opening, the same lateral
    release holds for the rest of the descent (None: only on the floor): in the hole the walls
    fix the peg's lateral position, and our impedance is centred at the TCP, 80 mm above the
    tip, so a lateral set-point error e only tilts the peg (e / 80 mm rad: 1.7 mm of estimate lag
    tilted a jammed peg 1.2 deg; the 0.1 mm clearance allows 0.15 deg) -- the seed's task-frame
    compliance at the peg has no such coupling. timeout_s: give up. blob: detector settings
    (:class:`percept.perception.blob.BlobParams` fields).
    blob_feature: "far_wall" (the visual likelihood projects the far-wall point that the
    detector measures, :func:`percept.perception.blob.far_wall_point_H`, computed at the first
    detection from the told receptacle pose, the receptacle's CAD and the believed camera pose)
    or "origin" (the seed: the hole origin H). clear_blob, max_speed_mm_s (None: unbounded),
    reinit_px (None: off): FilterParams.clear_blob / max_speed / reinit_px.
    compliance_centre: "tip" (the translational stiffness acts at the held peg's tip, nominal
    grasp: ``Command.compliance_centre``, the seed's compliance centred on the peg) or "tcp" (our
    end-effector's default, 80 mm above the tip: a lateral wall force at the tip turns the peg).
    peg_yaw_deg: the peg (and hand) turned this much about the hole axis on the whole path (its
    seated orientation times Rz; 90 deg keeps the round and square pairs seated by symmetry): at
    90 the path's tilt (about H's y) is about the hand's x axis, where the two pads resist with
    their normal forces, instead of about the finger axis, where only the pads' torsional
    friction holds the peg (our addition). friction_mu: the parts' assumed Coulomb friction in the
    tactile likelihood (FilterParams.friction_mu; None: the seed's frictionless comparison);
    sigma_force / sigma_normal: FilterParams' (N). retreat_after_s / retreat_max: no path
    progress this long (s) before the last segment sends the hand back to its start pose to
    re-localise the hole by the camera, then the path restarts, at most retreat_max times
    (:mod:`percept.control.dlr_retreat`, our addition; None: off). lateral_force_max: on the path,
    the set-point's offset across the hole axis from the measured compliance centre (the peg
    tip, or the TCP) is clamped so that the lateral spring force stays at most this many N
    (our addition; None: off): when the estimate jumps by millimetres at first contact, the
    set-point otherwise runs ahead of a peg the walls hold, and 5000 N/m x 4-5 mm presses the
    peg sideways with 20-27 N, which turns it in the fingers. min_ess_fraction: the filter's
    likelihood tempering (FilterParams.min_ess; None: off, the seed's full update)."""

    likelihood: str = "visual_tactile"
    camera: str = "dlr"
    n_samples: int = 320
    sigma_v_px: float = 10.0
    occlusion_px: float = 100.0
    sigma_velocity_mm_s: float = 0.25
    miss_likelihood: float = 0.2
    clip_z_band: bool = True
    filter_hz: float = 5.0
    start_step: int = 25
    path: list = field(default_factory=lambda: [list(r) for r in TILT_AND_ALIGN_NO_YAW])
    points_per_mm: float = 0.5
    points_per_deg: float = 1.0
    scale_xyz: float = 1.0
    d_t_max_mm: float = 5.0
    d_r_max_deg: float = 5.0
    stiffness_t: tuple[float, float, float] = (5000.0, 5000.0, 3000.0)
    stiffness_r: tuple[float, float, float] = (300.0, 300.0, 50.0)
    force_amp: tuple[float, float, float] = (3.0, 3.0, 0.0)
    force_freq: tuple[float, float, float] = (1.5, 2.0, 0.0)
    torque_amp: tuple[float, float, float] = (0.5, 0.5, 0.0)
    torque_freq: tuple[float, float, float] = (1.5, 1.4, 0.0)
    v_max: float = 0.02
    w_max_deg: float = 20.0
    blob_size_tol: float = 0.3
    init_timeout_s: float = 2.0
    settle_s: float = 2.0
    release_lateral: bool = True
    settle_tilt_stiffness: float | None = 10.0
    release_in_hole_mm: float | None = 5.0
    settle_overlay: bool = False
    depth_tol_mm: float = 5.0
    stall_s: float = 5.0
    stop_speed: float = 0.001
    timeout_s: float = 55.0
    seed: int = 0
    blob: dict = field(default_factory=dict)
    blob_feature: str = "far_wall"
    clear_blob: bool = True
    max_speed_mm_s: float | None = 10.0
    reinit_px: float | None = 50.0
    compliance_centre: str = "tip"
    peg_yaw_deg: float = 90.0
    friction_mu: float | None = 0.3
    sigma_force: float = 2.0
    sigma_normal: float = 8.0
    retreat_after_s: float | None = None
    retreat_max: int = 1
    lateral_force_max: float | None = None
    min_ess_fraction: float | None = None

    def __post_init__(self) -> None:
        from percept.perception.particle_filter import LIKELIHOODS

        if self.likelihood not in LIKELIHOODS:
            raise ConfigError(f"dlr_pf.likelihood must be one of {LIKELIHOODS}, got {self.likelihood!r}")
        for name in ("filter_hz", "v_max", "w_max_deg", "d_t_max_mm", "d_r_max_deg", "settle_s", "stop_speed",
                     "timeout_s", "init_timeout_s", "blob_size_tol", "sigma_force", "sigma_normal"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"dlr_pf.{name} must be > 0, got {getattr(self, name)}")
        if self.retreat_after_s is not None and not self.retreat_after_s > 0:
            raise ConfigError(f"dlr_pf.retreat_after_s must be > 0 or null, got {self.retreat_after_s}")
        if self.friction_mu is not None and not self.friction_mu >= 0:
            raise ConfigError(f"dlr_pf.friction_mu must be >= 0 or null, got {self.friction_mu}")
        for name in ("max_speed_mm_s", "reinit_px", "release_in_hole_mm", "settle_tilt_stiffness",
                     "lateral_force_max"):
            v = getattr(self, name)
            if v is not None and not v > 0:
                raise ConfigError(f"dlr_pf.{name} must be > 0 or null, got {v}")
        if self.min_ess_fraction is not None and not 0 < self.min_ess_fraction <= 1:
            raise ConfigError(f"dlr_pf.min_ess_fraction must be in (0, 1] or null, got {self.min_ess_fraction}")
        if self.compliance_centre not in ("tip", "tcp"):
            raise ConfigError(f"dlr_pf.compliance_centre must be 'tip' or 'tcp', got {self.compliance_centre!r}")
        if self.blob_feature not in ("far_wall", "origin"):
            raise ConfigError(f"dlr_pf.blob_feature must be 'far_wall' or 'origin', got {self.blob_feature!r}")
        if int(self.start_step) != self.start_step or self.start_step < 1:
            raise ConfigError(f"dlr_pf.start_step must be a positive integer, got {self.start_step}")
