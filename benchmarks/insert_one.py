"""Insert-One closed-loop benchmark (one JSON object on the last line).

Runs ``--episodes`` episodes of ``--controller`` (default insert_one) per task from the
table start (``--perturb``, default a 30 deg yaw offset in a well-calibrated cell) and
reports, from the controller's own calls (CPU, this process):

* tracker milliseconds per frame (``Tracker.update``, both cameras fused, the
  self-filter included), the table initialisation once per episode, and controller
  milliseconds per control step with the tracker's share left out;
* the tracker's error against ground truth, for this metric only: T_CO in the major
  camera (the believed T_BC^-1 times the tracked T_BO, against the true camera's view of
  the true object) in mm and deg, median and p90, on the table (before the grasp) and in
  the hand (after it); a symmetric part's yaw is folded onto the truth first;
* alignment iterations, the final e_c (believed) and the success count.

    python benchmarks/insert_one.py [--tasks amp15 nema_1_15] [--episodes 2] [--perturb insert_one_table1:yaw_p30]
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import percept  # noqa: F401  (MUJOCO_GL)
import numpy as np


def run(controller: str, task: str, perturb: str, episode: int) -> dict:
    from percept.control.insert_one_grasp import nearest_equivalent
    from percept.eval.catalog import Catalog
    from percept.eval.episode_setup import open_episode
    from percept.geometry.se3 import inv_pose, pose_error

    p_spec = perturb
    if ":" in perturb:  # a perturbation defined inside a suite file
        suite_name, label = perturb.split(":", 1)
        p_spec = next(c.perturb for c in Catalog().suite(suite_name).cells if c.perturb.name == label)
    with open_episode(task, controller, p_spec, episode) as ep:
        env, obs = ep.env, ep.obs
        ctrl = ep.make_controller()
        t0 = time.perf_counter()
        ctrl.reset(obs)
        reset_ms = 1e3 * (time.perf_counter() - t0)
        track_ms: list[float] = []
        update = ctrl.tracker.update

        def timed(*a, **k):
            t = time.perf_counter()
            out = update(*a, **k)
            track_ms.append(1e3 * (time.perf_counter() - t))
            return out

        ctrl.tracker.update = timed
        cam = ctrl.demo.camera
        errs: dict[str, list] = {"table": [], "hand": []}
        step_ms, failure = [], None
        for _ in range(int(60 * env.cfg.control_hz)):
            n0 = len(track_ms)
            t = time.perf_counter()
            try:
                act = ctrl.act(obs)
            except Exception as exc:  # noqa: BLE001 - a lost track ends the episode
                failure = f"{type(exc).__name__}: {exc}"
                break
            step_ms.append(1e3 * (time.perf_counter() - t) - sum(track_ms[n0:]))
            if len(track_ms) > n0 and act.phase not in ("search_descend", "search", "insert", "hold", "done"):
                T_CO = inv_pose(obs.calib[cam].T_BC) @ ctrl.tracker.T_BO
                T_true = inv_pose(env.true_camera_pose(cam)) @ env.object_pose()
                d, a = pose_error(nearest_equivalent(T_CO, T_true, env.part.symmetry), T_true)
                held = getattr(ctrl, "held", True)
                errs["hand" if held else "table"].append((1e3 * d, float(np.rad2deg(a))))
            if act.done:
                break
            obs = env.step(act.command)
            for h in ep.hooks:
                h.after_step(env, obs, ep.rng)
        e_c = ctrl.trace().get("e_c", [])
        return {"reset_ms": reset_ms, "track_ms": track_ms, "step_ms": step_ms, "errs": errs,
                "iterations": len(e_c), "final_e_c": e_c[-1] if e_c else None,
                "success": bool(env.info().seated), "failure": failure}


def _stats(v) -> dict | None:
    v = np.asarray(v, float)
    if v.size == 0:
        return None
    return {"median": round(float(np.median(v)), 3), "p90": round(float(np.percentile(v, 90)), 3), "n": int(v.size)}


DEFAULT_PERTURB = "insert_one_table1:yaw_p30"


def summarize(runs: list[dict]) -> dict:
    """The JSON entry of one task's episodes (see the module docstring)."""
    res = {"episodes": len(runs), "successes": sum(r["success"] for r in runs),
           "failures": [r["failure"] for r in runs if r["failure"]],
           "tracker_ms_per_frame": _stats([x for r in runs for x in r["track_ms"][1:]]),
           "reset_ms (table initialisation)": _stats([r["reset_ms"] for r in runs]),
           "controller_ms_per_step_without_tracker": _stats([x for r in runs for x in r["step_ms"]]),
           "alignment_iterations_median": float(np.median([r["iterations"] for r in runs])),
           "final_e_c_median": _stats([r["final_e_c"] for r in runs if r["final_e_c"] is not None])}
    for where in ("table", "hand"):
        e = np.array([x for r in runs for x in r["errs"][where]]).reshape(-1, 2)
        res[f"tracker_err_{where}_mm"] = _stats(e[:, 0])
        res[f"tracker_err_{where}_deg"] = _stats(e[:, 1])
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="insert_one")
    ap.add_argument("--tasks", nargs="+", default=["amp15", "nema_1_15", "spur_gear_shaft"])
    ap.add_argument("--perturb", default=DEFAULT_PERTURB)
    ap.add_argument("--episodes", type=int, default=2)
    a = ap.parse_args()
    out: dict = {"controller": a.controller, "perturb": a.perturb, "episodes_per_task": a.episodes}
    for task in a.tasks:
        out[task] = summarize([run(a.controller, task, a.perturb, e) for e in range(a.episodes)])
        print(f"{task}: {json.dumps(out[task])}", file=sys.stderr, flush=True)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
