"""Final position error of the dlr_pf hole estimate against ground truth, from an eval run.

    python benchmarks/dlr_estimate.py outputs/eval/dlr_moving_hole/results.jsonl

The controller's trace holds its estimate (est_x/y/z_mm, world) per control step; the true
hole origin follows from the suite's configuration: the nominal receptacle pose (H at the
table origin, ``z_H_mm`` above the table top: 70 mm for the DLR blocks) and, for the
``moving`` perturbation, the moving_receptacle defaults (still for 1 s, then 2 mm/s along +x
for at most 100 mm). Prints one JSON object per (task, perturbation): episodes, successes,
and the final estimate error (Euclidean, mm) min / max / mean, also of its lateral (xy) and
z parts, over all episodes and over the successful ones, of the weighted mean and (``rigid_*``,
when the trace has ``est_rigid_*``) of the rigid-contact estimate; with the traces of
``benchmarks/dlr_eval_grasp.py`` also ``slip_successful`` (the true in-hand offset of the peg
tip, world: no likelihood sees it) and ``rigid_held_successful`` (the rigid estimate's error
relative to the peg as held, i.e. plus that offset: what the filter itself gets wrong); and
the median filter step time (ms)
once the peg is past the fifth path frame (near or in contact; wall time of the eval machine).
"""
from __future__ import annotations

import argparse
import json
from collections import defaultdict

import numpy as np


def true_hole_mm(t: float, moving: bool, z_H_mm: float) -> np.ndarray:
    x = min(max(t - 1.0, 0.0) * 2.0, 100.0) if moving else 0.0
    return np.array([x, 0.0, z_H_mm])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("results")
    ap.add_argument("--controller", default="dlr_pf")
    ap.add_argument("--z_H_mm", type=float, default=70.0)
    a = ap.parse_args()
    rows = defaultdict(list)
    times = defaultdict(list)
    for line in open(a.results):
        r = json.loads(line)
        if r["controller"] != a.controller or "est_x_mm" not in r.get("trace", {}):
            continue
        tr = r["trace"]
        truth = true_hole_mm(r["sim_time_s"], r["perturbation"] == "moving", a.z_H_mm)
        est = np.array([tr["est_x_mm"][-1], tr["est_y_mm"][-1], tr["est_z_mm"][-1]])
        # the rigid-contact estimate (StepReport.estimate_rigid: the virtual penetration removed), if traced
        rig = np.array([tr[f"est_rigid_{a}_mm"][-1] for a in "xyz"]) if "est_rigid_x_mm" in tr else np.full(3, np.nan)
        # the error of the estimate relative to the peg as the filter believes it held: the true
        # in-hand offset s (world, from benchmarks/dlr_eval_grasp.py) puts a perfect filter at
        # truth - s, so est - truth + s is what the filter itself gets wrong
        slip = np.array([tr[f"slip_{a}_mm"][-1] for a in "xyz"]) if "slip_x_mm" in tr else np.full(3, np.nan)
        rows[(r["task"], r["perturbation"])].append((bool(r["success"]), est - truth, rig - truth, rig - truth + slip, slip))
        # filter step times once the peg is on the path past its first frames (in or near contact)
        ms = np.array(tr["filter_ms"])[np.nan_to_num(np.array(tr["path_index"]), nan=-1) >= 5]
        times[(r["task"], r["perturbation"])].extend(ms[::4].tolist())  # one per filter step
    out = {}
    for (task, pert), v in sorted(rows.items()):
        def stats(errs):
            e = np.array(errs).reshape(-1, 3)
            e = e[np.isfinite(e).all(axis=1)]
            if not len(e):
                return None
            n, lat = np.linalg.norm(e, axis=1), np.linalg.norm(e[:, :2], axis=1)
            return {"n": len(e), "min": float(n.min()), "max": float(n.max()), "mean": float(n.mean()),
                    "lateral_mean": float(lat.mean()), "z_mean": float(e[:, 2].mean())}
        out[f"{task}/{pert}"] = {"episodes": len(v), "successes": sum(s[0] for s in v),
                                 "all": stats([e[1] for e in v]), "successful": stats([e[1] for e in v if e[0]]),
                                 "rigid_all": stats([e[2] for e in v]),
                                 "rigid_successful": stats([e[2] for e in v if e[0]]),
                                 "rigid_held_successful": stats([e[3] for e in v if e[0]]),
                                 "slip_successful": stats([e[4] for e in v if e[0]]),
                                 "filter_ms_median_on_path": float(np.median(times[(task, pert)])) if times[(task, pert)] else None}
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
