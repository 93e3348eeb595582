"""Small numeric helpers of the tracker: projection with its Jacobian, depth look-ups at
pixels, robust (IRLS) weights. Pixel and frame conventions: docs/conventions.md."""
from __future__ import annotations

import numpy as np

from percept.geometry.camera import Intrinsics


def robust_weights(r: np.ndarray, k: float, kind: str) -> np.ndarray:
    """IRLS weights of normalised residuals r: Huber (1 inside k, k/|r| outside) or
    Tukey's biweight ((1 - (r/k)^2)^2 inside k, 0 outside: gross outliers drop out)."""
    a = np.abs(r)
    if kind == "tukey":
        return np.where(a < k, (1.0 - (a / k) ** 2) ** 2, 0.0)
    return np.where(a <= k, 1.0, k / np.maximum(a, 1e-12))


def project_with_jacobian(P: np.ndarray, K: Intrinsics) -> tuple[np.ndarray, np.ndarray]:
    """uv (N, 2) of camera points P (N, 3) and the projection Jacobian (N, 2, 3)."""
    X, Y, Z = P[:, 0], P[:, 1], np.maximum(P[:, 2], 1e-6)
    uv = np.stack([K.fx * X / Z + K.cx, K.fy * Y / Z + K.cy], axis=1)
    J = np.zeros((len(P), 2, 3))
    J[:, 0, 0] = K.fx / Z
    J[:, 0, 2] = -K.fx * X / Z**2
    J[:, 1, 1] = K.fy / Z
    J[:, 1, 2] = -K.fy * Y / Z**2
    return uv, J


def depth_points_at(depth: np.ndarray, K: Intrinsics, col: np.ndarray, row: np.ndarray) -> np.ndarray:
    """Back-projected points (..., 3) in C of pixels (row, col) (pixel centres); NaN where
    there is no return or the pixel is outside the image."""
    inside = (col >= 0) & (col < K.width) & (row >= 0) & (row < K.height)
    z = depth[np.where(inside, row, 0), np.where(inside, col, 0)].astype(float)
    z = np.where(inside & (z > 0), z, np.nan)
    return np.stack([(col + 0.5 - K.cx) * z / K.fx, (row + 0.5 - K.cy) * z / K.fy, z], axis=-1)
