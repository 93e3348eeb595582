"""The models against real labels: tiny obb_keypoints and pose_pairs datasets (64x64, seconds)."""
import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from percept.data import ObbKeypointDataset, PosePairDataset
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import euler_xyz_to_mat
from percept.models import make_model
from percept.models.siamese import prediction_to_label, targets_from_labels

from models_helpers import outputs_from_targets


@pytest.fixture(scope="module")
def roots(tiny_roots):
    return tiny_roots


def test_detector_targets_round_trip_on_dataset_labels(roots):
    batch = next(iter(DataLoader(ObbKeypointDataset(roots["obb_keypoints"]), batch_size=8)))
    model = make_model("obb_keypoint", width=8)
    H, W = batch["image"].shape[-2:]
    tg = model.encode_targets(batch, (H, W))
    out = outputs_from_targets(tg, 3, H // 4, W // 4, model.config.offset_scale)
    dets = model.decode(out, score_threshold=0.5)
    for b, d in enumerate(dets):
        assert len(d) == 1 and d[0].class_id == int(batch["class_id"][b])
        assert np.abs(d[0].corners - batch["corners"][b].numpy()).max() < 0.5
        assert np.abs(d[0].keypoints - batch["keypoints"][b].numpy()).max() < 0.5
        assert d[0].visibility.tolist() == batch["keypoints_vis"][b].tolist()
    loss, _ = model.loss(model(batch["image"]), tg)
    loss.backward()
    assert torch.isfinite(loss)


def test_siamese_targets_on_pose_pairs(roots):
    ds = PosePairDataset(roots["pose_pairs"])
    T_star = {c: np.asarray(m["T_HE_bottleneck"], float) for c, m in enumerate(ds.meta["classes"])}
    perturb = ds.reader.column("perturb")
    batch = next(iter(DataLoader(ds, batch_size=len(ds))))
    S = torch.as_tensor(np.stack([T_star[int(c)] for c in batch["class_id"]]))
    T_delta = torch.as_tensor(np.stack([ds.delta(*ds.pair(p)) for p in range(len(ds))]))
    t, q = targets_from_labels(T_delta, S)
    for p in range(len(ds)):
        a, b = ds.pair(p)
        P = [make_pose(euler_xyz_to_mat(*perturb[i][3:]), perturb[i][:3]) for i in (a, b)]
        D = P[0] @ inv_pose(P[1])  # the regression target is the perturbation difference
        np.testing.assert_allclose(t[p].numpy(), D[:3, 3], atol=1e-6)
    assert float(t.abs().max()) <= 2 * 0.010 + 1e-6  # bounded by the +-5/5/10 mm ranges (no lever arm)
    assert torch.allclose(prediction_to_label(t, q, S), T_delta, atol=1e-5)
    m = make_model("siamese", input_size=list(batch["image_a"].shape[-2:]), channels=[8, 8, 8, 8, 8])
    tp, qp = m(batch["image_a"][:4], batch["image_b"][:4])
    m.loss(tp, qp, t[:4], q[:4]).backward()
