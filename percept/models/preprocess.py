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
   Or, for a Siamese model trained with ``data.crop`` (h, w): no resize but a crop of the
   full-resolution image, the same window in both images of a pair, placed on the reference
   image A's box (:func:`crop_window`, :func:`crop_image`): the detail a sub-millimetre offset
   needs (0.33-0.45 mm per pixel at the bottleneck at 640 x 480) at a small input.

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


def crop_window(corners: np.ndarray, crop: tuple[int, int], image_size: tuple[int, int]) -> tuple[int, int]:
    """Top-left pixel (row, col) of the crop (h, w) centred on the mean of ``corners`` (4, 2) px
    (u, v), rounded to whole pixels (a crop moves no pixel: sub-pixel detail is kept) and kept
    inside the image (H, W)."""
    (h, w), (H, W) = (int(crop[0]), int(crop[1])), (int(image_size[0]), int(image_size[1]))
    if h > H or w > W:
        raise ValueError(f"crop {h}x{w} px is larger than the {H}x{W} image")
    c = np.asarray(corners, np.float64).reshape(-1, 2).mean(0)
    if not np.all(np.isfinite(c)):
        raise ValueError("crop_window: box corners are not finite")
    row = int(np.clip(np.floor(c[1] - h / 2 + 0.5), 0, H - h))
    col = int(np.clip(np.floor(c[0] - w / 2 + 0.5), 0, W - w))
    return row, col


def crop_image(x: torch.Tensor, window: tuple[int, int], crop: tuple[int, int]) -> torch.Tensor:
    """(C, H, W) -> (C, h, w): the pixels of ``crop`` (h, w) at top-left ``window`` (row, col)."""
    r, c = int(window[0]), int(window[1])
    return x[..., r:r + int(crop[0]), c:c + int(crop[1])]


def crop_pair(s: dict, crop: tuple[int, int]) -> dict:
    """Crop image_a / image_b and mask_a / mask_b of one pose_pairs sample in place, all at the
    window of image A's box (``corners_a``); the corners are shifted into the crop."""
    window = crop_window(s["corners_a"].numpy(), crop, tuple(s["image_a"].shape[-2:]))
    for k in ("image_a", "image_b", "mask_a", "mask_b"):
        if k in s:
            s[k] = crop_image(s[k], window, crop)
    shift = torch.tensor([window[1], window[0]], dtype=torch.float32)
    for k in ("corners_a", "corners_b"):
        if k in s:
            s[k] = s[k] - shift
    s["window"] = torch.tensor(window)
    return s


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


__all__ = ["crop_image", "crop_pair", "crop_window", "image_to_tensor", "network_input", "obb_mask", "resize_image", "resize_sample", "round_size",
           "scale_back"]
