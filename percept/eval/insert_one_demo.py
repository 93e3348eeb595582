"""Record Insert-One's one-shot demonstration of a task (stands in for kinesthetic teaching).

The object is put at the pre-insertion pose above the receptacle with ground truth (the
env's in-hand start with no offsets or noise: the nominal grasp, ``approach_height`` above
the opening) and one RGB-D frame of the controller's camera is taken, as the controller's
env overrides render it (all of that controller's world cameras are fused; T_CO_p is in
the first one's frame, the major camera). The tracker, started at the true object pose (the teacher knows
where they put it) and refined on that frame, gives T_CO_p; the end-effector's pose in
the same camera, T_CE_p, comes from the measured T_BE (also stored, T_BE_p) and the (here
exact) calibration.
The demonstrator also writes down how high above the receptacle surface they held the
object (``clearance_m``, the true height). The controller then only reads the file
(:func:`percept.control.insert_one_align.load_demo`).

    python -m percept.eval.insert_one_demo task=amp15 out=demos/insert_one.json

Keys: task (a task or part name), out (the JSON file; the task's entry is added or
replaced), controller (whose ``env`` overrides give the cameras; default insert_one),
camera (default: the first world camera that controller renders), updates (tracker
refinements on the frame, default 10), seed (the env reset seed, default 0).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from percept.control.insert_one_align import Demo, save_demo
from percept.geometry.se3 import inv_pose

_KEYS = ("task", "out", "controller", "camera", "updates", "seed")


def controller_tracker(controller: str = "insert_one") -> dict:
    """The TrackerConfig overrides of ``controller`` (its ``params.tracker``, may be empty)."""
    from percept.eval.catalog import Catalog

    return dict((Catalog().raw("controller", controller).get("params") or {}).get("tracker") or {})


def demo_env_dict(task: str, controller: str = "insert_one") -> dict:
    """The env config of the demonstration: the task's env with the controller's overrides,
    the in-hand start at the nominal pre-insertion pose, and no noise of any kind."""
    from percept.eval.catalog import Catalog
    from percept.eval.runner import deep_merge

    cat = Catalog()
    env = deep_merge(cat.task(task).env, cat.raw("controller", controller).get("env") or {})
    env["scene"] = {**env.get("scene", {}), "object_start": "in_hand"}
    for key in ("start_offset", "in_hand_sigma", "calib_sigma", "prior_sigma", "prior_camera", "receptacle_yaw"):
        env.pop(key, None)
    return env


def record_demo(env_dict: dict, camera: str | None = None, updates: int = 10, seed: int = 0,
                tracker: dict | None = None) -> Demo:
    """Render the demonstration frame of ``env_dict`` and track it (see the module text).
    ``tracker``: TrackerConfig overrides, the controller's own (``params.tracker``), so the
    demo's T_CO_p carries the same estimator's bias as the episodes' T_CO."""
    from percept.eval.runner import _make_env
    from percept.perception.tracker import Tracker, TrackerCamera, TrackerConfig
    from percept.control.insert_one import _view_model
    from percept.perception.hand_mask import hand_mask

    env = _make_env(env_dict)
    try:
        obs = env.reset(seed)
        world = [n for n, c in obs.calib.items() if c.mount == "world" and n in obs.images]
        cam = camera or (world[0] if world else None)
        if cam not in world:
            raise ValueError(f"demo camera {cam!r} is not a rendered world camera (rendered world cameras: {world})")
        cal = obs.calib[cam]
        # Every world camera the controller tracks with (its major camera is ``cam``).
        tracker = Tracker(_view_model(env.part), [TrackerCamera(n, obs.calib[n].K, obs.calib[n].T_BC) for n in world],
                          TrackerConfig.from_dict(dict(tracker or {})))
        T_BO_true = env.object_pose()
        tracker.set_pose(T_BO_true)
        res = None
        masks = {n: hand_mask(obs.calib[n].K, obs.calib[n].T_BC, obs.T_BE, obs.gripper_width) for n in world}
        for _ in range(updates):
            res = tracker.update(obs.images, masks)
        if res is None or res.status != "ok":
            raise RuntimeError(f"the tracker lost the object on the demonstration frame ({res})")
        T_HO = inv_pose(env.receptacle_pose()) @ T_BO_true
        return Demo(env.part.name, cam, inv_pose(cal.T_BC) @ res.T_BO, inv_pose(cal.T_BC) @ obs.T_BE,
                    float(T_HO[2, 3]), obs.T_BE.copy(), float(res.score))
    finally:
        env.close()


def main(argv: list[str] | None = None) -> Demo:
    args = dict(a.split("=", 1) for a in (sys.argv[1:] if argv is None else argv))
    unknown = sorted(set(args) - set(_KEYS))
    if unknown or "task" not in args or "out" not in args:
        raise SystemExit(f"usage: python -m percept.eval.insert_one_demo task=NAME out=FILE.json "
                         f"[controller=insert_one camera=NAME updates=10 seed=0]; unknown keys: {unknown}")
    env = demo_env_dict(args["task"], args.get("controller", "insert_one"))
    demo = record_demo(env, args.get("camera"), int(args.get("updates", 10)), int(args.get("seed", 0)),
                       controller_tracker(args.get("controller", "insert_one")))
    save_demo(Path(args["out"]), demo)
    print(f"{demo.part}: camera {demo.camera}, clearance {1e3 * demo.clearance_m:.2f} mm, tracker score "
          f"{demo.score:.3f}, T_EO_p translation {np.round(1e3 * demo.T_EO_p[:3, 3], 2).tolist()} mm -> {args['out']}")
    return demo


if __name__ == "__main__":
    main()
