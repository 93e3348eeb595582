"""Classical threshold segmentation of ring B (the baseline Yan et al. replace by the U-Net).

The seed: "Another method is to obtain the ring area via threshold segmentation. But the gray
value of the ring area is not evenly distributed due to the influence of light. Therefore, it
is difficult to accurately segment the ring area with threshold segmentation." This is that
method: grey = mean of R, G, B; one global Otsu threshold over the image; the bright pixels
form the mask. It has the same call shape as
:class:`percept.perception.learned.RingSegmenter` (an object with ``__call__(rgb) ->
Segmentation``), so :mod:`percept.perception.ring_features` runs unchanged on its output; the
"probability" is a soft step of the grey value around the threshold (width ``soft`` grey
levels), so the sub-pixel contour step sees the same kind of map.

>>> import numpy as np
>>> img = np.zeros((20, 30, 3), np.uint8); img[5:15, 5:25] = 200
>>> seg = ThresholdSegmenter()(img)
>>> int(seg.mask.sum()), bool(seg.mask[10, 10]), bool(seg.mask[0, 0])
(200, True, False)
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from percept.perception.learned import Segmentation

__all__ = ["ThresholdSegmenter"]


@dataclass
class ThresholdSegmenter:
    """soft: width of the soft step around the Otsu threshold (grey levels, > 0)."""

    soft: float = 4.0

    def __call__(self, rgb: np.ndarray, camera_preset: str | None = None) -> Segmentation:
        rgb = np.asarray(rgb)
        if rgb.ndim != 3 or rgb.shape[2] != 3:
            raise ValueError(f"ThresholdSegmenter needs an (H, W, 3) image, got {rgb.shape}")
        grey = rgb.astype(np.float32).mean(axis=2)
        t, _ = cv2.threshold(grey.astype(np.uint8), 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
        p = 1.0 / (1.0 + np.exp(-(grey - (t + 0.5)) / self.soft))
        return Segmentation(mask=p > 0.5, probability=p.astype(np.float32))
