"""Evaluation throughput: episodes/s with jobs=1 and jobs=2 on the same cells, and the wall time
of ``python eval.py`` (the default suite, all cores, from scratch).

    python benchmarks/eval.py [--suite default] [--episodes N] [--skip-default]

The last line printed is JSON.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import percept  # noqa: F401 - chooses the offscreen GL backend (the one place MUJOCO_GL is set)

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--suite", default="default", help="cells for the jobs=1 / jobs=2 comparison")
    ap.add_argument("--episodes", type=int, default=None, help="override episodes per cell")
    ap.add_argument("--skip-default", action="store_true", help="do not time `python eval.py`")
    args = ap.parse_args()

    from percept.eval import Catalog, run_suite

    suite = Catalog(ROOT / "configs").suite(args.suite, episodes=args.episodes)
    n = sum(c.episodes for c in suite.cells)
    out: dict = {"suite": args.suite, "cells": len(suite.cells), "episodes": n, "cpu_count": os.cpu_count(),
                 "loadavg_start": round(os.getloadavg()[0], 2)}
    with tempfile.TemporaryDirectory() as tmp:
        recs = {}
        for jobs in (1, 2):
            t0 = time.perf_counter()
            recs[jobs] = run_suite(suite, Path(tmp) / f"jobs{jobs}", jobs=jobs, progress=False)
            wall = time.perf_counter() - t0
            out[f"jobs{jobs}_wall_s"] = round(wall, 2)
            out[f"jobs{jobs}_episodes_per_s"] = round(n / wall, 3)
            print(f"jobs={jobs}: {n} episodes in {wall:.1f} s ({n / wall:.2f} episodes/s)", file=sys.stderr)
        out["speedup_jobs2"] = round(out["jobs1_wall_s"] / out["jobs2_wall_s"], 3)
        busy = sum(r["wall_time_s"] for r in recs[2])
        out["jobs2_overhead_s"] = round(out["jobs2_wall_s"] - busy / 2, 2)  # pool start-up + tail imbalance
        strip = lambda rs: sorted(json.dumps({k: v for k, v in r.items() if k not in ("wall_time_s", "video")},  # noqa: E731
                                             sort_keys=True) for r in rs)
        a, b = strip(recs[1]), strip(recs[2])
        out["identical_records"] = a == b
        out["differing_records"] = len(set(a) ^ set(b)) // 2
        out["success_rate"] = round(sum(r["success"] for r in recs[1]) / max(1, n), 3)
        if not args.skip_default:
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, str(ROOT / "eval.py"), f"out={tmp}/default", "progress=false"],
                                  cwd=tmp, capture_output=True, text=True)
            out["default_suite_wall_s"] = round(time.perf_counter() - t0, 2)
            out["default_suite_ok"] = proc.returncode == 0
            if proc.returncode:
                print(proc.stdout[-2000:], proc.stderr[-2000:], file=sys.stderr)
            else:
                s = json.loads((Path(tmp) / "default" / "summary.json").read_text())
                out["default_suite_episodes"] = s["episodes"]
    out["loadavg_end"] = round(os.getloadavg()[0], 2)  # other work on the machine skews the timings
    print(json.dumps(out))


if __name__ == "__main__":
    main()
