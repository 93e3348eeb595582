"""Capture EA-CTFVS's bottleneck of a task once (stands in for the seed's demonstration).

The one step of EA-CTFVS allowed ground truth, as the seed's human-taught bottleneck is:
with the task's env (the controller's camera overrides, the in-hand start, no noise, no
distractors), the end-effector is driven to the bottleneck pose computed from the true
receptacle pose -- the seated pose lifted ``height`` along the hole axis
(:func:`percept.sim.parts.poses.bottleneck_pose`), i.e. the plug inserted and lifted straight
out -- and left to settle. Then, as the seed's preparation phase does, the shipped detector
gives the box on the hand camera's image (the OBB mask of the bottleneck image) and the coarse
pipeline gives the keypoint frame K, so that ``T_KE = inv(T_BE T_EC T_CK) T_BE`` with the
measured pose. The entry is written to the bottleneck file
(:mod:`percept.control.ea_ctfvs_bottleneck`) with the checkpoints' sha256::

    python -m percept.eval.ea_ctfvs_capture task=dsub_a1 out=demos/ea_ctfvs.npz

Keys: task, out, controller (whose env overrides and detector are used; default ea_ctfvs),
height (m, default 0.12, the seed's 12 cm; the D435's 12 cm minimum range is respected: the
receptacle is then ~0.22 m from the camera), seed (the env reset seed, default 0), settle_s
(default 1.0), detector / refiner (checkpoints in place of the controller's; the capture's box
goes through the same two stages as the controller's, so that the stored keypoint frame and
its polarity are the ones the controller will see).
"""
from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import numpy as np

_KEYS = ("task", "out", "controller", "height", "seed", "settle_s", "detector", "refiner")


def _sha(path: str) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def capture(task: str, controller: str = "ea_ctfvs", height: float = 0.12, seed: int = 0,
            settle_s: float = 1.0, detector: str | None = None, refiner: str | None = None):
    """Drive to the true bottleneck of ``task`` and build its :class:`Bottleneck` entry."""
    from percept.control.base import controller_class
    from percept.control.ea_ctfvs import detector_class, select_box
    from percept.control.ea_ctfvs_bottleneck import Bottleneck
    from percept.control.ea_ctfvs_coarse import bin2, keypoint_frame
    from percept.control.motion import step_toward
    from percept.eval.catalog import Catalog
    from percept.eval.insert_one_demo import demo_env_dict
    from percept.eval.runner import _make_env
    from percept.geometry.se3 import inv_pose, pose_error
    from percept.perception.learned import BoxKeypointDetector, BoxRefiner
    from percept.sim.observation import Command
    from percept.sim.parts.poses import bottleneck_pose
    from percept.strict import from_dict

    params = Catalog().raw("controller", controller).get("params") or {}
    if detector:
        params = {**params, "detector": detector}
    if refiner is not None:
        params = {**params, "refiner": refiner}
    cfg = from_dict(controller_class(controller).Config, params, f"controller.{controller}")
    env = _make_env(demo_env_dict(task, controller))
    try:
        obs = env.reset(seed)
        if cfg.camera not in obs.images or obs.images[cfg.camera].depth is None:
            raise ValueError(f"camera {cfg.camera!r} is not rendered as RGB-D by the {controller} env (rendered: {sorted(obs.images)})")
        goal = env.receptacle_pose() @ bottleneck_pose(env.part, height, 0.0)  # ground truth: the capture only
        sp, t_settled = obs.T_BE.copy(), None
        dt = 1.0 / env.cfg.control_hz
        for _ in range(int(20.0 / dt)):
            sp = step_toward(sp, goal, dt, 0.1, 0.5)
            obs = env.step(Command(sp, 0.0))
            d, a = pose_error(obs.T_BE, goal)
            if np.allclose(sp, goal) and d < 1e-4 and a < 1e-3:
                t_settled = obs.t if t_settled is None else t_settled
                if obs.t - t_settled >= settle_s:
                    break
            else:
                t_settled = None
        else:
            raise RuntimeError(f"the end-effector did not settle at the bottleneck of {task} in 20 s")
        img, cal = obs.images[cfg.camera], obs.calib[cfg.camera]
        det = BoxKeypointDetector(cfg.detector, camera_preset="d435_wrist")
        cid = detector_class(det, env.part.name)
        small = bin2(img.rgb)
        dets = det(small, cfg.score_threshold)
        if cfg.refiner and dets:
            dets = BoxRefiner(cfg.refiner, camera_preset="d435_wrist")(img.rgb, dets, small.shape[:2])
        best = select_box(dets, cid, cfg.any_class)
        if best is None:
            raise RuntimeError(f"the detector finds no {env.part.name} in the bottleneck image"
                               f"{'' if cfg.any_class else ' (any_class=false: its class only)'}")
        corners = 2.0 * best.corners
        kf = keypoint_frame(corners, img.depth, cal.K)
        T_BK = obs.T_BE @ cal.T_EC @ kf.T_CK
        T_KE = inv_pose(T_BK) @ obs.T_BE
        T_KH = inv_pose(T_BK) @ env.receptacle_pose()  # ground truth (the capture only), for icp_kpts
        info = {"camera_preset": "d435_wrist", "controller": controller, "seed": seed, "task": task,
                "detector": cfg.detector, "detector_sha256": _sha(cfg.detector), "siamese": cfg.siamese,
                "refiner": cfg.refiner, "refiner_sha256": _sha(cfg.refiner) if cfg.refiner else "",
                "score": float(best.score), "detected_class": int(best.class_id), "plane_inliers": kf.inliers,
                "bottleneck_error_mm": float(1e3 * pose_error(obs.T_BE, goal)[0])}
        return Bottleneck(env.part.name, img.rgb.copy(), corners, T_KE, obs.T_BE.copy(), float(height), info, T_KH)
    finally:
        env.close()


def main(argv: list[str] | None = None):
    from percept.control.ea_ctfvs_bottleneck import save_bottleneck

    args = dict(a.split("=", 1) for a in (sys.argv[1:] if argv is None else argv))
    unknown = sorted(set(args) - set(_KEYS))
    if unknown or "task" not in args or "out" not in args:
        raise SystemExit("usage: python -m percept.eval.ea_ctfvs_capture task=NAME out=FILE.npz "
                         f"[controller=ea_ctfvs height=0.12 seed=0 settle_s=1.0]; unknown keys: {unknown}")
    bn = capture(args["task"], args.get("controller", "ea_ctfvs"), float(args.get("height", 0.12)),
                 int(args.get("seed", 0)), float(args.get("settle_s", 1.0)), args.get("detector"),
                args.get("refiner"))
    save_bottleneck(args["out"], bn)
    print(f"{bn.part}: box score {bn.info['score']:.3f}, {bn.info['plane_inliers']} plane points, "
          f"T_KE translation {np.round(1e3 * bn.T_KE[:3, 3], 2).tolist()} mm -> {args['out']}")
    return bn


if __name__ == "__main__":
    main()
