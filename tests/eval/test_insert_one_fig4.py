"""Insert-One's Fig. 4 numerical simulation: the controller's law converges to the true goal
under T_BC / T_EO noise, stays put when it is fed its own belief, and diverges with a gain or
a frame that is wrong; eval.py runs it as a numerical suite. ~1.5 s together."""
from __future__ import annotations

import json

import numpy as np
import pytest

from percept.control.insert_one_align import feedback_target
from percept.eval.insert_one_fig4 import make_goals, run_fig4, fig4_config, simulate
from percept.strict import ConfigError

GOALS = make_goals(20, seed=3)
N = 25


def _mean_curve(**kw) -> np.ndarray:
    """Mean true e_c over the goals: [start, n = 0, ..., N]."""
    return np.stack([simulate(g, iterations=N, **kw) for g in GOALS]).mean(axis=0)


def test_no_noise_eq5_is_exact_and_stays():
    e = _mean_curve()
    assert e[0] > 0.05  # the start is far from the goal
    assert np.all(e[1:] < 1e-9)


@pytest.mark.parametrize("noise", [{"bc_sigma": (8, 8)}, {"eo_sigma": (8, 8)}, {"bc_sigma": (4, 4), "eo_sigma": (4, 4)}])
def test_feedback_converges_to_the_true_goal_under_table2_noise(noise):
    e = _mean_curve(**noise)[1:]
    assert e[0] > 0.1  # eq. 5 alone leaves the noise's error (Direct Control)
    assert np.all(np.diff(e) < 0), "the mean e_c should fall at every iteration"
    assert e[20] < 2e-3 * e[0] and e[N] < 1e-4  # ~0.7 per step (K_R = 0.3), to the true T_CO_p


def test_the_believed_chain_as_measurement_never_corrects_the_noise():
    """Fed T_CO = T_BC'^-1 T_BE T_EO' (no image), the law agrees with eq. 5 and stays offset."""
    e = _mean_curve(bc_sigma=(8, 8), eo_sigma=(8, 8), measured="chain")[1:]
    assert e[0] > 0.1 and np.allclose(e, e[0], rtol=1e-6)


def test_tracker_noise_sets_a_floor():
    e = _mean_curve(bc_sigma=(8, 8), track_sigma=(0.5, 0.5))[1:]
    assert e[N] < 0.05 * e[0] and e[N] > 1e-3  # down to about the tracker's 0.5 mm / 0.5 deg


def test_rotation_gain_above_two_diverges():
    e = _mean_curve(bc_sigma=(8, 8), K_R=2.5)[1:]
    assert e[N] > 2 * e[0]


def test_a_law_in_the_wrong_frame_diverges():
    """The camera-frame residual applied as if it were in the world frame (R_BC dropped): the
    front camera looks ~125 deg away from the world's axes, so each step overshoots."""
    def wrong(T_BC, *args):
        return feedback_target(np.eye(4), *args)

    e = _mean_curve(bc_sigma=(8, 8), law=wrong)[1:]
    assert e[N] > 10 * e[0]


def test_run_fig4_summary_and_strict_params():
    cfg = fig4_config({"goals": 4, "iterations": 20, "bc_levels": [[0, 0], [8, 8]], "eo_levels": [[8, 8]]})
    r = run_fig4(cfg)
    assert [len(r["panels"][p]) for p in ("T_BC", "T_EO")] == [2, 1]
    s = r["panels"]["T_BC"][1]["summary"]
    assert set(s["e_c_mean"]) == {"0", "5", "10", "20"} and s["e_c_mean"]["10"] < s["e_c_mean"]["0"]
    assert s["iterations_to_eps"]["0.002"]["reached"] == "4/4"
    assert s["iterations_to_eps"]["1e-05"]["reached"] == "0/4"  # 20 iterations are too few for 1e-5 (~29)
    with pytest.raises(ConfigError, match="goalz"):
        fig4_config({"goalz": 3})
    with pytest.raises(ConfigError, match="measured"):
        fig4_config({"measured": "truth"})


def test_eval_runs_the_numerical_suite(tmp_path):
    from percept.eval.catalog import Catalog
    from percept.eval.cli import evaluate

    body = Catalog().raw("suite", "insert_one_fig4")
    body["numerical"]["params"].update(goals=3, iterations=6, bc_levels=[[8, 8]], eo_levels=[[8, 8]])
    summary = evaluate({"suite": body, "out": str(tmp_path)})
    assert (tmp_path / "fig4.png").stat().st_size > 1000
    assert json.loads((tmp_path / "summary.json").read_text())["panels"]["T_BC"]["8 mm / 8 deg"]
    assert summary["suite"] == "insert_one_fig4"
    body["numerical"]["params"]["goalz"] = 3
    with pytest.raises(ConfigError, match="goalz"):
        evaluate({"suite": body, "out": str(tmp_path)})
    with pytest.raises(ConfigError, match="episodes"):
        evaluate({"suite": "insert_one_fig4", "episodes": 2, "out": str(tmp_path)})
