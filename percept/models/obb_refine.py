"""Second stage of the oriented-box detector: class, polarity and refined points from a
box-aligned crop (EA-CTFVS coarse stage, seed 004; our addition to the seed's single stage).

Why a second stage. The single-stage ``obb_keypoint`` detector finds the receptacle's box
well (1.9 deg box angle at 320 x 240) but, at its stride-4 heat map, names the class right in
only 60 % of views and the polarity (which end of the box is corner0) at chance: the three
D-subs share one 24.5 mm flange height, and a D-sub's shell is a trapezoid whose wide and
narrow sides differ by 2.8 mm, one or two pixels at 320 x 240. This head looks again at one
box: the image is resampled (bilinear) into a (h, w) = ``crop_size`` window whose x axis runs
along the box's corner0 -> corner1 edge and whose scale puts the box's short side (the flange
height, the same for every class) at ``short_side_px`` crop pixels. Every box is therefore
seen upright and at one metric scale, about 0.77 mm per crop pixel at the defaults, so that

* the class is the part's length in the crop (41 / 49 / 63 mm for A1 / A2 / A3, i.e. 53 / 64 /
  82 crop px) and its pin rows, seen whole;
* the polarity is one binary decision on an upright trapezoid: is the wide side at the
  crop's top or bottom ("the given corner order is the true one turned by 180 deg");
* the corners and keypoints are regressed again in crop pixels, relative to the window.

Frames. Crop pixel (x, y) covers [x, x+1) x [y, y+1), x right along the box's x axis; the
map to image pixels (u right, v down, the dataset's convention) is the affine
``p_img = centre + k R(theta) (p_crop - (w/2, h/2))`` with ``k`` image px per crop px
(:func:`crop_transform`). Outputs are in crop px (``offset_scale`` px per unit) and in the
given corner order; :func:`apply_refinement` maps them back and undoes the 180-deg turn where
the polarity says so (kp1 / kp3 swap and kp2 reflects in kp0, as in the detector).

Training (``percept.models.training``): on obb_keypoints samples, the true box jittered the
way the first stage errs (``jitter_*``: centre shift as a fraction of the short side, angle,
scale) and turned by 180 deg half the time; colour jitter on top.
Input (N, in_channels, h, w) RGB in [0, 1].
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from percept.models.base import register_model
from percept.models.obb_keypoint import VIS_TURN, Detection, _conv, turn_corners, turn_keypoints, wing_loss

N_POINTS = 4


@dataclass
class ObbRefineConfig:
    """in_channels: 3 (RGB). num_classes: receptacle classes (A1, A2, A3). crop_size: (h, w)
    crop pixels. short_side_px: crop pixels spanned by the box's short side. width: channels of
    the first conv stage (stages 1, 2, 4, 8 x width, each halving the size). hidden: the fully
    connected layer. offset_scale: crop px per unit of the point outputs. Loss weights:
    polarity_weight (BCE), class_weight (CE), corner_weight (L1, crop px), keypoint_weight (Wing,
    crop px, wing_w / wing_eps). Training-only jitter of the true box: jitter_shift (centre,
    standard deviation as a fraction of the short side, clipped at 2 sigma), jitter_angle_deg
    (uniform +-), jitter_scale (log-uniform +-). min_visible: crops whose receptacle shows less
    than this fraction of its box (hidden behind the held plug: 14 % of obb_keypoints views show
    under 5 %) carry no class, polarity or point loss, and the metrics leave them out.
    antisymmetric_polarity: the polarity logit is f(crop) - f(crop turned by 180 deg) for the
    network's own polarity output f, so turning the crop flips the decision exactly and f only
    has to score "this looks the right way up" (twice the forward cost)."""

    in_channels: int = 3
    num_classes: int = 3
    crop_size: tuple[int, int] = (64, 128)
    short_side_px: float = 32.0
    width: int = 16
    hidden: int = 256
    offset_scale: float = 8.0
    polarity_weight: float = 1.0
    class_weight: float = 1.0
    corner_weight: float = 0.05
    keypoint_weight: float = 0.05
    wing_w: float = 5.0
    wing_eps: float = 1.0
    jitter_shift: float = 0.12
    jitter_angle_deg: float = 4.0
    jitter_scale: float = 0.12
    min_visible: float = 0.3
    antisymmetric_polarity: bool = False

    def __post_init__(self) -> None:
        self.crop_size = (int(self.crop_size[0]), int(self.crop_size[1]))
        h, w = self.crop_size
        if h % 16 or w % 16 or h < 16:
            raise ValueError(f"crop_size must be multiples of 16 (four stride-2 stages), got {self.crop_size}")
        if not 0 < self.short_side_px < h:
            raise ValueError(f"short_side_px must be in (0, crop height {h}), got {self.short_side_px}")
        if self.num_classes < 1 or self.width < 1 or self.hidden < 1:
            raise ValueError("num_classes, width and hidden must be >= 1")


@register_model
class ObbRefineNet(nn.Module):
    """(N, C, h, w) box-aligned crops -> {polarity (N,), classes (N, num_classes), corners
    (N, 8), keypoints (N, 8)}; points in units of ``offset_scale`` crop px, relative to the
    crop centre. The features are flattened, not pooled: where the corners are is the answer."""

    kind = "obb_refine"
    Config = ObbRefineConfig

    def __init__(self, config: ObbRefineConfig):
        super().__init__()
        self.config = cfg = config
        w = cfg.width
        chans = [cfg.in_channels, w, 2 * w, 4 * w, 8 * w]
        self.features = nn.Sequential(*[nn.Sequential(_conv(chans[i], chans[i + 1], 2), _conv(chans[i + 1], chans[i + 1]))
                                        for i in range(4)])
        h, wd = cfg.crop_size
        self.fc = nn.Sequential(nn.Flatten(), nn.Linear(8 * w * (h // 16) * (wd // 16), cfg.hidden), nn.ReLU(inplace=True))
        self.out = nn.Linear(cfg.hidden, 1 + cfg.num_classes + 4 * N_POINTS)
        nn.init.normal_(self.out.weight, std=1e-3)
        nn.init.zeros_(self.out.bias)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        if tuple(x.shape[-2:]) != self.config.crop_size:
            raise ValueError(f"obb_refine input {tuple(x.shape[-2:])}: expected crops of {self.config.crop_size}")
        y = self.out(self.fc(self.features(x)))
        c = self.config.num_classes
        pol = y[:, 0]
        if self.config.antisymmetric_polarity:
            pol = pol - self.out(self.fc(self.features(torch.flip(x, dims=(-2, -1)))))[:, 0]
        return {"polarity": pol, "classes": y[:, 1:1 + c], "corners": y[:, 1 + c:1 + c + 8],
                "keypoints": y[:, 1 + c + 8:]}

    def loss(self, outputs: dict, targets: dict) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        return refine_loss(outputs, targets, self.config)


# -- crop geometry ------------------------------------------------------------------------------

def box_frame(corners: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """(N, 4, 2) corners (image px, the detector's order) -> centre (N, 2), angle (N,) rad of
    the box's x axis (corner0 -> corner1 and corner3 -> corner2, averaged) in the image, and
    the short side (N,) px (the mean length of corner0 -> corner3 and corner1 -> corner2)."""
    c = corners
    ex = 0.5 * ((c[:, 1] - c[:, 0]) + (c[:, 2] - c[:, 3]))
    short = 0.5 * ((c[:, 3] - c[:, 0]).norm(dim=-1) + (c[:, 2] - c[:, 1]).norm(dim=-1))
    return c.mean(1), torch.atan2(ex[:, 1], ex[:, 0]), short


def crop_transform(corners: torch.Tensor, cfg: ObbRefineConfig) -> torch.Tensor:
    """(N, 4, 2) image-px corners -> (N, 2, 3) affine A with p_img = A @ [p_crop, 1] (crop px)."""
    centre, ang, short = box_frame(corners.float())
    k = short.clamp(min=1e-3) / cfg.short_side_px
    cs, sn = torch.cos(ang) * k, torch.sin(ang) * k
    R = torch.stack([torch.stack([cs, -sn], -1), torch.stack([sn, cs], -1)], -2)  # (N, 2, 2)
    h, w = cfg.crop_size
    half = torch.tensor([w / 2.0, h / 2.0], dtype=R.dtype)
    t = centre - (R @ half)
    return torch.cat([R, t[..., None]], -1)


def to_crop(points: torch.Tensor, A: torch.Tensor) -> torch.Tensor:
    """(N, P, 2) image px -> crop px under A (N, 2, 3) (its inverse)."""
    R, t = A[..., :2], A[..., 2]
    return torch.linalg.solve(R, (points - t[:, None]).transpose(1, 2)).transpose(1, 2)


def to_image(points: torch.Tensor, A: torch.Tensor) -> torch.Tensor:
    """(N, P, 2) crop px -> image px."""
    return points @ A[..., :2].transpose(1, 2) + A[:, None, :, 2]


def crop_images(images: torch.Tensor, A: torch.Tensor, crop_size: tuple[int, int]) -> torch.Tensor:
    """Resample (N, C, H, W) images (or one (C, H, W) image for every A) into (N, C, h, w)
    crops by bilinear interpolation; outside the image is 0."""
    h, w = crop_size
    n = A.shape[0]
    if images.dim() == 3:
        images = images[None].expand(n, -1, -1, -1)
    H, W = images.shape[-2:]
    ys, xs = torch.meshgrid(torch.arange(h, dtype=A.dtype) + 0.5, torch.arange(w, dtype=A.dtype) + 0.5, indexing="ij")
    grid = to_image(torch.stack([xs, ys], -1).reshape(1, -1, 2).expand(n, -1, -1), A)  # (N, h*w, 2) image px
    # grid_sample, align_corners=False: -1 is the left edge of pixel 0, +1 the right edge of the last
    norm = torch.stack([2 * grid[..., 0] / W - 1, 2 * grid[..., 1] / H - 1], -1).reshape(n, h, w, 2)
    return F.grid_sample(images.float(), norm.to(images.dtype if images.is_floating_point() else torch.float32),
                         mode="bilinear", padding_mode="zeros", align_corners=False)


def jitter_box(corners: torch.Tensor, cfg: ObbRefineConfig, g: torch.Generator | None = None) -> torch.Tensor:
    """(4, 2) true corners -> the same box moved, turned and scaled about its centre as
    ``cfg.jitter_*`` say (training input of the second stage)."""
    centre, _, short = box_frame(corners[None])
    rel = corners - centre
    shift = (torch.randn(2, generator=g).clamp(-2, 2) * cfg.jitter_shift * short)
    a = math.radians(cfg.jitter_angle_deg) * (2 * torch.rand((), generator=g) - 1)
    s = torch.exp(cfg.jitter_scale * (2 * torch.rand((), generator=g) - 1))
    R = torch.stack([torch.stack([torch.cos(a), -torch.sin(a)]), torch.stack([torch.sin(a), torch.cos(a)])])
    return centre + shift + s * rel @ R.T


# -- loss and decoding --------------------------------------------------------------------------

def refine_loss(outputs: dict, targets: dict, cfg: ObbRefineConfig) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """targets: polarity (N,) float 0/1, class_id (N,), corners / keypoints (N, 8) crop px
    relative to the crop centre (in the given order), keypoints_vis (N, 4); optional visible
    (N,) fraction of the box in view (crops under ``cfg.min_visible`` weigh 0)."""
    s = cfg.offset_scale
    wt = (targets["visible"] >= cfg.min_visible).float() if "visible" in targets else torch.ones_like(outputs["polarity"])
    nw = wt.sum().clamp(min=1)
    pol = (F.binary_cross_entropy_with_logits(outputs["polarity"], targets["polarity"].float(), reduction="none") * wt).sum() / nw
    cls = (F.cross_entropy(outputs["classes"], targets["class_id"].long(), reduction="none") * wt).sum() / nw
    corner = ((outputs["corners"] * s - targets["corners"]).abs().sum(-1) * wt).sum() / nw
    vm = (targets["keypoints_vis"] >= 1).float().repeat_interleave(2, -1) * wt[:, None]
    kp = (wing_loss(outputs["keypoints"] * s - targets["keypoints"], cfg.wing_w, cfg.wing_eps) * vm).sum() / nw
    total = (cfg.polarity_weight * pol + cfg.class_weight * cls + cfg.corner_weight * corner + cfg.keypoint_weight * kp)
    return total, {"polarity": pol, "class": cls, "corners": corner, "keypoints": kp}


def crop_targets(corners: torch.Tensor, keypoints: torch.Tensor, vis: torch.Tensor, turned: torch.Tensor,
                 A: torch.Tensor, cfg: ObbRefineConfig) -> dict[str, torch.Tensor]:
    """True (N, 4, 2) corners / keypoints (image px), (N, 4) visibility and (N,) bool
    ``turned`` (the input box is the true one turned by 180 deg) -> the regression targets in
    the input's order, crop px relative to the crop centre (N, 8), and its visibility."""
    n = corners.shape[0]
    c = torch.where(turned[:, None], turn_corners(corners.reshape(n, 8)), corners.reshape(n, 8)).reshape(n, 4, 2)
    k = torch.where(turned[:, None], turn_keypoints(keypoints.reshape(n, 8)), keypoints.reshape(n, 8)).reshape(n, 4, 2)
    v = torch.where(turned[:, None], vis[:, VIS_TURN], vis)
    h, w = cfg.crop_size
    mid = torch.tensor([w / 2.0, h / 2.0])
    return {"corners": (to_crop(c, A) - mid).reshape(n, 8), "keypoints": (to_crop(k, A) - mid).reshape(n, 8),
            "keypoints_vis": v, "polarity": turned.float()}


def decode_refinement(outputs: dict, A: torch.Tensor, cfg: ObbRefineConfig) -> dict[str, torch.Tensor]:
    """Network outputs for N crops and their transforms A -> class_id (N,), class_prob (N, C),
    turned (N,) bool, p_turned (N,), and corners / keypoints (N, 4, 2) in image px, in the
    TRUE order (the 180-deg turn undone where ``turned``)."""
    n = A.shape[0]
    h, w = cfg.crop_size
    mid = torch.tensor([w / 2.0, h / 2.0])
    c = to_image(outputs["corners"].detach().float().reshape(n, 4, 2) * cfg.offset_scale + mid, A)
    k = to_image(outputs["keypoints"].detach().float().reshape(n, 4, 2) * cfg.offset_scale + mid, A)
    p = torch.sigmoid(outputs["polarity"].detach().float())
    turned = p > 0.5
    c = torch.where(turned[:, None], turn_corners(c.reshape(n, 8)), c.reshape(n, 8)).reshape(n, 4, 2)
    k = torch.where(turned[:, None], turn_keypoints(k.reshape(n, 8)), k.reshape(n, 8)).reshape(n, 4, 2)
    prob = torch.softmax(outputs["classes"].detach().float(), -1)
    return {"class_id": prob.argmax(-1), "class_prob": prob, "turned": turned, "p_turned": p, "corners": c, "keypoints": k}


@torch.no_grad()
def apply_refinement(model: ObbRefineNet, image: torch.Tensor, detections: list[Detection],
                     scale: float = 1.0) -> list[Detection]:
    """Refine first-stage detections on one (3, H, W) image: class from the crop, polarity,
    corners and keypoints; the score is kept, and so is the visibility (turned with the box
    where the polarity says so). scale: the detections' points are pixels of an image of the
    same optics ``scale`` times smaller (2 for the detector's 2 x 2 bin); the refined points
    come back in those same pixels."""
    if not detections:
        return []
    cfg = model.config
    corners = torch.as_tensor(np.stack([d.corners for d in detections]) * scale, dtype=torch.float32)
    A = crop_transform(corners, cfg)
    out = decode_refinement(model(crop_images(image, A, cfg.crop_size)), A, cfg)
    res = []
    for i, d in enumerate(detections):
        vis = d.visibility[VIS_TURN] if bool(out["turned"][i]) else d.visibility
        res.append(Detection(int(out["class_id"][i]), d.score, out["corners"][i].numpy().astype(np.float64) / scale,
                             out["keypoints"][i].numpy().astype(np.float64) / scale, np.asarray(vis, np.int64)))
    return res
