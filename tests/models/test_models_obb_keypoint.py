"""Wing loss values, target encoding, and the encode -> decode round trip of the detector."""
import math

import numpy as np
import pytest
import torch

from percept.models import make_model
from percept.models.obb_keypoint import box_angle, decode, encode_targets, wing_loss

from models_helpers import det_labels, outputs_from_targets


@pytest.mark.parametrize("w, eps, x, expected", [
    # |x| < w: w ln(1 + |x| / eps)
    (10.0, 2.0, 1.0, 10 * math.log(1.5)),        # 4.0546511
    (10.0, 2.0, -3.0, 10 * math.log(2.5)),       # 9.1629073
    (4.0, 1.0, 0.5, 4 * math.log(1.5)),          # 1.6218604
    (10.0, 2.0, 0.0, 0.0),
    # |x| >= w: |x| - C, C = w - w ln(1 + w / eps)
    (10.0, 2.0, 15.0, 15 - (10 - 10 * math.log(6.0))),  # 22.9175947
    (4.0, 1.0, -6.0, 6 - (4 - 4 * math.log(5.0))),      # 8.4377516
    (10.0, 2.0, 10.0, 10 * math.log(6.0)),             # at |x| = w both pieces agree: 17.9175947
])
def test_wing_loss_hand_values(w, eps, x, expected):
    got = float(wing_loss(torch.tensor([x], dtype=torch.float64), w, eps)[0])
    assert got == pytest.approx(expected, abs=1e-9)


def test_wing_loss_literal_numbers():
    # the same values written out, so a wrong constant in both the code and the formula above is caught
    got = wing_loss(torch.tensor([1.0, -3.0, 15.0], dtype=torch.float64), 10.0, 2.0).tolist()
    assert got == pytest.approx([4.0546511, 9.1629073, 22.9175947], abs=1e-6)


def test_wing_loss_is_continuous_at_w():
    x = torch.tensor([10 - 1e-7, 10 + 1e-7], dtype=torch.float64)
    a, b = wing_loss(x, 10.0, 2.0).tolist()
    assert abs(a - b) < 1e-5


def test_encode_decode_round_trip():
    g = torch.Generator().manual_seed(3)
    H, W = 120, 160
    model = make_model("obb_keypoint", width=8)
    cfg = model.config
    labels = det_labels(6, H, W, g)
    tg = encode_targets(labels, (H, W), cfg)
    assert tg["heatmap"].shape == (6, 3, 30, 40)
    # exactly one peak of 1 per object, in the channel of its class, at the cell holding its centre
    for b in range(6):
        c = int(labels["class_id"][b])
        assert tg["heatmap"][b].eq(1).sum() == 1 and tg["heatmap"][b, c].max() == 1
        cu, cv = (labels["corners"][b].mean(0) / cfg.stride).floor().long().tolist()
        assert int(tg["ind"][b, 0]) == cv * 40 + cu
    out = outputs_from_targets(tg, 3, 30, 40, cfg.offset_scale)
    dets = model.decode(out, score_threshold=0.5)
    for b in range(6):
        assert len(dets[b]) == 1
        d = dets[b][0]
        assert d.class_id == int(labels["class_id"][b]) and d.score > 0.99
        assert np.abs(d.corners - labels["corners"][b].numpy()).max() < 0.5
        assert np.abs(d.keypoints - labels["keypoints"][b].numpy()).max() < 0.5
        assert d.visibility.tolist() == labels["keypoints_vis"][b].tolist()
        assert d.corners.shape == d.keypoints.shape == (4, 2) and d.visibility.shape == (4,)


def test_two_objects_per_image_and_padding():
    cfg = make_model("obb_keypoint", width=8).config
    g = torch.Generator().manual_seed(5)
    a, b = det_labels(2, 64, 96, g), det_labels(2, 64, 96, g)
    # object a centred at u = 25 px, object b at u = 70 px: their peaks are cells apart
    a["corners"][:, :, 0] += 25 - a["corners"][:, :, 0].mean(1, keepdim=True)
    b["corners"][:, :, 0] += 70 - b["corners"][:, :, 0].mean(1, keepdim=True)
    stacked = {k: torch.stack([a[k], b[k]], 1) for k in a}  # (N=2, M=2, ...)
    stacked["valid"] = torch.tensor([[True, True], [True, False]])
    tg = encode_targets(stacked, (64, 96), cfg)
    assert tg["ind"].shape == (2, 2)
    assert int(tg["heatmap"][0].eq(1).sum()) == 2 and int(tg["heatmap"][1].eq(1).sum()) == 1
    dets = decode(outputs_from_targets(tg, 3, 16, 24, cfg.offset_scale), cfg.stride, cfg.offset_scale, 0.5)
    assert [len(d) for d in dets] == [2, 1]


def test_class_out_of_range_is_an_error():
    cfg = make_model("obb_keypoint", num_classes=2, width=8).config
    labels = det_labels(1, 32, 32, torch.Generator().manual_seed(0))
    labels["class_id"][:] = 2
    with pytest.raises(ValueError, match="class_id 2 out of range"):
        encode_targets(labels, (32, 32), cfg)


def test_box_angle():
    assert box_angle(np.array([[0, 0], [1, 1], [0, 2], [-1, 1]])) == pytest.approx(math.pi / 4)


def test_a_box_turned_by_180_deg_costs_no_corner_loss_and_decodes_back():
    """The corner loss is blind to the 180-deg turn (the polarity head carries it), and decode
    undoes the turn where the polarity logit is positive."""
    import torch

    from percept.models import make_model
    from percept.models.obb_keypoint import turn_corners, turn_keypoints

    net = make_model("obb_keypoint", width=4)
    cfg = net.config
    corners = torch.tensor([[[20.0, 10.0], [40.0, 12.0], [38.0, 22.0], [21.0, 20.0]]])
    kps = torch.tensor([[[30.0, 16.0], [39.0, 17.0], [29.5, 21.0], [20.5, 15.0]]])
    labels = {"class_id": torch.tensor([1]), "corners": corners, "keypoints": kps,
              "keypoints_vis": torch.tensor([[2, 2, 1, 0]])}
    tg = net.encode_targets(labels, (48, 64))
    out = {k: torch.zeros(1, c, 12, 16) for k, c in (("heatmap", 3), ("corners", 8), ("keypoints", 8),
                                                     ("visibility", 12), ("polarity", 1))}
    i = int(tg["ind"][0, 0])
    out["heatmap"] -= 10.0
    out["heatmap"].view(1, 3, -1)[0, 1, i] = 10.0
    for flip, pol in ((False, -10.0), (True, 10.0)):
        c_rel = turn_corners(tg["corners"][0, 0]) if flip else tg["corners"][0, 0]
        k_rel = turn_keypoints(tg["keypoints"][0, 0]) if flip else tg["keypoints"][0, 0]
        out["corners"].view(1, 8, -1)[0, :, i] = c_rel / cfg.offset_scale
        out["keypoints"].view(1, 8, -1)[0, :, i] = k_rel / cfg.offset_scale
        out["polarity"].view(1, 1, -1)[0, 0, i] = pol
        _, parts = net.loss(out, tg)
        assert float(parts["corners"]) < 1e-4 and float(parts["keypoints"]) < 1e-3
        assert float(parts["polarity"]) < 1e-3  # the head is right about the turn
        ((d,),) = net.decode(out, 0.5)
        assert abs(d.corners - corners[0].numpy()).max() < 1e-4  # decoded in the labelled order
        assert abs(d.keypoints - kps[0].numpy()).max() < 1e-3
    out["polarity"].view(1, 1, -1)[0, 0, i] = -10.0  # wrong polarity: a large polarity loss
    assert float(net.loss(out, tg)[1]["polarity"]) > 5
    assert torch.equal(turn_keypoints(turn_keypoints(kps.reshape(1, 8))), kps.reshape(1, 8))


def test_class_head_round_trip_names_the_class_from_its_own_logits():
    g = torch.Generator().manual_seed(5)
    H, W = 120, 160
    model = make_model("obb_keypoint", width=8, class_head=True)
    cfg = model.config
    labels = det_labels(6, H, W, g)
    tg = encode_targets(labels, (H, W), cfg)
    assert tg["heatmap"].shape == (6, 1, 30, 40)  # one objectness map for every class
    assert tg["class"][:, 0].tolist() == labels["class_id"].tolist()
    out = outputs_from_targets(tg, 1, 30, 40, cfg.offset_scale)
    classes = torch.zeros(6, 3, 30 * 40)
    for b in range(6):
        classes[b, int(labels["class_id"][b]), int(tg["ind"][b, 0])] = 8.0
    out["classes"] = classes.reshape(6, 3, 30, 40)
    dets = model.decode(out, score_threshold=0.5)
    assert [d[0].class_id for d in dets] == labels["class_id"].tolist()
    # the class loss is zero-ish for right logits and large when every class is shifted by one
    out["polarity"] = torch.zeros(6, 1, 30, 40)
    _, parts = model.loss(out, tg)
    tg_wrong = dict(tg, **{"class": (tg["class"] + 1) % 3})
    _, parts_wrong = model.loss(out, tg_wrong)
    assert float(parts["class"]) < 0.01 < 5.0 < float(parts_wrong["class"])
    assert set(model(torch.rand(1, 3, 32, 32))) == {"heatmap", "corners", "keypoints", "visibility", "polarity", "classes"}
