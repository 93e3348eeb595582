"""Zero-shot model-based 6-DoF tracker (ICG-style: sparse viewpoint model, depth + region).

Needs only the part's mesh (:mod:`percept.perception.tracker_model`) and each camera's
intrinsics and believed pose ``T_BC``. Each :meth:`Tracker.update` refines the object pose
``T_BO`` from the previous one by Gauss-Newton on two modalities, fused over all cameras:

* **depth**: point-to-plane residuals ``n . (p - q)`` between the closest view's surface
  points p (normals n) and the back-projected depth q, found by searching a small pixel
  window around each projected model point for the nearest measured point; correspondences
  farther than a gate (shrinking over the iterations) are dropped and the rest are Huber
  weighted, so parts hidden by the gripper or the table simply drop out;
* **region**: correspondence lines through the projected contour points along the
  silhouette's normal; colour histograms give the edge position along each line
  (:mod:`percept.perception.tracker_region`) and the residual is the projected contour
  point's distance from it along the line (pixels). Pixels seen well in front of the model
  (an occluder) are ignored.

The pose is perturbed on the right, ``T_BO <- T_BO @ se3_exp(xi)``, so both Jacobians live
in the object frame: a point p moves by ``v + w x p`` and its residual's Jacobian is
``[a, p x a]`` with a the residual's direction in O. Frames and units: docs/conventions.md.
Parameters: :class:`~percept.perception.tracker_config.TrackerConfig` (re-exported here).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose, se3_exp
from percept.perception.mesh_depth import DepthFitConfig, DepthView, fit_to_depth
from percept.perception.tracker_config import TrackerConfig
from percept.perception.tracker_model import ViewModel
from percept.perception.tracker_geometry import depth_points_at, project_with_jacobian, robust_weights
from percept.perception.tracker_region import (ColourHistograms, edge_distribution, gather_pixels, line_samples,
                                               pixel_offsets)


@dataclass
class TrackerCamera:
    """One camera the tracker fuses: name (the key of its images), intrinsics, believed T_BC."""

    name: str
    K: Intrinsics
    T_BC: np.ndarray


@dataclass
class TrackResult:
    """Outcome of one update. T_BO: (4, 4) estimate (the previous one when lost).
    status: "ok" or "lost". score: in [0, 1] (1 = every model point explained).
    n_depth / n_region: depth and region residuals used in the last Gauss-Newton step."""

    T_BO: np.ndarray
    status: str
    score: float
    n_depth: int = 0
    n_region: int = 0


@dataclass
class _Frame:
    cam: TrackerCamera
    rgb: np.ndarray | None
    depth: np.ndarray | None
    hist: ColourHistograms
    mask: np.ndarray | None = None  # (H, W) bool: pixels known to show something else (the hand)


@dataclass
class _Corr:
    """Correspondences of one camera, held fixed over the Gauss-Newton steps of a search."""

    p_d: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # model points (O)
    n_d: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # their normals (O)
    q_d: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # measured points (C)
    p_r: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # contour points (O)
    c_r: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # line centres (px)
    n_r: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # line normals
    mu_r: np.ndarray = field(default_factory=lambda: np.zeros(0))  # edge offset (px)
    var_r: np.ndarray = field(default_factory=lambda: np.zeros(0))  # its variance (px^2)
    near_r: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_in_view: int = 0  # model surface points projected into the image
    it: int = 0  # the search (index into the per-search schedules)


class Tracker:
    """Frame-to-frame tracker of one rigid part seen by one or more calibrated cameras.

    >>> # tracker = Tracker(build_view_model(*concat_meshes(part.obj.visuals)), cams)
    >>> # tracker.set_pose(T_BO_guess); result = tracker.update(obs.images)
    """

    def __init__(self, model: ViewModel, cameras: list[TrackerCamera], cfg: TrackerConfig | None = None):
        if not cameras:
            raise ValueError("Tracker needs at least one camera")
        self.model, self.cameras, self.cfg = model, list(cameras), cfg or TrackerConfig()
        self.T_BO: np.ndarray | None = None
        self.hists = {c.name: ColourHistograms(self.cfg.hist_bins) for c in self.cameras}
        self.status = "uninitialised"
        self._fit_cfg = (DepthFitConfig(gates_m=tuple(self.cfg.fit_gates_m), sigma_m=self.cfg.depth_sigma_m / 2,
                                        cull_back=True) if self.cfg.fit_gates_m else None)

    def set_pose(self, T_BO: np.ndarray, frames: list[_Frame] | None = None) -> None:
        """Start (or restart) tracking from ``T_BO``. The colour histograms are relearnt at
        the next frame, or taken from ``frames`` (those a hypothesis was scored with)."""
        self.T_BO = np.array(T_BO, float)
        self.hists = {c.name: ColourHistograms(self.cfg.hist_bins) for c in self.cameras}
        for f in frames or []:
            self.hists[f.cam.name] = f.hist
        self.status = "ok"

    def move(self, T_delta: np.ndarray) -> None:
        """Predict a known rigid motion of the object, ``T_BO <- T_delta @ T_BO`` (world
        frame; e.g. the end-effector's own motion while it holds the part), keeping the
        colour model; the next :meth:`update` refines from there."""
        if self.T_BO is None:
            raise RuntimeError("Tracker.move before set_pose")
        self.T_BO = np.asarray(T_delta, float) @ self.T_BO

    # --- per-frame --------------------------------------------------------------------
    def frames(self, images, fresh_histograms: bool = False, masks=None) -> list[_Frame]:
        """The per-camera inputs of one update from ``images`` (cameras without images are
        skipped); ``fresh_histograms``: give each its own empty colour model (for scoring
        pose hypotheses independently); ``masks``: ``{camera: (H, W) bool}`` pixels known to
        show something other than the part (the robot's hand,
        :func:`percept.perception.hand_mask.hand_mask`), treated as hidden."""
        out = []
        for cam in self.cameras:
            im = images.get(cam.name)
            if im is None:
                continue
            rgb, depth = getattr(im, "rgb", None), getattr(im, "depth", None)
            if depth is None and rgb is None:
                continue
            hist = ColourHistograms(self.cfg.hist_bins) if fresh_histograms else self.hists[cam.name]
            out.append(_Frame(cam, rgb, depth, hist, None if masks is None else masks.get(cam.name)))
        if not out:
            raise ValueError(f"no images for the tracker's cameras {[c.name for c in self.cameras]}")
        return out

    def update(self, images, masks=None) -> TrackResult:
        """Refine the pose on one set of images (``{camera name: obj with .rgb (H, W, 3)
        uint8 and/or .depth (H, W) m}``, e.g. ``Observation.images``); ``masks`` as in
        :meth:`frames`."""
        if self.T_BO is None:
            raise RuntimeError("Tracker.update before set_pose")
        frames = self.frames(images, masks=masks)
        T_prev = self.T_BO.copy()
        T, n_d, n_r = self.refine(frames, T_prev)
        if self.cfg.fit_gates_m and n_d > 0:
            T = self._fit_depth(frames, T)
        score = self.score(frames, T)
        n_ok = n_d + n_r
        if score < self.cfg.lost_score or n_ok < self.cfg.min_correspondences:
            self.status = "lost"
            return TrackResult(T_prev, "lost", score, n_d, n_r)
        self.T_BO, self.status = T, "ok"
        self._update_histograms(frames, T)
        return TrackResult(T.copy(), "ok", score, n_d, n_r)

    def refine(self, frames: list[_Frame], T_BO: np.ndarray, corr_iterations: int | None = None) -> tuple[np.ndarray, int, int]:
        """Gauss-Newton refinement from ``T_BO``: (pose, depth residuals, region residuals).
        Histograms still empty are first learnt at ``T_BO``."""
        cfg = self.cfg
        T = T_BO.copy()
        fresh = [f for f in frames if f.rgb is not None and cfg.use_region and not f.hist.ready]
        if fresh and cfg.use_depth and any(f.depth is not None for f in frames):
            # No colour model yet: align on depth alone first, so the histograms are learnt
            # at a better pose than the prediction.
            T, _, _ = self._iterate(frames, T, corr_iterations, region=False)
        for f in fresh:
            self._learn_histograms(f, T, 1.0, 1.0)
        return self._iterate(frames, T, corr_iterations, region=cfg.use_region)

    def _iterate(self, frames: list[_Frame], T: np.ndarray, corr_iterations: int | None,
                 region: bool) -> tuple[np.ndarray, int, int]:
        cfg = self.cfg
        n_d = n_r = 0
        n_it = cfg.corr_iterations if corr_iterations is None else corr_iterations
        has_depth = cfg.use_depth and any(f.depth is not None for f in frames)
        for it in range(n_it):
            use_region = region and not (has_depth and it >= n_it - cfg.depth_only_final)
            corrs = [self._correspond(f, T, it, use_region) for f in frames]
            for _ in range(cfg.opt_iterations):
                H = np.diag([cfg.reg_translation] * 3 + [cfg.reg_rotation] * 3).astype(float)
                g = np.zeros(6)
                n_d = n_r = 0
                for f, c in zip(frames, corrs):
                    n_d += self._accumulate_depth(f, c, T, H, g)
                    n_r += self._accumulate_region(f, c, T, H, g)
                if n_d + n_r == 0:
                    return T, 0, 0
                xi = np.linalg.solve(H, -g)
                T = T @ se3_exp(xi)
        return T, n_d, n_r

    def _fit_depth(self, frames: list[_Frame], T_BO: np.ndarray) -> np.ndarray:
        """``cfg.fit_gates_m``'s depth fit of ``T_BO`` on the frames with depth."""
        if self.model.faces is None:
            raise ValueError("TrackerConfig.fit_gates_m needs a view model built with its faces")
        views = [DepthView(f.cam.K, f.cam.T_BC, np.asarray(f.depth, float), f.mask) for f in frames if f.depth is not None]
        return fit_to_depth(T_BO, views, self.model.vertices, self.model.faces, self._fit_cfg)[0]

    # --- correspondences ----------------------------------------------------------------
    def _view(self, cam: TrackerCamera, T_BO: np.ndarray) -> int:
        T_OC = inv_pose(T_BO) @ cam.T_BC
        return self.model.closest_view(T_OC[:3, 3] - self.model.center)

    def _correspond(self, f: _Frame, T_BO: np.ndarray, it: int, region: bool = True) -> _Corr:
        cfg, m, K = self.cfg, self.model, f.cam.K
        T_CO = inv_pose(f.cam.T_BC) @ T_BO
        R, t = T_CO[:3, :3], T_CO[:3, 3]
        k = self._view(f.cam, T_BO)
        c = _Corr()
        if cfg.use_depth and f.depth is not None:
            p, n = m.surface[k][m.surface_valid[k]], m.surface_normals[k][m.surface_valid[k]]
            P = p @ R.T + t
            front = (np.einsum("ij,ij->i", n @ R.T, P) < 0) & (P[:, 2] > 1e-3)
            p, n, P = p[front], n[front], P[front]
            uv, _ = project_with_jacobian(P, K)
            inview = (uv[:, 0] >= 0) & (uv[:, 0] < K.width) & (uv[:, 1] >= 0) & (uv[:, 1] < K.height)
            if f.mask is not None:  # behind the hand: not in view, not a miss
                inview[inview] = ~gather_pixels(f.mask, uv[inview])[0]
            p, n, P, uv = p[inview], n[inview], P[inview], uv[inview]
            c.n_in_view = len(p)
            if len(p) == 0:
                return c
            w = cfg.depth_window_px
            off = np.arange(-w, w + 1)
            col = np.floor(uv[:, 0]).astype(np.int64)[:, None, None] + off[None, None, :]
            row = np.floor(uv[:, 1]).astype(np.int64)[:, None, None] + off[None, :, None]
            col, row = np.broadcast_arrays(col, row)
            Q = depth_points_at(f.depth, K, col.reshape(len(p), -1), row.reshape(len(p), -1))
            dist = np.linalg.norm(Q - P[:, None, :], axis=2)
            dist = np.where(np.isfinite(dist), dist, np.inf)
            j = np.argmin(dist, axis=1) if len(p) else np.zeros(0, np.int64)
            best = dist[np.arange(len(p)), j]
            gate = cfg.depth_gate_m[min(it, len(cfg.depth_gate_m) - 1)]
            # Occluded: the measured depth at the point's own pixel is well in front of it
            # (the gripper's pads), even if some nearby pixel happens to match.
            zc = Q[:, (2 * w + 1) * w + w, 2]
            hidden = np.isfinite(zc) & (zc < P[:, 2] - cfg.occlusion_margin_m)
            ok = (best < gate) & ~hidden
            c.p_d, c.n_d, c.q_d = p[ok], n[ok], Q[np.arange(len(p)), j][ok]
        if region and cfg.use_region and f.rgb is not None and f.hist.ready:
            c.it = it
            step = cfg.region_steps_px[min(it, len(cfg.region_steps_px) - 1)]
            self._lines(f, T_CO, k, step, c)
        return c

    def _lines(self, f: _Frame, T_CO: np.ndarray, k: int, step: float, c: _Corr) -> None:
        """Correspondence lines of the view ``k`` at ``T_CO``, ``step`` px between samples."""
        cfg, m, K = self.cfg, self.model, f.cam.K
        R, t = T_CO[:3, :3], T_CO[:3, 3]
        p = m.contour[k][m.contour_valid[k]]
        P = p @ R.T + t
        if len(p) == 0:
            return
        uv, J = project_with_jacobian(P, K)
        nC = m.contour_normals[k][m.contour_valid[k]] @ R.T
        n2 = np.einsum("nij,nj->ni", J, nC)
        ln = np.linalg.norm(n2, axis=1)
        ok = (ln > 1e-9) & (P[:, 2] > 1e-3)
        n2 = n2 / np.maximum(ln, 1e-12)[:, None]
        s, pos = line_samples(uv, n2, cfg.region_samples, step)
        rgb, inside = gather_pixels(f.rgb, pos)
        ok &= inside.all(axis=1)
        hidden = self._hidden(f, pos, P[:, 2])
        # Lines mostly behind an occluder (or hidden at the contour itself) say nothing.
        ok &= (hidden.mean(axis=1) < 0.5) & ~hidden[:, cfg.region_samples // 2]
        if not ok.any():
            return
        pf = f.hist.foreground_probability(f.hist.index(rgb[ok]))
        pf[hidden[ok]] = 0.5  # an occluded pixel is neither object nor background
        mu, var, near = edge_distribution(pf, pixel_offsets(uv[ok], n2[ok], pos[ok]), step)
        c.p_r, c.c_r, c.n_r, c.mu_r, c.var_r, c.near_r = p[ok], uv[ok], n2[ok], mu, var, near

    def _hidden(self, f: _Frame, pos: np.ndarray, z_model: np.ndarray) -> np.ndarray:
        """(L, n) samples at ``pos`` whose measured depth is well in front of the model's
        depth ``z_model`` (L,) at the line: something (the gripper) hides the part there."""
        masked = np.zeros(pos.shape[:2], bool)
        if f.mask is not None:
            v, vin = gather_pixels(f.mask, pos)
            masked = vin & v
        if f.depth is None:
            return masked
        z, zin = gather_pixels(f.depth, pos)
        return masked | (zin & (z > 0) & (z < z_model[:, None] - self.cfg.occlusion_margin_m))

    # --- Gauss-Newton terms -----------------------------------------------------------
    def _accumulate_depth(self, f: _Frame, c: _Corr, T_BO: np.ndarray, H: np.ndarray, g: np.ndarray) -> int:
        if len(c.p_d) == 0:
            return 0
        cfg = self.cfg
        T_OC = inv_pose(T_BO) @ f.cam.T_BC
        q = c.q_d @ T_OC[:3, :3].T + T_OC[:3, 3]
        r = np.einsum("ij,ij->i", c.n_d, c.p_d - q) / cfg.depth_sigma_m
        J = np.concatenate([c.n_d, np.cross(c.p_d, c.n_d)], axis=1) / cfg.depth_sigma_m
        w = robust_weights(r, cfg.huber_k, cfg.robust)
        H += (J * w[:, None]).T @ J
        g += J.T @ (w * r)
        return len(r)

    def _accumulate_region(self, f: _Frame, c: _Corr, T_BO: np.ndarray, H: np.ndarray, g: np.ndarray) -> int:
        if len(c.p_r) == 0:
            return 0
        cfg = self.cfg
        T_CO = inv_pose(f.cam.T_BC) @ T_BO
        R = T_CO[:3, :3]
        P = c.p_r @ R.T + T_CO[:3, 3]
        uv, Jp = project_with_jacobian(P, f.cam.K)
        floor = cfg.region_sigma_px[min(c.it, len(cfg.region_sigma_px) - 1)]
        sig = np.sqrt(np.maximum(c.var_r, floor**2))
        r = (np.einsum("ij,ij->i", c.n_r, uv - c.c_r) - c.mu_r) / sig
        b = np.einsum("ni,nij->nj", c.n_r, Jp) @ R  # d(line coordinate)/d(point in O)
        J = np.concatenate([b, np.cross(c.p_r, b)], axis=1) / sig[:, None]
        w = cfg.region_weight * robust_weights(r, cfg.huber_k, "huber")
        H += (J * w[:, None]).T @ J
        g += J.T @ (w * r)
        return len(r)

    # --- score and histograms ---------------------------------------------------------------
    def score(self, frames: list[_Frame], T_BO: np.ndarray) -> float:
        """How well ``T_BO`` explains the images, in [0, 1]: the saturated form of the same
        residuals. Depth: mean over the model points projected into the images of
        ``exp(-r^2 / 2 sigma^2)`` (0 without a correspondence within the finest gate).
        Region: mean over the lines of the probability that the edge lies within one
        pixel of the projected contour. The mean of the modalities that have data."""
        last = len(self.cfg.depth_gate_m) + len(self.cfg.region_steps_px)
        parts_d, n_d, parts_r, n_r = 0.0, 0, 0.0, 0
        for f in frames:
            c = self._correspond(f, T_BO, last)
            if f.depth is not None and self.cfg.use_depth:
                T_OC = inv_pose(T_BO) @ f.cam.T_BC
                q = c.q_d @ T_OC[:3, :3].T + T_OC[:3, 3]
                r = np.einsum("ij,ij->i", c.n_d, c.p_d - q) / self.cfg.depth_sigma_m
                parts_d += float(np.exp(-0.5 * r * r).sum())
                n_d += c.n_in_view
            if len(c.near_r):
                parts_r += float(c.near_r.sum())
                n_r += len(c.near_r)
        terms = [parts_d / n_d if n_d else None, parts_r / n_r if n_r else None]
        terms = [x for x in terms if x is not None]
        return float(np.mean(terms)) if terms else 0.0

    def _learn_histograms(self, f: _Frame, T_BO: np.ndarray, rate_fg: float, rate_bg: float) -> None:
        T_CO = inv_pose(f.cam.T_BC) @ T_BO
        k = self._view(f.cam, T_BO)
        m, K = self.model, f.cam.K
        p = m.contour[k][m.contour_valid[k]]
        P = p @ T_CO[:3, :3].T + T_CO[:3, 3]
        uv, J = project_with_jacobian(P, K)
        n2 = np.einsum("nij,nj->ni", J, m.contour_normals[k][m.contour_valid[k]] @ T_CO[:3, :3].T)
        n2 /= np.maximum(np.linalg.norm(n2, axis=1), 1e-12)[:, None]
        s, pos = line_samples(uv, n2, self.cfg.region_samples, 1.0)
        rgb, inside = gather_pixels(f.rgb, pos)
        ok = inside.all(axis=1) & (P[:, 2] > 1e-3)
        if not ok.any():
            return
        idx = f.hist.index(rgb[ok])
        seen = ~self._hidden(f, pos[ok], P[ok, 2])
        # Skip the two samples next to the contour (they straddle the edge) and occluded ones.
        f.hist.update(idx[seen & (s < -1.0)], idx[seen & (s > 1.0)], rate_fg, rate_bg)

    def _update_histograms(self, frames: list[_Frame], T_BO: np.ndarray) -> None:
        if not self.cfg.use_region:
            return
        for f in frames:
            if f.rgb is not None:
                self._learn_histograms(f, T_BO, self.cfg.hist_rate_fg, self.cfg.hist_rate_bg)
