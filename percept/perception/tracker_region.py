"""Region (colour) modality of the tracker: colour histograms and correspondence lines.

As in ICG / SRT3D, the object's silhouette is probed along short lines through the
projected contour points, in the direction of the silhouette's outward normal. Pixel
colours along a line give per-pixel foreground probabilities from two colour histograms
(object, background); a step model along the line (foreground before the edge,
background after it) gives a distribution over where the silhouette edge really is.
Its mean and variance become a 1-D Gaussian residual for the Gauss-Newton step.
"""
from __future__ import annotations

import numpy as np

#: Probabilities are clipped to [P_MIN, 1 - P_MIN]: one odd pixel cannot veto an edge.
P_MIN = 0.02


class ColourHistograms:
    """Foreground / background colour histograms over RGB quantised to ``bins`` levels
    per channel (``bins**3`` cells), normalised to probabilities."""

    def __init__(self, bins: int = 16):
        if not 2 <= bins <= 64:
            raise ValueError(f"histogram bins must be in [2, 64], got {bins}")
        self.bins = int(bins)
        self.fg: np.ndarray | None = None
        self.bg: np.ndarray | None = None

    def index(self, rgb: np.ndarray) -> np.ndarray:
        """Histogram cell of each (..., 3) uint8 colour."""
        q = rgb.astype(np.int64) * self.bins // 256
        return (q[..., 0] * self.bins + q[..., 1]) * self.bins + q[..., 2]

    def update(self, fg_idx: np.ndarray, bg_idx: np.ndarray, rate_fg: float, rate_bg: float) -> None:
        """Blend in the colours seen inside (``fg_idx``) and outside (``bg_idx``) the
        silhouette at the current pose; the first update replaces the (empty) histograms."""
        n = self.bins**3
        for name, idx, rate in (("fg", fg_idx, rate_fg), ("bg", bg_idx, rate_bg)):
            h = np.bincount(idx.ravel(), minlength=n).astype(float) + 1e-3  # a little smoothing
            h /= h.sum()
            old = getattr(self, name)
            setattr(self, name, h if old is None else (1.0 - rate) * old + rate * h)

    @property
    def ready(self) -> bool:
        return self.fg is not None

    def foreground_probability(self, idx: np.ndarray) -> np.ndarray:
        """p(foreground | colour) for histogram cells ``idx``, clipped to [P_MIN, 1 - P_MIN]."""
        pf, pb = self.fg[idx], self.bg[idx]
        return np.clip(pf / (pf + pb), P_MIN, 1.0 - P_MIN)


def line_samples(centres: np.ndarray, normals: np.ndarray, n_samples: int, step: float) -> tuple[np.ndarray, np.ndarray]:
    """Pixel positions along correspondence lines.

    centres: (L, 2) continuous (u, v) of the projected contour points; normals: (L, 2)
    unit outward image normals; ``n_samples`` samples ``step`` pixels apart, centred on
    the contour. Returns offsets (n,) in pixels (negative = inside) and positions (L, n, 2)."""
    s = (np.arange(n_samples) - (n_samples - 1) / 2.0) * step
    return s, centres[:, None, :] + s[None, :, None] * normals[:, None, :]


def gather_pixels(img: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nearest pixel values of ``img`` (H, W, ...) at continuous ``uv`` (..., 2), and a
    mask of positions inside the image (outside ones read pixel 0)."""
    h, w = img.shape[:2]
    col = np.floor(uv[..., 0]).astype(np.int64)
    row = np.floor(uv[..., 1]).astype(np.int64)
    inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
    return img[np.where(inside, row, 0), np.where(inside, col, 0)], inside


def pixel_offsets(centres: np.ndarray, normals: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Offsets (L, n) along each line of the centres of the pixels sampled at ``uv``
    (L, n, 2): the sub-pixel positions the nearest-pixel samples really have."""
    pc = np.floor(uv) + 0.5
    return np.einsum("lnk,lk->ln", pc - centres[:, None, :], normals)


def edge_distribution(pf: np.ndarray, s: np.ndarray, step: float, amplitude: float = 0.45,
                      slope: float = 0.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where along each line the silhouette edge lies, under a smoothed step model.

    pf: (L, n) foreground probabilities of the pixels sampled along the lines; s: (L, n)
    their centres' offsets along the line (pixels, negative = inside), which need not be
    evenly spaced (nearest pixels of evenly spaced samples), so the model sees sub-pixel
    positions. An edge at offset e makes a pixel at s foreground with probability
    ``h = 0.5 - amplitude * tanh((s - e) / (2 slope step))`` (ICG's smoothed step); the
    likelihood of e is ``prod_k (h pf_k + (1 - h)(1 - pf_k))``, evaluated on a grid of a
    quarter ``step`` across the line. Returns the posterior mean (L,) and variance (L,)
    of e (pixels) and the posterior probability (L,) of ``|e| <= step`` (a quality score)."""
    lo, hi = float(s.min()), float(s.max())
    e = np.arange(np.floor(lo / step * 4) / 4, hi / step + 1e-9, 0.25) * step
    if len(e) < 2:
        e = np.array([lo, hi])
    h = 0.5 - amplitude * np.tanh((s[:, :, None] - e[None, None, :]) / (2.0 * slope * step))  # (L, n, m)
    lik = h * pf[:, :, None] + (1.0 - h) * (1.0 - pf[:, :, None])
    ll = np.log(lik).sum(axis=1)  # (L, m)
    ll -= ll.max(axis=1, keepdims=True)
    p = np.exp(ll)
    p /= p.sum(axis=1, keepdims=True)
    mean = p @ e
    var = p @ (e * e) - mean**2
    near = p[:, np.abs(e) <= step].sum(axis=1)
    return mean, np.maximum(var, 0.0), near
