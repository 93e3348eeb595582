"""Control-loop benchmark of the vision controllers (one JSON object on the last line).

For each controller (default: ea_ctfvs, end_to_end) on the D-sub tasks, runs ``--episodes``
episodes under a perturbation (default ``alignment_15cm+distractors``) and reports, from the
controller's own calls (CPU, the networks on ``threads`` torch threads):

* milliseconds per control step, by wall clock and (``*_cpu``) by the process's CPU time (the
  figure that holds on a shared or throttled machine): ``detect_vision`` / ``register_vision`` (coarse perception:
  detector + keypoint frame, or ICP), ``fine_vision`` (a servo step: detector + Siamese net),
  ``motion`` (steps that only move the set-point), median and p95, the first call of each
  (torch warm-up) left out;
* servo iterations (median) and how many episodes converged under the thresholds;
* the true bottleneck error when the insertion starts (ground truth, for this metric only):
  position (mm) and angle (deg) of the end-effector against the true bottleneck pose,
  median over episodes; ``bottleneck_planned_err_*``: the same for the pose the final move
  starts from (EA-CTFVS: the end-effector after ``descend=taught``'s turn about the net's
  pivot, the seated target lifted by the bottleneck height), also split about the true hole
  axis into lateral and axial mm, tilt and yaw deg (``bottleneck_planned_lateral_mm`` ...: the
  move presses on along the axis, so the axial part does not decide the insertion); and the
  success count;
* ``coarse_pivot_err_*`` / ``servo_pivot_err_*``: the same truth when the coarse move has
  settled and when the Siamese loop hands over to the final alignment, taken at the net's
  pivot (the receptacle as the hand sees it; mm, and the angle in deg), median.

Episodes are eval.py's (:func:`percept.eval.episode_setup.open_episode`: the same seeds,
perturbation draws and hooks).

For the hybrid visual servoing controllers (``hybrid_vs``, ``pbvs``, ``hybrid_vs_threshold``,
seed 002) the entry comes from ``benchmarks/hybrid_vs.py`` on their own task ``ring_hvs``
(perturbation ``hvs_start``, ``--tasks`` / ``--perturb`` do not apply): feature extraction ms
per frame (U-Net + ring features, the controller's trace), alignment steps to converge
(median, 0.1 mm / 0.1 deg) and the true alignment error before insertion.


``dlr_pf`` is not run in episodes here: its entry is the particle-filter step with 320 samples
on one thread (``benchmarks/particle_filter.py``'s synthetic insertion on the three DLR pairs,
pinned to one CPU): wall and CPU milliseconds per step in contact, and the rate that gives.

The Insert-One controllers (``insert_one``, ``insert_one_dc``, ``insert_one_wo_ics``, seed 000)
take their entry from ``benchmarks/insert_one.py`` on amp15 from the table at a 30 deg offset
(``--tasks`` / ``--perturb`` do not apply): tracker ms per frame, its error in the loop against
ground truth (table / in hand), controller ms per step without the tracker.

    python benchmarks/control.py [--controllers ea_ctfvs end_to_end hybrid_vs] [--tasks dsub_a1] [--episodes 3]
    python benchmarks/control.py --controllers dlr_pf insert_one   # the DLR filter step; Insert-One in the loop
"""
from __future__ import annotations

import os

# one BLAS thread, as eval.py's workers run (percept/util/pool.py) and as "one CPU core" means:
# with OpenBLAS's default two threads a loaded machine spent 2.6x the CPU time on the face
# plane's RANSAC (14.5 against 5.5 ms), and the process CPU time counts both threads
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import yaml  # noqa: E402

import percept  # noqa: E402,F401  (MUJOCO_GL)


def _split_error(T: np.ndarray, goal: np.ndarray) -> tuple[float, float, float, float]:
    """(lateral mm, |axial| mm, tilt deg, |yaw| deg) of pose T against goal, about goal's z
    (the hole axis at the bottleneck): the move presses on along the axis, so the axial part
    does not decide the insertion, the lateral part and the yaw do."""
    delta = T[:3, 3] - goal[:3, 3]
    z = goal[:3, 2]
    axial = float(delta @ z)
    R = goal[:3, :3].T @ T[:3, :3]
    tilt = float(np.degrees(np.arccos(np.clip(R[2, 2], -1.0, 1.0))))
    yaw = float(np.degrees(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1])))
    return 1e3 * float(np.linalg.norm(delta - axial * z)), 1e3 * abs(axial), tilt, abs(yaw)


def run(controller: str, task: str, perturb: str, episode: int, params: dict | None = None) -> dict:
    from percept.eval.episode_setup import open_episode
    from percept.geometry.se3 import error_in_frame, pose_error
    from percept.sim.parts.poses import bottleneck_pose

    with open_episode(task, controller, perturb, episode, params) as ep:
        env, obs = ep.env, ep.obs
        try:
            ctrl = ep.make_controller()
        except Exception as exc:  # noqa: BLE001 - e.g. no bottleneck of this part: counted, not fatal
            return {"ms": {}, "bottleneck_err": None, "iterations": None, "converged": False, "success": False,
                    "failure": f"setup: {type(exc).__name__}: {exc}"}
        ctrl.reset(obs)
        ms: dict[str, list[float]] = {}
        bn_err, bn_plan, failure, seen = None, None, None, set()
        stages: dict[str, tuple[float, float]] = {}
        bn = getattr(ctrl, "bn", None)
        star = None if bn is None else env.receptacle_pose() @ bottleneck_pose(env.part, bn.height, 0.0)
        for _ in range(int(60 * env.cfg.control_hz)):
            phase_before = getattr(ctrl, "phase", "")
            n_vision = sum(len(v) for v in ctrl.trace().values())
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                act = ctrl.act(obs)
            except Exception as exc:  # noqa: BLE001 - a perception failure ends the episode
                failure = f"{type(exc).__name__}: {exc}"
                break
            dt_ms, cpu_ms = 1e3 * (time.perf_counter() - t0), 1e3 * (time.process_time() - c0)
            key = "motion"
            if phase_before in ("detect", "register") or sum(len(v) for v in ctrl.trace().values()) > n_vision:
                key = f"{phase_before}_vision"  # a step that ran the networks (or ICP)
            if key in seen or key == "motion":
                ms.setdefault(key, []).append(dt_ms)
                ms.setdefault(f"{key}_cpu", []).append(cpu_ms)
            seen.add(key)  # the first call of each vision kind warms torch up: not a control-rate figure
            for stage, (a, b) in STAGES.items():  # the true error at the net's pivot after each stage
                if star is not None and stage not in stages and phase_before == a and getattr(ctrl, "phase", "") == b:
                    d, w = error_in_frame(env.info().T_BE, star, getattr(ctrl, "pivot_E", None))
                    stages[stage] = (1e3 * float(np.linalg.norm(d)), float(np.rad2deg(np.linalg.norm(w))))
            if bn_err is None and getattr(ctrl, "phase", "") == "insert":
                h = getattr(ctrl, "bn").height
                goal = env.receptacle_pose() @ bottleneck_pose(env.part, h, 0.0)
                d, a = pose_error(env.info().T_BE, goal)  # the true end-effector pose
                bn_err = (1e3 * d, float(np.rad2deg(a)))
                if getattr(ctrl, "T_seated", None) is not None:  # the pose the final move starts from
                    T_plan = ctrl.T_seated.copy()
                    T_plan[:3, 3] += h * np.asarray(ctrl.up, float)
                    d, a = pose_error(T_plan, goal)
                    bn_plan = (1e3 * d, float(np.rad2deg(a)), *_split_error(T_plan, goal))
            if act.done:
                break
            obs = env.step(act.command)
        info = env.info()
        return {"ms": ms, "bottleneck_err": bn_err, "bottleneck_planned_err": bn_plan, "iterations": getattr(ctrl, "iteration", None),
                "converged": bool(getattr(ctrl, "converged", False)), "success": bool(info.seated), "failure": failure,
                "stages": stages}


HVS = ("hybrid_vs", "pbvs", "hybrid_vs_threshold")
#: EA-CTFVS stages whose end the run records (phase before -> after): the coarse move settled,
#: the Siamese loop handing over to the final alignment
STAGES = {"coarse": ("coarse", "fine"), "servo": ("fine", "align")}


def hybrid_vs_entry(controller: str, episodes: int) -> dict:
    """The seed-002 figures of ``controller`` from benchmarks/hybrid_vs.py (same episodes)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("hvs_bench", Path(__file__).with_name("hybrid_vs.py"))
    hvs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hvs)
    recs = [hvs.run("ring_hvs", controller, "hvs_start", e) for e in range(episodes)]
    s = hvs.summarize(recs)
    return {"task": "ring_hvs", "perturb": "hvs_start", "episodes": s["episodes"], "successes": s["success"],
            "failures": s["failures"], "feature_ms_per_frame_median": s["feature_ms_median"],
            "steps_to_converge_median": s["steps_to_converge_median"], "converged": s["converged"],
            "align_pos_mm_median": s["align_pos_mm_median"], "align_angle_deg_median": s["align_angle_deg_median"]}


def dlr_filter_entry(samples: int = 320) -> dict:
    """The dlr_pf entry: filter step ms with ``samples`` samples on one CPU (see the docstring;
    run with OMP_NUM_THREADS=1 so that numpy's BLAS uses one thread too: reported)."""
    import os
    import sys

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import particle_filter as pfb

    keep = os.sched_getaffinity(0) if hasattr(os, "sched_setaffinity") else None
    try:
        if keep:
            os.sched_setaffinity(0, {sorted(keep)[0]})
        parts = {name: pfb.run(name, samples, 0) for name in pfb.PARTS}
    finally:
        if keep:
            os.sched_setaffinity(0, keep)
    keys = ("contact_ms_mean", "contact_cpu_ms_mean", "seated_cpu_ms_median", "hz_in_contact", "hz_in_contact_cpu",
            "free_ms_median")
    return {"samples": samples, "one_cpu": bool(keep), "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS"),
            "per_part": {n: {k: v[k] for k in keys} for n, v in parts.items()},
            "hz_in_contact_cpu_min": min(v["hz_in_contact_cpu"] for v in parts.values())}


INSERT_ONE = ("insert_one", "insert_one_dc", "insert_one_wo_ics")


def insert_one_entry(controller: str, episodes: int) -> dict:
    """The seed-000 figures of ``controller`` from benchmarks/insert_one.py (amp15, table, 30 deg)."""
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location("io_bench", Path(__file__).with_name("insert_one.py"))
    iob = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(iob)
    return iob.summarize([iob.run(controller, "amp15", iob.DEFAULT_PERTURB, e) for e in range(episodes)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", nargs="+", default=["ea_ctfvs", "end_to_end", "hybrid_vs"])
    ap.add_argument("--tasks", nargs="+", default=["dsub_a1", "dsub_a2", "dsub_a3"])
    ap.add_argument("--perturb", default="alignment_15cm+distractors")
    ap.add_argument("--episodes", type=int, default=2)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="controller params over the config file's (YAML values), e.g. --set align_refine=0")
    a = ap.parse_args()
    overrides = {}
    for kv in a.set:
        if "=" not in kv:
            raise SystemExit(f"--set takes KEY=VALUE, got {kv!r}")
        k, v = kv.split("=", 1)
        overrides[k] = yaml.safe_load(v)
    out: dict = {"perturb": a.perturb, "episodes_per_task": a.episodes, "blas_threads": os.environ.get("OPENBLAS_NUM_THREADS"),
                 **({"set": overrides} if overrides else {})}
    for c in a.controllers:
        entry = {**{h: lambda c=c: hybrid_vs_entry(c, a.episodes) for h in HVS},
                 **{i: lambda c=c: insert_one_entry(c, a.episodes) for i in INSERT_ONE},
                 "dlr_pf": dlr_filter_entry}.get(c)
        if entry is not None:  # a controller with its own benchmark
            out[c] = entry()
            print(f"{c}: {json.dumps(out[c])}", flush=True)
            continue
        runs = [run(c, t, a.perturb, e, overrides) for t in a.tasks for e in range(a.episodes)]
        ms: dict[str, list[float]] = {}
        for r in runs:
            for k, v in r["ms"].items():
                ms.setdefault(k, []).extend(v)
        errs = np.array([r["bottleneck_err"] for r in runs if r["bottleneck_err"] is not None]).reshape(-1, 2)
        plan = np.array([r.get("bottleneck_planned_err") for r in runs if r.get("bottleneck_planned_err") is not None]).reshape(-1, 6)
        its = [r["iterations"] for r in runs if r["iterations"] is not None]
        out[c] = {"episodes": len(runs), "successes": sum(r["success"] for r in runs),
                  "failures": [r["failure"] for r in runs if r["failure"]],
                  "ms_per_step": {k: {"median": round(float(np.median(v)), 2), "p95": round(float(np.percentile(v, 95)), 2),
                                      "n": len(v)} for k, v in ms.items()},
                  "servo_iterations_median": float(np.median(its)) if its else None,
                  "converged": sum(r["converged"] for r in runs),
                  "bottleneck_err_mm_median": round(float(np.median(errs[:, 0])), 3) if len(errs) else None,
                  "bottleneck_err_deg_median": round(float(np.median(errs[:, 1])), 3) if len(errs) else None,
                  "bottleneck_planned_err_mm_median": round(float(np.median(plan[:, 0])), 3) if len(plan) else None,
                  "bottleneck_planned_err_deg_median": round(float(np.median(plan[:, 1])), 3) if len(plan) else None,
                  **{f"bottleneck_planned_{k}_median": round(float(np.median(plan[:, i])), 3) if len(plan) else None
                     for i, k in enumerate(("lateral_mm", "axial_mm", "tilt_deg", "yaw_deg"), start=2)},
                  "bottleneck_planned_lateral_mm_max": round(float(np.max(plan[:, 2])), 3) if len(plan) else None,
                  **{f"{st}_pivot_err_{u}_median": round(float(np.median(v)), 3) if v else None
                     for st in STAGES for i, u in enumerate(("mm", "deg"))
                     for v in [[r["stages"][st][i] for r in runs if st in r.get("stages", {})]]}}
        print(f"{c}: {json.dumps(out[c])}", flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
