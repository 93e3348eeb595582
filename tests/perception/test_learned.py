"""The inference API (percept.perception.learned): the same numbers as the module on the
training preprocessing, the resize undone, and the clear errors."""
from __future__ import annotations

import numpy as np
import pytest
import torch
from torch.nn import functional as F
from torch.utils.data import Subset

from percept.data.datasets import ObbKeypointDataset, PosePairDataset, RingSegDataset
from percept.data.readers import DatasetReader
from percept.models import CheckpointError, make_model, save_checkpoint
from percept.models.preprocess import image_to_tensor, obb_mask
from percept.models.siamese import quat_to_mat
from percept.models.training.data import PairSplit, Prepared, dataset_info
from percept.perception.learned import (BoxKeypointDetector, BoxRefiner, PoseOffsetEstimator, RingSegmenter,
                                        observation_rgb, use_threads)
from percept.sim.observation import CameraImage, Observation

torch.set_num_threads(1)
SMALL = {"unet": {"base_channels": 2}, "obb_keypoint": {"width": 4},
         "obb_refine": {"width": 2, "hidden": 8, "crop_size": [16, 32], "short_side_px": 8},
         "siamese": {"channels": [4, 4, 4, 4, 4], "fc_hidden": [8, 8, 8, 8]}}


@pytest.fixture(scope="module")
def roots(tiny_roots):
    return tiny_roots


def checkpoint(path, kind, root, network_size=None, masked=None, crop=None, **cfg):
    """A fresh (seeded, randomly initialised) model of ``kind`` saved with the meta training
    writes: the dataset's preset and image size; network_size (h, w) when it resizes."""
    torch.manual_seed(0)
    info = dataset_info(root)
    size = tuple(crop or network_size or info["image_size"])
    if kind == "siamese":
        cfg = {**cfg, "input_size": list(size)}
    model = make_model(kind, **{**SMALL[kind], **cfg})
    # non-trivial BatchNorm statistics and last layer, so eval mode and outputs matter
    for m in model.modules():
        if isinstance(m, torch.nn.BatchNorm2d):
            m.running_mean.uniform_(-0.1, 0.1)
            m.running_var.uniform_(0.5, 1.5)
    if kind == "siamese":
        torch.nn.init.normal_(model.fc[-1].weight, std=0.1)
    extra = {"network_input_size": list(size), "masked": masked, "crop": list(crop) if crop else None}
    return save_checkpoint(path, model, {"camera_preset": info["camera_preset"], "input_size": list(info["image_size"]),
                                         "extra": extra})


def rgb_of(root, kind, i=0):
    return DatasetReader(root, kind=kind)[i]["rgb"]


def test_preprocessing_is_the_datasets(roots):
    s = DatasetReader(roots["pose_pairs"], kind="pose_pairs")[1]
    assert torch.equal(image_to_tensor(rgb_of(roots["ring_seg"], "ring_seg")), RingSegDataset(roots["ring_seg"])[0]["image"])
    m = obb_mask(s["corners_uv"], *s["rgb"].shape[:2])
    assert torch.equal(m[0], torch.from_numpy(s["obb_mask"]).float())
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        image_to_tensor(s["rgb"].astype(np.float32))  # a float image must be scaled already


@pytest.mark.parametrize("network_size", [None, (32, 32)])
def test_segmenter_equals_module_on_training_preprocessing(roots, tmp_path, network_size):
    root = roots["ring_seg"]
    path = checkpoint(tmp_path / "u.pt", "unet", root, network_size)
    seg = RingSegmenter(path, dataset_info(root)["camera_preset"])
    size = seg.network_size
    train_x = Prepared(Subset(RingSegDataset(root), [2]), size, None)[0]["image"][None]
    rgb = rgb_of(root, "ring_seg", 2)
    assert torch.equal(seg.prepare(rgb), train_x)
    out = seg(rgb)
    with torch.no_grad():
        logits = seg.model(train_x)
    logits = F.interpolate(logits, size=rgb.shape[:2], mode="bilinear", align_corners=False) if network_size else logits
    assert out.mask.shape == out.probability.shape == rgb.shape[:2] and out.mask.dtype == bool
    np.testing.assert_allclose(out.probability, torch.sigmoid(logits)[0, 0].numpy(), atol=1e-6, rtol=0)
    np.testing.assert_array_equal(out.mask, logits[0, 0].numpy() > 0)
    assert not seg.model.training


def test_detector_equals_module_on_training_preprocessing(roots, tmp_path):
    root = roots["obb_keypoints"]
    path = checkpoint(tmp_path / "d.pt", "obb_keypoint", root, (32, 32))
    det = BoxKeypointDetector(path, dataset_info(root)["camera_preset"])
    x = Prepared(Subset(ObbKeypointDataset(root), [1]), (32, 32), None)[0]["image"][None]
    want = det.model.decode(det.model(x), 0.0, 5)[0]
    got = det(rgb_of(root, "obb_keypoints", 1), score_threshold=0.0, max_detections=5)
    assert len(got) == len(want) == 5
    for g, w in zip(got, want):  # the tiny image is 64 x 64: everything scales by 2
        assert (g.class_id, g.score) == (w.class_id, w.score)
        np.testing.assert_allclose(g.corners, 2 * w.corners, atol=1e-6)
        np.testing.assert_allclose(g.keypoints, 2 * w.keypoints, atol=1e-6)
        np.testing.assert_array_equal(g.visibility, w.visibility)


def test_detections_are_in_the_images_own_pixels(roots, tmp_path, monkeypatch):
    """A network whose output is one known peak: the API returns its points in the 64 x 64
    image's pixels although the network ran at 32 x 16 (u scaled by 4, v by 2)."""
    import percept.perception.learned as learned
    monkeypatch.setattr(learned, "sparse_outputs", lambda model, x, k: model(x))  # the known maps below
    root = roots["obb_keypoints"]
    det = BoxKeypointDetector(checkpoint(tmp_path / "d.pt", "obb_keypoint", root, (32, 16)),
                              dataset_info(root)["camera_preset"])
    s, k = det.model.config.stride, det.model.config.offset_scale
    h, w = 32 // s, 16 // s
    i, j = 3, 2
    corners_net = np.array([[4.0, 6.0], [12.0, 6.0], [12.0, 14.0], [4.0, 14.0]])  # network px
    kps_net = corners_net + 1.0
    centre = np.array([(j + 0.5) * s, (i + 0.5) * s])
    heat = torch.full((1, 3, h, w), -10.0)
    heat[0, 2, i, j] = 10.0
    corners = torch.zeros(1, 8, h, w)
    corners[0, :, i, j] = torch.tensor((corners_net - centre).reshape(-1) / k)
    kps = torch.zeros(1, 8, h, w)
    kps[0, :, i, j] = torch.tensor((kps_net - centre).reshape(-1) / k)
    vis = torch.zeros(1, 12, h, w)
    vis[0, [2, 4, 6, 11], i, j] = 5.0  # states 2, 1, 0, 2
    det.model.forward = lambda x: {"heatmap": heat, "corners": corners, "keypoints": kps, "visibility": vis}
    (d,) = det(rgb_of(root, "obb_keypoints"))
    scale = np.array([64 / 16, 64 / 32])
    assert d.class_id == 2 and d.score > 0.99
    np.testing.assert_allclose(d.corners, corners_net * scale, atol=1e-5)
    np.testing.assert_allclose(d.keypoints, kps_net * scale, atol=1e-5)
    np.testing.assert_array_equal(d.visibility, [2, 1, 0, 2])


def test_refiner_works_in_the_detections_own_pixels(roots, tmp_path):
    """Detections of the 2 x 2 binned frame are refined on the full frame and come back in
    the binned frame's pixels: the same numbers as the module on the full frame's points."""
    from percept.models.obb_keypoint import Detection
    from percept.models.obb_refine import apply_refinement

    ck = checkpoint(tmp_path / "ref.pt", "obb_refine", roots["obb_keypoints"])
    ref = BoxRefiner(ck, camera_preset=dataset_info(roots["obb_keypoints"])["camera_preset"])
    torch.nn.init.normal_(ref.model.out.weight, std=0.05)  # points that move and a polarity that is not 0.5
    rgb = rgb_of(roots["obb_keypoints"], "obb_keypoints")
    c = np.array([[8.0, 10.0], [24.0, 11.0], [23.5, 18.0], [7.5, 17.0]])
    d = Detection(1, 0.8, c, c + 0.5, np.array([2, 2, 1, 2]))
    (r,) = ref(rgb, [d], detection_size=(rgb.shape[0] // 2, rgb.shape[1] // 2))
    (full,) = apply_refinement(ref.model, image_to_tensor(rgb), [Detection(1, 0.8, 2 * c, 2 * (c + 0.5), d.visibility)])
    assert np.allclose(r.corners, full.corners / 2) and np.allclose(r.keypoints, full.keypoints / 2)
    assert r.class_id == full.class_id and r.score == 0.8 and np.array_equal(r.visibility, full.visibility)
    assert not np.allclose(r.corners, c)  # it did refine
    with pytest.raises(ValueError, match="aspect"):
        ref(rgb, [d], detection_size=(32, 16))
    with pytest.raises(ValueError, match="px"):
        ref(rgb[:32], [d])


@pytest.mark.parametrize("masked", [True, False])
def test_pose_offset_equals_module_on_training_preprocessing(roots, tmp_path, masked):
    root = roots["pose_pairs"]
    path = checkpoint(tmp_path / "s.pt", "siamese", root, (32, 32), masked=masked)
    est = PoseOffsetEstimator(path, dataset_info(root)["camera_preset"])
    assert est.masked is masked
    pairs = PairSplit(root, np.arange(8), apply_mask=masked)
    p = next(p for p in range(len(pairs)) if len(set(pairs.pair(p))) == 2)
    sample = Prepared(Subset(pairs, [p]), (32, 32), None, masked)[0]
    a, b = pairs.pair(p)
    reader = DatasetReader(root, kind="pose_pairs")
    sa, sb = reader[a], reader[b]
    ref = est.reference(sa["rgb"], sa["corners_uv"])
    assert torch.equal(ref.input, sample["image_a"][None]) and ref.window is None
    off = est(ref, sb["rgb"], sb["corners_uv"])
    with torch.no_grad():
        t, q = est.model(sample["image_a"][None], sample["image_b"][None])
    np.testing.assert_allclose(off.t, t[0].numpy(), atol=1e-6)
    np.testing.assert_allclose(off.q, q[0].numpy(), atol=1e-6)
    assert abs(off.t).max() > 1e-5  # a non-trivial output (the last layer is not zero)
    T = off.T_delta
    np.testing.assert_allclose(T[:3, 3], off.t)
    np.testing.assert_allclose(T[:3, :3], quat_to_mat(torch.as_tensor(off.q)).numpy(), atol=1e-12)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("masked", [True, False])
def test_crop_model_equals_module_on_training_crops(roots, tmp_path, masked):
    """A crop model: both images cut at the window of A's box, as training's crop_pair does."""
    root = roots["pose_pairs"]
    est = PoseOffsetEstimator(checkpoint(tmp_path / "c.pt", "siamese", root, masked=masked, crop=(32, 40)),
                              dataset_info(root)["camera_preset"])
    assert est.crop == (32, 40)
    pairs = PairSplit(root, np.arange(8), apply_mask=masked)
    p = next(p for p in range(len(pairs)) if len(set(pairs.pair(p))) == 2)
    sample = Prepared(Subset(pairs, [p]), (32, 40), None, masked, crop=True)[0]
    a, b = pairs.pair(p)
    reader = DatasetReader(root, kind="pose_pairs")
    sa, sb = reader[a], reader[b]
    ref = est.reference(sa["rgb"], sa["corners_uv"])
    assert ref.window == tuple(sample["window"].tolist())
    c = sa["corners_uv"].mean(0)  # the window is centred on A's box, inside the 64 x 64 image
    assert abs(ref.window[0] + 16 - np.clip(c[1], 16, 48)) <= 0.5 and abs(ref.window[1] + 20 - np.clip(c[0], 20, 44)) <= 0.5
    assert torch.equal(ref.input, sample["image_a"][None])
    off = est(ref, sb["rgb"], sb["corners_uv"])
    assert ref.features is not None  # A's branch features are kept for the next call
    with torch.no_grad():
        t, q = est.model(sample["image_a"][None], sample["image_b"][None])
    np.testing.assert_allclose(off.t, t[0].numpy(), atol=1e-6)
    np.testing.assert_allclose(off.q, q[0].numpy(), atol=1e-6)
    again = est(ref, sb["rgb"], sb["corners_uv"])
    np.testing.assert_array_equal(again.t, off.t)
    with pytest.raises(ValueError, match="needs the box corners"):
        est.reference(sa["rgb"])


def test_masked_model_needs_corners(roots, tmp_path):
    root = roots["pose_pairs"]
    est = PoseOffsetEstimator(checkpoint(tmp_path / "s.pt", "siamese", root, masked=True), dataset_info(root)["camera_preset"])
    rgb = rgb_of(root, "pose_pairs")
    with pytest.raises(ValueError, match="needs the box corners"):
        est.reference(rgb)
    with pytest.raises(ValueError, match="needs the box corners"):
        est(rgb, rgb)


def test_wrong_kind_preset_size_and_corrupt_file_raise_clear_errors(roots, tmp_path):
    root = roots["ring_seg"]
    preset = dataset_info(root)["camera_preset"]
    path = checkpoint(tmp_path / "u.pt", "unet", root)
    with pytest.raises(CheckpointError, match=r"u\.pt.*holds a 'unet' model, expected 'obb_keypoint'"):
        BoxKeypointDetector(path, preset)
    with pytest.raises(CheckpointError, match=rf"u\.pt.*trained on camera preset '{preset}', not 'other_cam'"):
        RingSegmenter(path, "other_cam")
    seg = RingSegmenter(path, preset)
    rgb = rgb_of(root, "ring_seg")
    with pytest.raises(ValueError, match="camera preset 'other_cam'"):
        seg(rgb, camera_preset="other_cam")
    with pytest.raises(ValueError, match=r"32x48 px \(HxW\), model input is 64x64"):
        seg(np.zeros((32, 48, 3), np.uint8))
    with pytest.raises(ValueError, match=r"\(H, W, 3\)"):
        seg(rgb[..., 0])
    bad = tmp_path / "corrupt.pt"
    data = bytearray(path.read_bytes())
    bad.write_bytes(bytes(data[: len(data) // 2]))
    with pytest.raises(CheckpointError, match=r"corrupt\.pt"):
        RingSegmenter(bad, preset)


def test_threads_option_sets_the_thread_count(roots, tmp_path):
    root = roots["ring_seg"]
    seg = RingSegmenter(checkpoint(tmp_path / "u.pt", "unet", root), dataset_info(root)["camera_preset"], threads=2)
    try:
        seg(rgb_of(root, "ring_seg"))
        assert torch.get_num_threads() == 2
        use_threads(None)
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(1)


def test_observation_rgb_names_the_camera():
    rgb = np.zeros((4, 5, 3), np.uint8)
    obs = Observation(t=0.0, T_BE=np.eye(4), wrench=np.zeros(6), gripper_width=0.0,
                      images={"hand": CameraImage(rgb, None), "depth_cam": CameraImage(None, np.zeros((4, 5)))},
                      calib={}, T_BH_prior=np.eye(4))
    assert observation_rgb(obs, "hand") is rgb
    with pytest.raises(ValueError, match=r"no camera 'front'.*\['depth_cam', 'hand'\]"):
        observation_rgb(obs, "front")
    with pytest.raises(ValueError, match="'depth_cam' gives no RGB"):
        observation_rgb(obs, "depth_cam")


@pytest.mark.slow  # a fresh interpreter; tests/test_layers.py checks the layer rule itself
def test_importing_the_api_loads_neither_mujoco_nor_lightning():
    """Controllers import this module; it must stay free of the simulator and the trainer."""
    import subprocess
    import sys
    from pathlib import Path

    code = ("import sys, percept.perception.learned; "
            "print(sorted(m for m in ('mujoco', 'trimesh', 'lightning', 'hydra') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         cwd=Path(__file__).parents[2])
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_benchmark_reads_and_verifies_a_checkpoint(tmp_path, capsys):
    """benchmarks/train.py on one experiment: its last stdout line is the JSON it returns,
    the stored metrics are read back from the file and --verify recomputes the test split."""
    import importlib.util
    import json
    from pathlib import Path

    from percept.models.evaluate import evaluate_checkpoint

    spec = importlib.util.spec_from_file_location("bench_train", Path(__file__).parents[2] / "benchmarks" / "train.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    work, ck = tmp_path / "work", tmp_path / "ck"
    root = bench.bench_dataset(work, "ring_seg", None)
    info = dataset_info(root)
    torch.manual_seed(0)
    path = save_checkpoint(ck / "seg.pt", make_model("unet", base_channels=2), {
        "camera_preset": info["camera_preset"], "input_size": list(info["image_size"]), "dataset_checksum": info["checksum"],
        "test_metrics": {"iou": 0.25}, "extra": {"experiment": "unet_ring", "network_input_size": [64, 96],
                                                 "shifted_metrics": {"iou": 0.125}}})
    out = bench.main(["--experiments", "unet_ring", "--steps", "1", "--calls", "2", "--checkpoints", str(ck),
                      "--work", str(work), "--verify", "--data", str(root)])
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1]) == json.loads(json.dumps(out))
    rec = out["experiments"]["unet_ring"]
    assert rec["checkpoint"]["test"] == {"iou": 0.25} and rec["checkpoint"]["shifted"] == {"iou": 0.125}
    assert rec["checkpoint"]["verified"]["test"] == evaluate_checkpoint(path, root, split="test")
    assert rec["train"]["network_input"] == [64, 96] and rec["train"]["samples_per_s"] > 0
    assert rec["inference_ms"]["model"] == "shipped" and rec["inference_ms"]["1_threads"]["min"] > 0
