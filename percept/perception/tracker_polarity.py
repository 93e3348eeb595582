"""Tell a nearly symmetric part from its half-turned twin by the depth where the two differ.

A polarised part such as the NEMA 1-15P plug (``nema_1_15``) looks the same turned half a
turn about its axis except for a small feature (its blades are 6.35 and 7.94 mm wide, and
lying on the table they are under its body). The tracker's own score cannot tell the two
apart even once the part is lifted: it averages over the whole part, so a 1.6 mm difference
drowns in the residuals of the body (on the first six episodes of Insert-One's Table I cell
``nema_1_15`` at 0 deg, each hypothesis refined and scored on the frame after the lift, the
score preferred the wrong one in 2 with the tracker's colour model and in 5 with a fresh
one). :func:`check_polarity` therefore

1. refines both hypotheses, the tracked pose and the same pose turned by ``turn_rad``
   about the axis through the model's bounding-box centre along O's z, with the tracker's
   own Gauss-Newton (:meth:`~percept.perception.tracker.Tracker.refine`, fresh colour
   model each, so each sits where the images put it), then fits each to the measured depth
   by re-rendering it (:func:`~percept.perception.mesh_depth.fit_to_depth`, ``fit``). Why:
   the blades' difference is about one pixel wide, and the tracker's pose, 0.6 mm / 1.5 deg
   off on the lifted plug mostly hidden by the fingers, moved the silhouette's edges by as
   much; on those edges the decision went either way (Table I, plug adapter -30 deg episode
   11: 211 against 162 mm, turned wrongly; fitted: 0 against 270 mm);
2. renders both refined poses into every camera (:func:`~percept.perception.mesh_depth.render_depth`,
   an exact z-buffer of the part's mesh, pixel centres as the simulator's renderer samples them);
3. keeps the pixels where the two renders differ by more than ``differ_m`` (one sees the part
   and the other not, or they see it at different depths), not hidden by the hand mask and
   not covered by something in front of both;
4. sums each hypothesis's depth error there (clipped at ``cap_m``; a pixel a hypothesis
   leaves empty costs nothing if the measured point lies behind the other's surface) and
   keeps the hypothesis with the smaller sum, if it is smaller by a clear margin.

Frames: B the tracker's (believed) world frame, C each camera, O the object. Metres.
Only the images, the cameras' believed calibration, the hand mask and the part's mesh are
used (nothing from the simulator).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_z
from percept.perception.mesh_depth import DepthFitConfig, DepthView, fit_to_depth, render_depth
from percept.perception.tracker import Tracker

__all__ = ["PolarityConfig", "PolarityResult", "check_polarity", "render_depth", "turned_pose"]


@dataclass
class PolarityConfig:
    """turn_rad: the near-symmetry to test (rotation about O's z through the model centre).
    differ_m: two renders differ at a pixel when their depths differ by more than this (m).
    cap_m: a pixel's depth error counts at most this (m). occlusion_margin_m: a measured
    point this much in front of both renders is an occluder (skipped). min_pixels /
    min_margin_m: with fewer differing pixels, or summed errors closer than this (m), the
    check abstains and keeps the tracked pose (a truly symmetric part differs only by
    sub-pixel refinement noise; on ``nema_1_15`` the margin was 0.11-0.26 m).
    corr_iterations: the tracker's correspondence searches per hypothesis. fit: the depth fit
    of each refined hypothesis (None: the tracker's pose as it is, the check before the fit)."""

    turn_rad: float = float(np.pi)
    differ_m: float = 0.003
    cap_m: float = 0.01
    occlusion_margin_m: float = 0.008
    min_pixels: int = 5
    min_margin_m: float = 0.03
    corr_iterations: int = 5
    fit: DepthFitConfig | None = field(default_factory=DepthFitConfig)

    def __post_init__(self) -> None:
        if min(self.differ_m, self.cap_m, self.occlusion_margin_m) <= 0 or self.min_pixels < 1 or self.min_margin_m < 0:
            raise ValueError("PolarityConfig: differ_m, cap_m, occlusion_margin_m must be > 0, min_pixels >= 1, "
                             "min_margin_m >= 0")


@dataclass
class PolarityResult:
    """T_BO: the pose kept (refined); turned: whether it is the turned hypothesis.
    error_kept_m / error_turned_m: summed clipped depth errors (m) of the tracked and the
    turned hypothesis over the differing pixels; n_pixels: how many (all cameras);
    decided: False when there were fewer than ``min_pixels`` or the errors were closer than
    ``min_margin_m`` (the tracked pose is kept)."""

    T_BO: np.ndarray
    turned: bool
    error_kept_m: float
    error_turned_m: float
    n_pixels: int
    decided: bool
    frames: list = field(default_factory=list, repr=False)


def turned_pose(T_BO: np.ndarray, center_O: np.ndarray, turn_rad: float) -> np.ndarray:
    """``T_BO`` turned by ``turn_rad`` about the line through ``center_O`` (O) along O's z."""
    c = make_pose(np.eye(3), np.asarray(center_O, float))
    return np.asarray(T_BO, float) @ c @ make_pose(rot_z(turn_rad)) @ inv_pose(c)


def _errors(D: np.ndarray, Za: np.ndarray, Zb: np.ndarray, hidden: np.ndarray | None,
            cfg: PolarityConfig) -> tuple[float, float, int]:
    """Summed clipped depth errors of renders ``Za`` and ``Zb`` against the measured ``D``
    (0 = no return) over the pixels where they differ; and how many pixels those are."""
    meas = D > 0
    with np.errstate(invalid="ignore"):
        differ = (np.isfinite(Za) | np.isfinite(Zb)) & ~(np.abs(Za - Zb) <= cfg.differ_m) & meas
    if hidden is not None:
        differ &= ~hidden
    differ &= ~(D < np.minimum(Za, Zb) - cfg.occlusion_margin_m)  # something in front of both
    d, za, zb = D[differ], Za[differ], Zb[differ]

    def err(z: np.ndarray, z_other: np.ndarray) -> np.ndarray:
        e = np.minimum(np.abs(d - z), cfg.cap_m)
        empty = ~np.isfinite(z)  # this hypothesis sees past the part: fine if the point is behind
        return np.where(empty, np.where(d > z_other + cfg.differ_m, 0.0, cfg.cap_m), e)

    return float(err(za, zb).sum()), float(err(zb, za).sum()), int(differ.sum())


def check_polarity(tracker: Tracker, vertices: np.ndarray, faces: np.ndarray, images, masks=None,
                   cfg: PolarityConfig | None = None) -> PolarityResult:
    """Decide between the tracker's current pose and its ``cfg.turn_rad`` twin on one set of
    ``images`` (as :meth:`Tracker.update` takes them; ``masks``: ``{camera: (H, W) bool}``
    pixels known to show the hand). Does not change the tracker; the caller restarts it at
    ``result.T_BO`` (with ``result.frames``, whose colour models were learnt there)."""
    cfg = cfg or PolarityConfig()
    if tracker.T_BO is None:
        raise RuntimeError("check_polarity before the tracker has a pose")
    hyps = []
    for T0 in (tracker.T_BO, turned_pose(tracker.T_BO, tracker.model.center, cfg.turn_rad)):
        frames = tracker.frames(images, fresh_histograms=True, masks=masks)
        T, _, _ = tracker.refine(frames, T0, cfg.corr_iterations)
        if cfg.fit is not None:
            views = [DepthView(f.cam.K, f.cam.T_BC, np.asarray(f.depth, float), f.mask)
                     for f in frames if f.depth is not None]
            T, _ = fit_to_depth(T, views, vertices, faces, cfg.fit)
        hyps.append((T, frames))
    e_a = e_b = 0.0
    n = 0
    for f in hyps[0][1]:
        if f.depth is None:
            continue
        T_CB = inv_pose(f.cam.T_BC)
        Za, Zb = (render_depth(vertices, faces, T_CB @ T, f.cam.K) for T, _ in hyps)
        a, b, k = _errors(np.asarray(f.depth, float), Za, Zb, f.mask, cfg)
        e_a, e_b, n = e_a + a, e_b + b, n + k
    decided = n >= cfg.min_pixels and abs(e_a - e_b) >= cfg.min_margin_m
    turned = decided and e_b < e_a
    T, frames = hyps[1] if turned else hyps[0]
    return PolarityResult(T.copy(), turned, e_a, e_b, n, decided, frames)
