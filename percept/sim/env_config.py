"""The episode configuration of :class:`percept.sim.env.InsertionEnv`: what scene, which
cameras, the start pose and its noise, calibration noise, a moving receptacle (SI units: m,
rad, s, Hz)."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.sim.randomize import Appearance
from percept.sim.render import DepthNoise
from percept.sim.scene import SceneConfig


@dataclass
class ReceptacleMotion:
    """Moving receptacle (DLR): stay still for ``start_s``, then move at ``velocity``
    (m/s, world) until ``distance`` (m) is covered."""

    start_s: float = 0.0
    velocity: tuple[float, float, float] = (0.002, 0.0, 0.0)
    distance: float = 0.1

    def offset(self, t: float) -> np.ndarray:
        v = np.asarray(self.velocity, float)
        speed = np.linalg.norm(v)
        if speed == 0 or t <= self.start_s:
            return np.zeros(3)
        travelled = min((t - self.start_s) * speed, self.distance)
        return v / speed * travelled


@dataclass
class EnvConfig:
    """scene: the scene to build. control_hz: command rate (Hz). chunk_steps: physics steps
    between set-point updates (interpolation of commands within a control period).
    obs_cameras: cameras rendered into each Observation, mapped to modalities ("rgb",
    "depth", "rgbd"). approach_height: object tip height above the opening at the
    in-hand start pose (m). start_offset: (x, y, z, yaw) offset of that pose (m, rad).
    in_hand_sigma: (m, rad) Gaussian grasp-pose noise at reset, the way a part sits
    differently in a parallel gripper: translation in the grasp plane (E's x and z) and
    rotation about the finger axis (E's y). calib_sigma: (m, rad)
    Gaussian noise on the believed T_BC / T_EC. prior_sigma: (m, rad) noise on T_BH_prior.
    prior_camera: if set, T_BH_prior is the receptacle pose as located once at reset by
    that (world) camera and mapped through its *believed* calibration, so calibration
    noise corrupts it as it would on a real cell (Insert-One's T_BC noise study).
    depth_noise: the depth-sensor model of every observed depth image; None: each camera's
    own (its preset's, :mod:`percept.sim.cameras`; none for a custom camera).
    settle_s: time the gripper closes before the episode starts (s). appearance: if set,
    table material, colours and lighting are randomized at each reset (seeded,
    :mod:`percept.sim.randomize`).
    receptacle_yaw: (rad) the receptacle stands rotated by this angle about its own z axis
    while T_BH_prior (and the in-hand start pose) still assume the configured pose: it
    was moved after it was last located. A controller cannot read this from T_BE.
    start_offset_E: (x, y, z, rx, ry, rz) (m, rad) applied last to the in-hand start pose, in
    the end-effector frame: ``T_BE <- T_BE @ make_pose(euler_xyz(rx, ry, rz), (x, y, z))``
    (Yan's eye-in-hand start: retreat along E's z, shift along E's x, then a random 6-DoF
    offset of A relative to a tilted B).
    calib_rig: if set, the world cameras were calibrated as one rig (to each other exactly,
    then the rig to the robot): every world camera's believed pose carries the calibration
    error drawn for this named camera, applied in its frame, so relative poses are exact
    (Insert-One's two tracking cameras); None: each camera's own independent error.
    table_pose: (x, y, yaw) (m, m, rad) where the object stands upright on the table at
    reset when ``scene.object_start`` is "table" (Insert-One's start: the robot has to find
    and grasp it; the end-effector waits open, 0.3 m above the table origin).
    start_height: if set (m), the in-hand start is the seated pose lifted this much along the
    receptacle's z (:func:`percept.sim.parts.poses.bottleneck_pose`, EA-CTFVS's bottleneck) in
    place of ``approach_height`` above the opening; ``start_offset`` / ``start_offset_E`` apply
    after it as usual (the tolerance map of EA-CTFVS's Table 1 starts there)."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    control_hz: float = 20.0
    chunk_steps: int = 10
    obs_cameras: dict[str, str] = field(default_factory=dict)
    approach_height: float = 0.01
    start_offset: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    in_hand_sigma: tuple[float, float] = (0.0, 0.0)
    calib_sigma: tuple[float, float] = (0.0, 0.0)
    prior_sigma: tuple[float, float] = (0.0, 0.0)
    prior_camera: str | None = None
    depth_noise: DepthNoise | None = None
    receptacle_motion: ReceptacleMotion | None = None
    settle_s: float = 0.3
    appearance: Appearance | None = None
    receptacle_yaw: float = 0.0
    start_offset_E: tuple[float, float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    table_pose: tuple[float, float, float] = (0.15, -0.10, 0.0)
    calib_rig: str | None = None
    start_height: float | None = None

    def __post_init__(self) -> None:
        if self.control_hz <= 0 or self.chunk_steps < 1:
            raise ValueError("control_hz must be > 0 and chunk_steps >= 1")
        if self.start_height is not None and self.start_height < 0:
            raise ValueError(f"start_height must be >= 0 m (or None), got {self.start_height}")
        for cam, mode in self.obs_cameras.items():
            if mode not in ("rgb", "depth", "rgbd"):
                raise ValueError(f"obs_cameras[{cam!r}] must be 'rgb', 'depth' or 'rgbd', got {mode!r}")


__all__ = ["EnvConfig", "ReceptacleMotion"]
