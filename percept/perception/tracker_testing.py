"""Rendered scenes for testing and benchmarking the tracker (ground truth from the simulator).

:func:`tracking_env` builds an :class:`~percept.sim.env.InsertionEnv` with the part on the
table and one or two fixed world cameras looking at a table point; :func:`show` puts the
object (and optionally the end-effector, to occlude it) at given poses and renders the
observation. Ground truth is read back with :meth:`InsertionEnv.object_pose`, for metrics only.

>>> env = tracking_env("amp15")  # doctest: +SKIP
>>> obs, T_true = show(env, make_pose(rot_z(0.3), [0.15, -0.1, 0.0]))  # doctest: +SKIP
"""
from __future__ import annotations

import mujoco
import numpy as np

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import mat_to_quat, so3_exp
from percept.perception.tracker import TrackerCamera
from percept.sim.cameras import DepthNoise
from percept.sim.env import EnvConfig, InsertionEnv, Observation
from percept.sim.scene import CameraSpec, SceneConfig

#: The table point the cameras look at (m, world); the env's table start is near it.
LOOK_AT = (0.15, -0.10, 0.015)


def tracking_cameras(n: int = 2, size: int = 320, distance: float = 0.3, fovy: float = 45.0,
                     look_at: tuple[float, float, float] = LOOK_AT) -> list[CameraSpec]:
    """``n`` (1 or 2) square world cameras ``size`` pixels wide, ``distance`` m from
    ``look_at``, 45 deg above the table, 90 deg apart in azimuth (front and side)."""
    if n not in (1, 2):
        raise ValueError(f"tracking_cameras: n must be 1 or 2, got {n}")
    cams = []
    for i, az in enumerate((np.deg2rad(-15.0), np.deg2rad(-105.0))[:n]):
        h = distance * np.sqrt(0.5)
        pos = (look_at[0] + h * np.cos(az), look_at[1] + h * np.sin(az), look_at[2] + h)
        cams.append(CameraSpec(name=f"track{i}", mount="world", pos=pos, lookat=look_at, up=(0.0, 0.0, 1.0),
                               fovy=fovy, width=size, height=size))
    return cams


def tracking_env(part: str = "amp15", n_cameras: int = 2, size: int = 320,
                 depth_noise: DepthNoise | None = None, **camera_kw) -> InsertionEnv:
    """The part on the table seen by :func:`tracking_cameras` (RGB-D); ``depth_noise``:
    the depth-sensor model (None: noiseless)."""
    cams = tracking_cameras(n_cameras, size, **camera_kw)
    scene = SceneConfig(part=part, object_start="table", cameras=cams, backgrounds=0)
    cfg = EnvConfig(scene=scene, obs_cameras={c.name: "rgbd" for c in cams}, settle_s=0.01,
                    depth_noise=depth_noise or DepthNoise())
    env = InsertionEnv(cfg)
    env.reset(0)
    return env


def tracker_cameras(obs: Observation) -> list[TrackerCamera]:
    """The tracker's view of the observation's world cameras (believed calibration)."""
    return [TrackerCamera(name, cal.K, cal.T_BC) for name, cal in obs.calib.items()
            if cal.mount == "world" and name in obs.images]


def show(env: InsertionEnv, T_BO: np.ndarray, T_BE: np.ndarray | None = None,
         opening: float | None = None) -> tuple[Observation, np.ndarray]:
    """Put the object at ``T_BO`` (and the end-effector at ``T_BE`` with the fingers
    ``opening`` apart, default just touching the part) without stepping the physics, and
    render. Returns the observation and the true T_BO."""
    a = env.obj_qadr
    env.data.qpos[a:a + 3] = T_BO[:3, 3]
    env.data.qpos[a + 3:a + 7] = mat_to_quat(T_BO[:3, :3])
    if T_BE is not None:
        env.ee.place(T_BE, env.part.grasp.width + 0.002 if opening is None else opening)
    mujoco.mj_forward(env.model, env.data)
    return env.observe(), env.object_pose()


def perturb(T: np.ndarray, trans_m: float, rot_rad: float, rng: np.random.Generator) -> np.ndarray:
    """``T`` moved by exactly ``trans_m`` along and ``rot_rad`` about random directions
    (object frame)."""
    d = rng.normal(size=3)
    w = rng.normal(size=3)
    return T @ make_pose(so3_exp(w / np.linalg.norm(w) * rot_rad), d / np.linalg.norm(d) * trans_m)
