"""Parameters of the model-based tracker (:class:`percept.perception.tracker.Tracker`)."""
from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass
class TrackerConfig:
    """Tracker parameters (SI units, pixels where stated).

    corr_iterations: correspondence searches per frame; opt_iterations: Gauss-Newton steps
      per search (correspondences held fixed).
    use_depth / use_region: switch the two modalities (at least one).
    depth_sigma_m: standard deviation of a point-to-plane residual (m). huber_k: robust
      threshold in sigmas of both terms; robust: "huber" or "tukey" for the depth term
      (the region term is always Huber: its residuals are already scaled by each line's
      own uncertainty).
    depth_gate_m: per search, drop depth correspondences farther than this (m) from the
      predicted point (the last value repeats).
    depth_window_px: half-size of the pixel window searched around a projected point.
    region_steps_px: per search, spacing of the samples on a correspondence line (pixels;
      coarse first, so the basin is wide; the last value repeats). region_samples: samples
      per line. region_sigma_px: per search, floor on a line's edge standard deviation
      (pixels); large early on, so the region term steers but does not dominate while the
      colour model is still rough (ICG's schedule of standard deviations).
    region_weight: multiplies the region term against the depth term (0.3: with 1.0 the
      region term pulled some static frames into a 1 mm / 2 deg local minimum and the
      benchmark sequences came out worse, see benchmarks/tracker.py).
    occlusion_margin_m: a pixel seen this much closer than the model predicts there is
      hidden behind something (the gripper): a depth correspondence there is dropped, a
      line sample there counts as neither object nor background (and is not learnt into
      the histograms), and a line hidden at its centre or over half its length is skipped.
    hist_bins: colour histogram levels per channel; hist_rate_fg / hist_rate_bg: how fast
      the histograms follow new frames (1 = replace).
    reg_translation / reg_rotation: Tikhonov damping on the step (1/m^2, 1/rad^2, in the
      same normalised units as the residuals); keeps steps small when a term is weak.
    lost_score: below this score (in [0, 1], see :meth:`Tracker.score`) the track is lost.
    min_correspondences: fewer valid residuals than this over all cameras: lost.
    depth_only_final: the last this many correspondence searches of each refinement use the
      depth term alone (where a camera has depth; 0 = the region term in every search, as
      ICG). Our addition: the region term's edges are biased by up to a pixel or two where
      the part's silhouette borders similar colours (the grey receptacle behind a grey
      connector) or the fingers, about 1-2 mm at 320 px and 0.5 m; its wide basin steers
      the early searches and the depth term alone places the final pose (README,
      Insert-One, "T_EO noise").
    fit_gates_m: after the Gauss-Newton of each update, fit the pose to the measured depth by
      re-rendering the mesh (:func:`~percept.perception.mesh_depth.fit_to_depth`, one
      projective ICP iteration per entry, pixels paired within the entry, m; empty = off, the
      default). Our addition: the sparse surface points of the nearest precomputed view leave
      the pose of a part half hidden by the fingers ~1 deg off; every pixel of the exact
      render brings it to ~0.1 mm / 0.3 deg (benchmarks/tracker.py). Needs the model's faces.
    """

    corr_iterations: int = 5
    opt_iterations: int = 2
    use_depth: bool = True
    use_region: bool = True
    depth_sigma_m: float = 0.002
    huber_k: float = 1.5
    robust: str = "huber"
    depth_gate_m: tuple[float, ...] = (0.02, 0.01, 0.006, 0.004, 0.003)
    depth_window_px: int = 2
    region_steps_px: tuple[float, ...] = (3.0, 2.0, 1.0, 1.0, 1.0)
    region_samples: int = 12
    region_sigma_px: tuple[float, ...] = (4.0, 3.0, 2.0, 1.5, 1.5)
    region_weight: float = 0.3
    occlusion_margin_m: float = 0.008
    hist_bins: int = 16
    hist_rate_fg: float = 0.2
    hist_rate_bg: float = 0.2
    reg_translation: float = 1e3
    reg_rotation: float = 10.0
    lost_score: float = 0.3
    min_correspondences: int = 20
    depth_only_final: int = 0
    fit_gates_m: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if not (self.use_depth or self.use_region):
            raise ValueError("TrackerConfig: use_depth and use_region cannot both be off")
        if self.corr_iterations < 1 or self.opt_iterations < 1:
            raise ValueError("TrackerConfig: corr_iterations and opt_iterations must be >= 1")
        for key in ("depth_gate_m", "region_steps_px", "region_sigma_px"):
            v = getattr(self, key)
            if not v or min(v) <= 0:
                raise ValueError(f"TrackerConfig.{key} needs at least one value, all > 0, got {v!r}")
        if self.robust not in ("huber", "tukey"):
            raise ValueError(f"TrackerConfig.robust must be 'huber' or 'tukey', got {self.robust!r}")
        if any(g <= 0 for g in self.fit_gates_m):
            raise ValueError(f"TrackerConfig.fit_gates_m must be > 0, got {self.fit_gates_m}")
        if self.depth_only_final < 0:
            raise ValueError(f"TrackerConfig.depth_only_final must be >= 0, got {self.depth_only_final}")
        if self.region_samples < 4:
            raise ValueError(f"TrackerConfig.region_samples must be >= 4, got {self.region_samples}")

    @classmethod
    def from_dict(cls, d: dict) -> "TrackerConfig":
        """Build from a mapping; an unknown key is an error naming it."""
        names = {f.name for f in fields(cls)}
        for k in d:
            if k not in names:
                raise KeyError(f"unknown TrackerConfig key {k!r}; valid keys: {', '.join(sorted(names))}")
        d = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
        return cls(**d)
