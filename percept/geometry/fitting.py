"""Geometric fitting: ellipses in images, RANSAC planes in point clouds, keypoint frames.

* :func:`fit_ellipse` -- ring/hole outlines in pixels (Yan's hybrid servoing), via OpenCV.
* :func:`ransac_plane` -- surface normal from a depth point cloud (Yan's hybrid servoing).
* :func:`rotation_from_keypoints` -- EA-CTFVS Algorithm 1 (three 3-D keypoints to R).

Example:

>>> import numpy as np
>>> e = Ellipse(cx=50.0, cy=40.0, a=20.0, b=10.0, angle_rad=0.3)
>>> f = fit_ellipse(ellipse_points(e, 64))
>>> bool(abs(f.a - 20.0) < 1e-3 and abs(f.b - 10.0) < 1e-3 and abs(f.angle_rad - 0.3) < 1e-4)
True
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from percept.geometry._checks import as_array, as_points
from percept.geometry.so3 import orthonormalize

__all__ = ["Ellipse", "fit_ellipse", "ellipse_points", "ransac_plane", "rotation_from_keypoints"]


@dataclass
class Ellipse:
    """An ellipse in continuous pixel coordinates (u right, v down; see ``camera``).

    Attributes:
        cx, cy: centre (u, v), pixels.
        a: semi-major axis, pixels (a >= b).
        b: semi-minor axis, pixels.
        angle_rad: direction of the major axis, radians in [0, pi), measured from the +u
            axis towards +v (clockwise as seen on screen, since v points down).
    """

    cx: float
    cy: float
    a: float
    b: float
    angle_rad: float


def fit_ellipse(points: np.ndarray) -> Ellipse:
    """Least-squares ellipse through 2-D points (``cv2.fitEllipse``).

    The points are centred in float64 before OpenCV's float32 fit, so precision does not
    depend on where the ellipse lies in the image. OpenCV returns full axis lengths and
    the angle, in degrees, of its first ("width") axis; this converts to semi-axes with
    ``a >= b`` and the major-axis angle in radians in [0, pi).

    Args:
        points: (N, 2) points (u, v), N >= 5, in any 2-D pixel convention; the result is
            in the same convention (pass pixel centres, index + 0.5, for continuous
            coordinates).

    Returns:
        The fitted :class:`Ellipse`.
    """
    P = as_points(points, 2, "points")
    if P.shape[0] < 5:
        raise ValueError(f"fit_ellipse needs at least 5 points, got {P.shape[0]}")
    if not np.all(np.isfinite(P)):
        raise ValueError("points must be finite")
    mean = P.mean(axis=0)
    (ux, uy), (w, h), ang_deg = cv2.fitEllipse((P - mean).astype(np.float32))
    if not all(np.isfinite([ux, uy, w, h, ang_deg])) or min(w, h) <= 0.0:
        raise ValueError("fit_ellipse: degenerate point set (e.g. collinear points)")
    angle = np.deg2rad(ang_deg)
    if w >= h:
        a, b = 0.5 * w, 0.5 * h
    else:
        a, b = 0.5 * h, 0.5 * w
        angle += 0.5 * np.pi
    angle = float(np.mod(angle, np.pi))
    if angle >= np.pi:  # mod can round up to exactly pi
        angle = 0.0
    return Ellipse(float(ux + mean[0]), float(uy + mean[1]), float(a), float(b), angle)


def ellipse_points(e: Ellipse, n: int) -> np.ndarray:
    """Sample ``n`` points evenly in the parameter t on an ellipse.

    ``p(t) = c + a cos t [cos phi, sin phi] + b sin t [-sin phi, cos phi]``,
    t = 2 pi k / n, k = 0..n-1.

    Args:
        e: ellipse (pixels).
        n: number of points (>= 1).

    Returns:
        (n, 2) points (u, v), pixels.
    """
    if int(n) != n or n < 1:
        raise ValueError(f"n must be a positive integer, got {n}")
    t = np.linspace(0.0, 2.0 * np.pi, int(n), endpoint=False)
    c, s = np.cos(e.angle_rad), np.sin(e.angle_rad)
    x = e.a * np.cos(t)
    y = e.b * np.sin(t)
    return np.stack([e.cx + c * x - s * y, e.cy + s * x + c * y], axis=1)


def _fit_plane_svd(P: np.ndarray) -> tuple[np.ndarray, float]:
    """Total-least-squares plane through (M, 3) points: unit normal and offset d."""
    centroid = P.mean(axis=0)
    _, _, Vt = np.linalg.svd(P - centroid, full_matrices=False)
    n = Vt[-1]
    return n, float(-n @ centroid)


def _orient(n: np.ndarray, d: float) -> tuple[np.ndarray, float]:
    """Canonical sign: d > 0 (normal towards the frame origin); if d ~ 0, largest |n_i| > 0."""
    if abs(d) > 1e-12:
        flip = d < 0.0
    else:
        flip = n[int(np.argmax(np.abs(n)))] < 0.0
    return (-n, -d) if flip else (n, d)


def ransac_plane(
    points: np.ndarray,
    threshold_m: float,
    iterations: int = 200,
    rng: np.random.Generator | None = None,
    refits: int = 0,
) -> tuple[np.ndarray, float, np.ndarray]:
    """Robust plane ``n . x + d = 0`` by RANSAC on 3-point samples, then an SVD refit.

    Each iteration fits a plane through 3 random points and counts the points within
    ``threshold_m`` of it; the best hypothesis's inliers are refit by SVD (total least
    squares), and the returned mask holds the points within ``threshold_m`` of that refit
    plane. Rows containing NaN/inf (e.g. invalid depth pixels) are ignored and never inliers.

    Sign convention: the normal points towards the origin of the points' frame (d > 0),
    e.g. towards the camera for camera-frame points; if the plane passes through the
    origin, its largest component is positive.

    Args:
        points: (N, 3) points, metres (an (H, W, 3) cloud can be passed as ``P.reshape(-1, 3)``).
        threshold_m: inlier distance threshold, metres (> 0).
        iterations: number of RANSAC hypotheses (>= 1).
        rng: randomness source; None means ``np.random.default_rng(0)``, so results are
            always reproducible.
        refits: further SVD refits, each on the points within ``threshold_m`` of the last
            plane. The first refit uses the inliers of a 3-point hypothesis; with a threshold
            of ~2 noise sigmas they are a biased sample (a 13 mm-wide face under 1 mm depth
            noise came out 1.7 deg tilted); refitting on the refit plane's own inliers removes
            most of that bias.

    Returns:
        (normal (3,) unit vector, d in metres, inlier_mask (N,) bool).
    """
    P = as_points(points, 3, "points")
    if not threshold_m > 0.0:
        raise ValueError(f"threshold_m must be > 0, got {threshold_m}")
    if int(iterations) != iterations or iterations < 1:
        raise ValueError(f"iterations must be a positive integer, got {iterations}")
    rng = np.random.default_rng(0) if rng is None else rng
    valid_idx = np.flatnonzero(np.all(np.isfinite(P), axis=1))
    if valid_idx.size < 3:
        raise ValueError(f"ransac_plane needs at least 3 finite points, got {valid_idx.size}")
    Q = P[valid_idx]
    m = Q.shape[0]

    # All hypotheses at once: (iterations, 3) sample indices -> normals.
    samples = np.stack([rng.choice(m, size=3, replace=False) for _ in range(int(iterations))])
    a, b, c = Q[samples[:, 0]], Q[samples[:, 1]], Q[samples[:, 2]]
    normals = np.cross(b - a, c - a)
    norms = np.linalg.norm(normals, axis=1)
    scale = np.maximum(np.linalg.norm(b - a, axis=1) * np.linalg.norm(c - a, axis=1), 1e-300)
    good = norms > 1e-9 * scale  # drop (near-)collinear samples
    if not np.any(good):
        raise ValueError("ransac_plane: all samples were collinear; points do not span a plane")
    normals = normals[good] / norms[good, None]
    offsets = -np.einsum("ij,ij->i", normals, a[good])

    best_count, best_k = -1, 0
    chunk = max(1, 2_000_000 // m)  # bound the (m, chunk) distance matrix
    for start in range(0, normals.shape[0], chunk):
        dist = np.abs(Q @ normals[start : start + chunk].T + offsets[start : start + chunk])
        counts = np.count_nonzero(dist <= threshold_m, axis=0)
        k = int(np.argmax(counts))
        if counts[k] > best_count:
            best_count, best_k = int(counts[k]), start + k

    inl = np.abs(Q @ normals[best_k] + offsets[best_k]) <= threshold_m
    n, d = _fit_plane_svd(Q[inl]) if np.count_nonzero(inl) >= 3 else (normals[best_k], offsets[best_k])
    for _ in range(int(refits)):
        inl = np.abs(Q @ n + d) <= threshold_m
        if np.count_nonzero(inl) < 3:
            break
        n, d = _fit_plane_svd(Q[inl])
    n, d = _orient(n, float(d))
    mask = np.zeros(P.shape[0], dtype=bool)
    mask[valid_idx] = np.abs(Q @ n + d) <= threshold_m
    return n, d, mask


def rotation_from_keypoints(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Object orientation from three 3-D keypoints (EA-CTFVS Algorithm 1).

    As in the seed, with keypoints K = {k1, k2, k3} = {p0, p1, p2}: k1 (``p0``) is the
    centre of the hole (the frame origin, t = k1); the x axis points from k1 to k2
    (``v_x = p1 - p0``), the y axis from k1 to k3 (``v_y = p2 - p0``), and
    ``v_z = v_x x v_y``; each is normalized and ``R = [v_x v_y v_z]`` (as columns).

    Algorithm 1 stops there, which is a rotation only when v_x is perpendicular to v_y.
    Here that matrix is then projected onto SO(3) with :func:`orthonormalize` (SVD,
    nearest rotation in the Frobenius norm, sharing the error between x and y); its
    determinant is positive by construction, so the result is a proper rotation.

    Args:
        p0: (3,) keypoint k1, the origin (hole centre), in any frame (e.g. camera C), metres.
        p1: (3,) keypoint k2, along the object's +x axis from p0.
        p2: (3,) keypoint k3, along the object's +y axis from p0.

    Returns:
        (3, 3) rotation ``R`` whose columns are the object's axes in the keypoints' frame
        (i.e. ``R_FO`` when the keypoints are given in frame F).

    >>> import numpy as np
    >>> R = rotation_from_keypoints([0, 0, 0], [0, 2, 0], [-1, 0, 0])  # x -> +y, y -> -x
    >>> np.allclose(R, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    True
    """
    k1 = as_array(p0, (3,), "p0")
    k2 = as_array(p1, (3,), "p1")
    k3 = as_array(p2, (3,), "p2")
    vx = k2 - k1
    vy = k3 - k1
    vz = np.cross(vx, vy)
    nx, ny, nz = (float(np.linalg.norm(v)) for v in (vx, vy, vz))
    if not (np.isfinite([nx, ny, nz]).all() and nx > 0.0 and ny > 0.0 and nz > 1e-12 * nx * ny):
        raise ValueError("rotation_from_keypoints: keypoints are coincident or collinear")
    M = np.stack([vx / nx, vy / ny, vz / nz], axis=1)
    return orthonormalize(M)
