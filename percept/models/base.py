"""The model registry, ``make_model``, and the optional torchvision backbone shared by the models.

Every model is a plain ``nn.Module`` class with

* ``kind``: its registered name (``"unet"``, ``"obb_keypoint"``, ``"siamese"``),
* ``Config``: a dataclass of its constructor arguments (all JSON-plain values), and
* ``__init__(self, config)``; the instance keeps it as ``self.config``.

``make_model(name, **cfg)`` builds one with :func:`percept.strict.from_dict`, so an unknown
name lists the valid ones and an unknown key is an error naming the key.

>>> m = make_model("unet", base_channels=4)
>>> type(m).__name__, m.config.base_channels
('UNet', 4)
>>> make_model("resnet")  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
KeyError: "unknown model 'resnet'; valid model names: obb_keypoint, siamese, unet"
>>> make_model("unet", base_chanels=4)  # doctest: +IGNORE_EXCEPTION_DETAIL
Traceback (most recent call last):
ConfigError: unknown key(s) ['base_chanels'] in UNetConfig; valid keys: [...]
"""
from __future__ import annotations

import dataclasses
from collections import OrderedDict
import time
from pathlib import Path
from typing import Any

import torch
from torch import nn

from percept.strict import from_dict, to_plain
from percept.util.registry import Registry

#: name -> model class (each has ``kind``, ``Config`` and ``__init__(config)``).
MODELS: Registry[type[nn.Module]] = Registry("model")


def register_model(cls: type[nn.Module]) -> type[nn.Module]:
    """Class decorator: register ``cls`` under ``cls.kind``."""
    if not dataclasses.is_dataclass(getattr(cls, "Config", None)):
        raise TypeError(f"{cls.__name__}.Config must be a dataclass")
    MODELS.add(cls.kind, cls)
    return cls


def model_names() -> list[str]:
    _load_all()
    return MODELS.names()


def make_model(name: str, **cfg: Any) -> nn.Module:
    """Build the registered model ``name`` from config keys ``cfg`` (strictly checked)."""
    _load_all()
    cls = MODELS.get(name)
    return cls(from_dict(cls.Config, cfg))


def model_config(model: nn.Module) -> dict:
    """The plain-dict constructor arguments of a registered model (what a checkpoint stores)."""
    return to_plain(model.config)


def _load_all() -> None:
    # The model files register themselves on import; importing them here means
    # ``make_model`` works even when only percept.models.base was imported.
    from percept.models import obb_keypoint, obb_refine, siamese, unet  # noqa: F401


# -- optional pretrained torchvision backbone -------------------------------------------------

def _torchvision_net(name: str, weights_path: str | None, in_channels: int) -> nn.Module:
    """torchvision model ``name`` built with ``weights=None`` (nothing is downloaded), then
    given the local state_dict ``weights_path`` if any, its first conv widened to ``in_channels``."""
    import torchvision

    try:
        builder = torchvision.models.get_model_builder(name)
    except ValueError as exc:
        raise KeyError(f"unknown torchvision backbone {name!r}: {exc}") from None
    net = builder(weights=None)
    if weights_path is not None:
        state = torch.load(Path(weights_path), map_location="cpu", weights_only=True)
        net.load_state_dict(state)
    if in_channels != 3:
        _widen_first_conv(net, in_channels)
    return net


def _channels(body: nn.Module, in_channels: int, x: torch.Tensor | None = None) -> int:
    body.eval()  # probe the channel count without touching BatchNorm statistics
    with torch.no_grad():
        c = body(torch.zeros(1, in_channels, 64, 64) if x is None else x).shape[1]
    body.train()
    return int(c)


def torchvision_backbone(name: str, weights_path: str | None = None, in_channels: int = 3) -> tuple[nn.Module, int]:
    """A torchvision classification network cut before its pooling/classifier: a module
    mapping (N, in_channels, H, W) to a feature map (N, C, H/s, W/s), and C.

    name: a torchvision model builder (``"resnet18"``, ``"mobilenet_v3_small"``, ...), built
    with ``weights=None`` -- nothing is downloaded. weights_path: a local ``state_dict`` file
    of that model (e.g. one the user saved from torchvision's pretrained weights), loaded with
    ``torch.load(weights_only=True)``. in_channels 4 (RGB-D): the first convolution gets a
    fourth input channel, initialised to the mean of the RGB filters.
    """
    net = _torchvision_net(name, weights_path, in_channels)
    if hasattr(net, "features"):  # mobilenet, efficientnet, vgg, ...
        body = net.features
    else:  # resnet-like: everything up to the global pooling
        kids = [(k, m) for k, m in net.named_children() if k not in ("avgpool", "fc")]
        body = nn.Sequential(OrderedDict(kids))
    return body, _channels(body, in_channels)


def torchvision_resnet_stages(name: str, weights_path: str | None = None,
                              in_channels: int = 3) -> tuple[list[nn.Module], list[int]]:
    """A torchvision ResNet split into five stages at strides 2, 4, 8, 16, 32 (stem,
    maxpool + layer1, layer2, layer3, layer4) and their output channels -- the encoder of a
    U-Net. Same ``weights_path`` / ``in_channels`` rules as :func:`torchvision_backbone`."""
    net = _torchvision_net(name, weights_path, in_channels)
    if not all(hasattr(net, k) for k in ("conv1", "bn1", "relu", "maxpool", "layer1", "layer4")):
        raise ValueError(f"backbone {name!r} is not ResNet-like (the U-Net encoder needs conv1 ... layer4)")
    stages = [nn.Sequential(net.conv1, net.bn1, net.relu), nn.Sequential(net.maxpool, net.layer1),
              net.layer2, net.layer3, net.layer4]
    chans, x = [], torch.zeros(1, in_channels, 64, 64)
    for st in stages:
        chans.append(_channels(st, x.shape[1], x))
        st.eval()
        with torch.no_grad():
            x = st(x)
        st.train()
    return stages, chans


def _widen_first_conv(body: nn.Module, in_channels: int) -> None:
    for parent in body.modules():
        for key, child in parent.named_children():
            if isinstance(child, nn.Conv2d):
                new = nn.Conv2d(in_channels, child.out_channels, child.kernel_size, child.stride,
                                child.padding, bias=child.bias is not None)
                with torch.no_grad():
                    w = child.weight
                    extra = w.mean(dim=1, keepdim=True).expand(-1, max(in_channels - w.shape[1], 0), -1, -1)
                    new.weight.copy_(torch.cat([w, extra], 1)[:, :in_channels])
                    if child.bias is not None:
                        new.bias.copy_(child.bias)
                setattr(parent, key, new)
                return


def time_inference(model: nn.Module, inputs: tuple[torch.Tensor, ...] | torch.Tensor, threads: int = 1,
                   n: int = 50) -> dict[str, float]:
    """Wall time (ms) of one eval-mode, no-grad ``model(*inputs)`` call with ``threads``
    torch threads: {"median", "min"} over ``n`` calls after 5 warm-up calls. On a shared
    machine the minimum is the better estimate of the uncontended cost."""
    inputs = (inputs,) if isinstance(inputs, torch.Tensor) else tuple(inputs)
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        model = model.eval()
        ts = []
        with torch.inference_mode():
            for _ in range(5):
                model(*inputs)
            for _ in range(n):
                t0 = time.perf_counter()
                model(*inputs)
                ts.append(time.perf_counter() - t0)
        ts.sort()
        return {"median": 1000 * ts[len(ts) // 2], "min": 1000 * ts[0]}
    finally:
        torch.set_num_threads(old)
