"""Checkpoint evaluation: evaluate_checkpoint's metric keys on tiny datasets, refusals, the CLI,
and the metrics themselves on known answers (perfect predictions, the zero baseline)."""
from __future__ import annotations

import numpy as np
import pytest
import torch

from percept.data.datasets import ObbKeypointDataset
from percept.data.testing import tiny_dataset
from percept.models import make_model
from percept.models.evaluate import evaluate_checkpoint, main, parse_args
from percept.models.siamese import label_to_net, pose_to_tq
from percept.models.training import metrics as M
from percept.models.training.config import train_config_from_dict
from percept.models.training.run import train
from percept.strict import ConfigError
from tests.models.models_helpers import outputs_from_targets

SMALL = {"unet": {"base_channels": 2}, "obb_keypoint": {"width": 4},
         "siamese": {"channels": [4, 4, 4, 4, 4], "fc_hidden": [8, 8, 8, 8]}}
KIND = {"unet": "ring_seg", "obb_keypoint": "obb_keypoints", "siamese": "pose_pairs"}


@pytest.fixture(scope="module")
def trained(tmp_path_factory, tiny_roots):
    base = tmp_path_factory.mktemp("eval")
    roots = tiny_roots
    ckpts = {}
    for name, cfg in SMALL.items():
        tc = train_config_from_dict({
            "experiment": name, "model": {"name": name, **cfg}, "out": str(base / "runs" / name),
            "data": {"root": str(roots[KIND[name]]), "batch_size": 4, "pairs_per_epoch": 8, "eval_pairs": 4},
            "trainer": {"max_epochs": 1, "progress_bar": False, "logger": "csv"}})
        ckpts[name] = train(tc).checkpoint
    return roots, ckpts


def test_evaluate_checkpoint_returns_the_metric_keys(trained):
    roots, ckpts = trained
    seg = evaluate_checkpoint(ckpts["unet"], roots["ring_seg"])
    assert {"iou", "dice", "loss"} <= set(seg) and seg["n_images"] == 8 and 0 <= seg["iou"] <= seg["dice"] <= 1
    det = evaluate_checkpoint(ckpts["obb_keypoint"], roots["obb_keypoints"])
    assert {"detection_rate", "obb_iou", "angle_err_deg_median", "kp_err_px_median", "kp_err_px_p95"} <= set(det)
    pose = evaluate_checkpoint(ckpts["siamese"], roots["pose_pairs"], max_pairs=0)
    for rng in ("all", "near"):
        for s in ("all", "distr", "clean"):
            for a in ("tx_mm", "ty_mm", "tz_mm", "roll_deg", "pitch_deg", "yaw_deg"):
                assert f"{rng}_{s}_{a}" in pose and f"{rng}_{s}_zero_{a}" in pose
    assert pose["all_all_n"] == pose["all_distr_n"] + pose["all_clean_n"] > 0
    test = evaluate_checkpoint(ckpts["unet"], roots["ring_seg"], split="test")
    assert test["n_images"] == 1  # the training run's own test split (10 % of 8, at least one)


def test_evaluate_refuses_other_kinds_and_splits_of_other_data(trained, tmp_path):
    roots, ckpts = trained
    with pytest.raises(ValueError, match="needs 'ring_seg'"):
        evaluate_checkpoint(ckpts["unet"], roots["pose_pairs"])
    other = tiny_dataset("ring_seg", tmp_path, seed=5)
    with pytest.raises(ValueError, match="training dataset"):
        evaluate_checkpoint(ckpts["unet"], other, split="test")
    bigger = tiny_dataset("ring_seg", tmp_path / "b", size=96)
    with pytest.raises(ValueError, match="96x96"):
        evaluate_checkpoint(ckpts["unet"], bigger)


def test_cli_prints_table_and_writes_json(trained, tmp_path, capsys):
    roots, ckpts = trained
    out = tmp_path / "m.json"
    assert main([f"ckpt={ckpts['siamese']}", f"data={roots['pose_pairs']}", f"json={out}"]) == 0
    text = capsys.readouterr().out
    assert "predict zero" in text and "near / distractors" in text and out.is_file()
    assert main([f"ckpt={ckpts['unet']}", f"data={roots['ring_seg']}", "spilt=test"]) == 1
    assert "spilt" in capsys.readouterr().err
    with pytest.raises(ConfigError, match="missing"):
        parse_args(["ckpt=x"])


# -- the metrics on known answers -------------------------------------------------------------

def test_seg_metrics_perfect_and_empty():
    mask = torch.zeros(2, 1, 8, 8)
    mask[0, :, 2:6, 2:6] = 1
    r = M.seg_records(mask * 20 - 10, mask)
    assert np.allclose(r["iou"], 1) and np.allclose(r["dice"], 1)
    half = mask.clone()
    half[0, :, 2:4] = 0  # predict half of the square
    r = M.seg_records(half * 20 - 10, mask)
    assert r["iou"][0] == pytest.approx(0.5) and r["dice"][0] == pytest.approx(2 / 3)


def test_detection_metrics_of_exact_outputs_are_perfect(tmp_path):
    root = tiny_dataset("obb_keypoints", tmp_path)
    ds = ObbKeypointDataset(root)
    batch = torch.utils.data.default_collate([ds[i] for i in range(4)])
    net = make_model("obb_keypoint", width=4)
    tg = net.encode_targets(batch, (64, 64))
    out = outputs_from_targets(tg, 3, 16, 16, net.config.offset_scale)
    r = M.summarise_det(M.det_records(net, out, batch))
    assert r["detection_rate"] == 1 and r["obb_iou"] > 0.999
    assert r["kp_err_px_median"] < 1e-3 and r["angle_err_deg_median"] < 1e-3
    wrong = {**out, "heatmap": out["heatmap"].roll(1, dims=1)}  # every class shifted by one
    assert M.summarise_det(M.det_records(net, wrong, batch))["detection_rate"] == 0
    # the scale back to dataset pixels applies to the label and the prediction alike
    assert M.summarise_det(M.det_records(net, out, batch, (2.0, 2.0)))["kp_err_px_median"] < 1e-3


def test_polygon_iou():
    sq = np.array([[0, 0], [2, 0], [2, 2], [0, 2]], float)
    assert M.polygon_iou(sq, sq) == pytest.approx(1)
    assert M.polygon_iou(sq, sq + [1, 0]) == pytest.approx(1 / 3)


def test_pose_metrics_exact_prediction_and_zero_baseline():
    from percept.geometry.se3 import make_pose
    from percept.geometry.so3 import euler_xyz_to_mat

    T_star = make_pose(euler_xyz_to_mat(np.pi, 0, 0.3), [0.01, 0.02, 0.13])
    D = np.stack([make_pose(euler_xyz_to_mat(*np.deg2rad([0.5, -0.2, 0.3])), [0.0004, -0.0008, 0.0002]),
                  make_pose(euler_xyz_to_mat(*np.deg2rad([4.0, 2.0, -3.0])), [0.003, 0.001, -0.006])])
    T_delta = np.stack([T_star @ d @ np.linalg.inv(T_star) for d in D])
    Ts = torch.as_tensor(np.stack([T_star, T_star]))
    t, q = pose_to_tq(label_to_net(torch.as_tensor(T_delta), Ts))
    r = M.pose_records(t.float(), q.float(), torch.as_tensor(T_delta), Ts, torch.tensor([True, False]))
    assert np.abs(r["err_mm"]).max() < 1e-3 and np.abs(r["err_deg"]).max() < 1e-3
    s = M.summarise_pose(r)
    assert s["near_all_n"] == 1 and s["all_all_n"] == 2 and s["all_distr_n"] == 1
    assert s["near_all_zero_tx_mm"] == pytest.approx(0.4, abs=1e-4)
    assert s["near_all_zero_roll_deg"] == pytest.approx(0.5, abs=1e-3)
    assert s["all_clean_zero_tz_mm"] == pytest.approx(6.0, abs=1e-4)
    zero = M.pose_records(torch.zeros(2, 3), torch.tensor([[1.0, 0, 0, 0]] * 2), torch.as_tensor(T_delta), Ts,
                          torch.tensor([True, False]))
    z = M.summarise_pose(zero)
    assert z["all_all_tx_mm"] == pytest.approx(s["all_all_zero_tx_mm"], abs=1e-4)


@pytest.mark.parametrize("name, kind", [("pose_pairs_near", "pose_pairs"), ("pose_pairs_shifted", "pose_pairs"),
                                        ("obb_keypoints_shifted", "obb_keypoints"), ("ring_seg_shifted", "ring_seg")])
def test_evaluation_dataset_configs_compose(name, kind):
    """The near-bottleneck and shifted dataset configs build strict generate configs of their kind,
    with their ranges outside (near: inside) the training config's."""
    from pathlib import Path

    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from percept.data.config import generate_config_from_dict

    configs = Path(__file__).resolve().parents[2] / "configs"
    with initialize_config_dir(config_dir=str(configs), version_base="1.3"):
        cfg = OmegaConf.to_container(compose("generate", overrides=[f"dataset={name}", "n=10"]), resolve=True)
        train = OmegaConf.to_container(compose("generate", overrides=[f"dataset={kind}", "n=10"]), resolve=True)
    cfg.pop("hydra", None)
    train.pop("hydra", None)
    g, t = generate_config_from_dict(cfg), generate_config_from_dict(train)
    assert g.kind == kind and g.out == f"datasets/{name}"
    if name.endswith("_near"):
        assert max(g.dataset.trans_range) <= 0.0005 and max(g.dataset.rot_range_deg) <= 0.5
        assert g.dataset.camera == t.dataset.camera  # same images as training, so the model accepts them
    else:
        assert g.dataset.appearance.color_jitter > t.dataset.appearance.color_jitter
        assert g.dataset.backgrounds > t.dataset.backgrounds and g.dataset.distractors[0] > t.dataset.distractors[0]
