"""Simulator benchmark: physics steps/s per part pair, render ms/frame, one scripted insertion.

    python benchmarks/sim.py [--parts round_peg_round_hole ...] [--quick]

Prints progress to stderr and one JSON object as the last line of stdout.
Physics: the env inserting the part straight down from the aligned in-hand pose at
80 mm/s (set-point) and pressing it seated with 30 N, 3 s of sim time in all;
``env_steps_per_s`` counts env.step overhead (set-point interpolation, checks,
contact bookkeeping), ``raw_steps_per_s_pressed`` times mj_step alone from the
pressed, seated state. Single process, so both are per core.
``raw_steps_per_s_pressed_cpu`` divides by the process's CPU time instead of wall time, and
each raw figure is the best of ``--repeats`` runs of 2000 steps: on a machine shared with
other jobs the wall-clock rate drops with the load, the CPU-time rate much less.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import percept  # noqa: F401  (first: sets MUJOCO_GL before mujoco loads)
import mujoco
import numpy as np

from percept.eval.demo import scripted_insertion
from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.parts import part_names
from percept.sim.scene import CameraSpec, SceneConfig, default_cameras


def physics(part: str, sim_s: float, press_N: float = 30.0, repeats: int = 3) -> dict:
    """Approach, insert and press the seated part with ``press_N`` (the set-point below the
    seated pose by press_N / K_z), then hold: ``sim_s`` of sim time in all. The raw rate is
    timed from the pressed, seated state (the contact-heaviest moment of an insertion)."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=part)))
    obs = env.reset(0)
    T = obs.T_BE.copy()
    z_end = T[2, 3] - env.cfg.approach_height - env.part.insertion_depth - press_N / env.cfg.scene.impedance.K_t[2]
    n = int(sim_s * env.cfg.control_hz)
    t0 = time.perf_counter()
    for _ in range(n):
        T = T.copy()
        T[2, 3] = max(z_end, T[2, 3] - 0.080 / env.cfg.control_hz)
        obs = env.step(Command(T, 0.0))
    env_rate = n * env.n_steps / (time.perf_counter() - t0)
    info = env.info()
    walls, cpus = [], []
    for _ in range(repeats):
        snap = mujoco.MjData(env.model)
        mujoco.mj_copyData(snap, env.model, env.data)
        t0, c0 = time.perf_counter(), time.process_time()
        mujoco.mj_step(env.model, snap, nstep=2000)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    raw_rate, raw_cpu = 2000 / min(walls), 2000 / max(min(cpus), 1e-9)
    return {"env_steps_per_s": round(env_rate), "raw_steps_per_s_pressed": round(raw_rate),
            "raw_steps_per_s_pressed_cpu": round(raw_cpu),
            "contacts_pressed": int(snap.ncon), "seated": bool(info.seated),
            "press_force_N": round(float(info.object_contact_force), 1),
            "peak_penetration_mm": round(1e3 * float(info.peak_penetration), 4)}


def rendering(repeats: int) -> dict:
    out = {}
    for w, h in ((128, 96), (320, 240), (640, 480)):
        cams = [CameraSpec(c.name, preset=c.preset, width=w, height=h) for c in default_cameras()]
        env = InsertionEnv(EnvConfig(scene=SceneConfig(cameras=cams, distractors=4)))
        env.reset(0)
        r = env.renderer
        r.render(env.data, "hand", rgb=True, depth=True, seg=True)  # warm up the context
        row = {}
        for mode in ("rgb", "depth", "seg"):
            t0 = time.perf_counter()
            for _ in range(repeats):
                r.render(env.data, "hand", rgb=mode == "rgb", depth=mode == "depth", seg=mode == "seg")
            row[f"{mode}_ms"] = round(1e3 * (time.perf_counter() - t0) / repeats, 2)
        t0 = time.perf_counter()
        for _ in range(repeats):
            r.render(env.data, "hand", rgb=True, depth=True)
        row["rgbd_ms"] = round(1e3 * (time.perf_counter() - t0) / repeats, 2)
        out[f"{w}x{h}"] = row
        env.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", nargs="*", default=None)
    ap.add_argument("--quick", action="store_true", help="fewer render repeats, 2 s of physics")
    ap.add_argument("--repeats", type=int, default=3, help="raw timing: best of this many runs of 2000 steps")
    ap.add_argument("--physics-only", action="store_true", help="skip rendering and the scripted insertion")
    args = ap.parse_args()
    parts = args.parts or part_names()
    result = {"mujoco": mujoco.__version__, "physics": {}, "render": {}}
    for p in parts:
        print(f"physics {p}", file=sys.stderr)
        result["physics"][p] = physics(p, 2.0 if args.quick else 3.0, repeats=args.repeats)
    rates = [v["raw_steps_per_s_pressed"] for v in result["physics"].values()]
    result["physics_min_raw_steps_per_s_pressed"] = int(np.min(rates))
    result["physics_min_raw_steps_per_s_pressed_cpu"] = int(np.min([v["raw_steps_per_s_pressed_cpu"]
                                                                    for v in result["physics"].values()]))
    if args.physics_only:
        print(json.dumps(result))
        return
    print("rendering", file=sys.stderr)
    result["render"] = rendering(10 if args.quick else 50)
    print("scripted insertion", file=sys.stderr)
    env = InsertionEnv(EnvConfig(scene=SceneConfig(object_start="table")))
    t0 = time.perf_counter()
    demo = scripted_insertion(env)
    result["scripted_insertion"] = {"part": demo["part"], "success": demo["success"],
                                    "sim_time_s": round(demo["sim_time_s"], 2),
                                    "wall_time_s": round(time.perf_counter() - t0, 2)}
    print(json.dumps(result))


if __name__ == "__main__":
    main()
