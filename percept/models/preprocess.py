"""The one image preprocessing of the perception networks, shared by training and inference.

Training (:mod:`percept.models.training.data`) and the inference API
(:mod:`percept.perception.learned`) both turn a camera image into a network input with
these functions, so a model sees at run time exactly what it saw in training:

1. :func:`image_to_tensor`: (H, W, 3) uint8 RGB -> (3, H, W) float32 in [0, 1] (``/ 255``,
   the datasets' own conversion; a float image in [0, 1] is taken as it is).
2. For the Siamese M_ei input only: multiply by the OBB mask (1 inside the quadrilateral of
   the receptacle's top-face corners, :func:`obb_mask`), at the image's own size, before
   resizing -- the order of the ``pose_pairs`` dataset.
3. :func:`resize_image`: to the network input (h, w) by bilinear interpolation with
   antialiasing (``align_corners=False``); masks nearest. No resize when the sizes agree.

Pixel coordinates (u right, v down, pixel (v, u) covering [u, u+1) x [v, v+1)) scale by
``size / original`` under this resize (:func:`resize_sample` scales labels that way), so
points predicted at the network input map back by :func:`scale_back` (``original / size``).
"""
from __future__ import annotations

import numpy as np
import torch
from torch.nn import functional as F


def image_to_tensor(rgb: np.ndarray) -> torch.Tensor:
    """(H, W, 3) RGB -> (3, H, W) float32 in [0, 1]. uint8 is divided by 255 (as the datasets
    do); a float image must already be in [0, 1] (checked) and is only transposed."""
    a = np.asarray(rgb)
    if a.ndim != 3 or a.shape[2] != 3:
        raise ValueError(f"expected an (H, W, 3) RGB image, got shape {a.shape}")
    t = torch.from_numpy(np.ascontiguousarray(a)).permute(2, 0, 1)
    if a.dtype == np.uint8:
        return t.float().div_(255.0)
    if not np.issubdtype(a.dtype, np.floating):
        raise ValueError(f"RGB image of dtype {a.dtype}: expected uint8 or float in [0, 1]")
    t = t.float()
    if t.numel() and (float(t.min()) < 0.0 or float(t.max()) > 1.0):
        raise ValueError(f"float RGB image with values in [{float(t.min()):.3g}, {float(t.max()):.3g}], expected [0, 1]")
    return t.contiguous()


def obb_mask(corners: np.ndarray, height: int, width: int) -> torch.Tensor:
    """(1, H, W) float32 mask, 1 on pixels whose centre lies inside the quadrilateral
    ``corners`` (4, 2) px (u, v): the ``obb_mask`` the pose_pairs dataset stores."""
    from percept.data.labels import polygon_mask  # cv2; imported only where a mask is needed

    c = np.asarray(corners, np.float64)
    if c.shape != (4, 2):
        raise ValueError(f"OBB corners must be (4, 2) pixels, got shape {c.shape}")
    return torch.from_numpy(polygon_mask(c, int(height), int(width))).float()[None]


def resize_image(x: torch.Tensor, size: tuple[int, int], nearest: bool = False) -> torch.Tensor:
    """(C, H, W) -> (C, h, w) = ``size``: bilinear with antialiasing (``nearest`` for masks);
    returned unchanged when the size already agrees."""
    if tuple(x.shape[-2:]) == tuple(size):
        return x
    mode = "nearest" if nearest else "bilinear"
    kw = {} if nearest else {"align_corners": False, "antialias": True}
    return F.interpolate(x[None], size=tuple(size), mode=mode, **kw)[0]


def network_input(image: torch.Tensor, size: tuple[int, int], mask: torch.Tensor | None = None) -> torch.Tensor:
    """The network input of one (3, H, W) float image: times ``mask`` (1, H, W) when given
    (M_ei), then resized to ``size`` (h, w). The function training and inference share."""
    if mask is not None:
        image = image * mask
    return resize_image(image, size)


def resize_sample(s: dict, size: tuple[int, int]) -> dict:
    """Resize the images / masks of one dataset sample to ``size`` (H, W) in place; scale its
    pixel labels (corners, keypoints) by ``size / original``. Returns the sample."""
    keys = [k for k in ("image", "image_a", "image_b") if k in s]
    h0, w0 = s[keys[0]].shape[-2:]
    if (h0, w0) == tuple(size):
        return s
    for k in keys:
        s[k] = network_input(s[k], size)  # a pose_pairs image is already masked by its dataset
    for k in ("mask", "mask_a", "mask_b", "depth"):
        if k in s:
            s[k] = resize_image(s[k], size, nearest=True)
    scale = torch.tensor([size[1] / w0, size[0] / h0])
    for k in ("corners", "keypoints"):
        if k in s:
            s[k] = s[k] * scale
    return s


def scale_back(points: np.ndarray, size: tuple[int, int], original: tuple[int, int]) -> np.ndarray:
    """Pixel points (..., 2) (u, v) at the network input ``size`` (h, w) -> the image's own
    pixels at ``original`` (H, W): times (W / w, H / h)."""
    s = np.array([original[1] / size[1], original[0] / size[0]], np.float64)
    return np.asarray(points, np.float64) * s


def round_size(size: tuple[int, int], multiple: int) -> tuple[int, int]:
    """(H, W) rounded to the nearest multiple (at least one multiple)."""
    return tuple(max(multiple, int(round(v / multiple)) * multiple) for v in size)


__all__ = ["image_to_tensor", "network_input", "obb_mask", "resize_image", "resize_sample", "round_size",
           "scale_back"]
