"""Reports worth reading: true errors beside believed ones, successes and failures apart,
every failure listed, reference entries labelled, pending entries saying so."""
from pathlib import Path

from percept.eval.catalog import Catalog
from percept.eval.report import colors, failure_lines, plot_traces, render_seed_table, write_report
from percept.eval.results import summarize
from percept.eval.runner import TRUE_TRACES, EpisodeJob, run_episode
from percept.eval.specs import TableSpec


def _rec(ctrl="direct", pert="none", ep=0, success=True, task="t", fp=None, trace=None, failure=None):
    return {"task": task, "controller": ctrl, "perturbation": pert, "episode": ep, "seed": ep,
            "fingerprint": fp or f"{task}-{ctrl}-{pert}", "success": success,
            "failure": None if success else (failure or "not_seated"), "sim_time_s": 1.0, "trace": trace or {}}


def test_records_keep_the_true_error_per_controller_iteration():
    cat = Catalog()
    job = EpisodeJob(cat.task("default"), cat.controller("direct"), cat.perturb("calib_noise"), 0, 3, "fp")
    rec = run_episode(job)
    tr = rec["trace"]
    assert set(TRUE_TRACES) <= set(tr) and "believed_lateral_error_mm" in tr
    assert len(tr["true_lateral_error_mm"]) == len(tr["believed_lateral_error_mm"]) > 10
    # 8 mm calibration noise: what the direct baseline believes is not the truth
    assert max(abs(a - b) for a, b in zip(tr["true_lateral_error_mm"], tr["believed_lateral_error_mm"])) > 0.5


def test_trace_plots_one_figure_per_cell_with_successes_and_failures_apart(tmp_path):
    recs = []
    for c in range(2):  # one figure per cell (colour uniqueness beyond tab10 is checked below)
        for ep in range(4):
            t = {"true_lateral_error_mm": [5.0, 3.0, 1.0 + ep], "believed_lateral_error_mm": [4.0, 2.0, 0.5],
                 "true_depth_remaining_mm": [30.0, 10.0, 0.0]}
            recs.append(_rec(task=f"t{c}", ep=ep, success=ep % 2 == 0, trace=t))
    recs.append(_rec(task="all_ok", trace=t))  # a cell without failures: its failure panels stay empty
    cells = summarize(recs)
    paths = plot_traces(recs, cells, tmp_path)
    assert len(paths) == 3 and len({p.name for p in paths}) == 3
    assert all(p.exists() and p.stat().st_size > 1000 for p in paths)
    assert len(set(colors(25))) == 25 and len(set(colors(12))) == 12


def test_every_failure_is_listed_or_counted():
    recs = [_rec(ep=i, success=False, failure="timeout_sim") for i in range(4)]
    lines = failure_lines(recs)
    assert len(lines) == 4 and all("timeout_sim" in x for x in lines)  # not 1 of 4 per (cell, kind)
    many = [_rec(ep=i, success=False) for i in range(60)] + [_rec(ep=99)]
    lines = failure_lines(many, limit=50)
    assert len(lines) == 51 and lines[-1].startswith("- ... and 10 more")


def test_reference_and_pending_entries_are_labelled():
    table = TableSpec(title="T", row_header=["noise"], metric="rate",
                      columns=[{"label": "Direct", "controller": "direct"}, {"label": "Oracle", "controller": "oracle"},
                               {"label": "Ours", "controller": "ours"}],
                      rows=[{"label": "none", "perturb": "none"}, {"label": "calib", "perturb": "calib_noise"}],
                      published=[["0.50", "—", "0.92"], ["0.40", "—", "0.90"]])
    recs = [_rec("direct", "none"), _rec("oracle", "none"), _rec("direct", "calib_noise", success=False),
            _rec("oracle", "calib_noise")]
    effects = {"none": [], "calib_noise": ["calibration_noise"]}
    text, entries = render_seed_table(table, recs, effects)
    ours = {(e["row"][0], e["column"]): e["ours"] for e in entries}
    assert ours[("none", "Direct")] == "1.00 (Direct, exact prior)"
    assert ours[("calib", "Direct")] == "0.00"  # noisy prior: the baseline, not a reference
    assert ours[("none", "Oracle")] == ours[("calib", "Oracle")] == "1.00 (Oracle (ground truth))"
    assert ours[("none", "Ours")] == "pending" and "—" not in {ours[k] for k in ours}
    assert "not results comparable" in text and '"pending"' in text


def test_report_lists_failures_and_draws_cell_traces(tmp_path):
    t = {"true_lateral_error_mm": [2.0, 1.0], "alignment_error_mm": [2.0, 1.0]}
    recs = [_rec("oracle", ep=i, success=i > 1, trace=t) for i in range(5)]
    write_report(tmp_path, "s", summarize(recs), recs, [], {})
    report = (tmp_path / "report.md").read_text()
    assert "## Failures (2 of 5 episodes)" in report and report.count("): not_seated") == 2
    assert "trace_t_oracle_none.png" in report and Path(tmp_path / "plots" / "trace_t_oracle_none.png").exists()


def test_trace_band_leaves_iterations_without_values_blank_and_silent():
    """A trace iteration with NaN in every episode (no blob yet) is NaN in the band, no warning."""
    import warnings

    import numpy as np

    from percept.eval.report import _band

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        med, q1, q3 = _band([[np.nan, 1.0, 2.0], [np.nan, 3.0, 4.0]])
    assert np.isnan(med[0]) and np.allclose(med[1:], [2.0, 3.0]) and np.allclose(q1[1:], [1.5, 2.5])
