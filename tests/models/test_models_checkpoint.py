"""Checkpoint files: round trip, and every kind of bad file raises CheckpointError naming it."""
import io

import numpy as np
import pytest
import torch

from percept.models import CheckpointError, CheckpointMeta, check_input, load_model, make_model, save_checkpoint
from percept.models.checkpoint import SCHEMA_VERSION, read_checkpoint

META = {"camera_preset": "wrist_d435", "input_size": [32, 32], "dataset_checksum": "sha256:abc",
        "training_command": "python train.py experiment=unet_ring", "test_metrics": {"iou": 0.97}}


def _model(kind="unet"):
    cfg = {"unet": {"base_channels": 4},
           "obb_keypoint": {"width": 8},
           "siamese": {"input_size": [32, 32], "channels": [8, 8, 8, 8, 8], "fc_hidden": [16, 16, 16, 16]}}[kind]
    m = make_model(kind, **cfg)
    # make the BatchNorm running statistics non-trivial, so the round trip has to carry them
    m.train()
    with torch.no_grad():
        if kind == "siamese":
            m(torch.rand(4, 3, 32, 32), torch.rand(4, 3, 32, 32))
        else:
            m(torch.rand(4, 3, 32, 32))
    return m.eval()


def _raw_save(path, obj):
    buf = io.BytesIO()
    torch.save(obj, buf)
    path.write_bytes(buf.getvalue())


@pytest.mark.parametrize("kind", ["unet", "obb_keypoint", "siamese"])
def test_round_trip_identical_outputs(tmp_path, kind):
    m = _model(kind)
    p = save_checkpoint(tmp_path / f"{kind}.pt", m, META)
    assert sorted(x.name for x in tmp_path.iterdir()) == [f"{kind}.pt"]  # no temporary left behind
    m2 = load_model(p, expect_kind=kind, camera_preset="wrist_d435")
    assert not m2.training and type(m2) is type(m) and m2.config == m.config
    assert m2.meta.test_metrics == {"iou": 0.97} and m2.meta.input_size == (32, 32)
    x = torch.rand(2, 3, 32, 32)
    with torch.no_grad():
        if kind == "siamese":
            y = torch.rand(2, 3, 32, 32)
            for a, b in zip(m(x, y), m2(x, y)):
                assert torch.equal(a, b)
        elif kind == "obb_keypoint":
            a, b = m(x), m2(x)
            assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
        else:
            assert torch.equal(m(x), m2(x))


def test_wrong_kind_and_preset(tmp_path):
    p = save_checkpoint(tmp_path / "u.pt", _model(), META)
    with pytest.raises(CheckpointError, match=r"u\.pt.*'unet' model, expected 'siamese'"):
        load_model(p, expect_kind="siamese")
    with pytest.raises(CheckpointError, match=r"u\.pt.*camera preset 'wrist_d435', not 'overhead'"):
        load_model(p, camera_preset="overhead")


def test_newer_schema_and_missing_key(tmp_path):
    p = save_checkpoint(tmp_path / "u.pt", _model(), META)
    obj = torch.load(p, weights_only=True)
    _raw_save(tmp_path / "new.pt", {**obj, "schema_version": SCHEMA_VERSION + 1})
    with pytest.raises(CheckpointError, match=r"new\.pt.*schema_version 2 is newer"):
        load_model(tmp_path / "new.pt")
    _raw_save(tmp_path / "nokind.pt", {k: v for k, v in obj.items() if k != "kind"})
    with pytest.raises(CheckpointError, match=r"nokind\.pt.*missing key\(s\) \['kind'\]"):
        load_model(tmp_path / "nokind.pt")
    meta = {k: v for k, v in obj["meta"].items() if k != "camera_preset"}
    _raw_save(tmp_path / "nopreset.pt", {**obj, "meta": meta})
    with pytest.raises(CheckpointError, match=r"nopreset\.pt.*invalid meta"):
        load_model(tmp_path / "nopreset.pt")
    _raw_save(tmp_path / "other.pt", {"state_dict": obj["state_dict"]})
    with pytest.raises(CheckpointError, match=r"other\.pt.*not a percept-model checkpoint"):
        load_model(tmp_path / "other.pt")
    bad_cfg = {**obj, "config": {**obj["config"], "base_channels": 8}}
    _raw_save(tmp_path / "cfg.pt", bad_cfg)
    with pytest.raises(CheckpointError, match=r"cfg\.pt.*cannot rebuild 'unet'"):
        load_model(tmp_path / "cfg.pt")


def test_corrupt_and_truncated_files(tmp_path):
    p = save_checkpoint(tmp_path / "u.pt", _model(), META)
    data = p.read_bytes()
    (tmp_path / "trunc.pt").write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match=r"trunc\.pt.*corrupt or truncated"):
        load_model(tmp_path / "trunc.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint at all")
    with pytest.raises(CheckpointError, match=r"junk\.pt"):
        load_model(tmp_path / "junk.pt")
    # flip bytes inside the weights: the zip may still read, the recorded digest catches it
    obj = torch.load(p, weights_only=True)
    name = next(k for k, v in obj["state_dict"].items() if v.dtype == torch.float32 and v.numel() > 10)
    obj["state_dict"][name].view(-1)[3] += 1.0
    _raw_save(tmp_path / "flip.pt", obj)
    with pytest.raises(CheckpointError, match=r"flip\.pt.*sha256"):
        load_model(tmp_path / "flip.pt")
    raw = bytearray(data)
    mid = len(raw) // 2
    raw[mid:mid + 64] = bytes(64)
    (tmp_path / "zeroed.pt").write_bytes(bytes(raw))
    with pytest.raises(CheckpointError, match=r"zeroed\.pt"):
        load_model(tmp_path / "zeroed.pt")
    with pytest.raises(CheckpointError, match=r"absent\.pt.*no such"):
        load_model(tmp_path / "absent.pt")


def test_save_refuses_bad_meta(tmp_path):
    with pytest.raises(CheckpointError, match=r"x\.pt.*invalid meta.*camera_prest"):
        save_checkpoint(tmp_path / "x.pt", _model(), {**META, "camera_prest": "a"})
    with pytest.raises(CheckpointError, match="in_channels=4"):
        save_checkpoint(tmp_path / "x.pt", _model(), {**META, "in_channels": 4})
    assert not (tmp_path / "x.pt").exists()


def test_check_input():
    meta = CheckpointMeta(camera_preset="wrist_d435", input_size=(96, 128))
    check_input(np.zeros((96, 128, 3), np.float32), meta, "wrist_d435")
    check_input(torch.zeros(2, 3, 96, 128), meta)
    with pytest.raises(ValueError, match="camera preset 'overhead', model trained on 'wrist_d435'"):
        check_input(np.zeros((96, 128, 3)), meta, "overhead")
    with pytest.raises(ValueError, match="image of 128x128 px.*model input is 96x128"):
        check_input(torch.zeros(3, 128, 128), meta)
    with pytest.raises(ValueError, match="4 channels, model takes 3"):
        check_input(np.zeros((96, 128, 4)), meta)
