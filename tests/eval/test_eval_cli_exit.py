"""A task that cannot be built stops the evaluation with a one-line reason (exit code 2 from
eval.py) instead of a table of 0 % cells."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from percept.eval.cli import TaskBuildError, evaluate

REPO = Path(__file__).resolve().parents[2]


def _missing_mesh_suite(path: Path) -> dict:
    return {"name": "adhoc", "cells": [{"task": "user_mesh", "controller": "oracle"}],
            "tasks": {"user_mesh": {"env": {"scene": {"part_dims": {"object_mesh": str(path)}}}}}}


def test_missing_mesh_raises_before_any_episode(tmp_path):
    missing = tmp_path / "missing.stl"
    out = tmp_path / "out"
    with pytest.raises(TaskBuildError, match=r"task 'user_mesh' cannot be built: .*missing\.stl.*does not exist") as e:
        evaluate({"suite": _missing_mesh_suite(missing), "episodes": 2, "jobs": 1, "videos": 0, "out": str(out),
                  "progress": False})
    assert "\n" not in str(e.value) and e.value.exit_code == 2
    assert not (out / "results.jsonl").exists()


def test_every_episode_failing_at_setup_raises(tmp_path, monkeypatch):
    import percept.eval.runner as runner

    def broken(env_dict):
        raise RuntimeError("no GL context\n(second line)")

    monkeypatch.setattr(runner, "_make_env", broken)
    out = tmp_path / "out"
    with pytest.raises(TaskBuildError, match=r"every episode of round_peg_round_hole x oracle x none \(2\) "
                                             r"failed at setup: .*no GL context") as e:
        evaluate({"suite": "adhoc", "cell": {"task": "round_peg_round_hole"}, "episodes": 2, "jobs": 1, "videos": 0, "out": str(out),
                  "progress": False})
    assert "\n" not in str(e.value)
    assert (out / "summary.json").exists()  # the report is written first


def test_eval_py_exits_2_naming_the_file(tmp_path):
    missing = tmp_path / "no_such_part.stl"
    env = {**os.environ, "MUJOCO_GL": "egl", "HYDRA_FULL_ERROR": "0"}
    proc = subprocess.run(
        [sys.executable, str(REPO / "eval.py"), "suite=adhoc", "cell.task=user_mesh",
         f"+suite.tasks.user_mesh.env.scene.part_dims.object_mesh={missing}", "episodes=1", "jobs=1", "videos=0",
         f"out={tmp_path / 'out'}", "progress=false", f"hydra.run.dir={tmp_path / 'hydra'}"],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    last = proc.stderr.strip().splitlines()[-1]
    assert last.startswith("eval.py: error: task 'user_mesh' cannot be built") and str(missing) in last, proc.stderr
