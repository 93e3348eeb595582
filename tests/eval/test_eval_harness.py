"""End to end: suites run into tmp_path, are independent of jobs, resume, survive faults, merge."""
import json

import pytest

from percept.eval.catalog import Catalog
from percept.eval.cli import evaluate
from percept.eval.merge import merge
from percept.eval.results import read_records
from percept.eval.runner import WALL_FIELDS, EpisodeJob, run_episode, run_suite
from percept.eval.specs import Cell

FAULTY = {"controller": "faulty", "module": "percept.eval.testing"}
SUMMARY_FIELDS = {"task", "controller", "perturbation", "episodes", "successes", "success_rate", "wilson_low",
                  "wilson_high", "median_pos_err_mm", "median_rot_err_deg", "median_sim_time_s",
                  "median_wall_time_s", "median_insertion_depth_mm", "failures"}
RECORD_FIELDS = {"task", "controller", "perturbation", "seed", "episode", "success", "failure", "pos_err_mm",
                 "rot_err_deg", "insertion_depth_mm", "sim_time_s", "control_steps", "wall_time_s",
                 "peak_contact_force_N", "trace"}


def _strip(recs):
    return sorted(({k: v for k, v in r.items() if k not in WALL_FIELDS} for r in recs),
                  key=lambda r: (r["fingerprint"], r["episode"]))


def test_two_episode_suite_end_to_end(tmp_path, capsys):
    summary = evaluate({"suite": "smoke", "out": str(tmp_path), "jobs": 1, "videos": 1, "progress": False})
    for f in ("results.jsonl", "summary.json", "report.md", "config.yaml", "suite.json", "plots/success.png"):
        assert (tmp_path / f).exists(), f
    recs = read_records(tmp_path / "results.jsonl")
    assert len(recs) == 2 and RECORD_FIELDS <= set(recs[0])
    assert all(r["success"] for r in recs), [r["failure"] for r in recs]
    assert recs[0]["trace"] and all(isinstance(v, list) for v in recs[0]["trace"].values())
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert len(on_disk["cells"]) == 2 and SUMMARY_FIELDS <= set(on_disk["cells"][0])
    assert summary["cells"][0]["success_rate"] == 1.0
    assert "| default | none |" in capsys.readouterr().out
    report = (tmp_path / "report.md").read_text()
    assert "success.png" in report and "trace_" in report
    assert any(r.get("video") for r in recs)


@pytest.mark.slow  # a process pool (jobs=2) against jobs=1: `pytest -m slow` / `make test-all`
def test_results_do_not_depend_on_jobs_and_rerun_skips(tmp_path):
    suite = Catalog().suite({"name": "t", "episodes": 2, "cells": [
        {"task": "default", "controller": ["oracle", "direct"], "perturb": "calib_noise_small"}]})
    one = run_suite(suite, tmp_path / "j1", jobs=1, progress=False)
    two = run_suite(suite, tmp_path / "j2", jobs=2, progress=False)
    assert len(one) == 4 and _strip(one) == _strip(two)
    lines = (tmp_path / "j1" / "results.jsonl").read_text().splitlines()
    again = run_suite(suite, tmp_path / "j1", jobs=1, progress=False)
    assert (tmp_path / "j1" / "results.jsonl").read_text().splitlines() == lines  # nothing rerun
    assert _strip(again) == _strip(one)
    bigger = Catalog().suite({"name": "t", "episodes": 3, "cells": [
        {"task": "default", "controller": ["oracle", "direct"], "perturb": "calib_noise_small"}]})
    more = run_suite(bigger, tmp_path / "j1", jobs=1, progress=False)
    assert len(more) == 6 and len(read_records(tmp_path / "j1" / "results.jsonl")) == 6


def test_a_raising_controller_does_not_stop_the_suite(tmp_path):
    cat = Catalog()
    suite = cat.suite({"name": "t", "episodes": 1, "cells": [{"task": "default", "controller": "oracle"}]})
    for name, raise_at in (("faulty_reset", -1), ("faulty_act", 2)):
        ctrl = cat.controller(name, {**FAULTY, "params": {"raise_at": raise_at}})
        suite.cells.insert(0, Cell(cat.task("default"), ctrl, cat.perturb("none"), 1))
    recs = {r["controller"]: r for r in run_suite(suite, tmp_path, jobs=2, progress=False)}
    assert recs["faulty_reset"]["failure"].startswith("controller raised: RuntimeError")
    assert recs["faulty_act"]["failure"].startswith("controller raised: RuntimeError: faulty controller: raise at act 2")
    assert recs["faulty_act"]["success"] is False and recs["oracle"]["success"] is True


def test_divergence_and_limits_become_failure_reasons(monkeypatch):
    from percept.sim.env import InsertionEnv, SimulationError

    cat = Catalog()
    task = cat.task("default")
    job = EpisodeJob(task, cat.controller("oracle"), cat.perturb("none"), 0, 1, "fp")
    calls = {"n": 0}
    real_step = InsertionEnv.step

    def step(self, cmd):
        calls["n"] += 1
        if calls["n"] == 3:
            raise SimulationError("simulation diverged at t=0.150s (warnings: ['mjWARN_BADQACC'])")
        return real_step(self, cmd)

    monkeypatch.setattr(InsertionEnv, "step", step)
    rec = run_episode(job)
    assert rec["failure"].startswith("diverged: simulation diverged") and not rec["success"]
    monkeypatch.setattr(InsertionEnv, "step", real_step)
    task.max_sim_s = 0.5
    rec = run_episode(EpisodeJob(task, cat.controller("oracle"), cat.perturb("none"), 0, 1, "fp"))
    assert rec["failure"] == "timeout_sim" and rec["sim_time_s"] >= 0.5
    task.max_sim_s, task.max_wall_s = 30.0, 0.0
    rec = run_episode(EpisodeJob(task, cat.controller("oracle"), cat.perturb("none"), 0, 1, "fp"))
    assert rec["failure"] == "timeout_wall"
    bad = cat.task("default", {"env": {"scene": {"part": "round_peg_round_hole", "part_dims": {"peg_diameter": 0.2}}}})
    rec = run_episode(EpisodeJob(bad, cat.controller("oracle"), cat.perturb("none"), 0, 1, "fp"))
    assert rec["failure"].startswith("setup failed: PartError")


@pytest.mark.slow  # subprocess / multi-process; runs in make test-all and CI
def test_shards_merge_into_one_summary(tmp_path):
    base = {"suite": "smoke", "jobs": 1, "videos": 0, "progress": False}
    full = evaluate({**base, "out": str(tmp_path / "full")})
    for i in range(2):
        evaluate({**base, "out": str(tmp_path / f"s{i}"), "shard": f"{i}/2"})
    assert len(read_records(tmp_path / "s0" / "results.jsonl")) == 1
    merged = merge([tmp_path / "s0", tmp_path / "s1"], tmp_path / "merged")
    key = lambda c: (c["task"], c["controller"], c["perturbation"], c["successes"], c["episodes"])  # noqa: E731
    assert sorted(map(key, merged["cells"])) == sorted(map(key, full["cells"]))
    assert (tmp_path / "merged" / "report.md").exists()
