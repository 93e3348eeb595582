"""Hole blob detector for the visual likelihood (DLR seed Sec. 4.5, eq. 7).

A thin wrapper of OpenCV's ``cv2.SimpleBlobDetector`` on a grey image: the hole's opening
seen from above is a dark, compact region. The measurement is the centre of the
largest accepted blob in continuous pixel coordinates (docs/conventions.md: the pixel at
row v, column u covers [u, u+1) x [v, v+1)); OpenCV reports centres on the pixel-index
grid (pixel centre = integer), hence the + 0.5. ``None`` means no detection (a lost blob).
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass
class BlobParams:
    """Detector settings (pixels). dark: look for dark blobs on a lighter background.
    min_area / max_area: blob area bounds, px^2. min_circularity: 0 accepts any shape
    (a square hole is 0.785 circular), min_convexity / min_inertia likewise 0..1."""

    dark: bool = True
    min_area: float = 50.0
    max_area: float = 1e6
    min_circularity: float = 0.5
    min_convexity: float = 0.8
    min_inertia: float = 0.3
    threshold_step: float = 10.0
    min_threshold: float = 10.0
    max_threshold: float = 220.0

    def __post_init__(self) -> None:
        if not 0 < self.min_area < self.max_area:
            raise ValueError(f"BlobParams needs 0 < min_area < max_area, got {self.min_area}, {self.max_area}")


class BlobDetector:
    """``detect(image)`` -> (u, v) px of the largest blob, or None."""

    def __init__(self, params: BlobParams | None = None):
        self.params = p = params or BlobParams()
        cv = cv2.SimpleBlobDetector_Params()
        cv.filterByColor = True
        cv.blobColor = 0 if p.dark else 255
        cv.filterByArea = True
        cv.minArea, cv.maxArea = float(p.min_area), float(p.max_area)
        cv.filterByCircularity = p.min_circularity > 0
        cv.minCircularity = float(p.min_circularity)
        cv.filterByConvexity = p.min_convexity > 0
        cv.minConvexity = float(p.min_convexity)
        cv.filterByInertia = p.min_inertia > 0
        cv.minInertiaRatio = float(p.min_inertia)
        cv.thresholdStep = float(p.threshold_step)
        cv.minThreshold, cv.maxThreshold = float(p.min_threshold), float(p.max_threshold)
        self._det = cv2.SimpleBlobDetector_create(cv)

    def detect_all(self, image: np.ndarray) -> list[tuple[float, float, float]]:
        """All accepted blobs as (u, v, diameter) px, largest first. image: (H, W) or
        (H, W, 3) uint8 (RGB)."""
        img = np.asarray(image)
        if img.ndim == 3:
            img = cv2.cvtColor(np.ascontiguousarray(img), cv2.COLOR_RGB2GRAY)
        if img.dtype != np.uint8:
            raise ValueError(f"blob detector needs a uint8 image, got {img.dtype}")
        kps = self._det.detect(img)
        blobs = [(k.pt[0] + 0.5, k.pt[1] + 0.5, k.size) for k in kps]
        return sorted(blobs, key=lambda b: -b[2])

    def detect(self, image: np.ndarray) -> np.ndarray | None:
        """(2,) centre (u, v) px of the largest blob, or None when there is none."""
        blobs = self.detect_all(image)
        return None if not blobs else np.array(blobs[0][:2])
