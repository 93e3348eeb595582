"""U-Net ring segmenter (Yan et al., seed 002, Fig. 7): image -> ring-area mask logits.

Four down stages (two 3x3 conv + BN + ReLU, then 2x2 max-pool), a bottleneck block, and four
up stages (bilinear 2x upsampling, concatenation with the skip of the same scale, two 3x3
convs); a 1x1 conv gives the logits. Channels: ``base_channels * 2**i`` at depth i (the
bottleneck has 16x). Input (N, in_channels, H, W) with H and W multiples of 16; output
(N, 1, H, W) logits of the ring area (``sigmoid > 0.5`` is the mask). RGB in [0, 1]
(``in_channels=4``: depth in metres as a fourth channel).

Bilinear upsampling rather than transposed convolutions: fewer weights and no checkerboard
artefacts, at the same CPU cost for the small widths used here.

CPU time per call (batch 1, eval mode, no grad, torch 2.14, this project's 2-core machine
with other jobs running, load average ~2.8; ms as median / minimum of 100 calls, two runs
where they differed; ``python -m percept.models.timing --unet-channels 4 6 8``)::

    base_channels  params   128x128 1 thread   2 threads   96x128 1 thread   2 threads
    4              0.12 M   5.9-8.4 / 5.3      4.8-5.3 / 4.0   3.7-4.3 / 3.4    3.7 / 3.1
    6              0.28 M   8.4-8.6 / 7.9      5.9-6.8 / 5.4   5.8-6.7 / 5.4    5.7 / 4.7
    8              0.49 M   10.0-11.5 / 8.8    7.7 / 6.7       7.6-8.2 / 6.9    6.7 / 5.6

(16 channels, the first probe's 1.3-2 M-parameter size: 16-22 ms at one thread.) The issue's
budget is 10 ms per call: the default ``base_channels=6`` stays under it at 128x128 on one
thread with ~1.5 ms to spare for pre/post-processing; 8 fits only at 96x128 or with two
threads; 4 is the choice if the budget must hold under heavy load. (At load average 4 the
same command gave medians up to twice these and minima within ~10 % of them.)
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn
from torch.nn import functional as F

from percept.models.base import register_model, torchvision_resnet_stages


@dataclass
class UNetConfig:
    """in_channels: 3 (RGB) or 4 (RGB-D). base_channels: width of the first stage.
    backbone: optional torchvision ResNet (e.g. "resnet18") whose stem and layer1-3 are the
    four down stages and layer4 the bottleneck (then H, W must be multiples of 32);
    backbone_weights: a local state_dict file for it (nothing is downloaded)."""

    in_channels: int = 3
    base_channels: int = 6
    backbone: str | None = None
    backbone_weights: str | None = None

    def __post_init__(self) -> None:
        if self.in_channels not in (1, 3, 4):
            raise ValueError(f"in_channels must be 1, 3 or 4, got {self.in_channels}")
        if self.base_channels < 1:
            raise ValueError("base_channels must be >= 1")


def conv_block(c_in: int, c_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU(inplace=True),
                         nn.Conv2d(c_out, c_out, 3, padding=1, bias=False), nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


@register_model
class UNet(nn.Module):
    kind = "unet"
    Config = UNetConfig
    #: H and W must be multiples of this (four 2x poolings).
    multiple = 16

    def __init__(self, config: UNetConfig):
        super().__init__()
        self.config = config
        b = config.base_channels
        if config.backbone is None:
            c = [b * 2 ** i for i in range(5)]
            self.down = nn.ModuleList([conv_block(config.in_channels, c[0])] + [conv_block(c[i], c[i + 1]) for i in range(3)])
            self.mid = conv_block(c[3], c[4])
            up_out = c[:4]
            self.final = None
        else:
            stages, c = torchvision_resnet_stages(config.backbone, config.backbone_weights, config.in_channels)
            self.down, self.mid = nn.ModuleList(stages[:4]), stages[4]
            up_out = [b * 2 ** i for i in range(4)]
            # the encoder's first stage is at stride 2: one more upsampling back to full size
            self.final = conv_block(up_out[0], b)
            self.multiple = 32
        # up stage i: upsample the stage below's output, concatenate down stage i's skip
        below = [up_out[1], up_out[2], up_out[3], c[4]]
        self.up = nn.ModuleList([conv_block(below[i] + c[i], up_out[i]) for i in range(4)])
        self.head = nn.Conv2d(b if self.final is not None else up_out[0], 1, 1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(N, C, H, W) -> (N, 1, H, W) logits."""
        h, w = x.shape[-2:]
        if h % self.multiple or w % self.multiple:
            raise ValueError(f"unet input {h}x{w}: height and width must be multiples of {self.multiple}")
        skips = []
        for block in self.down:
            x = block(x)
            skips.append(x)
            if self.final is None:
                x = F.max_pool2d(x, 2)  # (the ResNet stages downsample themselves)
        x = self.mid(x)
        for i in reversed(range(4)):
            x = F.interpolate(x, size=skips[i].shape[-2:], mode="bilinear", align_corners=False)
            x = self.up[i](torch.cat([x, skips[i]], 1))
        if self.final is not None:
            x = self.final(F.interpolate(x, size=(h, w), mode="bilinear", align_corners=False))
        return self.head(x)


def segmentation_loss(logits: torch.Tensor, mask: torch.Tensor, dice_weight: float = 1.0) -> torch.Tensor:
    """Binary cross-entropy plus ``dice_weight`` x soft Dice loss. logits, mask: (N, 1, H, W),
    mask in {0, 1}. BCE gives per-pixel gradients; Dice keeps the thin ring from being
    drowned by the background."""
    bce = F.binary_cross_entropy_with_logits(logits, mask)
    p = torch.sigmoid(logits)
    inter = (p * mask).sum((1, 2, 3))
    dice = 1 - (2 * inter + 1) / (p.sum((1, 2, 3)) + mask.sum((1, 2, 3)) + 1)
    return bce + dice_weight * dice.mean()
