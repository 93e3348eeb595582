"""Single-stage oriented-box + keypoint detector (EA-CTFVS coarse stage, seed 004).

Per object: class (A1/A2/A3: ``num_classes``), an oriented box as its four corners
``corner0..3`` and the four keypoints ``kp0..kp3`` with visibility (0 outside the image,
1 occluded, 2 visible), all in input pixels (u right, v down; pixel (row v, col u) covers
[u, u+1) x [v, v+1)), the label conventions of the ``obb_keypoints`` dataset.

Design: anchor-free, CenterNet-style. At output stride ``stride`` (cell (i, j) covers input
pixels [j s, (j+1) s) x [i s, (i+1) s), its centre at ((j + 0.5) s, (i + 0.5) s)) the network
predicts

* ``heatmap`` (N, num_classes, h, w): logits of "an object's centre (mean of its four
  corners) lies in this cell", trained against Gaussian bumps (focal loss); with
  ``class_head`` one channel (any receptacle) and
* ``classes`` (N, num_classes, h, w) (``class_head`` only): class logits, trained by
  cross-entropy at the object's centre cell (YOLO's objectness + class split). Measured on
  obb_keypoints at 320 x 240 after 12 epochs: with a heat map per class every clear view
  was found (score >= 0.1) but only 74 % with the right class, although the three D-subs'
  boxes differ plainly in aspect ratio (flange 31 / 39 / 53 mm on one 12 mm height): the
  three per-class focal losses each learn their own peak and compete near the centre, while
  one cross-entropy learns the choice directly;
* ``corners`` (N, 8, h, w) and ``keypoints`` (N, 8, h, w): each point's (u, v) minus the cell
  centre, in units of ``offset_scale`` px (channel 2k is u of point k, 2k+1 its v);
* ``visibility`` (N, 12, h, w): logits of the three visibility states of each keypoint
  (channels 3k..3k+2 for keypoint k);
* ``polarity`` (N, 1, h, w): logit of "the regressed corners are the box turned by 180 deg".

Polarity. The receptacles lie at any yaw, and a D-sub shell is a trapezoid only a pixel or
two away from its 180-deg-turned self at this size, so a plain L1 on ordered corners is
minimised, until the polarity is learned, by the mean of corner k and corner k + 2: the box
collapses onto its centre (measured: boxes of 3-5 px for 15 px receptacles after 5 epochs,
box-angle errors of ~90 deg). The corner loss therefore takes the better of the labelled
order and the order shifted by two (the same box turned by 180 deg), and the ``polarity`` head
learns which one the regression chose; decoding undoes the shift where it says so. The box
is learned at once, the polarity as a separate binary decision (its error is a 180-deg box
angle error, reported by the metrics). Keypoints and their visibility follow the same choice:
turned by 180 deg, kp1 (+x) and kp3 (-x) swap and kp2 (+y) becomes its point reflection in
kp0 (exact under an affine projection, to a fraction of a pixel here).

Why this rather than YOLOOD's anchors + angle classes: (1) the four corners are regressed
directly, so the box angle is not quantised into angle bins (the target is <= 1 deg of box
angle, finer than any practical bin count) and no long-side/short-side angle convention is
needed; (2) no anchor sizes to fit by k-means for a handful of classes of known size;
(3) one peak per object, found by a 3x3 max-pool, replaces NMS of rotated boxes, so several
objects and distractors in view decode without extra machinery (distractors are simply
background for the heat map); (4) the network is a small encoder-decoder that runs in a few
ms on CPU. Keypoints are regressed with the Wing loss (``wing_w``, ``wing_eps``, in pixels),
as the seed does, because it keeps gradients large for errors of a pixel or less.

Input (N, in_channels, H, W), RGB in [0, 1], H and W multiples of ``stride``.

CPU time per call at the obb_keypoints dataset's 160x120 (batch 1, this project's shared
2-core machine, median / minimum of 60 calls): width 16 (the default, 0.35 M parameters)
3.8 / 3.6 ms on one thread, 3.4 / 3.1 ms on two; width 24: 6.8 / 6.4 ms; width 8: 2.2 / 1.9 ms.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from percept.models.base import register_model, torchvision_backbone

N_POINTS = 4  # corners, and keypoints, per object
N_VIS = 3  # visibility states: 0 out of the image, 1 occluded, 2 visible


@dataclass
class ObbKeypointConfig:
    """in_channels: 3 (RGB) or 4 (RGB-D). num_classes: object classes (A1, A2, A3).
    width: channels of the first stage (stages have 1, 2, 4, 8 x width). stride: output
    stride of the maps (4 or 8). offset_scale: px per unit of the corner / keypoint outputs.
    sigma_frac, min_sigma: Gaussian of the target heat map, sigma = max(min_sigma,
    sigma_frac * sqrt(box area)) in cells. wing_w, wing_eps: Wing loss parameters (px).
    loss weights: heatmap_weight, corner_weight (L1, px), keypoint_weight (Wing, px),
    visibility_weight (cross-entropy), polarity_weight (binary cross-entropy), class_weight
    (cross-entropy of the class head). class_head: one objectness heat map plus class logits
    (True) or a heat map per class (False, CenterNet's). score_threshold, max_detections: for decode().
    backbone: optional torchvision model name used as the encoder (e.g. "resnet18"),
    backbone_weights: a local state_dict file for it (nothing is downloaded)."""

    in_channels: int = 3
    num_classes: int = 3
    width: int = 16
    stride: int = 4
    offset_scale: float = 16.0
    sigma_frac: float = 0.1
    min_sigma: float = 0.7
    wing_w: float = 10.0
    wing_eps: float = 2.0
    heatmap_weight: float = 1.0
    corner_weight: float = 0.1
    keypoint_weight: float = 0.1
    visibility_weight: float = 0.2
    polarity_weight: float = 0.5
    class_weight: float = 1.0
    class_head: bool = False
    score_threshold: float = 0.3
    max_detections: int = 10
    backbone: str | None = None
    backbone_weights: str | None = None

    def __post_init__(self) -> None:
        if self.stride not in (4, 8):
            raise ValueError(f"stride must be 4 or 8, got {self.stride}")
        if self.num_classes < 1 or self.width < 1:
            raise ValueError("num_classes and width must be >= 1")
        if self.wing_w <= 0 or self.wing_eps <= 0:
            raise ValueError("wing_w and wing_eps must be > 0")


def _conv(c_in: int, c_out: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


@register_model
class ObbKeypointNet(nn.Module):
    kind = "obb_keypoint"
    Config = ObbKeypointConfig

    def __init__(self, config: ObbKeypointConfig):
        super().__init__()
        self.config = cfg = config
        w = cfg.width
        if cfg.backbone is None:
            # strides 2, 4, 8, 16; a light top-down path brings stride 16 back to the output stride
            self.enc = nn.ModuleList([
                nn.Sequential(_conv(cfg.in_channels, w, 2), _conv(w, w)),
                nn.Sequential(_conv(w, 2 * w, 2), _conv(2 * w, 2 * w)),
                nn.Sequential(_conv(2 * w, 4 * w, 2), _conv(4 * w, 4 * w)),
                nn.Sequential(_conv(4 * w, 8 * w, 2), _conv(8 * w, 8 * w))])
            # lateral 1x1 convs of the stride-4, 8 and 16 stages (stride 2 feeds only the encoder)
            self.lateral = nn.ModuleList([nn.Conv2d(c, 2 * w, 1) for c in (2 * w, 4 * w, 8 * w)])
            self.body = None
        else:
            self.body, c = torchvision_backbone(cfg.backbone, cfg.backbone_weights, cfg.in_channels)
            self.lateral = nn.ModuleList([nn.Conv2d(c, 2 * w, 1)])
            self.enc = None
        self.neck = _conv(2 * w, 2 * w)
        n_out = {"heatmap": 1 if cfg.class_head else cfg.num_classes, "corners": 2 * N_POINTS,
                 "keypoints": 2 * N_POINTS, "visibility": N_VIS * N_POINTS, "polarity": 1}
        if cfg.class_head:
            n_out["classes"] = cfg.num_classes
        self.heads = nn.ModuleDict({k: nn.Sequential(_conv(2 * w, 2 * w), nn.Conv2d(2 * w, n, 1))
                                    for k, n in n_out.items()})
        # prior of ~1 % object cells, so the focal loss starts small (CenterNet's initialisation)
        nn.init.constant_(self.heads["heatmap"][-1].bias, -math.log(99.0))
        for k in ("corners", "keypoints"):  # start every point at its cell centre
            nn.init.normal_(self.heads[k][-1].weight, std=1e-3)
            nn.init.zeros_(self.heads[k][-1].bias)

    def forward(self, x: torch.Tensor) -> dict[str, torch.Tensor]:
        """(N, C, H, W) -> {heatmap, corners, keypoints, visibility}, maps (N, *, H/s, W/s)."""
        f = self.neck_features(x)
        return {k: head(f) for k, head in self.heads.items()}

    def neck_features(self, x: torch.Tensor) -> torch.Tensor:
        """(N, C, H, W) -> (N, 2 * width, H/s, W/s), the maps every head reads."""
        s = self.config.stride
        H, W = x.shape[-2:]
        if H % s or W % s:
            raise ValueError(f"obb_keypoint input {H}x{W}: height and width must be multiples of {s}")
        size = (H // s, W // s)
        if self.body is not None:
            f = F.interpolate(self.lateral[0](self.body(x)), size=size, mode="bilinear", align_corners=False)
        else:
            feats = []
            for stage in self.enc:
                x = stage(x)
                feats.append(x)
            f = self.lateral[2](feats[3])
            for i in (2, 1):  # strides 8, 4: upsample and add the lateral features
                f = F.interpolate(f, size=feats[i].shape[-2:], mode="bilinear", align_corners=False) + self.lateral[i - 1](feats[i])
            if f.shape[-2:] != size:  # stride 8: pool the stride-4 sum down
                f = F.adaptive_avg_pool2d(f, size)
        return self.neck(f)

    # -- training ---------------------------------------------------------------------------
    def encode_targets(self, labels: dict, image_size: tuple[int, int]) -> dict[str, torch.Tensor]:
        return encode_targets(labels, image_size, self.config)

    def loss(self, outputs: dict, targets: dict) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        return detection_loss(outputs, targets, self.config)

    @torch.no_grad()
    def decode(self, outputs: dict, score_threshold: float | None = None,
               max_detections: int | None = None) -> list[list["Detection"]]:
        cfg = self.config
        return decode(outputs, cfg.stride, cfg.offset_scale,
                      cfg.score_threshold if score_threshold is None else score_threshold,
                      cfg.max_detections if max_detections is None else max_detections)


@dataclass
class Detection:
    """One detected object. class_id: index into the dataset's classes; score in (0, 1);
    corners (4, 2) and keypoints (4, 2) float pixels (u, v); visibility (4,) int in {0, 1, 2}."""

    class_id: int
    score: float
    corners: np.ndarray
    keypoints: np.ndarray
    visibility: np.ndarray


# -- losses ---------------------------------------------------------------------------------

def wing_loss(x: torch.Tensor, w: float = 10.0, eps: float = 2.0) -> torch.Tensor:
    """Elementwise Wing loss (Feng et al. 2018; seed 004 eq.) of the differences ``x``:
    ``w ln(1 + |x|/eps)`` for ``|x| < w``, ``|x| - C`` otherwise, ``C = w - w ln(1 + w/eps)``
    (so the two pieces meet at ``|x| = w``)."""
    a = x.abs()
    c = w - w * math.log1p(w / eps)
    return torch.where(a < w, w * torch.log1p(a / eps), a - c)


def focal_heatmap_loss(logits: torch.Tensor, target: torch.Tensor, alpha: float = 2.0, beta: float = 4.0) -> torch.Tensor:
    """CenterNet's penalty-reduced focal loss, summed and divided by the number of peaks
    (cells where target == 1, at least 1). logits, target: (N, C, h, w)."""
    p = torch.sigmoid(logits).clamp(1e-4, 1 - 1e-4)
    pos = target.eq(1).float()
    pos_loss = -(torch.log(p) * (1 - p) ** alpha * pos).sum()
    neg_loss = -(torch.log(1 - p) * p ** alpha * (1 - target) ** beta * (1 - pos)).sum()
    return (pos_loss + neg_loss) / pos.sum().clamp(min=1)


#: keypoint k of the turned object is keypoint VIS_TURN[k] of the object (kp2's stands in for its reflection)
VIS_TURN = [0, 3, 2, 1]


def turn_corners(c: torch.Tensor) -> torch.Tensor:
    """(..., 8) corners (u0, v0, ..., u3, v3) -> the same box turned by 180 deg (corner k -> k + 2)."""
    return c.reshape(c.shape[:-1] + (N_POINTS, 2)).roll(-2, dims=-2).reshape(c.shape)


def turn_keypoints(k: torch.Tensor) -> torch.Tensor:
    """(..., 8) keypoints kp0..kp3 -> those of the object turned by 180 deg about kp0: kp1 and
    kp3 swap, kp2 becomes 2 kp0 - kp2. Its own inverse."""
    p = k.reshape(k.shape[:-1] + (N_POINTS, 2))
    out = torch.stack([p[..., 0, :], p[..., 3, :], 2 * p[..., 0, :] - p[..., 2, :], p[..., 1, :]], -2)
    return out.reshape(k.shape)


def _gather(maps: torch.Tensor, ind: torch.Tensor) -> torch.Tensor:
    """maps (N, K, h, w), ind (N, M) flat cell indices -> (N, M, K)."""
    n, k = maps.shape[:2]
    flat = maps.reshape(n, k, -1)
    return flat.gather(2, ind[:, None, :].expand(-1, k, -1)).permute(0, 2, 1)


def detection_loss(outputs: dict, targets: dict, cfg: ObbKeypointConfig) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Total loss and its parts (heatmap focal, corner L1 px, keypoint Wing px, visibility CE)."""
    valid = targets["valid"]
    nv = valid.sum().clamp(min=1)
    s = cfg.offset_scale
    hm = focal_heatmap_loss(outputs["heatmap"], targets["heatmap"])
    c_pred = _gather(outputs["corners"], targets["ind"]) * s  # (N, M, 8) px
    k_pred = _gather(outputs["keypoints"], targets["ind"]) * s
    v_pred = _gather(outputs["visibility"], targets["ind"])  # (N, M, 12)
    p_pred = _gather(outputs["polarity"], targets["ind"])[..., 0]  # (N, M)
    vm = valid[..., None].float()
    t0 = targets["corners"]
    l0 = (c_pred - t0).abs().sum(-1)
    l1 = (c_pred - turn_corners(t0)).abs().sum(-1)
    flip = (l1 < l0).detach()  # (N, M): the regression is nearer the box turned by 180 deg
    corner = (torch.minimum(l0, l1) * vm[..., 0]).sum() / nv
    k_t = torch.where(flip[..., None], turn_keypoints(targets["keypoints"]), targets["keypoints"])
    v_t = torch.where(flip[..., None], targets["visibility"][..., VIS_TURN], targets["visibility"])
    kp = (wing_loss(k_pred - k_t, cfg.wing_w, cfg.wing_eps) * vm).sum() / nv
    ce = F.cross_entropy(v_pred.reshape(-1, N_VIS), v_t.reshape(-1), reduction="none")
    vis = (ce.reshape(valid.shape + (N_POINTS,)) * vm).sum() / (nv * N_POINTS)
    pol = (F.binary_cross_entropy_with_logits(p_pred, flip.float(), reduction="none") * vm[..., 0]).sum() / nv
    parts = {"heatmap": hm, "corners": corner, "keypoints": kp, "visibility": vis, "polarity": pol}
    if "classes" in outputs:
        ce_c = F.cross_entropy(_gather(outputs["classes"], targets["ind"]).reshape(-1, cfg.num_classes),
                               targets["class"].reshape(-1), reduction="none")
        parts["class"] = (ce_c.reshape(valid.shape) * vm[..., 0]).sum() / nv
    total = (cfg.heatmap_weight * hm + cfg.corner_weight * corner + cfg.keypoint_weight * kp
             + cfg.visibility_weight * vis + cfg.polarity_weight * pol + cfg.class_weight * parts.get("class", 0.0))
    return total, parts


# -- targets and decoding -------------------------------------------------------------------

def encode_targets(labels: dict, image_size: tuple[int, int], cfg: ObbKeypointConfig) -> dict[str, torch.Tensor]:
    """Dataset labels -> training targets.

    labels: a batch as :class:`percept.data.ObbKeypointDataset` collates it -- ``class_id``
    (N,), ``corners`` (N, 4, 2) px, ``keypoints`` (N, 4, 2) px, ``keypoints_vis`` (N, 4) -- or
    with an object axis (N, M, ...) and an optional ``valid`` (N, M) bool for M objects per
    image. image_size: (H, W) of the input.

    Returns heatmap (N, C, h, w) in [0, 1] (exactly 1 at each object's centre cell), ind (N, M)
    flat index of that cell, valid (N, M) bool, corners and keypoints (N, M, 8) px relative to
    the cell centre, visibility (N, M, 4) int64.
    """
    s = cfg.stride
    H, W = image_size
    h, w = H // s, W // s
    corners = torch.as_tensor(labels["corners"], dtype=torch.float32)
    single = corners.dim() == 3
    def obj(a, dtype):
        a = torch.as_tensor(a, dtype=dtype)
        return a.unsqueeze(1) if single else a
    corners = obj(corners, torch.float32)
    kps = obj(labels["keypoints"], torch.float32)
    vis = obj(labels["keypoints_vis"], torch.int64)
    cls = obj(labels["class_id"], torch.int64)
    n, m = cls.shape
    valid = obj(labels["valid"], torch.bool) if "valid" in labels else torch.ones(n, m, dtype=torch.bool)

    centre = corners.mean(2)  # (N, M, 2) px
    cell = torch.stack([(centre[..., 0] / s).floor().clamp(0, w - 1), (centre[..., 1] / s).floor().clamp(0, h - 1)], -1)
    cell_px = (cell + 0.5) * s  # (N, M, 2)
    ind = (cell[..., 1] * w + cell[..., 0]).long()
    # box area from the shoelace formula, in cells^2
    x, y = corners[..., 0], corners[..., 1]
    area = 0.5 * (x * y.roll(-1, -1) - x.roll(-1, -1) * y).sum(-1).abs() / s ** 2
    sigma = torch.clamp(cfg.sigma_frac * area.sqrt(), min=cfg.min_sigma)  # (N, M) cells

    heat = torch.zeros(n, 1 if cfg.class_head else cfg.num_classes, h, w)
    jj = torch.arange(w, dtype=torch.float32) + 0.5
    ii = torch.arange(h, dtype=torch.float32) + 0.5
    for b in range(n):
        for k in range(m):
            if not valid[b, k]:
                continue
            c = int(cls[b, k])
            if not 0 <= c < cfg.num_classes:
                raise ValueError(f"class_id {c} out of range for num_classes={cfg.num_classes}")
            cu, cv = centre[b, k] / s
            g = torch.exp(-((jj[None, :] - cu) ** 2 + (ii[:, None] - cv) ** 2) / (2 * sigma[b, k] ** 2))
            g.view(-1)[ind[b, k]] = 1.0
            ch = 0 if cfg.class_head else c
            heat[b, ch] = torch.maximum(heat[b, ch], g)
    return {"heatmap": heat, "ind": ind, "valid": valid, "class": cls.clamp(min=0),
            "corners": (corners - cell_px[:, :, None, :]).reshape(n, m, 2 * N_POINTS),
            "keypoints": (kps - cell_px[:, :, None, :]).reshape(n, m, 2 * N_POINTS),
            "visibility": vis}


def decode(outputs: dict, stride: int, offset_scale: float, score_threshold: float = 0.3,
           max_detections: int = 10) -> list[list[Detection]]:
    """Network outputs -> per image, detections sorted by score (local heat-map maxima over a
    3x3 window, over all classes, with sigmoid score >= ``score_threshold``; with a class head
    the objectness peaks, each named by its cell's most likely class)."""
    heat = torch.sigmoid(outputs["heatmap"].detach().float())
    n, C, h, w = heat.shape
    peaks = heat * (F.max_pool2d(heat, 3, 1, 1) == heat)
    k = min(max_detections, C * h * w)
    scores, flat = peaks.reshape(n, -1).topk(k, dim=1)
    cls, cell = flat // (h * w), flat % (h * w)
    if "classes" in outputs:  # one objectness map: the class head names the class
        cls = _gather(outputs["classes"].detach().float(), cell).argmax(-1)
    centre = torch.stack([(cell % w).float() + 0.5, (cell // w).float() + 0.5], -1) * stride  # (N, k, 2)
    corners = _gather(outputs["corners"].detach().float(), cell).reshape(n, k, N_POINTS, 2) * offset_scale + centre[:, :, None]
    kps = _gather(outputs["keypoints"].detach().float(), cell).reshape(n, k, N_POINTS, 2) * offset_scale + centre[:, :, None]
    vis = _gather(outputs["visibility"].detach().float(), cell).reshape(n, k, N_POINTS, N_VIS).argmax(-1)
    if "polarity" in outputs:  # undo the regression's 180-deg turn where the polarity head says so
        turned = _gather(outputs["polarity"].detach().float(), cell)[..., 0] > 0  # (N, k)
        rel_c, rel_k = corners - centre[:, :, None], kps - centre[:, :, None]
        rel_c = torch.where(turned[..., None, None], turn_corners(rel_c.reshape(n, k, -1)).reshape(rel_c.shape), rel_c)
        rel_k = torch.where(turned[..., None, None], turn_keypoints(rel_k.reshape(n, k, -1)).reshape(rel_k.shape), rel_k)
        corners, kps = rel_c + centre[:, :, None], rel_k + centre[:, :, None]
        vis = torch.where(turned[..., None], vis[..., VIS_TURN], vis)
    scores, cls, corners, kps, vis = (a.cpu() for a in (scores, cls, corners, kps, vis))
    out = []
    for b in range(n):
        keep = (scores[b] >= score_threshold).nonzero().flatten().tolist()
        out.append([Detection(int(cls[b, i]), float(scores[b, i]), corners[b, i].numpy().astype(np.float64),
                              kps[b, i].numpy().astype(np.float64), vis[b, i].numpy().astype(np.int64))
                    for i in keep])
    return out


def box_angle(corners: np.ndarray) -> float:
    """Image angle (rad) of the box edge corner0 -> corner1, atan2(dv, du)."""
    d = np.asarray(corners[1], float) - np.asarray(corners[0], float)
    return float(np.arctan2(d[1], d[0]))
