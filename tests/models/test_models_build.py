"""Registry, configs, forward/backward of each model at a small size, and overfitting one fixed batch."""
import time

import pytest
import torch

from percept.models import make_model, model_names
from percept.models.obb_keypoint import ObbKeypointNet
from percept.models.siamese import SiameseNet, targets_from_labels
from percept.models.unet import UNet, segmentation_loss
from percept.strict import ConfigError

from models_helpers import det_labels

TINY = {
    "unet": {"base_channels": 4},
    "obb_keypoint": {"width": 8},
    "siamese": {"input_size": [32, 32], "channels": [8, 8, 16, 16, 16], "fc_hidden": [64, 32, 32, 16]},
}


def test_registry_names_and_errors():
    assert model_names() == ["obb_keypoint", "obb_refine", "siamese", "unet"]
    with pytest.raises(KeyError, match="valid model names: obb_keypoint, obb_refine, siamese, unet"):
        make_model("resnet")
    with pytest.raises(ConfigError, match="base_chanels"):
        make_model("unet", base_chanels=4)
    with pytest.raises(ConfigError, match="in_channels"):
        make_model("siamese", in_channels=2)
    assert isinstance(make_model("unet"), UNet)
    assert isinstance(make_model("obb_keypoint", num_classes=5), ObbKeypointNet)
    assert make_model("siamese", input_size=[64, 64]).config.input_size == (64, 64)


def _grads_ok(model):
    grads = [p.grad for p in model.parameters() if p.requires_grad]
    assert all(g is not None and torch.isfinite(g).all() for g in grads)
    assert any(g.abs().sum() > 0 for g in grads)


def test_unet_forward_backward():
    m = make_model("unet", **TINY["unet"])
    for shape in [(2, 3, 32, 32), (1, 3, 48, 64)]:
        out = m(torch.rand(shape))
        assert out.shape == (shape[0], 1, *shape[2:])
    segmentation_loss(out, (torch.rand_like(out) > 0.5).float()).backward()
    _grads_ok(m)
    with pytest.raises(ValueError, match="multiples of 16"):
        m(torch.rand(1, 3, 40, 32))
    assert make_model("unet", in_channels=4, base_channels=4)(torch.rand(1, 4, 32, 32)).shape == (1, 1, 32, 32)


def test_obb_keypoint_forward_backward():
    m = make_model("obb_keypoint", **TINY["obb_keypoint"])
    x = torch.rand(2, 3, 48, 64)
    out = m(x)
    assert out["heatmap"].shape == (2, 3, 12, 16)
    assert out["corners"].shape == out["keypoints"].shape == (2, 8, 12, 16)
    assert out["visibility"].shape == (2, 12, 12, 16)
    loss, parts = m.loss(out, m.encode_targets(det_labels(2, 48, 64, torch.Generator().manual_seed(1)), (48, 64)))
    assert set(parts) == {"heatmap", "corners", "keypoints", "visibility", "polarity"}
    assert out["polarity"].shape == (2, 1, 12, 16)
    loss.backward()
    _grads_ok(m)
    s8 = make_model("obb_keypoint", width=8, stride=8)(torch.rand(1, 3, 48, 64))
    assert s8["heatmap"].shape == (1, 3, 6, 8)
    with pytest.raises(ValueError, match="multiples of 4"):
        m(torch.rand(1, 3, 50, 64))


def test_siamese_forward_backward_and_identity_start():
    m = make_model("siamese", **TINY["siamese"])
    a, b = torch.rand(3, 3, 32, 32), torch.rand(3, 3, 32, 32)
    t, q = m(a, b)
    assert t.shape == (3, 3) and q.shape == (3, 4)
    assert torch.allclose(q.norm(dim=1), torch.ones(3))
    # the output layer starts at zero: the initial prediction is the identity motion
    assert torch.allclose(t, torch.zeros(3, 3)) and torch.allclose(q, torch.tensor([1.0, 0, 0, 0]).expand(3, 4))
    m.loss(t, q, torch.full((3, 3), 0.003), torch.tensor([[0.99, 0.1, 0.0, 0.0]] * 3)).backward()
    assert m.fc[-1].weight.grad.abs().sum() > 0
    with pytest.raises(ValueError, match="expected \\(3, 32, 32\\)"):
        m(torch.rand(1, 3, 64, 64), torch.rand(1, 3, 64, 64))
    m4 = make_model("siamese", **{**TINY["siamese"], "in_channels": 4})
    assert m4(torch.rand(1, 4, 32, 32), torch.rand(1, 4, 32, 32))[0].shape == (1, 3)


def _overfit(model, step_loss, steps, lr, budget_s=6.0):
    """Train on one fixed batch with Adam; returns (first loss, last loss)."""
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    t0, first, last = time.perf_counter(), None, None
    for _ in range(steps):
        opt.zero_grad()
        loss = step_loss()
        loss.backward()
        opt.step()
        first = float(loss.detach()) if first is None else first
        last = float(loss.detach())
        if last < first / 10 or time.perf_counter() - t0 > budget_s:
            break
    return first, last


def test_unet_overfits_one_batch():
    g = torch.Generator().manual_seed(0)
    x = torch.rand(4, 3, 32, 32, generator=g)
    # a ring-like target: a function of position and of the image, so it must be learned
    v, u = torch.meshgrid(torch.arange(32.0), torch.arange(32.0), indexing="ij")
    r = ((u - 16) ** 2 + (v - 16) ** 2).sqrt()
    mask = ((r > 6) & (r < 11)).float().expand(4, 1, 32, 32) * (x[:, :1] > 0.3).float()
    torch.manual_seed(0)
    m = make_model("unet", **TINY["unet"]).train()
    first, last = _overfit(m, lambda: segmentation_loss(m(x), mask), 300, 2e-2)
    assert last < first / 10, (first, last)


@pytest.mark.parametrize("class_head", [False, True])
def test_obb_keypoint_overfits_one_batch(class_head):
    g = torch.Generator().manual_seed(0)
    x = torch.rand(2, 3, 32, 32, generator=g)
    m = make_model("obb_keypoint", width=8, class_head=class_head).train()
    tg = m.encode_targets(det_labels(2, 32, 32, g), (32, 32))
    first, last = _overfit(m, lambda: m.loss(m(x), tg)[0], 300, 1e-2)
    assert last < first / 10, (first, last)


def test_siamese_overfits_one_batch():
    g = torch.Generator().manual_seed(0)
    a, b = torch.rand(8, 3, 32, 32, generator=g), torch.rand(8, 3, 32, 32, generator=g)
    t_true = (torch.rand(8, 3, generator=g) - 0.5) * 0.02  # +-10 mm
    q_true = torch.nn.functional.normalize(torch.cat([torch.ones(8, 1), (torch.rand(8, 3, generator=g) - 0.5) * 0.2], 1), dim=1)
    m = make_model("siamese", **TINY["siamese"]).train()
    first, last = _overfit(m, lambda: m.loss(*m(a, b), t_true, q_true), 400, 3e-3)
    assert last < first / 10, (first, last)
