"""Hybrid visual servoing (seed 002) figures: features ms per frame, steps to converge, the true
alignment error before insertion, success; JSON on stdout (one object).

    python benchmarks/hybrid_vs.py [episodes=10] [controllers=hybrid_vs,pbvs,hybrid_vs_threshold]
        [perturb=hvs_start,hvs_start+lighting] [frames=20] [out=FILE.jsonl]
    python benchmarks/hybrid_vs.py results=outputs/eval/hybrid_vs/results.jsonl [plot=FILE.png]

Each episode is the eval harness's episode (the ring_hvs task, the same seeds as
``python eval.py suite=hybrid_vs``, :func:`percept.eval.runner.episode_seed`) run in this
process, with ground truth read at one extra moment: when the controller leaves the camera
alignment stage, the true pose of E relative to B is compared with the capture pose stored in
the desired-image file (``truth.T_HE``), giving the alignment error the insertion starts from
(position of E in mm, angle in deg, and the yaw about B's axis). Success is the harness's
judge (seated, no physics violation). ``steps_to_converge``: the first alignment iteration at
which every believed error component is below 0.1 mm / 0.1 deg (the controller's trace; None if
never). ``frames``: frames for the feature-extraction timing (U-Net + features, 1 thread).
``cap_reached_inserted`` / ``cap_reached_stopped``: episodes that used up the controller's
alignment iterations and then inserted (believed error within its insertion tolerance) or
stopped with ``NotConverged``.

With ``results=``: no episodes are run; the eval suite's records give success, steps to
converge, the overshoot (:func:`overshoot`: how far past zero each believed error component went, as a
fraction of its start; median, p90 and count over the episodes starting >= 2 mm / 2 deg off) and the believed error
curves per alignment step (median and quartiles per step over
the episodes of each cell, the seed's Figs. 10 and 15), drawn to ``plot`` if given.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def steps_to_converge(trace: dict, tol_mm: float = 0.1, tol_deg: float = 0.1) -> int | None:
    """First alignment iteration whose believed errors are all below the tolerances."""
    keys_mm, keys_deg = ("e_x_mm", "e_y_mm", "e_z_mm"), ("e_rx_deg", "e_ry_deg", "e_rz_deg")
    n = len(trace.get("e_x_mm", []))
    for i in range(n):
        if all(abs(trace[k][i]) < tol_mm for k in keys_mm) and all(abs(trace[k][i]) < tol_deg for k in keys_deg):
            return i
    return None


def run(task_name: str, ctrl_name: str, perturb: str, episode: int, seed: int = 0) -> dict:
    """One episode as the harness runs it, plus the true alignment error at the hand-over."""
    from percept.control import TaskKnowledge, make_controller
    from percept.eval.catalog import Catalog
    from percept.eval.perturb import apply_effects
    from percept.eval.runner import _make_env, deep_merge, episode_seed, judge
    from percept.geometry.se3 import inv_pose
    from percept.geometry.so3 import rotation_angle, so3_log

    cat = Catalog()
    task, ctrl_spec, pert = cat.task(task_name), cat.controller(ctrl_name), cat.perturb(perturb)
    s = episode_seed(seed, task.name, episode)
    rng = np.random.default_rng([s, 1])
    env_dict, hooks = apply_effects(pert.effects, deep_merge(task.env, ctrl_spec.env), rng)
    env = _make_env(env_dict)
    rec = {"controller": ctrl_name, "perturb": pert.name, "episode": episode, "seed": s, "failure": None}
    try:
        obs = env.reset(s)
        ctrl = make_controller(ctrl_spec.kind, TaskKnowledge(env.part, env.cfg.control_hz, env.cfg.scene.impedance),
                               ctrl_spec.params)
        T_HE_d = np.array(ctrl.desired.meta["truth"]["T_HE"])
        failure = None
        try:
            ctrl.reset(obs)
            steps = 0
            while obs.t < task.max_sim_s:
                was = ctrl.phase
                a = ctrl.act(obs)
                if was == "align" and ctrl.phase != "align":
                    # hand-over: the measured pose the insertion starts from vs the capture pose
                    T_HE = inv_pose(env.receptacle_pose()) @ env.ee.pose()
                    dT = inv_pose(T_HE_d) @ T_HE
                    rec.update(align_pos_mm=float(1e3 * np.linalg.norm(T_HE[:3, 3] - T_HE_d[:3, 3])),
                               align_lateral_mm=float(1e3 * np.linalg.norm(T_HE[:2, 3] - T_HE_d[:2, 3])),
                               align_angle_deg=float(np.rad2deg(rotation_angle(dT[:3, :3]))),
                               align_yaw_deg=float(np.rad2deg(so3_log(dT[:3, :3])[2])))
                if a.done:
                    break
                obs = env.step(a.command)
                steps += 1
            else:
                failure = "timeout_sim"
        except Exception as exc:  # noqa: BLE001 - the harness records it the same way
            failure = f"controller raised: {type(exc).__name__}: {exc}"
        info = env.info()
        failure, ok = judge(failure, bool(info.seated), bool(info.physics_violation))
        tr = ctrl.trace() if hasattr(ctrl, "_trace") and ctrl._trace else {}
        rec.update(success=ok, failure=failure, iterations=len(tr.get("e_x_mm", [])),
                   converged_flag=tr["converged"][0] if tr.get("converged") else None,
                   steps_to_converge=steps_to_converge(tr) if tr else None,
                   e_pos_mm=tr.get("e_pos_mm"), e_rot_deg=tr.get("e_rot_deg"),
                   feature_ms=float(np.median(tr["feature_ms"])) if tr.get("feature_ms") else None,
                   sim_s=float(info.t))
    finally:
        env.close()
    return rec


def feature_timing(frames: int) -> dict:
    """ms per frame of the U-Net + ring features on the desired image (1 torch thread)."""
    from percept.control import TaskKnowledge, make_controller
    from percept.geometry.camera import Intrinsics
    from percept.sim.parts import make_part

    ctrl = make_controller("hybrid_vs", TaskKnowledge(make_part("ring_connector"), 20.0), {})
    d = ctrl.desired
    k = np.load(ROOT / "demos/hybrid_vs" / d.meta["image"])["K"]
    K = Intrinsics(k[0], k[1], k[2], k[3], int(k[4]), int(k[5]))
    ctrl.features(d.rgb, d.depth, K)
    out = {}
    for name, fn in (("unet_ms", lambda: ctrl.segment(d.rgb)),
                     ("features_ms", lambda: __import__("percept.perception.ring_features", fromlist=["x"]).ring_features(
                         ctrl.segment(d.rgb).probability, d.depth, K)),):
        ts = []
        for _ in range(frames):
            t0 = time.perf_counter()
            fn()
            ts.append(1e3 * (time.perf_counter() - t0))
        out[name] = float(np.median(ts))
    out["features_only_ms"] = out["features_ms"] - out["unet_ms"]
    return out


def _not_converged(flags: list, failures: list) -> dict:
    """Episodes whose alignment hit its iteration cap: inserted anyway (within the controller's
    insertion tolerance; trace ``converged`` 0) or stopped (``NotConverged``)."""
    return {"cap_reached_inserted": sum(f == 0.0 for f in flags),
            "cap_reached_stopped": sum(str(x).startswith("controller raised: NotConverged") for x in failures)}


OVERSHOOT_KEYS = ("e_x_mm", "e_y_mm", "e_z_mm", "e_rx_deg", "e_ry_deg", "e_rz_deg")


def overshoot(trace: dict, floor: float = 2.0) -> dict[str, float]:
    """How far each believed error component crossed past zero, as a fraction of where it
    started: ``max_k max(0, -sign(e_0) e_k) / |e_0|``, for the components that started above
    ``floor`` (mm or deg; smaller starts are noise-dominated). 0 = a monotone approach, 0.3 =
    it went 30 % past the goal."""
    out = {}
    for key in OVERSHOOT_KEYS:
        e = trace.get(key) or []
        if len(e) >= 2 and abs(e[0]) >= floor:
            out[key] = max(0.0, max(-np.sign(e[0]) * v for v in e[1:])) / abs(e[0])
    return out


def summarize(recs: list[dict]) -> dict:
    def med(key, only_ok=False):
        v = [r[key] for r in recs if r.get(key) is not None and (r["success"] or not only_ok)]
        return float(np.median(v)) if v else None

    conv = [r["steps_to_converge"] for r in recs if r.get("steps_to_converge") is not None]
    return {"episodes": len(recs), "success": int(sum(r["success"] for r in recs)),
            "success_rate": float(np.mean([r["success"] for r in recs])) if recs else None,
            "converged": len(conv), "steps_to_converge_median": float(np.median(conv)) if conv else None,
            "iterations_median": med("iterations"),
            "align_pos_mm_median": med("align_pos_mm"), "align_lateral_mm_median": med("align_lateral_mm"),
            "align_angle_deg_median": med("align_angle_deg"),
            "align_abs_yaw_deg_median": float(np.median([abs(r["align_yaw_deg"]) for r in recs if "align_yaw_deg" in r]))
            if any("align_yaw_deg" in r for r in recs) else None,
            "feature_ms_median": med("feature_ms"),
            **_not_converged([r.get("converged_flag") for r in recs], [r["failure"] for r in recs]),
            "failures": sorted({str(r["failure"]) for r in recs if r["failure"]})}


def from_results(path: str, plot: str | None = None) -> dict:
    """Success, steps to converge and per-step error curves from an eval suite's results.jsonl."""
    cells: dict[str, list[dict]] = {}
    for line in open(path):
        r = json.loads(line)
        cells.setdefault(f"{r['controller']} x {r['perturbation']}", []).append(r)
    out = {}
    curves = {}
    for key, recs in sorted(cells.items()):
        conv = [steps_to_converge(r["trace"]) for r in recs if r["trace"].get("e_x_mm")]
        conv_ok = [c for c in conv if c is not None]
        pos = [r["trace"]["e_pos_mm"] for r in recs if r["trace"].get("e_pos_mm")]
        rot = [r["trace"]["e_rot_deg"] for r in recs if r["trace"].get("e_rot_deg")]
        n = max((len(p) for p in pos), default=0)

        def band(series):
            rows = [[s[i] for s in series if len(s) > i] for i in range(n)]
            return [[float(np.percentile(v, q)) for q in (25, 50, 75)] if v else None for v in rows]

        curves[key] = (band(pos), band(rot))
        over: dict[str, list[float]] = {}
        for r in recs:
            for k, v in overshoot(r["trace"]).items():
                over.setdefault(k, []).append(v)
        out[key] = {"episodes": len(recs), "success": int(sum(r["success"] for r in recs)),
                    "overshoot_median_p90": {k: [round(float(np.median(v)), 3), round(float(np.percentile(v, 90)), 3), len(v)]
                                             for k, v in over.items()},
                    "converged": len(conv_ok), "steps_to_converge_median": float(np.median(conv_ok)) if conv_ok else None,
                    "steps_to_converge_p90": float(np.percentile(conv_ok, 90)) if conv_ok else None,
                    **_not_converged([(r["trace"].get("converged") or [None])[0] for r in recs], [r["failure"] for r in recs]),
                    "e_pos_mm_median_per_step": [b[1] if b else None for b in curves[key][0]][:12],
                    "e_rot_deg_median_per_step": [b[1] if b else None for b in curves[key][1]][:12],
                    "failures": sorted({str(r["failure"])[:80] for r in recs if r["failure"]})}
    if plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(10, 3.6))
        for key, (pb, rb) in curves.items():
            if not any(pb):
                continue
            for ax, b in zip(axes, (pb, rb)):
                steps = [i for i, v in enumerate(b) if v]
                med = [b[i][1] for i in steps]
                line, = ax.plot(steps, med, label=key)
                ax.fill_between(steps, [b[i][0] for i in steps], [b[i][2] for i in steps], alpha=0.2, color=line.get_color())
        axes[0].set(xlabel="alignment step", ylabel="position error |e_xyz| (mm)", yscale="log",
                    title="position error (cf. seed Figs. 10a / 15a)")
        axes[1].set(xlabel="alignment step", ylabel="largest angle error (deg)", yscale="log",
                    title="orientation error (cf. Figs. 10b / 15b)")
        axes[1].legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(plot, dpi=110)
    return out


def main(argv: list[str]) -> None:
    import percept  # noqa: F401  (chooses MUJOCO_GL before anything imports mujoco)
    import torch

    torch.set_num_threads(1)
    args = dict(a.split("=", 1) for a in argv)
    if "results" in args:
        print(json.dumps(from_results(args["results"], args.get("plot")), indent=1))
        return
    n = int(args.get("episodes", 10))
    start = int(args.get("start", 0))
    ctrls = args.get("controllers", "hybrid_vs,pbvs,hybrid_vs_threshold").split(",")
    perts = args.get("perturb", "hvs_start,hvs_start+lighting").split(",")
    out = Path(args["out"]) if "out" in args else None
    result = {"task": "ring_hvs", "cells": {}}
    if int(args.get("frames", 20)) > 0:
        result["feature_timing"] = feature_timing(int(args.get("frames", 20)))
    for p in perts:
        for c in ctrls:
            recs = []
            for e in range(start, start + n):
                r = run("ring_hvs", c, p, e)
                recs.append(r)
                if out is not None:
                    with open(out, "a") as f:
                        f.write(json.dumps(r) + "\n")
            result["cells"][f"{c} x {p}"] = summarize(recs)
    print(table2(result), file=sys.stderr)
    print(json.dumps(result, indent=1))


#: What the seed publishes for Table 2's layout (its numeric Table 2 entries are not in our copy).
PUBLISHED = {"hybrid_vs": ("about 8 (Fig. 10)", "50/50"), "pbvs": ("about 10 (Fig. 15)", "successful (n not given)"),
             "hybrid_vs_threshold": ("not run", "not run")}


def table2(result: dict) -> str:
    """The seed's Table 2 layout (steps, final position / orientation errors) as markdown, ours
    beside the published figures."""
    lines = ["| method | perturbation | steps to converge (paper) | steps to converge (ours, median) | "
             "alignment error before insertion, mm / deg (ours, median) | success (paper) | success (ours) |",
             "|---|---|---|---|---|---|---|"]
    for key, c in result["cells"].items():
        ctrl, pert = key.split(" x ")
        steps, ok = PUBLISHED.get(ctrl, ("—", "—"))
        fmt = lambda v, f: "—" if v is None else f.format(v)  # noqa: E731
        lines.append(f"| {ctrl} | {pert} | {steps} | {fmt(c['steps_to_converge_median'], '{:.1f}')} "
                     f"({c['converged']}/{c['episodes']} converged) | {fmt(c['align_pos_mm_median'], '{:.3f}')} / "
                     f"{fmt(c['align_angle_deg_median'], '{:.3f}')} | {ok} | {c['success']}/{c['episodes']} |")
    return "\n".join(lines)


if __name__ == "__main__":
    main(sys.argv[1:])
