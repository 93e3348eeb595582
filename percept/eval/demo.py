"""Scripted oracle demo: grasp the round peg from the table, carry it over the hole, insert.

Uses ground truth (this is an *oracle* script, a check of the world, not a
method): object and receptacle poses come from ``env.info()``. Saves a video
from the fixed front camera and prints success and timings.

    python -m percept.eval.demo --part round_peg_round_hole --out outputs/demo
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from percept.control.motion import reached, step_toward
from percept.util.io import write_json_atomic
from percept.geometry.se3 import inv_pose, make_pose
from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.scene import CameraSpec, SceneConfig, default_cameras


def scripted_insertion(env: InsertionEnv, frames: list | None = None, camera: str = "front",
                       max_steps: int = 1200) -> dict:
    """Run grasp -> lift -> carry -> align -> insert with ground truth; return a result dict."""
    dt = 1.0 / env.cfg.control_hz
    part = env.part
    obs = env.reset(0)
    info = env.info()
    T_OG = part.grasp.T_OG
    open_w = min(part.grasp.width + 0.03, 0.11)
    target = obs.T_BE.copy()
    phases = []
    t_wall = time.perf_counter()

    def go(goal: np.ndarray, grip: float, v: float = 0.08, w: float = 0.8, settle: int = 0) -> None:
        nonlocal target, obs
        for _ in range(max_steps):
            target = step_toward(target, goal, dt, v, w)
            obs = env.step(Command(target, grip))
            if frames is not None:
                frames.append(env.renderer.render(env.data, camera).rgb)
            if reached(target, goal):
                break
        for _ in range(settle):
            obs = env.step(Command(target, grip))
            if frames is not None:
                frames.append(env.renderer.render(env.data, camera).rgb)

    T_grasp = info.T_BO @ T_OG
    go(T_grasp @ make_pose(t=[0, 0, 0.06]), open_w); phases.append(("above_object", env.data.time))
    go(T_grasp, open_w, v=0.03); phases.append(("at_grasp", env.data.time))
    go(T_grasp, 0.0, settle=10); phases.append(("grasped", env.data.time))
    go(T_grasp @ make_pose(t=[0, 0, 0.12]), 0.0, v=0.05); phases.append(("lifted", env.data.time))
    info = env.info()
    T_EO = inv_pose(info.T_BE) @ info.T_BO  # true in-hand pose after the grasp (oracle)
    above = info.T_BH @ make_pose(t=[0, 0, 0.03]) @ inv_pose(T_EO)
    go(above, 0.0); phases.append(("above_hole", env.data.time))
    go(info.T_BH @ make_pose(t=[0, 0, 0.003]) @ inv_pose(T_EO), 0.0, v=0.01); phases.append(("aligned", env.data.time))
    # Insert: keep re-aligning laterally on ground truth, descend at 10 mm/s.
    seated_steps = 0
    for _ in range(max_steps):
        info = env.info()
        seated_steps = seated_steps + 1 if info.seated else 0
        if seated_steps >= 10:  # keep pushing 0.5 s after seating so it bottoms out
            break
        T_EO = inv_pose(info.T_BE) @ info.T_BO
        goal = info.T_BH @ part.T_HO_seated @ make_pose(t=[0, 0, -0.003]) @ inv_pose(T_EO)
        target = step_toward(target, goal, dt, 0.01, 0.2)
        obs = env.step(Command(target, 0.0))
        if frames is not None:
            frames.append(env.renderer.render(env.data, camera).rgb)
    phases.append(("inserted", env.data.time))
    info = env.info()
    return {
        "part": part.name,
        "success": bool(info.seated),
        "depth_remaining_mm": 1e3 * info.depth_remaining,
        "lateral_error_mm": 1e3 * info.lateral_error,
        "sim_time_s": float(env.data.time),
        "wall_time_s": time.perf_counter() - t_wall,
        "peak_contact_force_N": info.peak_contact_force,
        "phases": {name: round(t, 3) for name, t in phases},
    }


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="round_peg_round_hole")
    ap.add_argument("--out", default="outputs/demo")
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args(argv)
    cams = default_cameras()
    cams = [c if c.name != "front" else CameraSpec("front", "world", (0.55, -0.35, 0.40), (0.05, -0.05, 0.05),
                                                  fovy=45.0, width=320, height=240) for c in cams]
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=args.part, object_start="table", cameras=cams)))
    frames: list | None = None if args.no_video else []
    result = scripted_insertion(env, frames)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if frames:
        import imageio.v2 as imageio

        from percept.util.io import write_file_atomic

        write_file_atomic(out / "demo.mp4", lambda tmp: imageio.mimsave(tmp, frames[::2], fps=10, macro_block_size=8))
        result["video"] = str(out / "demo.mp4")
    write_json_atomic(out / "result.json", result, indent=2)
    print(json.dumps(result, indent=2))
    env.close()
    return result


if __name__ == "__main__":
    main()
