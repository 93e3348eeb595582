"""Siamese pose-offset network (EA-CTFVS fine stage, seed 004, Fig. 4).

Two weight-sharing CNN branches map image A (the bottleneck image) and image B (the live
image) to feature maps; the flattened features are subtracted, ``f(A) - f(B)``, and five fully
connected layers give (dx, dy, dz, qw, qx, qy, qz): a translation in metres and a unit
quaternion. Input: (N, in_channels, H, W) each, RGB in [0, 1] (the OBB-masked image for M_ei,
the whole image for M_whole; ``in_channels=4`` adds depth in metres), H, W = ``input_size``.

**Regression frame.** The ``pose_pairs`` label is ``T_delta = T_A inv(T_B)`` with
``T_X = T_HE`` of image X, expressed in the receptacle frame H. Writing
``T_X = T* P_X`` (``T* = T_HE*``, the class's bottleneck pose, ``P_X`` the perturbation)::

    T_delta = T* D inv(T*),   D = P_A inv(P_B)

so the label's translation is ``R* t_D + (I - R* R_D R*^T) t*``: it carries the lever arm of
the rotation about H's origin, ``t*`` being the bottleneck position 13.6 cm from it for the
D-sub parts (a 5 deg rotation alone moves it by ~12 mm, against at most 11 mm of actual
perturbation). ``D`` itself, the motion in the bottleneck end-effector frame E*, carries the
same lever arm the other way round: a tilt of E about its own origin swings the receptacle,
13.6 cm away, across the image by 2.4 mm per degree, exactly as a 2.4 mm shift would, and the
only cue that tells the two apart is the receptacle's foreshortening (cos 1 deg = 0.99985).
Regressed in E*, every tilt error reappears as a translation error (the first network trained
in E* beat predicting zero near the bottleneck in rotation but not in x / y).

The network therefore regresses the motion about a **pivot** at the receptacle: the frame
``P = T* Tp`` with E*'s axes and its origin at ``pivot`` (m, in E*; ``train.py`` sets it to
the receptacle origin seen from the dataset's bottleneck, ``-R*^T t*`` = (0, 0, -0.136) for
the D-subs), ``Dp = inv(Tp) D Tp``. Its translation is the receptacle's displacement seen
from the hand, which is what the image shows directly (a shift of the part in the image, or
its scale), and its rotation is the tilt about the part itself, which moves the part in the
image hardly at all: the two are decoupled, and an error in the weakly seen tilt no longer
spoils the well seen translation. It is also what the fixed insertion move needs: with the
receptacle's position in E right, a residual tilt tilts the peg at the hole instead of
moving it off the hole. ``pivot = (0, 0, 0)`` (the default of a bare config) is E* itself.
:func:`regression_frame` gives ``P`` for :func:`label_to_net` / :func:`net_to_label` (which
map between the label and any frame S: ``D_S = inv(S) T_delta S``);
:meth:`SiameseNet.to_ee` maps an output to E. At the servo's use, A is the bottleneck image
(``P_A = I``): ``D = inv(P_B) = inv(T_B) T*`` is exactly the motion in the live end-effector's
own frame that reaches the bottleneck, ``T_new = T_live @ to_ee(t, q)``, in any world frame --
the controller needs neither H nor T*.

CPU time per call (both branches and the FC layers, batch 1, 128x128, default config,
0.40 M parameters; shared 2-core machine, median / minimum of 60 calls): 1.5 / 1.3 ms on one
thread, 1.1 / 1.0 ms on two.

Loss (seed eq.): ``w RMSE(t in m) + (1 - w) RMSE(q)``, w = 0.99. q and -q are the same
rotation: the quaternion error of each sample is the smaller of ``|q - q*|`` and
``|q + q*|``, so the network is never pushed across the sign flip.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from percept.models.base import register_model, torchvision_backbone


@dataclass
class SiameseConfig:
    """in_channels: 3 (RGB) or 4 (RGB-D). input_size: (H, W) of each image, px.
    channels: output channels of the stride-2 convolutions of a branch (five in the
    default). fc_hidden: widths of the hidden fully connected layers (four, so five FC
    layers with the output). t_scale: metres per unit of the raw translation output (the
    outputs start at the scale of the labels). loss_w: weight of the translation RMSE.
    backbone / backbone_weights: optional torchvision encoder for the branches and a local
    state_dict for it (nothing is downloaded); its map is pooled to ``backbone_grid``.
    pivot: origin of the regression frame in E*, m (see the module docstring); None = E*'s
    origin (checkpoints from before the pivot); train.py puts the receptacle there."""

    in_channels: int = 3
    input_size: tuple[int, int] = (128, 128)
    channels: tuple[int, ...] = (16, 32, 64, 64, 64)
    fc_hidden: tuple[int, ...] = (256, 128, 64, 32)
    t_scale: float = 0.01
    loss_w: float = 0.99
    backbone: str | None = None
    backbone_weights: str | None = None
    backbone_grid: tuple[int, int] = (4, 4)
    pivot: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.pivot is not None:
            if len(self.pivot) != 3:
                raise ValueError(f"pivot must be 3 coordinates in metres, got {self.pivot}")
            self.pivot = tuple(float(v) for v in self.pivot)
        if self.in_channels not in (3, 4):
            raise ValueError(f"in_channels must be 3 (RGB) or 4 (RGB-D), got {self.in_channels}")
        if not self.channels or not self.fc_hidden:
            raise ValueError("channels and fc_hidden must not be empty")
        if not 0 <= self.loss_w <= 1:
            raise ValueError("loss_w must be in [0, 1]")


@register_model
class SiameseNet(nn.Module):
    kind = "siamese"
    Config = SiameseConfig

    def __init__(self, config: SiameseConfig):
        super().__init__()
        self.config = cfg = config
        if cfg.backbone is None:
            layers, c_in = [], cfg.in_channels
            for i, c in enumerate(cfg.channels):
                k = 5 if i == 0 else 3
                layers += [nn.Conv2d(c_in, c, k, 2, k // 2, bias=False), nn.BatchNorm2d(c), nn.ReLU(inplace=True)]
                c_in = c
            self.branch = nn.Sequential(*layers)
        else:
            body, _ = torchvision_backbone(cfg.backbone, cfg.backbone_weights, cfg.in_channels)
            self.branch = nn.Sequential(body, nn.AdaptiveAvgPool2d(cfg.backbone_grid))
        self.branch.eval()  # probe the flattened size without touching BatchNorm statistics
        with torch.no_grad():
            n_feat = self.branch(torch.zeros(1, cfg.in_channels, *cfg.input_size)).numel()
        self.branch.train()
        fcs, d = [], n_feat
        for h in cfg.fc_hidden:
            fcs += [nn.Linear(d, h), nn.ReLU(inplace=True)]
            d = h
        fcs.append(nn.Linear(d, 7))
        self.fc = nn.Sequential(*fcs)
        nn.init.zeros_(self.fc[-1].weight)  # start at the identity motion
        nn.init.zeros_(self.fc[-1].bias)

    def features(self, x: torch.Tensor) -> torch.Tensor:
        """(N, C, H, W) -> (N, F) flattened branch features."""
        if tuple(x.shape[-2:]) != tuple(self.config.input_size) or x.shape[1] != self.config.in_channels:
            raise ValueError(f"siamese input {tuple(x.shape[1:])}: expected "
                             f"({self.config.in_channels}, {self.config.input_size[0]}, {self.config.input_size[1]})")
        return self.branch(x).flatten(1)

    def forward(self, image_a: torch.Tensor, image_b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Images A (bottleneck) and B (live), (N, C, H, W) each -> t (N, 3) m and unit q
        (N, 4) (w, x, y, z): the motion D of A relative to B in the bottleneck frame E*."""
        fa, fb = self.features(torch.cat([image_a, image_b], 0)).chunk(2, 0)
        return self.head(fa, fb)

    def head(self, features_a: torch.Tensor, features_b: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Branch features of A and B, (N, F) each (:meth:`features`) -> (t, q) as :meth:`forward`
        (a fixed bottleneck image's features can be computed once)."""
        out = self.fc(features_a - features_b)
        t = out[:, :3] * self.config.t_scale
        q = F.normalize(out[:, 3:] + out.new_tensor([1.0, 0.0, 0.0, 0.0]), dim=1)
        return t, q

    def loss(self, t: torch.Tensor, q: torch.Tensor, t_true: torch.Tensor, q_true: torch.Tensor) -> torch.Tensor:
        return pose_loss(t, q, t_true, q_true, self.config.loss_w)

    def to_ee(self, t: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
        """Outputs (t (N, 3) m, q (N, 4)) in the pivot frame -> the motion D (N, 4, 4) float64
        in the end-effector frame: ``Tp Dp inv(Tp)``."""
        Tp = pivot_pose(self.config.pivot, torch.float64)
        return Tp @ tq_to_pose(t.double(), q.double()) @ _inv(Tp)


def pose_loss(t: torch.Tensor, q: torch.Tensor, t_true: torch.Tensor, q_true: torch.Tensor, w: float = 0.99) -> torch.Tensor:
    """``w * RMSE(t) + (1 - w) * RMSE(q)``; t (N, 3) m, q (N, 4) unit. Each sample's
    quaternion error is the smaller of those against q_true and -q_true."""
    rmse_t = torch.sqrt(((t - t_true) ** 2).mean() + 1e-16)  # eps: a finite gradient at 0
    dq = torch.minimum(((q - q_true) ** 2).sum(1), ((q + q_true) ** 2).sum(1))
    rmse_q = torch.sqrt(dq.mean() / 4 + 1e-16)
    return w * rmse_t + (1 - w) * rmse_q


# -- frames ---------------------------------------------------------------------------------

def _as_t(T) -> tuple[torch.Tensor, bool]:
    is_np = isinstance(T, np.ndarray)
    return torch.as_tensor(T, dtype=torch.float64), is_np


def _inv(T: torch.Tensor) -> torch.Tensor:
    R, t = T[..., :3, :3], T[..., :3, 3:]
    out = torch.zeros_like(T)
    out[..., :3, :3] = R.transpose(-1, -2)
    out[..., :3, 3:] = -R.transpose(-1, -2) @ t
    out[..., 3, 3] = 1.0
    return out


def pivot_pose(pivot, dtype=torch.float64) -> torch.Tensor:
    """(4, 4) pure translation to ``pivot`` (3,) m (None: the identity)."""
    T = torch.eye(4, dtype=dtype)
    if pivot is not None:
        T[:3, 3] = torch.as_tensor(pivot, dtype=dtype)
    return T


def regression_frame(T_star, pivot):
    """The frame the network regresses in, as poses in H: ``T* Tp`` (..., 4, 4), E*'s axes at
    ``pivot`` (m, in E*). T_star numpy -> numpy; torch -> torch float64."""
    S, is_np = _as_t(T_star)
    P = S @ pivot_pose(pivot)
    return P.numpy() if is_np else P


def receptacle_pivot(T_star) -> tuple[float, float, float]:
    """The receptacle origin in the bottleneck frame E*, ``-R*^T t*``, averaged over the classes'
    bottleneck poses T_star (C, 4, 4) (m): the pivot train.py uses."""
    S = np.asarray(T_star, np.float64).reshape(-1, 4, 4)
    p = -np.einsum("cji,cj->ci", S[:, :3, :3], S[:, :3, 3]).mean(0)
    return tuple(float(v) for v in p)


def label_to_net(T_delta, T_star):
    """Label frame -> the frame ``T_star`` (..., 4, 4) in H: ``D = inv(T*) T_delta T*`` (the
    regression frame when T_star is :func:`regression_frame`'s; E* for the bare bottleneck
    pose). Numpy in, numpy out; torch in, torch float64 out."""
    T, is_np = _as_t(T_delta)
    S, _ = _as_t(T_star)
    D = _inv(S) @ T @ S
    return D.numpy() if is_np else D


def net_to_label(D, T_star):
    """Regression frame -> label frame: ``T_delta = T* D inv(T*)`` (inverse of :func:`label_to_net`)."""
    Dt, is_np = _as_t(D)
    S, _ = _as_t(T_star)
    T = S @ Dt @ _inv(S)
    return T.numpy() if is_np else T


def quat_to_mat(q: torch.Tensor) -> torch.Tensor:
    """Unit quaternions (..., 4) (w, x, y, z) -> rotation matrices (..., 3, 3)."""
    q = F.normalize(q, dim=-1)
    w, x, y, z = q.unbind(-1)
    return torch.stack([
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1).reshape(q.shape[:-1] + (3, 3))


def mat_to_quat(R: torch.Tensor) -> torch.Tensor:
    """Rotation matrices (..., 3, 3) -> unit quaternions (..., 4) (w, x, y, z) with w >= 0.
    Each matrix uses the best-conditioned of the four standard formulas."""
    m = R
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    cands = torch.stack([
        torch.stack([1 + tr, m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1),
        torch.stack([m[..., 2, 1] - m[..., 1, 2], 1 + 2 * m[..., 0, 0] - tr, m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0]], -1),
        torch.stack([m[..., 0, 2] - m[..., 2, 0], m[..., 0, 1] + m[..., 1, 0], 1 + 2 * m[..., 1, 1] - tr, m[..., 1, 2] + m[..., 2, 1]], -1),
        torch.stack([m[..., 1, 0] - m[..., 0, 1], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1], 1 + 2 * m[..., 2, 2] - tr], -1),
    ], -2)  # (..., 4 formulas, 4)
    diag = torch.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    best = diag.argmax(-1)
    q = cands.gather(-2, best[..., None, None].expand(best.shape + (1, 4))).squeeze(-2)
    q = F.normalize(q, dim=-1)
    return torch.where(q[..., :1] < 0, -q, q)


def pose_to_tq(D: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(..., 4, 4) -> translation (..., 3) and unit quaternion (..., 4), w >= 0."""
    D = torch.as_tensor(D)
    return D[..., :3, 3], mat_to_quat(D[..., :3, :3])


def tq_to_pose(t: torch.Tensor, q: torch.Tensor) -> torch.Tensor:
    """Translation (..., 3) and quaternion (..., 4) -> (..., 4, 4)."""
    T = torch.zeros(t.shape[:-1] + (4, 4), dtype=t.dtype, device=t.device)
    T[..., :3, :3] = quat_to_mat(q.to(t.dtype))
    T[..., :3, 3] = t
    T[..., 3, 3] = 1.0
    return T


def targets_from_labels(T_delta: torch.Tensor, T_star: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Training targets (t (N, 3) m, q (N, 4)) in the frame T_star, float32, from the label
    T_delta (N, 4, 4) and the regression frame (:func:`regression_frame`) or bottleneck pose
    T_star (N, 4, 4) of each pair's class."""
    t, q = pose_to_tq(label_to_net(torch.as_tensor(T_delta), torch.as_tensor(T_star)))
    return t.float(), q.float()


def prediction_to_label(t: torch.Tensor, q: torch.Tensor, T_star: torch.Tensor) -> torch.Tensor:
    """Network output -> T_delta (N, 4, 4) float64 in the label frame H."""
    return net_to_label(tq_to_pose(t.double(), q.double()), torch.as_tensor(T_star))
