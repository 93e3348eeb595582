"""Desired-image capture of Yan's hybrid servoing (seed 002, stage A of Fig. 6), once per task.

The seed teaches by hand: assemble A into B once, retreat D1 along the end-effector's z, shift
along its x until the camera sees B (that shift is D2), store the image there as the desired
image. Here ground truth stands in for the manual assembly (the one step of the method allowed
to use it): the task's env starts A at its capture pose (``approach_height`` = D1 - depth and
``start_offset_E`` = (D2, 0, 0) put the TCP D1 above and D2 beside the seated pose of B as
configured, with no perturbation); the true seated end-effector pose ``T_BE_seat`` = T_BH
T_HO_seated T_OE (the object as actually held) and the measured T_BE give the offsets actually
realised, ``inv(T_BE) T_BE_seat`` = translation (-D2, 0, -D1) (its residual rotation is stored).
One RGB frame of the hand camera and the mean of ``frames`` depth frames standing still
(an addition to the seed, see ``capture``) are the desired image.

Written: ``<out>.json`` (part, camera, D1, D2, d, the offset, the U-Net features of the desired
image for reference, and ground-truth T_HE / T_HC of the capture for metrics) and ``<out>.npz``
(rgb uint8 (H, W, 3), depth float32 (H, W) m, the believed T_EC, intrinsics).

    python -m percept.eval.hybrid_vs_demo task=ring_hvs out=demos/hybrid_vs/ring_connector.json

Keys: task (default ring_hvs), out (default demos/hybrid_vs/<part>.json), d (m, default
0.003), seed (env reset seed, default 0), frames (depth frames averaged, default 16), checkpoint (the U-Net whose features are stored for
reference; default checkpoints/unet_ring.pt).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from percept.geometry.se3 import inv_pose
from percept.geometry.so3 import rotation_angle

_KEYS = ("task", "out", "d", "seed", "checkpoint", "frames")


def capture_env_dict(task: str) -> dict:
    """The task's env with no perturbation or noise: A at the capture pose over B as configured."""
    from percept.eval.catalog import Catalog

    env = Catalog().task(task).env
    env = {**env, "scene": {**env.get("scene", {}), "object_start": "in_hand"}}
    for key in ("start_offset", "in_hand_sigma", "calib_sigma", "prior_sigma", "prior_camera", "receptacle_yaw",
                "appearance"):
        env.pop(key, None)
    return env


def capture(env_dict: dict, camera: str = "hand", d: float = 0.003, seed: int = 0,
            checkpoint: str | None = "checkpoints/unet_ring.pt", frames: int = 16) -> tuple[dict, dict]:
    """(json dict, npz arrays) of the desired image of ``env_dict`` (see the module text); the
    stored depth is the per-pixel mean of ``frames`` depth images standing still (the sensor's
    noise would otherwise bias every episode's plane the same way, by ~0.03 deg)."""
    from percept.control.hybrid_vs import mean_depth
    from percept.eval.runner import _make_env
    from percept.sim.observation import Command

    env = _make_env(env_dict)
    try:
        obs = env.reset(seed)
        T_BE0, depths = obs.T_BE.copy(), [obs.images[camera].depth]
        for _ in range(frames - 1):  # standing still; the last frame's pose is the capture's
            obs = env.step(Command(T_BE0, 0.0))
            depths.append(obs.images[camera].depth)
        im, cal = obs.images[camera], obs.calib[camera]
        if cal.mount != "hand" or im.rgb is None or im.depth is None:
            raise ValueError(f"camera {camera!r} must be an eye-in-hand rgbd camera")
        T_BH, T_BO = env.receptacle_pose(), env.object_pose()
        T_EO = inv_pose(obs.T_BE) @ T_BO
        T_BE_seat = T_BH @ env.part.T_HO_seated @ inv_pose(T_EO)
        off = inv_pose(obs.T_BE) @ T_BE_seat
        preset = next(c.preset for c in env.cfg.scene.cameras if c.name == camera)
        meta = {"part": env.part.name, "camera": camera, "camera_preset": preset,
                "D1": float(-off[2, 3]), "D2": float(-off[0, 3]), "d": float(d),
                "offset_lateral_y_mm": float(1e3 * off[1, 3]),
                "offset_rotation_deg": float(np.rad2deg(rotation_angle(off[:3, :3]))),
                "T_capture_seat": off.tolist(),
                "truth": {"T_HE": (inv_pose(T_BH) @ obs.T_BE).tolist(),
                          "T_HC": (inv_pose(T_BH) @ env.true_camera_pose(camera)).tolist()},
                "image_size": [int(im.rgb.shape[0]), int(im.rgb.shape[1])]}
        K = cal.K
        depth = mean_depth(depths).astype(np.float32)
        meta["depth_frames"] = int(frames)
        arrays = {"rgb": im.rgb, "depth": depth, "T_EC": cal.T_EC,
                  "K": np.array([K.fx, K.fy, K.cx, K.cy, K.width, K.height], float)}
        if checkpoint:
            from percept.perception.learned import RingSegmenter
            from percept.perception.ring_features import ring_features

            seg = RingSegmenter(checkpoint, camera_preset=preset, threads=1)
            meta["features_unet"] = ring_features(seg(im.rgb).probability, depth, K).as_dict()
        return meta, arrays
    finally:
        env.close()


def main(argv: list[str] | None = None) -> dict:
    args = dict(a.split("=", 1) for a in (sys.argv[1:] if argv is None else argv))
    unknown = sorted(set(args) - set(_KEYS))
    if unknown:
        raise SystemExit(f"usage: python -m percept.eval.hybrid_vs_demo [task=ring_hvs out=FILE.json d=0.003 seed=0 "
                         f"checkpoint=checkpoints/unet_ring.pt]; unknown keys: {unknown}")
    env = capture_env_dict(args.get("task", "ring_hvs"))
    meta, arrays = capture(env, d=float(args.get("d", 0.003)), seed=int(args.get("seed", 0)),
                           checkpoint=args.get("checkpoint", "checkpoints/unet_ring.pt") or None,
                           frames=int(args.get("frames", 16)))
    out = Path(args.get("out", f"demos/hybrid_vs/{meta['part']}.json"))
    out.parent.mkdir(parents=True, exist_ok=True)
    meta["image"] = out.with_suffix(".npz").name
    np.savez_compressed(out.with_suffix(".npz"), **arrays)
    out.write_text(json.dumps(meta, indent=1) + "\n")
    f = meta.get("features_unet", {})
    print(f"{meta['part']}: D1 {1e3 * meta['D1']:.2f} mm, D2 {1e3 * meta['D2']:.2f} mm, d {1e3 * meta['d']:.1f} mm, "
          f"centre {np.round(f.get('centre_uv', []), 2).tolist()} px, z {1e3 * f.get('z', np.nan):.2f} mm, "
          f"grooves {np.round(f.get('groove_angles_deg', []), 2).tolist()} deg -> {out}")
    return meta


if __name__ == "__main__":
    main()
