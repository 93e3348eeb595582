"""``eval.py`` with extra ground-truth traces of the held part's pose in the hand (analysis only).

    python benchmarks/dlr_eval_grasp.py suite=dlr_moving_hole jobs=1 [any eval.py overrides]

Adds to each record's ``trace`` (one entry per control step, beside the harness's
``true_lateral_error_mm`` / ``true_depth_remaining_mm``): ``grasp_dx/dy/dz_mm``, the true
position of the part's origin O (the peg tip) in the hand frame E minus the nominal grasp's,
and ``grasp_rot_deg``, the angle between the true and the nominal in-hand orientation, and
``slip_x/y/z_mm``, the in-hand offset in the world frame (true tip minus believed tip). They
come from the simulator (``env.object_pose()``) and are never shown to the controller; the
episodes, their success and every other field are those of ``eval.py``. Used for the dlr_pf
failure analysis (the peg turning and sliding in the two-finger grasp) in the README.
"""
from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np

import percept.eval.runner as runner
from percept.geometry.se3 import inv_pose
from percept.geometry.so3 import rotation_angle
from percept.sim.success import seat_errors

_BASE = dict(runner.TRUE_TRACES)
GRASP_KEYS = ("grasp_dx_mm", "grasp_dy_mm", "grasp_dz_mm", "grasp_rot_deg", "slip_x_mm", "slip_y_mm", "slip_z_mm")


def true_errors_with_grasp(env) -> tuple[float, ...]:
    """The harness's true errors (mm) followed by the in-hand offset of O's origin (mm, E), the
    in-hand angle (deg) and the same offset in the world B (mm): where the true peg tip lies
    minus where the nominal grasp puts it, ``R_BE d_E``."""
    errs = seat_errors(env.part, inv_pose(env.receptacle_pose()) @ env.object_pose())
    base = [1e3 * float(errs[i]) for i in _BASE.values()]
    T_EO = inv_pose(env.ee.pose()) @ env.object_pose()
    T_EO_nom = inv_pose(np.asarray(env.part.grasp.T_OG, float))
    d = 1e3 * (T_EO[:3, 3] - T_EO_nom[:3, 3])
    rot = float(np.rad2deg(rotation_angle(T_EO_nom[:3, :3].T @ T_EO[:3, :3])))
    d_B = np.asarray(env.ee.pose(), float)[:3, :3] @ d
    return tuple(base) + (float(d[0]), float(d[1]), float(d[2]), rot) + tuple(float(v) for v in d_B)


def main() -> None:
    runner.TRUE_TRACES = dict(_BASE, **{k: None for k in GRASP_KEYS})
    runner._true_errors = true_errors_with_grasp
    root = Path(__file__).resolve().parents[1]
    sys.argv = [str(root / "eval.py")] + sys.argv[1:]
    runpy.run_path(str(root / "eval.py"), run_name="__main__")


if __name__ == "__main__":
    main()
