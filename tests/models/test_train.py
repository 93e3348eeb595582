"""train.py's library function on tiny datasets: one short epoch of each experiment loads with
load_model; resume continues from last.ckpt; splits never share a source image; config errors
name the key; the Hydra composition of each experiment builds."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from percept.models import load_model
from percept.models.training.config import train_config_from_dict
from percept.models.training.data import PerceptDataModule, pair_images, split_indices
from percept.models.training.run import train
from percept.strict import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"
EXPERIMENTS = {"unet_ring": "ring_seg", "obb_keypoint": "obb_keypoints", "obb_refine": "obb_keypoints",
               "siamese_ei": "pose_pairs", "siamese_whole": "pose_pairs"}
#: small networks so one epoch is a fraction of a second on one core
#: (the experiments' crop / input size are for the full-size datasets, not the 64 x 64 tiny ones)
SMALL = {"unet_ring": ["model.base_channels=2"], "obb_keypoint": ["model.width=4", "data.image_size=null", "data.train_crop=[32,48]"],
         "obb_refine": ["model.width=2", "model.hidden=8", "model.crop_size=[16,32]", "model.short_side_px=8"],
         "siamese_ei": ["model.channels=[4,4,4,4,4]", "model.fc_hidden=[8,8,8,8]", "data.crop=null"],
         "siamese_whole": ["model.channels=[4,4,4,4,4]", "model.fc_hidden=[8,8,8,8]", "data.crop=null"]}


@pytest.fixture(scope="module")
def roots(tiny_roots):
    return tiny_roots


def composed(experiment: str, overrides: list[str]) -> dict:
    """The config train.py would build (Hydra composition of configs/train.yaml)."""
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=str(CONFIGS), version_base="1.3"):
        cfg = compose("train", overrides=[f"experiment={experiment}", *overrides])
    out = OmegaConf.to_container(cfg, resolve=True)
    out.pop("hydra", None)
    return out


def config(experiment, root, out, *extra):
    over = [f"data.root={root}", f"out={out}", "trainer.max_epochs=1", "trainer.limit_train_batches=2",
            "trainer.progress_bar=false", "trainer.logger=csv", "data.batch_size=2", "data.pairs_per_epoch=8",
            "data.eval_pairs=4", *extra]
    keys = {e.split("=")[0] for e in extra}
    over += [o for o in SMALL[experiment] if o.split("=")[0] not in keys]
    return train_config_from_dict({**composed(experiment, over), "command": f"pytest {experiment}"})


@pytest.mark.parametrize("experiment", sorted(EXPERIMENTS))
def test_one_short_epoch_of_each_experiment_loads(experiment, roots, tmp_path):
    cfg = config(experiment, roots[EXPERIMENTS[experiment]], tmp_path / experiment)
    res = train(cfg)
    assert res.global_step == 2 and res.resumed_from is None
    model = load_model(res.checkpoint)
    assert model.kind == cfg.model_name and not model.training
    meta = model.meta
    assert meta.camera_preset and tuple(meta.input_size) == (64, 64)
    assert len(meta.dataset_checksum) == 64 and meta.training_command == f"pytest {experiment}"
    assert meta.test_metrics and set(meta.test_metrics) == set(res.test_metrics)
    assert meta.extra["masked"] == (None if experiment in ("unet_ring", "obb_keypoint", "obb_refine")
                                    else experiment == "siamese_ei")
    assert (res.out / "checkpoints" / "last.ckpt").is_file() and (res.out / "metrics.json").is_file()
    (csv,) = list((res.out / "logs").glob("version_*/metrics.csv"))
    header = csv.read_text().splitlines()[0].split(",")
    assert "time/wall_s" in header  # the model card plots the validation metric against it
    # the saved weights are the trained net's (not a fresh initialisation)
    fresh = type(model)(model.config)
    assert any(not torch.equal(a, b) for a, b in zip(model.state_dict().values(), fresh.state_dict().values()))


def test_resume_continues_from_last_ckpt(roots, tmp_path):
    out = tmp_path / "run"
    first = train(config("unet_ring", roots["ring_seg"], out))
    assert first.global_step == 2
    again = train(config("unet_ring", roots["ring_seg"], out, "trainer.max_epochs=3"))
    assert again.resumed_from == out / "checkpoints" / "last.ckpt"
    assert again.global_step == 6 and again.epoch == 3
    state = torch.load(out / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert state["global_step"] == 6
    with pytest.raises(ConfigError, match="last.ckpt exists"):
        train(config("unet_ring", roots["ring_seg"], out, "resume=false"))
    with pytest.raises(ConfigError, match="no .*last.ckpt"):
        train(config("unet_ring", roots["ring_seg"], tmp_path / "fresh", "resume=true"))


def test_resume_does_not_restart(roots, tmp_path, monkeypatch):
    """A resumed run of 1 more epoch adds exactly that epoch's steps (a restart from step 0
    with max_epochs=2 would run 2 epochs = 4 steps in this session)."""
    from percept.models.training import modules

    out = tmp_path / "run"
    train(config("unet_ring", roots["ring_seg"], out))
    steps = []
    orig = modules.SegModule.training_step
    monkeypatch.setattr(modules.SegModule, "training_step",
                        lambda self, b, i: (steps.append(self.global_step), orig(self, b, i))[1])
    res = train(config("unet_ring", roots["ring_seg"], out, "trainer.max_epochs=2"))
    assert steps == [2, 3] and res.global_step == 4


def test_init_warm_starts_from_a_percept_checkpoint(roots, tmp_path, monkeypatch):
    """init= loads the given model.pt's weights before the first step (and records it); a
    checkpoint of another kind or other constructor arguments is refused, naming what differs."""
    from percept.models.checkpoint import CheckpointError
    from percept.models.training import modules

    first = train(config("unet_ring", roots["ring_seg"], tmp_path / "a"))
    src = load_model(first.checkpoint)
    seen = []
    orig = modules.SegModule.training_step

    def spy(self, b, i):
        if not seen:
            seen.append({k: v.detach().clone() for k, v in self.net.state_dict().items()})
        return orig(self, b, i)

    monkeypatch.setattr(modules.SegModule, "training_step", spy)
    res = train(config("unet_ring", roots["ring_seg"], tmp_path / "b", f"init={first.checkpoint}"))
    assert all(torch.equal(seen[0][k], v) for k, v in src.state_dict().items())
    rec = load_model(res.checkpoint).meta.extra["init_from"]
    assert rec["path"] == str(first.checkpoint) and rec["training_command"] == "pytest unet_ring"
    # resumed, the run keeps saying where it began (from the file's meta, without rebuilding it)
    again = train(config("unet_ring", roots["ring_seg"], tmp_path / "b", f"init={first.checkpoint}", "trainer.max_epochs=2"))
    assert again.resumed_from is not None
    assert load_model(again.checkpoint).meta.extra["init_from"]["path"] == str(first.checkpoint)
    with pytest.raises(ConfigError, match="base_channels"):
        train(config("unet_ring", roots["ring_seg"], tmp_path / "c", f"init={first.checkpoint}", "model.base_channels=3"))
    det = train(config("obb_keypoint", roots["obb_keypoints"], tmp_path / "d"))
    with pytest.raises(CheckpointError, match="expected 'unet'"):
        train(config("unet_ring", roots["ring_seg"], tmp_path / "e", f"init={det.checkpoint}"))


def test_splits_never_share_a_source_image(roots):
    s = split_indices(50, 0.2, 0.1, seed=3)
    assert sum(len(v) for v in s.values()) == 50 and len(np.unique(np.concatenate(list(s.values())))) == 50
    assert (len(s["val"]), len(s["test"])) == (10, 5)
    cfg = train_config_from_dict({"model": {"name": "siamese"},
                                  "data": {"root": str(roots["pose_pairs"]), "val_fraction": 0.25,
                                           "test_fraction": 0.25, "eval_pairs": 0}})
    dm = PerceptDataModule(cfg.data, "pose_pairs", (64, 64))
    dm.setup()
    used = {k: pair_images(dm.sets[k]) for k in ("train", "val", "test")}
    assert all(used.values())
    assert not used["train"] & used["val"] and not used["train"] & used["test"] and not used["val"] & used["test"]
    for k in used:  # every image a split's pairs use is one of that split's images
        assert used[k] <= set(dm.split[k].tolist())
    # the image-wise splits of the other kinds are the same permutation
    cfg = train_config_from_dict({"model": {"name": "unet"}, "data": {"root": str(roots["ring_seg"])}})
    dm = PerceptDataModule(cfg.data, "ring_seg", (64, 64))
    dm.setup()
    idx = {k: set(dm.sets[k].base.indices) for k in ("train", "val", "test")}
    assert not idx["train"] & idx["val"] and not idx["train"] & idx["test"] and not idx["val"] & idx["test"]


@pytest.mark.parametrize("bad, key", [({"data": {"root": "x", "batchsize": 2}}, "batchsize"),
                                      ({"trainer": {"max_epoch": 2}}, "max_epoch"),
                                      ({"model": {"name": "unet", "base_chanels": 4}}, "base_chanels"),
                                      ({"optimiser": {}}, "optimiser")])
def test_unknown_config_key_names_the_key(bad, key):
    values = {"model": {"name": "unet"}, "data": {"root": "x"}, **bad}
    with pytest.raises(ConfigError, match=key):
        train_config_from_dict(values)


def test_unknown_key_through_hydra_composition_names_the_key(roots):
    values = composed("unet_ring", [f"data.root={roots['ring_seg']}", "+data.bach_size=3"])
    with pytest.raises(ConfigError, match="bach_size"):
        train_config_from_dict(values)


def test_experiments_compose_to_their_models(roots):
    for exp, kind in EXPERIMENTS.items():
        cfg = train_config_from_dict(composed(exp, [f"data.root={roots[kind]}"]))
        assert cfg.experiment == exp and cfg.data_kind == kind and cfg.trainer.accelerator == "cpu"
        assert cfg.out == f"outputs/train/{exp}"
    assert train_config_from_dict(composed("siamese_whole", ["data.root=x"])).data.masked is False
    gpu = train_config_from_dict(composed("siamese_ei", ["data.root=x", "trainer=ddp"]))
    assert (gpu.trainer.accelerator, gpu.trainer.strategy) == ("gpu", "ddp")


def test_dataset_of_another_kind_is_refused(roots, tmp_path):
    cfg = config("unet_ring", roots["pose_pairs"], tmp_path / "x")
    with pytest.raises(ValueError, match="pose_pairs"):
        train(cfg)


def test_training_without_a_validation_split_keeps_the_last_weights(roots, tmp_path):
    res = train(config("unet_ring", roots["ring_seg"], tmp_path / "noval", "data.val_fraction=0"))
    assert res.global_step == 2 and load_model(res.checkpoint).kind == "unet"


@pytest.mark.slow  # subprocess / multi-process; runs in make test-all and CI
def test_train_py_entry_point(roots, tmp_path):
    """The user's way in: python train.py experiment=... data.root=... (a subprocess; the
    unknown-key path of the same composition is tested in-process above)."""
    import os
    import subprocess
    import sys

    repo = CONFIGS.parent
    env = {**os.environ, "PYTHONPATH": str(repo), "OMP_NUM_THREADS": "1"}
    base = [sys.executable, str(repo / "train.py"), "experiment=unet_ring", f"data.root={roots['ring_seg']}",
            f"out={tmp_path / 'run'}", "trainer.max_epochs=1", "trainer.limit_train_batches=1", "trainer.threads=1",
            "trainer.progress_bar=false", "model.base_channels=2", f"hydra.run.dir={tmp_path / 'hydra'}"]
    done = subprocess.run(base, capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    model = load_model(tmp_path / "run" / "model.pt")
    assert model.meta.training_command.startswith("python train.py experiment=unet_ring data.root=")


def test_siamese_trains_on_full_resolution_crops(roots, tmp_path):
    """data.crop: the net's input is the crop (no resize), recorded for the inference API."""
    cfg = config("siamese_ei", roots["pose_pairs"], tmp_path / "crop", "data.crop=[32,40]")
    res = train(cfg)
    model = load_model(res.checkpoint)
    assert tuple(model.config.input_size) == (32, 40)
    assert model.meta.extra["crop"] == [32, 40] and model.meta.extra["network_input_size"] == [32, 40]
    assert tuple(model.meta.input_size) == (64, 64)  # the camera images it takes
    with pytest.raises(ValueError, match="data.crop is for the siamese"):
        train(config("unet_ring", roots["ring_seg"], tmp_path / "bad", "data.crop=[32,32]"))
    with pytest.raises(ValueError, match="set one"):
        config("siamese_ei", roots["pose_pairs"], tmp_path / "bad2", "data.crop=[32,32]", "data.image_size=[32,32]")
