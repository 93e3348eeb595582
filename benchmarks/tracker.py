"""Tracker benchmark: ms per frame and error against ground truth, with and without the region term.

    python benchmarks/tracker.py [--part amp15] [--frames 60] [--size 320] [--quick]

Two rendered sequences of the part (D435-like depth noise: 1 mm, 2 % dropout), seen by
two fixed world cameras 0.3 m away (``percept.perception.tracker_testing``):

* ``table``: the part stands on the table at a random yaw, is found by the global
  initialisation, then slides along an arc while turning (0.7 mm and 1 deg per frame)
  and finally rises and tilts (0.5 mm and 0.3 deg per frame): 25 mm, 36 deg, 12 mm and
  7 deg over 60 frames;
* ``in_hand``: the same path with the gripper holding the part at its grasp pose (it hides
  about half of the part's pixels), started from ground truth perturbed by 3 mm / 3 deg;
  also with the self-filter (``+self_filter``: the hand's pixels masked out from its CAD
  and the measured end-effector pose, :mod:`percept.perception.hand_mask`), as the
  Insert-One controllers track.

Each sequence runs with depth + region (ICG's schedule), with depth + region and the last
two searches on depth alone (``depth_final``: ``TrackerConfig(depth_only_final=2)``), with
that and the depth fit after each update (``fit``: ``fit_gates_m=FIT_GATES``, one
re-rendering ICP iteration; the Insert-One controllers' setting) and with depth only, with
both cameras and with the first alone. Frames are rendered once beforehand; only the tracker is timed: wall ms
and CPU ms (process time) per frame. Errors: translation (mm) and rotation (deg) of
T_BO against the simulator's ground truth (``pose_error``), median and 90th percentile
over the frames. Prints progress to stderr and one JSON object as the last line of stdout.
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import percept  # noqa: F401  (first: sets MUJOCO_GL before mujoco loads)
import numpy as np

from percept.geometry.se3 import make_pose, pose_error
from percept.geometry.so3 import rot_x, rot_z
from percept.perception.hand_mask import hand_mask
from percept.perception.tracker import Tracker, TrackerConfig
from percept.perception.tracker_init import initialise_on_table
from percept.perception.tracker_model import build_view_model, concat_meshes
from percept.perception.tracker_testing import LOOK_AT, perturb, show, tracker_cameras, tracking_env
from percept.sim.cameras import DepthNoise


#: The depth fit's gates (m) in the ``fit`` mode: one projective ICP iteration per frame.
FIT_GATES = (0.003,)

#: Motion per frame along the path: slide (m), yaw (rad), lift (m), tilt (rad).
SLIDE, YAW, LIFT, TILT = 0.0007, np.deg2rad(1.0), 0.0005, np.deg2rad(0.3)


def path(n: int, yaw0: float) -> list[np.ndarray]:
    """T_BO along the benchmark path, ``n`` frames: the first 60 % slide along an arc on
    the table while turning, the rest lift and tilt (per-frame steps SLIDE, YAW, LIFT, TILT)."""
    out = []
    n_slide = int(round(0.6 * n))
    for k in range(n):
        ks, kl = min(k, n_slide), max(0, k - n_slide)
        x = LOOK_AT[0] - 0.01 + SLIDE * ks
        y = LOOK_AT[1] + 0.01 * np.sin(np.pi * ks / max(n_slide, 1))
        R = rot_z(yaw0 + YAW * ks) @ rot_x(TILT * kl)
        out.append(make_pose(R, [x, y, LIFT * kl]))
    return out


def render(env, poses: list[np.ndarray], in_hand: bool) -> list[tuple]:
    frames = []
    for T in poses:
        T_BE = T @ env.part.grasp.T_OG if in_hand else make_pose(t=[0.0, 0.0, 0.5])
        frames.append(show(env, T, T_BE))
    return frames


def run(model, frames, cams, cfg: TrackerConfig, start: str, rng: np.random.Generator,
        self_filter: bool = False) -> dict:
    tr = Tracker(model, cams, cfg)
    obs0, T0 = frames[0]
    out: dict = {}
    if start == "init":
        t0, c0 = time.perf_counter(), time.process_time()
        res = initialise_on_table(tr, obs0.images)
        out["init_ms"] = round((time.perf_counter() - t0) * 1e3, 1)
        out["init_cpu_ms"] = round((time.process_time() - c0) * 1e3, 1)
        out["init_status"] = res.status
        if res.T_BO is not None:
            dt, dr = pose_error(res.T_BO, T0)
            out["init_error_mm"], out["init_error_deg"] = round(dt * 1e3, 3), round(float(np.rad2deg(dr)), 3)
        else:
            tr.set_pose(T0)
    else:
        tr.set_pose(perturb(T0, 0.003, np.deg2rad(3.0), rng))
    errs, wall, cpu, lost = [], [], [], 0
    for obs, T_true in frames:
        t0, c0 = time.perf_counter(), time.process_time()
        masks = None
        if self_filter:  # the hand's pixels from its CAD and the measured pose, inside the timing
            masks = {c.name: hand_mask(c.K, c.T_BC, obs.T_BE, obs.gripper_width) for c in cams}
        res = tr.update(obs.images, masks)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        lost += res.status == "lost"
        dt, dr = pose_error(res.T_BO, T_true)
        errs.append((dt * 1e3, np.rad2deg(dr)))
    e = np.array(errs)
    out.update(ms_per_frame=round(1e3 * float(np.median(wall)), 2), cpu_ms_per_frame=round(1e3 * float(np.median(cpu)), 2),
               median_error_mm=round(float(np.median(e[:, 0])), 3), median_error_deg=round(float(np.median(e[:, 1])), 3),
               p90_error_mm=round(float(np.percentile(e[:, 0], 90)), 3),
               p90_error_deg=round(float(np.percentile(e[:, 1], 90)), 3), lost_frames=int(lost), frames=len(frames))
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", default="amp15")
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--size", type=int, default=320, help="camera width = height (pixels)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quick", action="store_true", help="15 frames")
    args = ap.parse_args(argv)
    n = 15 if args.quick else args.frames
    env = tracking_env(args.part, n_cameras=2, size=args.size, depth_noise=DepthNoise(sigma_m=0.001, dropout=0.02))
    t0 = time.perf_counter()
    model = build_view_model(*concat_meshes(env.part.obj.visuals))
    result: dict = {"part": args.part, "size": args.size, "frames": n,
                    "model_build_s": round(time.perf_counter() - t0, 2), "runs": {}}
    rng = np.random.default_rng(args.seed)
    poses = path(n, rng.uniform(-np.pi, np.pi))
    for seq, in_hand in (("table", False), ("in_hand", True)):
        frames = render(env, poses, in_hand)
        cams_all = tracker_cameras(frames[0][0])
        for cams_name, cams in (("2cam", cams_all), ("1cam", cams_all[:1])):
            for mode, cfg in (("depth+region", TrackerConfig()), ("depth+region,depth_final", TrackerConfig(depth_only_final=2)),
                              ("depth+region,depth_final,fit", TrackerConfig(depth_only_final=2, fit_gates_m=FIT_GATES)),
                              ("depth", TrackerConfig(use_region=False))):
                key = f"{seq}/{cams_name}/{mode}"
                print(f"[tracker] {key}", file=sys.stderr, flush=True)
                result["runs"][key] = run(model, frames, cams, cfg, "init" if seq == "table" else "perturbed",
                                          np.random.default_rng(args.seed))
                if in_hand and mode != "depth":  # the controllers' setting: the hand masked out
                    print(f"[tracker] {key}+self_filter", file=sys.stderr, flush=True)
                    result["runs"][key + "+self_filter"] = run(model, frames, cams, cfg, "perturbed",
                                                               np.random.default_rng(args.seed), self_filter=True)
    env.close()
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
