"""Ring features of Yan et al. (seed 002): ellipses, centre, grooves, plane normal, depth.

From a ring-area probability map (the U-Net's, :class:`percept.perception.learned.RingSegmenter`,
or a classical threshold, :mod:`percept.perception.ring_threshold`) and the depth image of one
eye-in-hand frame:

1. contours: the map is upsampled ``upsample`` x (bilinear), cut at 0.5 and closed by a
   1.5 px disc (a mask broken across the ring still encloses the bore), so contour points
   are sub-pixel; the outer contour of the largest component is the outer edge, its largest
   hole the inner edge (the paper: "the two contours containing most edge points");
2. least-squares ellipses (eqs. 1-2, :func:`percept.geometry.fitting.fit_ellipse`); the inner
   contour runs into the five grooves, so its fit is repeated without the points lying more
   than ``inner_outlier_px`` outside the previous fit;
3. centre (u0, v0): the mean of the two ellipse centres (px);
4. grooves (eqs. 3-4): the similar ellipse ``a_in + k (a_out - a_in)``, k = 0.25, is scanned
   at ``n_scan`` parameter angles; runs of points off the ring (probability < 0.5) are the
   grooves, each reported by the circular mean of its points' directions from the centre.
   Directions are taken in normalised image coordinates ((u - cx) / fx, (v - cy) / fy), so a
   rotation of the ring about the optical axis shifts them all by that angle (this camera has
   non-square pixels: fx / fy = 1.11); radians, from +x_C towards +y_C (clockwise on screen),
   i.e. a positive rotation about +z_C;
5. plane (eqs. 5-7): ring pixels (probability > ``core_prob``) with valid depth are
   deprojected and fit by RANSAC; ``normal_C`` is the unit ring normal pointing away from the
   camera (into B), theta_x = -asin(n_y), theta_y = asin(n_x) (rad): with these signs
   ``+k * (theta_current - theta_desired)`` is the camera rotation about x_C / y_C that
   restores the desired view (:mod:`percept.control.hybrid_vs`);
6. the centre depth ``z`` (m): the ray through (u0, v0) met with the fitted plane (the centre of
   the ring is a hole, so no depth pixel lies on it), and ``P_C`` = that 3-D point.

A frame where any step fails raises :class:`NoRing` with the reason (no ring pixels, no
inner contour, too few depth points, ...).

>>> import numpy as np
>>> from percept.geometry.camera import Intrinsics
>>> K = Intrinsics(300.0, 300.0, 96.0, 62.5, 192, 125)
>>> prob, depth = synthetic_ring(K, z=0.2, r_in=0.017, r_out=0.0215, grooves_deg=(10, 100, 200))
>>> f = ring_features(prob, depth, K)
>>> bool(np.hypot(*(f.centre_uv - (96.0, 62.5))) < 0.05), round(f.z, 4), len(f.groove_angles)
(True, 0.2, 3)
"""
from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.fitting import Ellipse, ellipse_points, fit_ellipse, ransac_plane

__all__ = ["FeatureConfig", "NoRing", "RingFeatures", "groove_points_3d", "local_contrast", "match_grooves", "refine_rotation",
           "ring_features", "synthetic_ring", "wrap"]


class NoRing(RuntimeError):
    """No ring features in this frame (the message says which step failed)."""


@dataclass
class FeatureConfig:
    """k: similar-ellipse coefficient (seed: 0.25). n_scan: scan points on it. upsample: contour
    upsampling factor. inner_outlier_px: inner points this far outside the first inner fit are
    dropped (groove notches), px. close_px, min_hole: closing radius of the mask (px) and the
    smallest bore / outer area ratio (see ``_contours``). min_area_px: smallest ring area accepted, px. core_prob:
    ring pixels used for the plane must exceed this probability (away from the edges).
    ransac_threshold_m, ransac_iterations: the plane fit. min_depth_points: fewest plane points.
    min_groove_points: shortest groove run kept (scan points). band, band_n, band_margin: the
    similar ellipses (k range, count) and the widening of a run's span (fraction) over which
    a groove's angle is averaged (see ``_grooves``)."""

    k: float = 0.25
    n_scan: int = 720
    upsample: int = 4
    close_px: float = 1.5
    min_hole: float = 0.3
    inner_outlier_px: float = 0.6
    min_area_px: int = 150
    core_prob: float = 0.9
    ransac_threshold_m: float = 0.001
    ransac_iterations: int = 100
    min_depth_points: int = 50
    min_groove_points: int = 2
    band: tuple[float, float] = (0.0, 0.45)
    band_n: int = 10
    band_margin: float = 0.5


@dataclass
class RingFeatures:
    """centre_uv (2,) px; outer / inner: ellipses (px); groove_angles (G,) rad (see module doc),
    groove_uv (G, 2) px: the groove run centres on the similar ellipse; normal_C (3,) unit,
    away from the camera; theta_x, theta_y (rad); z (m) and P_C (3,) m: the ring centre on
    the fitted plane; n_ring_px: mask pixels; n_plane: RANSAC inliers."""

    centre_uv: np.ndarray
    outer: Ellipse
    inner: Ellipse
    groove_angles: np.ndarray
    groove_uv: np.ndarray
    normal_C: np.ndarray
    theta_x: float
    theta_y: float
    z: float
    P_C: np.ndarray
    n_ring_px: int = 0
    n_plane: int = 0
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON-ready summary (px, rad, m)."""
        e = lambda el: [el.cx, el.cy, el.a, el.b, el.angle_rad]  # noqa: E731
        return {"centre_uv": self.centre_uv.tolist(), "outer": e(self.outer), "inner": e(self.inner),
                "groove_angles": self.groove_angles.tolist(), "groove_angles_deg": np.rad2deg(self.groove_angles).tolist(),
                "normal_C": self.normal_C.tolist(), "theta_x": self.theta_x, "theta_y": self.theta_y,
                "z": self.z, "P_C": self.P_C.tolist()}


def wrap(a):
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(a, float) + np.pi) % (2 * np.pi) - np.pi


def _contours(prob: np.ndarray, up: int, close_px: float = 1.5,
              min_hole: float = 0.3) -> tuple[np.ndarray, np.ndarray, int]:
    """(outer (N, 2), inner (M, 2)) sub-pixel contour points in continuous pixel coordinates and
    the ring's pixel count, from the probability map. The upsampled mask is closed with a disc
    of radius ``close_px`` (image px) first, so that a mask broken across the ring by a pixel
    or two still encloses the bore; the bore (the largest hole) must cover at least
    ``min_hole`` of the outer contour's area (the ring's is 0.63)."""
    H, W = prob.shape
    n_px = int(np.count_nonzero(prob > 0.5))
    big = cv2.resize(prob.astype(np.float32), (W * up, H * up), interpolation=cv2.INTER_LINEAR)
    m = (big > 0.5).astype(np.uint8)
    if close_px > 0:
        k = 2 * int(round(close_px * up)) + 1
        m = cv2.morphologyEx(m, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    cs, hier = cv2.findContours(m, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    if not cs:
        raise NoRing("no ring pixels in the mask")
    hier = hier[0]
    outers = [i for i in range(len(cs)) if hier[i][3] < 0]
    best = max(outers, key=lambda i: cv2.contourArea(cs[i]))
    holes = [i for i in range(len(cs)) if hier[i][3] == best]
    if not holes:
        raise NoRing("the ring component has no inner contour (no hole)")
    hole = max(holes, key=lambda i: cv2.contourArea(cs[i]))
    if cv2.contourArea(cs[hole]) < min_hole * cv2.contourArea(cs[best]):
        raise NoRing(f"the ring component has no inner contour of the bore's size (largest hole "
                     f"{cv2.contourArea(cs[hole]) / up ** 2:.0f} px, outer {cv2.contourArea(cs[best]) / up ** 2:.0f} px)")
    # Upsampled pixel index j covers [j, j+1) / up in image pixels; its centre is (j + 0.5) / up.
    to_px = lambda c: (c[:, 0, :].astype(float) + 0.5) / up  # noqa: E731
    return to_px(cs[best]), to_px(cs[hole]), n_px


def _ellipse_residual(e: Ellipse, P: np.ndarray) -> np.ndarray:
    """Approximate signed distance (px) of points outside (+) / inside (-) ellipse ``e``."""
    c, s = np.cos(e.angle_rad), np.sin(e.angle_rad)
    d = P - (e.cx, e.cy)
    x, y = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
    rho = np.sqrt((x / e.a) ** 2 + (y / e.b) ** 2)
    return (rho - 1.0) * np.hypot(x, y) / np.maximum(rho, 1e-9)


def _bilinear(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Bilinear samples of ``img`` at continuous pixel coordinates (pixel centres at +0.5)."""
    H, W = img.shape
    x = np.clip(uv[:, 0] - 0.5, 0, W - 1.001)
    y = np.clip(uv[:, 1] - 0.5, 0, H - 1.001)
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    return ((1 - fx) * (1 - fy) * img[y0, x0] + fx * (1 - fy) * img[y0, x0 + 1]
            + (1 - fx) * fy * img[y0 + 1, x0] + fx * fy * img[y0 + 1, x0 + 1])


def _similar_ellipse(outer: Ellipse, inner: Ellipse, k: float, centre: np.ndarray) -> Ellipse:
    """Eq. 3: axes a_in + k (a_out - a_in), b_in + k (b_out - b_in), the outer orientation."""
    return Ellipse(float(centre[0]), float(centre[1]), inner.a + k * (outer.a - inner.a),
                   inner.b + k * (outer.b - inner.b), outer.angle_rad)


def _grooves(prob: np.ndarray, outer: Ellipse, inner: Ellipse, centre: np.ndarray, K: Intrinsics,
             cfg: "FeatureConfig") -> tuple[np.ndarray, np.ndarray]:
    """Scan the similar ellipse k = ``cfg.k``; (angles (G,), uv (G, 2)) of the runs off the ring.

    Each run of scan points with probability < 0.5 is one groove (eq. 4's parameter-angle
    set). Its angle is the average direction of the groove area around the run: the
    directions (from the centre, normalised image coordinates) of points on ``cfg.band_n``
    similar ellipses with k in ``cfg.band`` over the run's parameter span (widened by
    ``cfg.band_margin`` of its length on each side), weighted by 1 - probability. With
    grooves only 3-8 px wide here, the weighted area average moves smoothly with the ring; the
    two ends of a single scan run jump with the pixel grid (0.5-1.5 deg per groove)."""
    n = cfg.n_scan
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    sim = _similar_ellipse(outer, inner, cfg.k, centre)
    uv = ellipse_points(sim, n)
    off = _bilinear(prob, uv) < 0.5
    if off.all() or not off.any():
        return np.zeros(0), np.zeros((0, 2))
    # Start the scan on a ring point so that no run is split by the wrap of the parameter.
    start = int(np.flatnonzero(~off)[0])
    order = [(i + start) % n for i in range(n)] + [start]
    runs, run = [], []
    for i in order:
        if off[i]:
            run.append(i)
        else:
            if len(run) >= cfg.min_groove_points:
                runs.append(run)
            run = []
    band = [_similar_ellipse(outer, inner, k, centre) for k in np.linspace(*cfg.band, cfg.band_n)]
    angles, pts = [], []
    for run in runs:
        t0, span = t[run[0]], float(wrap(t[run[-1]] - t[run[0]])) % (2 * np.pi)
        m = cfg.band_margin * max(span, 2 * np.pi / n) + 2 * np.pi / n
        tt = t0 - m + np.linspace(0.0, span + 2 * m, 4 * (len(run) + 4))
        num = 0.0 + 0.0j
        for e in band:
            c, s_ = np.cos(e.angle_rad), np.sin(e.angle_rad)
            x, y = e.a * np.cos(tt), e.b * np.sin(tt)
            q = np.stack([e.cx + c * x - s_ * y, e.cy + s_ * x + c * y], axis=1)
            w = 1.0 - _bilinear(prob, q)
            num += (w * np.exp(1j * np.arctan2((q[:, 1] - centre[1]) / K.fy, (q[:, 0] - centre[0]) / K.fx))).sum()
        angles.append(float(np.angle(num)))
        pts.append(uv[run].mean(axis=0))
    return np.array(angles), np.array(pts).reshape(-1, 2)


def ring_features(prob: np.ndarray, depth: np.ndarray | None, K: Intrinsics,
                  cfg: FeatureConfig | None = None, rng: np.random.Generator | None = None) -> RingFeatures:
    """The features of one frame (module docstring). ``prob``: (H, W) ring probability in [0, 1]
    (a boolean mask works too); ``depth``: (H, W) metres along the optical axis (0 = none);
    ``K``: the camera's intrinsics. Raises :class:`NoRing` naming the failed step."""
    cfg = cfg or FeatureConfig()
    prob = np.asarray(prob, np.float32)
    if prob.shape != (K.height, K.width):
        raise ValueError(f"probability map of shape {prob.shape}, camera is {K.height} x {K.width}")
    outer_pts, inner_pts, n_px = _contours(prob, cfg.upsample, cfg.close_px, cfg.min_hole)
    if n_px < cfg.min_area_px:
        raise NoRing(f"ring area {n_px} px < {cfg.min_area_px} px")
    if len(outer_pts) < 20 or len(inner_pts) < 20:
        raise NoRing(f"too few contour points (outer {len(outer_pts)}, inner {len(inner_pts)})")
    outer = fit_ellipse(outer_pts)
    inner = fit_ellipse(inner_pts)
    for _ in range(2):  # drop the groove notches (outside the bore's ellipse) and refit
        keep = _ellipse_residual(inner, inner_pts) < cfg.inner_outlier_px
        if keep.sum() < 20:
            break
        inner = fit_ellipse(inner_pts[keep])
    if not (inner.a < outer.a and inner.b < outer.b):
        raise NoRing("inner ellipse not inside the outer one")
    centre = np.array([(outer.cx + inner.cx) / 2, (outer.cy + inner.cy) / 2])
    g_ang, g_uv = _grooves(prob, outer, inner, centre, K, cfg)

    if depth is None:
        raise NoRing("no depth image (the plane normal needs depth)")
    depth = np.asarray(depth, np.float64)
    vs, us = np.nonzero((prob > cfg.core_prob) & (depth > 0) & np.isfinite(depth))
    if len(us) < cfg.min_depth_points:
        raise NoRing(f"{len(us)} ring pixels with depth < {cfg.min_depth_points}")
    z = depth[vs, us]
    P = np.stack([(us + 0.5 - K.cx) * z / K.fx, (vs + 0.5 - K.cy) * z / K.fy, z], axis=1)
    n, d, inl = ransac_plane(P, cfg.ransac_threshold_m, cfg.ransac_iterations, rng)
    if inl.sum() < cfg.min_depth_points:
        raise NoRing(f"plane fit: {int(inl.sum())} inliers < {cfg.min_depth_points}")
    n_away = -n  # ransac_plane's normal points towards the camera (d > 0)
    ray = np.array([(centre[0] - K.cx) / K.fx, (centre[1] - K.cy) / K.fy, 1.0])
    zc = float(-d / (n @ ray))
    return RingFeatures(centre_uv=centre, outer=outer, inner=inner, groove_angles=g_ang, groove_uv=g_uv,
                        normal_C=n_away, theta_x=float(-np.arcsin(n_away[1])), theta_y=float(np.arcsin(n_away[0])),
                        z=zc, P_C=ray * zc, n_ring_px=n_px, n_plane=int(inl.sum()),
                        extra={"plane_d": float(d)})


def groove_points_3d(f: RingFeatures, K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """The grooves' directions measured in 3-D (for the position-based law, eq. 9): each groove
    pixel's ray met with the fitted plane, its angle about the ring normal in the plane frame
    (x: x_C projected on the plane, z: ``normal_C``); (angles (G,) rad, points (G, 3) m)."""
    if len(f.groove_uv) == 0:
        return np.zeros(0), np.zeros((0, 3))
    n = f.normal_C
    rays = np.stack([(f.groove_uv[:, 0] - K.cx) / K.fx, (f.groove_uv[:, 1] - K.cy) / K.fy,
                     np.ones(len(f.groove_uv))], axis=1)
    P = rays * (f.extra["plane_d"] / (rays @ n))[:, None]  # plane: n_away . p = d
    ex = np.array([1.0, 0.0, 0.0]) - n * n[0]
    ex /= np.linalg.norm(ex)
    ey = np.cross(n, ex)
    D = P - f.P_C
    return np.arctan2(D @ ey, D @ ex), P


def match_grooves(current: np.ndarray, desired: np.ndarray, tol: float = np.deg2rad(8.0), near: float | None = None,
                  window: float = np.deg2rad(10.0)) -> tuple[float, int]:
    """The rotation ``delta`` (rad, in [-pi, pi)) that best maps the desired groove angles onto
    the current ones (``current ~ desired + delta``, modulo 2 pi), and how many grooves it matches.

    Every pairing (current i, desired j) proposes ``delta = current_i - desired_j``; a proposal
    scores the number of desired grooves with a current groove within ``tol`` of
    ``desired + delta`` (ties: smaller summed residual); the winner is refined by the circular
    mean of its matched residuals. Five unevenly spaced grooves have one best rotation; missing
    or extra (spurious) detections only lower the count. Caution, the seed's five angles are
    nearly symmetric under a turn of ~230 deg: four of them then land within 6 deg of another
    groove, so with one groove missed the true rotation wins only on the residuals. Hence
    ``near`` (rad, optional; an addition to the seed): where the caller expects the rotation
    (the servo: what its last command left), only proposals within ``window`` of it compete,
    unless none is there. Raises :class:`NoRing` if nothing can be matched.

    >>> d = np.deg2rad([10.26, 39.06, 138.60, 174.96, 270.54])
    >>> delta, n = match_grooves(wrap(d + np.deg2rad(-170.0)), d)
    >>> round(float(np.rad2deg(delta)), 6), n
    (-170.0, 5)
    """
    c, dsr = np.asarray(current, float), np.asarray(desired, float)
    if len(c) == 0 or len(dsr) == 0:
        raise NoRing(f"groove matching: {len(c)} current and {len(dsr)} desired grooves")
    proposals = [float(wrap(ci - dj)) for ci in c for dj in dsr]
    if near is not None:
        close = [p for p in proposals if abs(wrap(p - near)) < window]
        proposals = close or proposals
    best = (-1, np.inf, 0.0)
    for delta in proposals:
        res = np.abs(wrap(c[None, :] - dsr[:, None] - delta)).min(axis=1)
        ok = res < tol
        score = (int(ok.sum()), float(res[ok].sum()))
        if score[0] > best[0] or (score[0] == best[0] and score[1] < best[1]):
            best = (score[0], score[1], delta)
    n, _, delta = best
    r = wrap(c[None, :] - dsr[:, None] - delta)
    idx = np.abs(r).argmin(axis=1)
    res = r[np.arange(len(dsr)), idx]
    ok = np.abs(res) < tol
    delta = float(wrap(delta + np.angle(np.exp(1j * res[ok]).mean())))
    return delta, int(n)


def synthetic_ring(K: Intrinsics, z: float, r_in: float, r_out: float, grooves_deg=(), groove_w_deg: float = 8.0,
                   groove_depth: float = 0.002, R_CH: np.ndarray | None = None, t_C: np.ndarray | None = None,
                   supersample: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(probability (H, W) float32 = ring area fraction per pixel, depth (H, W) m) of an ideal
    grooved ring annulus r_in..r_out (m) whose centre sits at ``t_C`` (default (0, 0, z)) with
    rotation ``R_CH`` (default: facing the camera, H's z towards it, H's x along x_C); grooves
    (angles in H, deg, from H's x about H's z) cut the inner edge ``groove_depth`` outward
    over ``groove_w_deg``. For tests: the true centre, normal and grooves are known."""
    R = np.diag([1.0, -1.0, -1.0]) if R_CH is None else np.asarray(R_CH, float)
    t = np.array([0.0, 0.0, z]) if t_C is None else np.asarray(t_C, float)
    s = supersample
    uu, vv = np.meshgrid((np.arange(K.width * s) + 0.5) / s, (np.arange(K.height * s) + 0.5) / s)
    rays = np.stack([(uu - K.cx) / K.fx, (vv - K.cy) / K.fy, np.ones_like(uu)], -1)
    nz = R[:, 2]
    lam = (t @ nz) / (rays @ nz)
    P = rays * lam[..., None] - t
    x, y = P @ R[:, 0], P @ R[:, 1]
    r, a = np.hypot(x, y), np.arctan2(y, x)
    ring = (r >= r_in) & (r <= r_out)
    for g in grooves_deg:
        near = np.abs(wrap(a - np.deg2rad(g))) < np.deg2rad(groove_w_deg) / 2
        ring &= ~(near & (r < r_in + groove_depth))
    prob = ring.reshape(K.height, s, K.width, s).mean(axis=(1, 3)).astype(np.float32)
    zc = (rays * lam[..., None])[..., 2]
    depth = zc[s // 2::s, s // 2::s].astype(np.float32)
    depth[prob < 0.5] = 0.0
    return prob, depth
