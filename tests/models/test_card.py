"""A trained run ships as checkpoints/<name>.pt beside a model card with its figures."""
from __future__ import annotations

import pytest

from percept.models import load_model
from percept.models.card import read_val_curve, write_card
from percept.models.training.run import train

from test_train import config  # noqa: E402  (the tiny-run config of tests/models/test_train.py)


@pytest.fixture(scope="module")
def run(tmp_path_factory, tiny_ring):
    base = tmp_path_factory.mktemp("card")
    root = tiny_ring
    res = train(config("unet_ring", root, base / "run", "trainer.max_epochs=2"))
    return res.out, root


def test_card_copies_the_checkpoint_and_states_its_figures(run, tmp_path):
    out_dir, root = run
    card = write_card(out_dir, "unet_tiny", shifted=str(root), out=tmp_path)
    shipped = load_model(tmp_path / "unet_tiny.pt")
    assert shipped.kind == "unet" and set(shipped.meta.extra["shifted_metrics"]) >= {"iou", "dice"}
    assert (tmp_path / "unet_tiny_val.png").stat().st_size > 1000
    text = card.read_text()
    assert "pytest unet_ring" in text and "kind ring_seg, n = 8, seed 0" in text and "## Shifted split" in text
    t, v, how = read_val_curve(out_dir, "val/iou")
    assert len(t) == len(v) == 2 and how.startswith("measured") and t[0] < t[1]
    assert f"| iou | " in text


def test_card_refuses_an_oversized_checkpoint(run, tmp_path):
    with pytest.raises(ValueError, match="over the"):
        write_card(run[0], "big", out=tmp_path, max_mb=1e-6)


def test_card_of_a_warm_started_run_names_the_run_it_began_from(run, tmp_path):
    out_dir, root = run
    warm = train(config("unet_ring", root, tmp_path / "warm", f"init={out_dir / 'model.pt'}"))
    text = write_card(warm.out, "unet_warm", out=tmp_path / "ship").read_text()
    assert "**Warm start**" in text and str(out_dir / "model.pt") in text and "pytest unet_ring" in text
    assert "**Warm start**" not in write_card(out_dir, "unet_cold", out=tmp_path / "ship").read_text()
