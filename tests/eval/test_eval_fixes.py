"""Harness fixes of issue 8: episode counts < 1 are errors naming the cell, a cell's
fingerprint covers the checkpoint files its controller loads, unknown names in a
perturbation list are listed with the valid ones."""
import subprocess
import sys
from pathlib import Path

import pytest

from percept.eval.catalog import Catalog
from percept.eval.cli import evaluate
from percept.eval.results import read_records
from percept.eval.runner import run_suite
from percept.eval.specs import Cell
from percept.strict import ConfigError

REPO = Path(__file__).resolve().parents[2]
LOADER = {"controller": "loader", "module": "percept.eval.testing"}


def _suite(**cell):
    return {"name": "x", "cells": [{"task": "default", "controller": "oracle", **cell}]}


@pytest.mark.parametrize("n", [0, -3, "2"])
def test_a_cell_with_fewer_than_one_episode_is_an_error_naming_it(n):
    with pytest.raises(ConfigError, match=r"suite x cells\[0\]: episodes must be an integer >= 1"):
        Catalog().suite(_suite(episodes=n))


@pytest.mark.parametrize("body", [{"episodes": 0}, {"episodes": -3}])
def test_a_suite_with_fewer_than_one_episode_is_an_error(body):
    with pytest.raises(ConfigError, match="suite x: episodes must be"):
        Catalog().suite({**_suite(), **body})
    with pytest.raises(ConfigError, match=r"suite x \(episodes override\)"):
        Catalog().suite(_suite(), episodes=body["episodes"])


@pytest.mark.parametrize("n", [0, -3])
def test_the_episodes_override_is_an_error_before_anything_runs(tmp_path, n):
    with pytest.raises(ConfigError, match="episodes must be >= 1"):
        evaluate({"suite": "smoke", "episodes": n, "out": str(tmp_path), "progress": False})
    with pytest.raises(ConfigError, match=r"cells\[0\]: episodes must be"):
        evaluate({"suite": "adhoc", "cell": {"episodes": n}, "out": str(tmp_path), "progress": False})
    assert not list(tmp_path.iterdir())


def test_a_suite_without_cells_is_an_error():
    with pytest.raises(ConfigError, match="suite x has no cells"):
        Catalog().suite({"name": "x", "cells": []})


def test_run_suite_refuses_a_cell_built_by_hand_with_zero_episodes(tmp_path):
    cat = Catalog()
    bad = Cell(cat.task("default"), cat.controller("oracle"), cat.perturb("none"), 0)
    from percept.eval.specs import Suite

    with pytest.raises(ValueError, match="cell default x oracle x none: episodes must be"):
        run_suite(Suite("hand", [bad]), tmp_path, jobs=1, progress=False)


def _loader_suite(weights: Path) -> dict:
    return {"name": "ckpt", "controllers": {"learned": {**LOADER, "params": {"weights": str(weights)}}},
            "cells": [{"task": "default", "controller": "learned", "episodes": 1}]}


def test_fingerprint_includes_the_checkpoint_and_a_retrained_model_is_rerun(tmp_path):
    weights = tmp_path / "model.pt"
    weights.write_bytes(b"epoch 1")
    first = Catalog().suite(_loader_suite(weights))
    (cell,) = first.cells
    assert set(cell.controller.checkpoints) == {"weights"}
    out = tmp_path / "out"
    recs1 = run_suite(first, out, jobs=1, progress=False)
    weights.write_bytes(b"epoch 2")  # same path, same params: only the bytes differ
    second = Catalog().suite(_loader_suite(weights))
    assert second.cells[0].fingerprint != cell.fingerprint
    recs2 = run_suite(second, out, jobs=1, progress=False)
    assert recs2[0]["fingerprint"] == second.cells[0].fingerprint != recs1[0]["fingerprint"]
    assert len(read_records(out / "results.jsonl")) == 2  # rerun, not reused
    weights.write_bytes(b"epoch 1")
    assert Catalog().suite(_loader_suite(weights)).cells[0].fingerprint == cell.fingerprint


def test_a_missing_checkpoint_is_an_error_naming_it(tmp_path):
    missing = tmp_path / "no_such_model.pt"
    with pytest.raises(ConfigError, match=r"controller learned.params.weights: checkpoint file .*no_such_model\.pt"):
        Catalog().suite(_loader_suite(missing))


def test_params_ending_in_checkpoint_are_checkpoints():
    from dataclasses import dataclass

    from percept.eval.specs import checkpoint_names

    @dataclass
    class Cfg:
        encoder_checkpoint: str | None = None
        gain: float = 1.0

    assert checkpoint_names(Cfg) == ["encoder_checkpoint"]


def test_an_unknown_name_in_a_perturbation_list_lists_the_valid_ones(tmp_path):
    proc = subprocess.run([sys.executable, str(REPO / "eval.py"), "suite=adhoc", "cell.perturb=[calib_noise,nope]",
                           "progress=false", f"out={tmp_path / 'out'}", f"hydra.run.dir={tmp_path / 'hydra'}"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120)
    last = proc.stderr.strip().splitlines()[-1]
    assert proc.returncode == 1, proc.stderr
    assert "unknown perturbation 'nope'" in last and "valid perturbation names:" in last and "calib_noise" in last
    suite = {"name": "x", "cells": [{"task": "default", "controller": "oracle", "perturb": ["none", "nope"]}]}
    with pytest.raises(ConfigError, match="unknown perturbation 'nope'.*valid perturbation names:.*calib_noise"):
        evaluate({"suite": suite, "out": str(tmp_path / "x")})


def test_fingerprint_hashes_resolved_values_not_how_they_were_written():
    """Defaults live in the dataclasses only, so the fingerprint must cover them: writing a
    default out (or leaving it to the dataclass) gives the same cell, changing it does not."""
    cat = Catalog()
    bare = Catalog().suite({"name": "x", "perturbations": {"k": {"effects": {"knock": {}}}},
                            "cells": [{"task": "default", "controller": "direct", "perturb": "k"}]}).cells[0]
    spelled = Catalog().suite({
        "name": "x", "perturbations": {"k": {"effects": {"knock": {"trans_mm": 10.0, "rot_deg": 10.0, "at_s": 0.2}}}},
        "controllers": {"direct": {"params": {"v_insert": 0.01}}},
        "tasks": {"default": {"env": {"control_hz": 20.0}}},
        "cells": [{"task": "default", "controller": "direct", "perturb": "k"}]}).cells[0]
    assert spelled.fingerprint == bare.fingerprint
    assert bare.perturb.effects == [["knock", {"trans_mm": 10.0, "rot_deg": 10.0, "at_s": 0.2, "lift_mm": 10.0,
                                               "distribution": "uniform", "max_penetration_mm": 0.2}]]
    assert bare.controller.params["v_insert"] == 0.01  # the Config default, recorded in suite.json
    changed = Catalog().suite({"name": "x", "tasks": {"default": {"env": {"control_hz": 25.0}}},
                               "cells": [{"task": "default", "controller": "direct"}]}).cells[0]
    assert changed.fingerprint != cat.suite({"name": "x", "cells": [{"task": "default", "controller": "direct"}]}).cells[0].fingerprint
