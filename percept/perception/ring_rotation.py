"""The hybrid servo's ring rotation refined by registering the ring area of the desired image
onto the current one (our addition to seed 002's groove angles; angles in rad, images (H, W)
grey, pixel coordinates with centres at +0.5). :func:`refine_rotation` is what
:mod:`percept.control.hybrid_vs` calls near convergence."""
from __future__ import annotations

import cv2
import numpy as np

from percept.geometry.camera import Intrinsics
from percept.perception.ring_features import RingFeatures, wrap


def _band_mask(shape: tuple[int, int], f: RingFeatures, outer_px: float, inner_px: float) -> np.ndarray:
    """(H, W) uint8: 1 between the inner ellipse shrunk by ``inner_px`` and the outer one grown
    by ``outer_px``."""
    m = np.zeros(shape, np.uint8)
    for e, grow, val in ((f.outer, outer_px, 1), (f.inner, -inner_px, 0)):
        # cv2 draws in pixel-index coordinates (centres at integers): ours are shifted by 0.5
        cv2.ellipse(m, ((e.cx - 0.5, e.cy - 0.5), (2 * (e.a + grow), 2 * (e.b + grow)), float(np.rad2deg(e.angle_rad))),
                    val, -1)
    return m


def local_contrast(img: np.ndarray, sigma_px: float = 2.0, floor: float = 2.0) -> np.ndarray:
    """(H, W) float32: ``img`` minus its local mean over a Gaussian of ``sigma_px``, divided by
    the local standard deviation (at least ``floor``, in ``img``'s units), so the edges stay and
    smooth shading and gain changes (another key light) go."""
    g = np.asarray(img, np.float32)
    m = cv2.GaussianBlur(g, (0, 0), sigma_px)
    v = cv2.GaussianBlur((g - m) ** 2, (0, 0), sigma_px)
    return (g - m) / np.sqrt(v + floor ** 2)


def refine_rotation(cur_img: np.ndarray, des_img: np.ndarray, cur: RingFeatures, des: RingFeatures, K: Intrinsics,
                    coarse: float, margin_px: float = 1.5, inner_margin_px: float = 4.0,
                    iterations: int = 100, max_change_deg: float = 0.75) -> float | None:
    """The ring's rotation about the optical axis (rad, ``current ~ desired + delta`` as in
    :func:`match_grooves`) refined by registering the whole ring area of the desired image onto
    the current one; None if the registration fails (then keep ``coarse``).

    Not in the seed, an addition of ours. The seed takes the mean parameter angle of each
    groove (eq. 4); at 192 x 125 the grooves are 3-8 px wide and 0.1 deg is 0.05 px at their
    radius, so each groove's angle jumps by 0.5-1.5 deg with the pixel grid and the matched
    rotation by 0.1-0.7 deg (measured). Here the grey images (float, any scale) within
    the ring (``_band_mask``: ``margin_px`` beyond the outer ellipse, where the background
    starts, and ``inner_margin_px`` into the bore, still B) are aligned by an
    affine warp maximising the enhanced correlation coefficient (``cv2.findTransformECC``:
    invariant to the images' gain and offset), started from ``coarse`` about the ellipse
    centres, so all groove and ring edges fit at once, sub-pixel; the rotation is read in
    normalised image coordinates (this camera's pixels are not square). ``coarse`` (from the
    groove matching) must be within a few degrees: the caller uses this near convergence; a
    result more than ``max_change_deg`` from it is refused (None: a registration misled, e.g.
    by a shadow; the groove angles are within ~0.5 deg)."""
    S = np.diag([K.fx, K.fy])
    c, s_ = np.cos(coarse), np.sin(coarse)
    A = S @ np.array([[c, -s_], [s_, c]]) @ np.linalg.inv(S)  # the rotation in pixel coordinates
    t = cur.centre_uv - A @ des.centre_uv  # des centre -> cur centre (same 0.5 convention both sides)
    W = np.hstack([A, t[:, None]]).astype(np.float32)
    # cv2 pixel-index coordinates: x_idx = u - 0.5 on both sides, so t' = t + (A - I) (0.5, 0.5)
    W[:, 2] += ((A - np.eye(2)) @ np.array([0.5, 0.5])).astype(np.float32)
    crit = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, iterations, 1e-6)
    try:
        _, W = cv2.findTransformECC(np.asarray(des_img, np.float32), np.asarray(cur_img, np.float32), W,
                                    cv2.MOTION_AFFINE, crit, _band_mask(cur_img.shape[:2], cur, margin_px, inner_margin_px), 3)
    except cv2.error:
        return None
    An = np.linalg.inv(S) @ W[:, :2].astype(float) @ S
    delta = float(np.arctan2(An[1, 0] - An[0, 1], An[0, 0] + An[1, 1]))
    return delta if abs(wrap(delta - coarse)) < np.deg2rad(max_change_deg) else None


__all__ = ["local_contrast", "refine_rotation"]
