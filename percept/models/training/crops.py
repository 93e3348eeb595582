"""Training samples of the second-stage box head (:mod:`percept.models.obb_refine`).

Each obb_keypoints sample gives one crop: its true box, turned by 180 deg with probability
1/2 (the polarity label), jittered as the first stage errs (``jitter_*`` of the model
config), cut from the full-resolution image by :func:`crop_images`, colour-jittered for
training. Validation and test draw their turn and jitter from a generator seeded by the
sample index, so their metrics compare across epochs and runs.
"""
from __future__ import annotations

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset

from percept.models.obb_refine import ObbRefineConfig, crop_images, crop_targets, crop_transform, jitter_box
from percept.models.training.config import AugmentConfig


class BoxCrops(Dataset):
    """base: obb_keypoints samples (a Subset of ObbKeypointDataset). Items: image (3, h, w)
    crop; A (2, 3) crop -> image px; class_id; polarity () float; corners / keypoints (8,)
    crop px from the crop centre (the input's order); keypoints_vis (4,); and the true
    corners_img / keypoints_img (4, 2) image px for metrics; visible () the fraction of the
    true box's area covered by the receptacle's instance mask (:func:`visible_fraction`)."""

    def __init__(self, base: Dataset, cfg: ObbRefineConfig, augment: AugmentConfig | None, seeded: bool):
        self.base, self.cfg, self.augment, self.seeded = base, cfg, augment, seeded

    def __len__(self) -> int:
        return len(self.base)

    def __getitem__(self, i: int) -> dict:
        from percept.models.training.data import color_jitter  # data imports this module

        s = self.base[i]
        g = torch.Generator().manual_seed(1_000_003 * int(i) + 17) if self.seeded else None
        turned = bool(torch.rand((), generator=g) < 0.5)
        true_c, true_k = s["corners"].float(), s["keypoints"].float()
        given = torch.roll(true_c, -2, 0) if turned else true_c  # the box turned by 180 deg: corner k -> k + 2
        A = crop_transform(jitter_box(given, self.cfg, g)[None], self.cfg)
        crop = crop_images(s["image"], A, self.cfg.crop_size)[0]
        if self.augment is not None and self.augment.enabled:
            crop = color_jitter(crop, self.augment, g)
        t = crop_targets(true_c[None], true_k[None], s["keypoints_vis"][None], torch.tensor([turned]), A, self.cfg)
        return {"image": crop, "A": A[0], "class_id": s["class_id"], "polarity": t["polarity"][0],
                "corners": t["corners"][0], "keypoints": t["keypoints"][0], "keypoints_vis": t["keypoints_vis"][0],
                "corners_img": true_c, "keypoints_img": true_k, "keypoints_vis_img": s["keypoints_vis"],
                "visible": torch.tensor(visible_fraction(s["mask"], true_c), dtype=torch.float32)}


def visible_fraction(mask: torch.Tensor, corners: torch.Tensor) -> float:
    """Fraction of the (4, 2) px box's pixels where the (1, H, W) or (H, W) instance mask is
    set: 1 in a clear view, 0 when the held plug or the image edge hides the receptacle."""
    m = np.asarray(mask).reshape(mask.shape[-2:]) > 0
    poly = np.zeros(m.shape, np.uint8)
    cv2.fillPoly(poly, [np.round(np.asarray(corners, np.float64)).astype(np.int32)], 1)
    area = int(poly.sum())
    return float((m & (poly > 0)).sum() / area) if area else 0.0
