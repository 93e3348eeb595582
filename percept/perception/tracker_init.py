"""Global initialisation of the tracker for a part lying on the table (segmentation-free).

1. Back-project every camera's depth into the world (believed ``T_BC``) and fit the table
   plane by RANSAC (:func:`percept.geometry.fitting.ransac_plane`).
2. Pixels standing ``min_height_m``..``max_height_m`` above the plane, grouped into
   connected blobs per image, give candidate positions (blob centroids, merged across
   cameras when closer than the part's radius).
3. Each candidate position times each yaw hypothesis (and each resting orientation of the
   part, upright by default as :class:`~percept.sim.env.InsertionEnv` places it) gives a
   pose standing on the plane; each is refined by the tracker's own Gauss-Newton
   iterations, with its own fresh colour model, and scored by the tracker's score.
4. The best-scoring pose starts the tracker (with the colour model it was scored with).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from percept.geometry.camera import depth_to_points
from percept.geometry.fitting import ransac_plane
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_z
from percept.perception.tracker import Tracker


@dataclass
class TableInitConfig:
    """Parameters of :func:`initialise_on_table`.

    n_yaw: yaw hypotheses, evenly spaced over 360 deg (the tracker converges from about
      half their spacing). rest_rotations: (3, 3) orientations of the part relative to the
      plane frame before the yaw (identity: O's z along the table normal).
    plane_threshold_m / plane_iterations: RANSAC inlier distance (m) and hypotheses.
    plane_points: at most this many depth points enter the plane fit (random subset).
    min_height_m / max_height_m: a pixel belongs to a blob when this high above the plane.
    min_blob_pixels: smaller blobs are noise. max_candidates: positions tried (largest
      blobs first). corr_iterations: the tracker's correspondence searches per hypothesis.
    max_tilt_deg / max_plane_gap_m: a refined hypothesis must still lie on the table: its
      orientation within this angle of the hypothesis's and its lowest vertex within this
      distance of the plane (otherwise it fitted something else, e.g. the receptacle).
    min_score: the best hypothesis must score at least this (and the tracker's lost_score).
    seed: randomness of the plane fit.
    """

    n_yaw: int = 12
    rest_rotations: list[np.ndarray] = field(default_factory=lambda: [np.eye(3)])
    plane_threshold_m: float = 0.002
    plane_iterations: int = 200
    plane_points: int = 20000
    min_height_m: float = 0.004
    max_height_m: float = 0.25
    min_blob_pixels: int = 30
    max_candidates: int = 3
    corr_iterations: int = 8
    max_tilt_deg: float = 15.0
    max_plane_gap_m: float = 0.005
    min_score: float = 0.5
    seed: int = 0

    def __post_init__(self) -> None:
        if self.n_yaw < 1 or self.max_candidates < 1 or self.corr_iterations < 1:
            raise ValueError("TableInitConfig: n_yaw, max_candidates and corr_iterations must be >= 1")
        if not 0 < self.min_height_m < self.max_height_m:
            raise ValueError("TableInitConfig: need 0 < min_height_m < max_height_m")


@dataclass
class InitResult:
    """T_BO: best pose (None when nothing was found); score: its tracker score in [0, 1];
    status: "ok", or "not_found" (no table, no blob, or no hypothesis scoring above the
    tracker's lost_score). plane: (normal (3,), d) of the table in B (n . x + d = 0).
    hypotheses: every (T_BO, score) tried."""

    T_BO: np.ndarray | None
    score: float
    status: str
    plane: tuple[np.ndarray, float] | None = None
    hypotheses: list[tuple[np.ndarray, float]] = field(default_factory=list)


def _plane(clouds: list[np.ndarray], cam_pos: np.ndarray, cfg: TableInitConfig) -> tuple[np.ndarray, float]:
    pts = np.concatenate([c.reshape(-1, 3) for c in clouds])
    pts = pts[np.isfinite(pts).all(axis=1)]
    rng = np.random.default_rng(cfg.seed)
    if len(pts) > cfg.plane_points:
        pts = pts[rng.choice(len(pts), cfg.plane_points, replace=False)]
    n, d, _ = ransac_plane(pts, cfg.plane_threshold_m, cfg.plane_iterations, rng)
    if n @ cam_pos + d < 0:  # normal towards the cameras (up)
        n, d = -n, -d
    return n, float(d)


def _blob_centroids(clouds, n, d, cfg: TableInitConfig) -> list[tuple[np.ndarray, int]]:
    """(centroid (3,) on the plane, pixel count) of each blob above the plane, all cameras."""
    out = []
    for P in clouds:
        h = P @ n + d
        mask = np.isfinite(h) & (h > cfg.min_height_m) & (h < cfg.max_height_m)
        labels, k = ndimage.label(mask)
        if k == 0:
            continue
        sizes = np.bincount(labels.ravel(), minlength=k + 1)
        for lab in np.flatnonzero(sizes >= cfg.min_blob_pixels):
            if lab == 0:
                continue
            c = P[labels == lab].mean(axis=0)
            out.append((c - (c @ n + d) * n, int(sizes[lab])))
    return out


def _merge(cands: list[tuple[np.ndarray, int]], radius: float) -> list[np.ndarray]:
    """Merge candidates closer than ``radius`` (pixel-weighted), largest first."""
    groups: list[list] = []
    for c, w in sorted(cands, key=lambda x: -x[1]):
        for g in groups:
            if np.linalg.norm(g[0] / g[1] - c) < radius:
                g[0], g[1] = g[0] + w * c, g[1] + w
                break
        else:
            groups.append([w * c, w])
    return [g[0] / g[1] for g in sorted(groups, key=lambda g: -g[1])]


def _plane_frame(n: np.ndarray) -> np.ndarray:
    """(3, 3) rotation whose z is the plane normal and whose x is B's x projected on it."""
    x = np.array([1.0, 0.0, 0.0]) - n[0] * n
    if np.linalg.norm(x) < 1e-6:
        x = np.array([0.0, 1.0, 0.0]) - n[1] * n
    x /= np.linalg.norm(x)
    return np.stack([x, np.cross(n, x), n], axis=1)


def standing_pose(vertices: np.ndarray, center_O: np.ndarray, R_BO: np.ndarray, c: np.ndarray,
                  n: np.ndarray, d: float) -> np.ndarray:
    """T_BO with orientation ``R_BO`` whose bounding-box centre lies over the plane point
    ``c`` and whose lowest vertex touches the plane ``n . x + d = 0``."""
    t = c - R_BO @ center_O
    lowest = float(np.min(vertices @ R_BO.T @ n + t @ n + d))
    return make_pose(R_BO, t - lowest * n)


def _on_table(T: np.ndarray, T0: np.ndarray, vertices: np.ndarray, n: np.ndarray, d: float,
              cfg: TableInitConfig) -> bool:
    """Whether the refined pose ``T`` still rests on the plane like its hypothesis ``T0``."""
    cos_tilt = np.clip((np.trace(T0[:3, :3].T @ T[:3, :3]) - 1.0) / 2.0, -1.0, 1.0)
    lowest = float(np.min(vertices @ T[:3, :3].T @ n + T[:3, 3] @ n + d))
    return np.degrees(np.arccos(cos_tilt)) <= cfg.max_tilt_deg and abs(lowest) <= cfg.max_plane_gap_m


def initialise_on_table(tracker: Tracker, images, cfg: TableInitConfig | None = None) -> InitResult:
    """Find the part on the table in ``images`` (``{camera: obj with .rgb, .depth}``) and
    start ``tracker`` there when found (see the module docstring)."""
    cfg = cfg or TableInitConfig()
    frames = [f for f in tracker.frames(images) if f.depth is not None]
    if not frames:
        raise ValueError("initialise_on_table needs depth images")
    clouds = [depth_to_points(f.depth, f.cam.K, f.cam.T_BC) for f in frames]
    cam_pos = np.mean([f.cam.T_BC[:3, 3] for f in frames], axis=0)
    try:
        n, d = _plane(clouds, cam_pos, cfg)
    except ValueError:
        return InitResult(None, 0.0, "not_found")
    cands = _merge(_blob_centroids(clouds, n, d, cfg), tracker.model.radius)[: cfg.max_candidates]
    R_plane = _plane_frame(n)
    m = tracker.model
    best: tuple | None = None
    tried = []
    for c in cands:
        for R_rest in cfg.rest_rotations:
            for yaw in np.arange(cfg.n_yaw) * (2.0 * np.pi / cfg.n_yaw):
                T0 = standing_pose(m.vertices, m.center, R_plane @ rot_z(yaw) @ np.asarray(R_rest, float), c, n, d)
                hyp = tracker.frames(images, fresh_histograms=True)
                T, _, _ = tracker.refine(hyp, T0, cfg.corr_iterations)
                s = tracker.score(hyp, T) if _on_table(T, T0, m.vertices, n, d, cfg) else 0.0
                tried.append((T, s))
                if best is None or s > best[1]:
                    best = (T, s, hyp)
    if best is None or best[1] < max(cfg.min_score, tracker.cfg.lost_score):
        return InitResult(None, 0.0 if best is None else best[1], "not_found", (n, d), tried)
    tracker.set_pose(best[0], best[2])
    return InitResult(best[0], best[1], "ok", (n, d), tried)
