"""Optional torchvision backbones (no downloads; a local weights file), and the doctests of percept.models."""
import doctest
import importlib

import pytest
import torch
import torchvision

from percept.models import make_model
from percept.models.base import torchvision_backbone


def test_backbone_loads_a_local_weights_file(tmp_path):
    ref = torchvision.models.resnet18(weights=None)
    torch.nn.init.constant_(ref.conv1.weight, 0.25)  # recognisable weights
    torch.save(ref.state_dict(), tmp_path / "r18.pt")
    body, c = torchvision_backbone("resnet18", str(tmp_path / "r18.pt"))
    assert c == 512 and torch.equal(body.conv1.weight, ref.conv1.weight)
    body4, _ = torchvision_backbone("resnet18", str(tmp_path / "r18.pt"), in_channels=4)
    assert body4.conv1.weight.shape[1] == 4
    assert torch.equal(body4.conv1.weight[:, :3], ref.conv1.weight)
    with pytest.raises(KeyError, match="unknown torchvision backbone 'resnet_0'"):
        torchvision_backbone("resnet_0")


def test_models_with_backbones_run():
    det = make_model("obb_keypoint", width=8, backbone="resnet18")
    out = det(torch.rand(1, 3, 64, 96))
    assert out["heatmap"].shape == (1, 3, 16, 24)
    sia = make_model("siamese", input_size=[64, 64], backbone="mobilenet_v3_small", backbone_grid=[2, 2])
    t, q = sia(torch.rand(2, 3, 64, 64), torch.rand(2, 3, 64, 64))
    assert t.shape == (2, 3) and q.shape == (2, 4)
    unet = make_model("unet", base_channels=4, backbone="resnet18")
    assert unet(torch.rand(1, 3, 64, 96)).shape == (1, 1, 64, 96)
    unet(torch.rand(2, 3, 32, 32)).mean().backward()
    assert unet.down[0][0].weight.grad is not None
    with pytest.raises(ValueError, match="multiples of 32"):
        unet(torch.rand(1, 3, 48, 48))
    with pytest.raises(Exception, match="not ResNet-like"):
        make_model("unet", backbone="mobilenet_v3_small")


@pytest.mark.parametrize("name", ["percept.models.base", "percept.models.unet", "percept.models.obb_keypoint",
                                  "percept.models.siamese", "percept.models.checkpoint"])
def test_doctests(name):
    res = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert res.failed == 0


def test_timing_report_shape():
    from percept.models.timing import measure

    out = measure(unet_channels=(4,), threads=(1,), n=2)
    assert set(out) == {"unet[base_channels=4] 128x128", "unet[base_channels=4] 96x128", "obb_keypoint 120x160",
                        "siamese 128x128", "load_average"}
    t = out["siamese 128x128"]["1_threads"]
    assert 0 < t["min"] <= t["median"]
