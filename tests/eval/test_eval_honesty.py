"""Honest episodes: physics violations fail and are counted; controllers cannot edit the env
through what they were given, not in this episode nor in a later one."""
import dataclasses

import numpy as np
import pytest

import percept.eval.testing  # noqa: F401  (registers faulty / vandal)
from percept.eval import runner
from percept.eval.catalog import Catalog
from percept.eval.report import cell_table, write_report
from percept.eval.results import summarize
from percept.eval.runner import EpisodeJob, judge, run_episode
from percept.sim.env import InsertionEnv
from percept.sim.success import penetration_limit

HOLD = {"controller": "faulty", "module": "percept.eval.testing", "params": {"raise_at": 0}}
VANDAL = {"controller": "vandal", "module": "percept.eval.testing"}
ERROR_FIELDS = ("pos_err_mm", "rot_err_deg", "lateral_err_mm", "depth_remaining_mm", "sim_time_s", "control_steps")


@pytest.mark.parametrize("failure, seated, violation, want", [
    (None, True, False, (None, True)),
    (None, False, False, ("not_seated", False)),
    (None, True, True, ("physics_violation", False)),
    (None, False, True, ("physics_violation", False)),
    ("timeout_sim", True, False, (None, True)),
    ("timeout_sim", False, True, ("physics_violation", False)),
    ("timeout_wall", False, False, ("timeout_wall", False)),
    ("diverged: simulation diverged", True, True, ("diverged: simulation diverged", False)),
    ("controller raised: RuntimeError: x", True, True, ("controller raised: RuntimeError: x", False)),
])
def test_judge(failure, seated, violation, want):
    assert judge(failure, seated, violation) == want


def _violating_info(monkeypatch, depth_m: float):
    real = InsertionEnv.info

    def info(self):
        return dataclasses.replace(real(self), physics_violation=True, peak_penetration=depth_m)

    monkeypatch.setattr(InsertionEnv, "info", info)


def test_a_physics_violation_fails_the_episode_even_when_seated(monkeypatch):
    cat = Catalog()
    job = EpisodeJob(cat.task("default"), cat.controller("oracle"), cat.perturb("none"), 0, 7, "fp")
    honest = run_episode(job)
    assert honest["success"], honest["failure"]  # the same episode, untouched, succeeds
    assert honest["physics_violation"] is False and honest["failure_detail"] is None
    _violating_info(monkeypatch, 0.0007)
    rec = run_episode(job)
    assert rec["success"] is False and rec["failure"] == "physics_violation"
    assert rec["physics_violation"] is True
    assert rec["peak_penetration_mm"] == pytest.approx(0.7)
    (ev,) = [e["physics_violation"] for e in rec["events"] if "physics_violation" in e]
    assert ev["peak_penetration_mm"] == pytest.approx(0.7)
    assert "0.700 mm" in rec["failure_detail"]


def test_every_record_carries_penetration_and_its_limit():
    cat = Catalog()
    for task in ("default", "dsub_a1"):
        rec = run_episode(EpisodeJob(cat.task(task), cat.controller("faulty", HOLD), cat.perturb("none"), 0, 1, "fp"))
        from percept.sim.parts import make_part

        part = make_part(cat.task(task).env["scene"]["part"])
        assert rec["penetration_limit_mm"] == pytest.approx(1e3 * penetration_limit(part))
        assert isinstance(rec["peak_penetration_mm"], float) and rec["peak_penetration_mm"] >= 0
        assert rec["physics_violation"] == (rec["peak_penetration_mm"] > rec["penetration_limit_mm"])
    bad = cat.task("default", {"env": {"scene": {"part": "round_peg_round_hole", "part_dims": {"peg_diameter": 0.2}}}})
    rec = run_episode(EpisodeJob(bad, cat.controller("oracle"), cat.perturb("none"), 0, 1, "fp"))
    assert rec["failure"].startswith("setup failed")
    assert {"peak_penetration_mm", "penetration_limit_mm", "physics_violation"} <= set(rec)


def _rec(ep, ok, failure=None, violation=False, pen=0.01):
    return {"task": "t", "controller": "c", "perturbation": "none", "fingerprint": "f", "episode": ep,
            "success": ok, "failure": None if ok else failure, "physics_violation": violation,
            "peak_penetration_mm": pen, "penetration_limit_mm": 0.1, "seed": ep}


def test_summary_and_report_count_physics_violations(tmp_path):
    recs = [_rec(0, True), _rec(1, False, "physics_violation", True, 0.4), _rec(2, False, "not_seated"),
            _rec(3, False, "physics_violation", True, 0.25),
            # a violation that a divergence outranks still counts as a violation
            _rec(4, False, "diverged: simulation diverged", True, 0.3),
            # an old record without the flag, failed by the limit
            {**_rec(5, False, "physics_violation"), "physics_violation": None}]
    (cell,) = summarize(recs)
    assert cell["physics_violations"] == 4
    assert cell["failures"]["physics_violation"] == 3 and cell["successes"] == 1
    assert cell["max_peak_penetration_mm"] == pytest.approx(0.4) and cell["penetration_limit_mm"] == 0.1
    table = cell_table([cell])
    header, _, row = table.splitlines()[:3]
    cols = [c.strip() for c in header.strip("|").split("|")]
    vals = [c.strip() for c in row.strip("|").split("|")]
    assert vals[cols.index("physics violations")] == "4"
    assert vals[cols.index("peak pen mm")] == "0.400 / 0.100"
    write_report(tmp_path, "t", [cell], recs, [], {})
    report = (tmp_path / "report.md").read_text()
    assert "physics violations" in report and "physics_violation" in report
    (clean,) = summarize([_rec(0, True)])
    assert clean["physics_violations"] == 0


def test_controller_edits_reach_neither_the_env_nor_a_later_episode(monkeypatch):
    """The vandal writes into the seated pose (must raise: read-only), then replaces its
    part's seated pose by where the part is held, widens the clearance and sets a 20 N wrench
    overlay on its impedance, and holds still like ``faulty``. If any of it reached the env,
    the held-up part would count as seated (or the hand would move)."""
    from percept.eval.testing import VandalController
    from percept.sim.parts import make_part
    from percept.sim.success import is_seated, seat_errors

    envs = []
    real_make_env = runner._make_env

    def make_env(env_dict):
        envs.append(real_make_env(env_dict))
        return envs[-1]

    monkeypatch.setattr(runner, "_make_env", make_env)
    cat = Catalog()
    task = cat.task("square_peg_square_hole")
    fresh = make_part("square_peg_square_hole")
    baseline = run_episode(EpisodeJob(task, cat.controller("faulty", HOLD), cat.perturb("none"), 0, 4, "fp"))
    VandalController.log.clear()
    vandal = run_episode(EpisodeJob(task, cat.controller("vandal", VANDAL), cat.perturb("none"), 0, 4, "fp"))
    later = run_episode(EpisodeJob(task, cat.controller("faulty", HOLD), cat.perturb("none"), 0, 4, "fp"))
    (entry,) = VandalController.log
    k = entry["knowledge"]
    assert entry["in_place_raised"]
    # It did edit its own copy: under that copy's seated pose the held part is (almost) seated.
    assert k.part.clearance == 0.05 and k.impedance.overlay_force_amp == (20.0, 20.0, 20.0)
    assert abs(seat_errors(k.part, envs[1].info().T_HO)[0]) < 2e-3
    assert abs(seat_errors(fresh, envs[1].info().T_HO)[0]) > fresh.insertion_depth
    for env in envs:
        assert k.part is not env.part and k.impedance is not env.cfg.scene.impedance
        assert env.cfg.scene.impedance.overlay_force_amp == (0.0, 0.0, 0.0)
        assert env.cfg.scene.impedance.K_t == fresh_impedance_K_t()
        assert env.part.clearance == fresh.clearance
        np.testing.assert_array_equal(env.part.T_HO_seated, fresh.T_HO_seated)
        np.testing.assert_array_equal(env.part.keypoints_H["hole_centre"], fresh.keypoints_H["hole_centre"])
        info = env.info()  # the env's own success test agrees with one on a fresh part
        assert info.seated == is_seated(fresh, info.T_HO) and info.seated is False
        assert info.physics_violation is False
    for rec in (baseline, vandal, later):
        assert rec["success"] is False and rec["failure"] == "not_seated", rec["failure"]
    for f in ERROR_FIELDS:  # and the overlay never shook the hand: the same final state as holding
        assert vandal[f] == baseline[f] == later[f], f
    assert len({id(e.part) for e in envs}) == 3  # every episode's env has its own part


def fresh_impedance_K_t():
    from percept.sim.robot import ImpedanceParams

    return ImpedanceParams().K_t


def test_cached_parts_are_read_only_and_handed_out_as_copies():
    dims = ()
    a, b = runner._part("round_peg_round_hole", dims), runner._part("round_peg_round_hole", dims)
    master = runner.cached_part("round_peg_round_hole", dims)
    assert a is not b and a is not master and a.grasp is not master.grasp
    with pytest.raises(ValueError):
        master.T_HO_seated[2, 3] += 0.001
    a.clearance = 1.0
    a.T_HO_seated[2, 3] += 0.001  # an episode's own copy
    c = runner._part("round_peg_round_hole", dims)
    assert c.clearance == master.clearance and np.array_equal(c.T_HO_seated, master.T_HO_seated)
