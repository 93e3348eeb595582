"""Blob-detector benchmark on rendered frames of the dlr_pf fixed camera.

    python benchmarks/blob.py [--parts ...] [--positions 11]

For each DLR part pair and hole position x in [0, 100] mm (the moving hole's track) the env
is built with the camera of configs/controller/dlr_pf.yaml, the peg held either "far"
(12 cm beside and 10 cm above the opening: the suite's start) or "near" (3 cm beside, 3 cm
above: the hand over the hole). Prints one JSON object: per part and pose the detection
rate and the pixel error of the detected centre against the projection of the true hole
origin H (mean, max, mean signed u / v) and against the projection of the far-wall point
(:func:`percept.perception.blob.far_wall_point_H`, from the CAD and the camera position:
``wall_*``), and the detector's milliseconds per frame.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import percept  # noqa: E402,F401  (first: sets MUJOCO_GL before mujoco loads)
import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from percept.geometry.camera import project_points_world  # noqa: E402
from percept.perception.blob import BlobDetector, far_wall_point_H  # noqa: E402
from percept.perception.contact_model import ContactModel, receptacle_mesh  # noqa: E402
from percept.sim.env import EnvConfig, InsertionEnv  # noqa: E402
from percept.sim.scene import CameraSpec, SceneConfig  # noqa: E402

CAMERA = dict(name="dlr", mount="world", pos=(0.05, -0.65, 0.72), lookat=(0.05, 0.0, 0.07), up=(0.0, 0.0, 1.0),
              fovy=30.0, width=640, height=480)
POSES = {"far": (-0.12, 0.0, 0.09, 0.0), "near": (-0.03, 0.0, 0.02, 0.0)}
PARTS = ("round_peg_round_hole", "square_peg_square_hole", "round_peg_square_hole")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", nargs="+", default=list(PARTS))
    ap.add_argument("--positions", type=int, default=11)
    a = ap.parse_args()
    det = BlobDetector()
    out: dict = {"camera": CAMERA, "detector": det.params.__dict__, "results": {}}
    ms = []
    for part in a.parts:
        for pose, off in POSES.items():
            errs, wall_errs, found = [], [], 0
            for x in np.linspace(0.0, 0.1, a.positions):
                env = InsertionEnv(EnvConfig(scene=SceneConfig(part=part, cameras=[CameraSpec(**CAMERA)],
                                                               receptacle_pos=(float(x), 0.0, 0.0)),
                                             obs_cameras={"dlr": "rgb"}, start_offset=off))
                obs = env.reset(0)
                c = obs.calib["dlr"]
                T_BH = env.info().T_BH
                truth = project_points_world(T_BH[:3, 3][None], c.T_BC, c.K)[0]
                f_H = far_wall_point_H(receptacle_mesh(env.part), ContactModel.from_part(env.part).voxmap, T_BH,
                                       c.T_BC[:3, 3])
                wall = project_points_world((T_BH[:3, :3] @ f_H + T_BH[:3, 3])[None], c.T_BC, c.K)[0]
                t0 = time.perf_counter()
                uv = det.detect(obs.images["dlr"].rgb)
                ms.append(1e3 * (time.perf_counter() - t0))
                env.close()
                if uv is not None:
                    found += 1
                    errs.append(uv - truth)
                    wall_errs.append(uv - wall)
            e = np.array(errs).reshape(-1, 2)
            n = np.linalg.norm(e, axis=1)
            ew = np.array(wall_errs).reshape(-1, 2)
            nw = np.linalg.norm(ew, axis=1)
            out["results"][f"{part}/{pose}"] = {
                "frames": a.positions, "detected": found, "rate": found / a.positions,
                "err_px_mean": float(n.mean()) if len(n) else None, "err_px_max": float(n.max()) if len(n) else None,
                "bias_u_px": float(e[:, 0].mean()) if len(n) else None, "bias_v_px": float(e[:, 1].mean()) if len(n) else None,
                "wall_err_px_mean": float(nw.mean()) if len(nw) else None,
                "wall_err_px_max": float(nw.max()) if len(nw) else None,
                "wall_bias_u_px": float(ew[:, 0].mean()) if len(nw) else None,
                "wall_bias_v_px": float(ew[:, 1].mean()) if len(nw) else None,
                "far_wall_point_H_mm": [round(1e3 * float(v), 2) for v in f_H]}
            print(part, pose, out["results"][f"{part}/{pose}"], file=sys.stderr, flush=True)
    out["detector_ms_median"] = float(np.median(ms))
    print(json.dumps(out))


if __name__ == "__main__":
    main()
