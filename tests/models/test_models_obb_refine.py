"""The second-stage box head (percept.models.obb_refine): crop geometry, the 180-deg turn
convention, target/decode round trips, the visibility weighting, and that it can learn a
polarity from an upright trapezoid."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from percept.models import make_model
from percept.models.obb_keypoint import Detection, turn_corners
from percept.models.obb_refine import (ObbRefineConfig, apply_refinement, crop_images, crop_targets, crop_transform,
                                       decode_refinement, jitter_box, to_crop, to_image)
from percept.models.training.crops import visible_fraction
from percept.models.training.metrics import refine_records, summarise_refine


def box(cx=100.0, cy=80.0, length=60.0, short=24.0, angle_deg=30.0) -> torch.Tensor:
    """(4, 2) corners CCW from (-x, -y) in the image, x along the box's long side."""
    a = math.radians(angle_deg)
    ex, ey = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    c = np.array([cx, cy])
    pts = [c - ex * length / 2 - ey * short / 2, c + ex * length / 2 - ey * short / 2,
           c + ex * length / 2 + ey * short / 2, c - ex * length / 2 + ey * short / 2]
    return torch.tensor(np.array(pts), dtype=torch.float32)


def test_crop_frame_puts_the_box_upright_at_the_configured_scale():
    cfg = ObbRefineConfig()
    c = box()
    A = crop_transform(c[None], cfg)
    p = to_crop(c[None], A)[0]
    h, w = cfg.crop_size
    assert torch.allclose(p.mean(0), torch.tensor([w / 2, h / 2]), atol=1e-4)
    assert torch.allclose(p[1] - p[0], torch.tensor([60.0 * cfg.short_side_px / 24.0, 0.0]), atol=1e-3)
    assert torch.allclose(p[3] - p[0], torch.tensor([0.0, cfg.short_side_px]), atol=1e-3)
    assert torch.allclose(to_image(p[None], A)[0], c, atol=1e-4)


def test_crop_samples_the_image_where_the_transform_says():
    cfg = ObbRefineConfig()
    img = torch.zeros(3, 160, 200)
    img[:, 70, 120] = 1.0  # pixel (u=120, v=70), centre (120.5, 70.5)
    A = crop_transform(box()[None], cfg)
    crop = crop_images(img, A, cfg.crop_size)[0, 0]
    where = to_crop(torch.tensor([[[120.5, 70.5]]]), A)[0, 0]
    peak = torch.nonzero(crop == crop.max())[0]  # (row, col)
    assert abs(float(peak[1]) + 0.5 - float(where[0])) <= 1.0 and abs(float(peak[0]) + 0.5 - float(where[1])) <= 1.0


def test_a_turned_box_gives_the_crop_turned_by_half_a_turn():
    cfg = ObbRefineConfig()
    img = torch.rand(3, 160, 200)
    c = box()
    a = crop_images(img, crop_transform(c[None], cfg), cfg.crop_size)
    b = crop_images(img, crop_transform(turn_corners(c.reshape(1, 8)).reshape(1, 4, 2), cfg), cfg.crop_size)
    assert torch.allclose(a, torch.flip(b, dims=(-2, -1)), atol=1e-3)  # float32 sin / cos of theta + pi


@pytest.mark.parametrize("turned", [False, True])
def test_targets_decode_back_to_the_true_points(turned):
    cfg = ObbRefineConfig()
    true_c = box(angle_deg=-70.0)
    true_k = torch.stack([true_c.mean(0), 0.5 * (true_c[1] + true_c[2]), 0.5 * (true_c[2] + true_c[3]),
                          0.5 * (true_c[0] + true_c[3])])
    given = torch.roll(true_c, -2, 0) if turned else true_c
    A = crop_transform(jitter_box(given, cfg, torch.Generator().manual_seed(3))[None], cfg)
    vis = torch.tensor([[2, 2, 1, 0]])
    t = crop_targets(true_c[None], true_k[None], vis, torch.tensor([turned]), A, cfg)
    out = {"polarity": torch.tensor([8.0 if turned else -8.0]), "classes": torch.tensor([[0.0, 3.0, 0.0]]),
           "corners": t["corners"] / cfg.offset_scale, "keypoints": t["keypoints"] / cfg.offset_scale}
    dec = decode_refinement(out, A, cfg)
    assert bool(dec["turned"][0]) is turned and int(dec["class_id"][0]) == 1
    assert torch.allclose(dec["corners"][0], true_c, atol=1e-3)
    assert torch.allclose(dec["keypoints"][0], true_k, atol=1e-3)
    # the visibility travels with the order of the given box
    assert t["keypoints_vis"][0].tolist() == ([2, 0, 1, 2] if turned else [2, 2, 1, 0])


def test_hidden_receptacles_carry_no_class_or_polarity_loss():
    cfg = ObbRefineConfig(crop_size=(32, 64), short_side_px=12, width=2, hidden=8)
    net = make_model("obb_refine", crop_size=[32, 64], short_side_px=12, width=2, hidden=8)
    out = net(torch.rand(2, 3, 32, 64))
    tgt = {"polarity": torch.tensor([1.0, 0.0]), "class_id": torch.tensor([0, 2]), "corners": torch.zeros(2, 8),
           "keypoints": torch.zeros(2, 8), "keypoints_vis": torch.full((2, 4), 2)}
    _, seen = net.loss(out, {**tgt, "visible": torch.tensor([1.0, 1.0])})
    _, hidden = net.loss(out, {**tgt, "visible": torch.tensor([cfg.min_visible - 0.01, 0.0])})
    assert float(seen["class"].detach()) > 0.5 and float(seen["polarity"].detach()) > 0.5
    assert all(float(v.detach()) == 0.0 for v in hidden.values())


def test_visible_fraction_of_a_box():
    c = box(cx=40, cy=30, length=30, short=12, angle_deg=0)
    mask = torch.zeros(1, 60, 80)
    assert visible_fraction(mask, c) == 0.0
    mask[0, 20:40, 20:60] = 1
    assert visible_fraction(mask, c) == pytest.approx(1.0)
    mask[0, :, 40:] = 0
    assert 0.4 < visible_fraction(mask, c) < 0.6


def _trapezoid_image(c: torch.Tensor, wide_at_plus_y: bool, size=(96, 128)) -> torch.Tensor:
    """A grey image with a white trapezoid inside box ``c``: its +y side (corner3 -> corner2)
    full length and its -y side half as long (or the other way round)."""
    import cv2

    cn = c.numpy().astype(np.float64)
    mid_lo, mid_hi = 0.5 * (cn[0] + cn[1]), 0.5 * (cn[3] + cn[2])
    def shrink(a, b, m):
        return m + 0.5 * (a - m), m + 0.5 * (b - m)
    if wide_at_plus_y:
        p0, p1 = shrink(cn[0], cn[1], mid_lo)
        poly = [p0, p1, cn[2], cn[3]]
    else:
        p3, p2 = shrink(cn[3], cn[2], mid_hi)
        poly = [cn[0], cn[1], p2, p3]
    img = np.full(size + (3,), 60, np.uint8)
    cv2.fillPoly(img, [np.round(np.array(poly)).astype(np.int32)], (230, 230, 230))
    return torch.from_numpy(img).permute(2, 0, 1).float() / 255


def test_the_head_learns_a_polarity_from_upright_crops():
    """Trapezoids wide at the part's +y: the true order shows the wide side at the crop's
    bottom, the turned order at its top; a wrong turn convention could not be learned."""
    torch.manual_seed(0)
    cfg_kw = dict(crop_size=[32, 64], short_side_px=12, width=4, hidden=16)
    net = make_model("obb_refine", **cfg_kw)
    cfg = net.config
    g = torch.Generator().manual_seed(0)
    xs, ys, As = [], [], []
    for i in range(96):
        c = box(cx=64 + 10 * float(torch.rand((), generator=g)), cy=48, length=36, short=14,
                angle_deg=360 * float(torch.rand((), generator=g)))
        img = _trapezoid_image(c, wide_at_plus_y=True)
        turned = i % 2 == 1
        given = torch.roll(c, -2, 0) if turned else c
        A = crop_transform(jitter_box(given, cfg, g)[None], cfg)
        xs.append(crop_images(img, A, cfg.crop_size)[0])
        ys.append(float(turned))
        As.append(A[0])
    x, y = torch.stack(xs), torch.tensor(ys)
    opt = torch.optim.Adam(net.parameters(), 3e-3)
    for _ in range(60):
        opt.zero_grad()
        out = net(x[:64])
        loss = torch.nn.functional.binary_cross_entropy_with_logits(out["polarity"], y[:64])
        loss.backward()
        opt.step()
    net.eval()
    with torch.no_grad():
        acc = float(((net(x[64:])["polarity"] > 0).float() == y[64:]).float().mean())
    assert acc >= 0.9


def test_apply_refinement_keeps_the_score_and_turns_the_visibility():
    net = make_model("obb_refine", crop_size=[32, 64], short_side_px=12, width=2, hidden=8).eval()
    with torch.no_grad():  # a head that always says "turned" and "class 2"
        net.out.weight.zero_()
        net.out.bias.zero_()
        net.out.bias[0] = 5.0
        net.out.bias[3] = 5.0
    c = box(cx=60, cy=40, length=30, short=12).numpy().astype(np.float64)
    d = Detection(0, 0.7, c, c.copy(), np.array([2, 2, 1, 0]))
    (r,) = apply_refinement(net, torch.rand(3, 96, 128), [d])
    assert r.class_id == 2 and r.score == 0.7
    assert r.visibility.tolist() == [2, 0, 1, 2]
    # zero point outputs = the crop centre for every point, turned back: all at the box centre
    assert np.allclose(r.corners, c.mean(0), atol=1e-3)
    assert apply_refinement(net, torch.rand(3, 96, 128), []) == []


def test_refine_metrics_count_only_visible_crops():
    cfg = ObbRefineConfig()
    c = box()
    A = crop_transform(torch.stack([c, c]), cfg)
    dec = {"corners": torch.stack([c, c]), "keypoints": torch.stack([c, c]), "turned": torch.tensor([False, True]),
           "class_id": torch.tensor([1, 0])}
    batch = {"corners_img": torch.stack([c, c]), "keypoints_img": torch.stack([c, c]),
             "keypoints_vis_img": torch.full((2, 4), 2), "polarity": torch.tensor([0.0, 0.0]),
             "class_id": torch.tensor([1, 1]), "visible": torch.tensor([1.0, 0.1]), "A": A}
    m = summarise_refine(refine_records(dec, batch, min_visible=0.3))
    assert m["n_crops"] == 1 and m["polarity_right"] == 1.0 and m["class_right"] == 1.0
    assert m["corner_err_px_median"] == pytest.approx(0.0, abs=1e-6)
    m_all = summarise_refine(refine_records(dec, batch))
    assert m_all["n_crops"] == 2 and m_all["polarity_right"] == 0.5 and m_all["class_right"] == 0.5


def test_antisymmetric_polarity_flips_exactly_with_the_crop():
    net = make_model("obb_refine", crop_size=[32, 64], short_side_px=12, width=2, hidden=8,
                     antisymmetric_polarity=True).eval()
    torch.nn.init.normal_(net.out.weight, std=0.1)
    x = torch.rand(3, 3, 32, 64)
    with torch.no_grad():
        a, b = net(x)["polarity"], net(torch.flip(x, dims=(-2, -1)))["polarity"]
    assert torch.allclose(a, -b, atol=1e-5) and a.abs().min() > 0


def test_refined_maps_detections_through_the_full_frame_and_back():
    from percept.models.training.metrics import refined

    net = make_model("obb_refine", crop_size=[32, 64], short_side_px=12, width=2, hidden=8).eval()
    torch.nn.init.normal_(net.out.weight, std=0.05)
    frames = torch.rand(1, 3, 96, 128)
    c = (box(cx=60, cy=40, length=30, short=12) / 2).numpy().astype(np.float64)  # in the 48 x 64 image
    d = Detection(0, 0.6, c, c.copy(), np.array([2, 2, 2, 2]))
    (got,) = refined(net, [[d]], frames, (48, 64))[0]
    (full,) = apply_refinement(net, frames[0], [Detection(0, 0.6, 2 * c, 2 * c, d.visibility)])
    assert np.allclose(got.corners, full.corners / 2, atol=1e-5) and got.class_id == full.class_id
