"""Particle-filter benchmark: step time with 320 samples on one core, per DLR part pair.

    python benchmarks/particle_filter.py [--parts round_peg_round_hole ...] [--samples 320] [--repeats 1]

Prints progress to stderr and one JSON object as the last line of stdout. One process,
BLAS limited to one thread and, where the OS allows, pinned to one CPU. Each run is a
synthetic insertion (the measurements of tests/perception/test_particle_filter.py: the
contact model's wrench at the true hole and its projection, with noise): 5 steps with
the peg away from the hole ("free"), the peg descending through the opening ("entry",
tip above 10 mm into the hole), inside it ("inserted") and pressing on the floor
("seated"), with dlr_pf's tactile comparison (``DlrConfig``: friction cone, sigma_force,
sigma_normal; the other filter settings the seed's defaults). Step times (ms) include propagation with the bridge test, both likelihoods
and resampling, by wall clock and by the thread's CPU time (``*_cpu_*``: the figure that holds
on a shared machine); the voxel map / point shell build is timed apart (cached after it).
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from percept.control.dlr import DlrConfig  # noqa: E402
from percept.geometry.camera import Intrinsics  # noqa: E402
from percept.perception.contact_model import ContactModel  # noqa: E402
from percept.perception.particle_filter import FilterParams, ParticleFilter, PinholeCamera  # noqa: E402
from percept.sim.parts import dlr  # noqa: E402

PARTS = {"round_peg_round_hole": dlr.round_peg_round_hole, "square_peg_square_hole": dlr.square_peg_square_hole,
         "round_peg_square_hole": dlr.round_peg_square_hole}


def _camera() -> PinholeCamera:
    T_BC = np.eye(4)
    T_BC[:3, :3] = np.diag([1.0, -1.0, -1.0])
    T_BC[:3, 3] = [0.5, 0.0, 1.0]
    return PinholeCamera(Intrinsics.from_fovy(40, 1620, 1220), T_BC)


def run(part_name: str, samples: int, seed: int) -> dict:
    part = PARTS[part_name]()
    t0 = time.perf_counter()
    ContactModel.from_part(part)
    build_s = time.perf_counter() - t0
    cam = _camera()
    rng = np.random.default_rng(seed)
    hole = np.array([0.52, 0.03, 0.0])
    # the tactile comparison dlr_pf runs (friction cone, its sigmas), the rest the seed's defaults
    d = DlrConfig()
    params = FilterParams(n_samples=samples, friction_mu=d.friction_mu, sigma_force=d.sigma_force,
                          sigma_normal=d.sigma_normal)
    pf = ParticleFilter.for_part(part, cam, params, seed=seed)
    pf.initialise_from_detection(cam.project(hole[None])[0] + rng.normal(0, 2.0, 2), 0.0)
    depth = part.insertion_depth
    phases: dict[str, list[float]] = {"free": [], "entry": [], "inserted": [], "seated": []}
    cpu: dict[str, list[float]] = {name: [] for name in phases}  # the thread's CPU time per step
    k = 0
    while True:
        k += 1
        if k <= 5:
            tip, phase = hole + [0.15, 0.0, 0.1], "free"
        else:
            z = 0.006 - 0.003 * (k - 5)
            if z < -depth - 0.4e-3 and len(phases["seated"]) >= 8:
                break
            z = max(z, -depth - 0.4e-3)
            tip = hole + [0.0, 0.0, z]
            phase = "entry" if z > -0.01 else ("inserted" if z > -depth else "seated")
        T = np.eye(4)
        T[:3, 3] = tip
        w = pf.model.evaluate(T, hole[None]).wrench[0] + rng.normal(0, [0.5] * 3 + [0.02] * 3)
        uv = cam.project(hole[None])[0] + rng.normal(0, 2.0, 2)
        if np.linalg.norm(uv - cam.project(tip[None])[0]) < 100:
            uv = None
        c0 = time.thread_time()
        r = pf.step(0.2 * k, T, w, uv)
        phases[phase].append(r.ms)
        cpu[phase].append(1e3 * (time.thread_time() - c0))
    err = np.linalg.norm(r.estimate - hole)
    out = {"build_s": round(build_s, 2), "shell_points": len(pf.model.shell.points),
           "final_error_mm": round(1e3 * float(err), 3)}
    all_ms = []
    for name, ms in phases.items():
        all_ms += ms
        out[f"{name}_ms_median"] = round(float(np.median(ms)), 1)
        out[f"{name}_ms_max"] = round(float(np.max(ms)), 1)
    out["contact_ms_mean"] = round(float(np.mean(phases["entry"] + phases["inserted"] + phases["seated"])), 1)
    out["hz_in_contact"] = round(1e3 / out["contact_ms_mean"], 1)
    contact_cpu = cpu["entry"] + cpu["inserted"] + cpu["seated"]
    out["contact_cpu_ms_mean"] = round(float(np.mean(contact_cpu)), 1)
    out["seated_cpu_ms_median"] = round(float(np.median(cpu["seated"])), 1)
    out["hz_in_contact_cpu"] = round(1e3 / out["contact_cpu_ms_mean"], 1)
    out["steps"] = len(all_ms)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", nargs="+", default=list(PARTS), choices=list(PARTS))
    ap.add_argument("--samples", type=int, default=320)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    pinned = False
    if hasattr(os, "sched_setaffinity"):
        try:
            os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
            pinned = True
        except OSError:
            pass
    result = {"samples": args.samples, "pinned_one_cpu": pinned, "target_hz": 20, "parts": {}}
    for name in args.parts:
        print(f"[pf bench] {name} ...", file=sys.stderr, flush=True)
        result["parts"][name] = run(name, args.samples, args.seed)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
