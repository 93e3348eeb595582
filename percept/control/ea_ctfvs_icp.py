"""The ICP baselines of EA-CTFVS (seed 004 Table 2): ``icp`` and ``icp_kpts``.

Open loop, as in the seed: on the first frame the receptacle template
(:func:`percept.control.icp.template_points`, from the part's CAD) is registered against the
hand camera's depth cloud (believed calibration, table plane removed) from an initial pose,
the end-effector is moved to the bottleneck pose of the registered receptacle
(``T_BH T_HE*``, ``T_HE*`` = the CAD seated pose lifted by the bottleneck height) and the
predefined move inserts (the same insertion as :mod:`percept.control.ea_ctfvs`).

* ``icp``: the initial pose is the workspace centre (``workspace_centre``, on the table, zero
  yaw): "the initial transformation matrix is set to transform from the end-effector to the
  center point of the workspace".
* ``icp_kpts``: the initial pose is the coarse stage's (detector keypoint frame K with the
  bottleneck file's ``T_KH``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.base import Action, ScriptedInsertion, TaskKnowledge, register_controller
from percept.control.ea_ctfvs import EaCtfvsConfig, EaCtfvsController, ReceptacleNotDetected, detector_class
from percept.control.ea_ctfvs_bottleneck import load_bottleneck
from percept.control.ea_ctfvs_coarse import CoarseFailure, keypoint_frame
from percept.control.icp import icp, scene_points, template_points
from percept.geometry.se3 import make_pose
from percept.sim.observation import Observation


@dataclass
class IcpConfig(EaCtfvsConfig):
    """EA-CTFVS settings (camera, bottleneck file for the height and, for icp_kpts, T_KH and the
    detector; speeds, insertion) plus: init ("centre" or "keypoints"), workspace_centre (x, y, z)
    m in the world frame, template_n points, icp_iterations, max_dist (m)."""

    init: str = "centre"
    workspace_centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    template_n: int = 1500
    icp_iterations: int = 40
    max_dist: float = 0.02

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.init not in ("centre", "keypoints"):
            raise ValueError(f"init must be 'centre' or 'keypoints', got {self.init!r}")


@register_controller("icp")
class IcpController(EaCtfvsController):
    Config = IcpConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: IcpConfig):
        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.bn = load_bottleneck(cfg.bottleneck, self.part.name)
        self.refiner = None
        # no Siamese net here: the taught turn (descend="taught") pivots about the receptacle
        # where the bottleneck puts it, the bottleneck height below the tool
        self.pivot_E = np.array([0.0, 0.0, -self.bn.height])
        if cfg.init == "keypoints":
            from percept.perception.learned import BoxKeypointDetector, BoxRefiner

            if self.bn.T_KH is None:
                raise ValueError(f"{cfg.bottleneck}: entry {self.part.name!r} has no T_KH (capture it again)")
            self.detector = BoxKeypointDetector(cfg.detector, self.bn.camera_preset, threads=cfg.threads)
            if cfg.refiner:
                self.refiner = BoxRefiner(cfg.refiner, self.bn.camera_preset, threads=cfg.threads)
            self.class_id = detector_class(self.detector, self.part.name)
        meshes = [v.mesh for v in self.part.receptacle.visuals]
        self.template = template_points(meshes, cfg.template_n)
        lift = make_pose(t=[0.0, 0.0, self.bn.height])
        self.T_HE_star = lift @ self.part.T_HO_seated @ self.part.grasp.T_OG
        self._trace = {}

    def reset(self, obs: Observation) -> None:
        self.script = ScriptedInsertion(self.cfg, self.part.insertion_depth, self.k.dt, self.k.impedance.K_t)
        self.setpoint, self.goal = obs.T_BE.copy(), obs.T_BE.copy()
        self.phase, self.attempts, self._reached_at = "register", 0, None
        self._trace = {"icp_rmse_mm": [], "icp_inliers": [], "icp_iterations": []}

    def act(self, obs: Observation) -> Action:
        if self.phase == "register":
            return self._register(obs)
        if self.phase == "coarse":
            if not self._move(obs):
                return self._hold("coarse")
            return self._start_insert(obs)
        return self._insert(obs)

    def _register(self, obs: Observation) -> Action:
        img, cal = self._frame(obs), obs.calib[self.cfg.camera]
        if img.depth is None:
            raise ValueError(f"{self.name}: camera {self.cfg.camera!r} gives no depth")
        T_BC = obs.T_BE @ cal.T_EC
        if self.cfg.init == "centre":
            T0 = make_pose(t=self.cfg.workspace_centre)
        else:
            corners = self._detect(img.rgb)
            if corners is None:
                self.attempts += 1
                if self.attempts >= self.cfg.detect_attempts:
                    raise ReceptacleNotDetected(f"no {self.part.name} box in {self.attempts} frames (icp_kpts init)")
                return self._hold("register")
            try:
                T0 = T_BC @ keypoint_frame(corners, img.depth, cal.K).T_CK @ self.bn.T_KH
            except CoarseFailure as exc:
                raise ReceptacleNotDetected(f"icp_kpts init: {exc}") from exc
        res = icp(self.template, scene_points(img.depth, cal.K, T_BC), T0, self.cfg.icp_iterations, self.cfg.max_dist)
        self._trace["icp_rmse_mm"].append(1e3 * res.rmse)
        self._trace["icp_inliers"].append(res.inliers)
        self._trace["icp_iterations"].append(float(res.iterations))
        self.goal = res.T_BH @ self.T_HE_star
        self.phase = "coarse"
        return self._hold("coarse")


@dataclass
class IcpKptsConfig(IcpConfig):
    """ICP initialised by the coarse stage's keypoint frame."""

    init: str = "keypoints"


@register_controller("icp_kpts")
class IcpKptsController(IcpController):
    Config = IcpKptsConfig


__all__ = ["IcpController", "IcpKptsController"]
