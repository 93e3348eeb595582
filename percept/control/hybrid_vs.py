"""Hybrid visual servoing of Yan et al. (seed 002): camera alignment, then insertion by D1, D2, d.

Three controllers share this class:

* ``hybrid_vs``: the U-Net ring mask (:class:`percept.perception.learned.RingSegmenter`, the
  shipped ``checkpoints/unet_ring.pt``), the features of :mod:`percept.perception.ring_features`
  and the hybrid law, eq. 8 (k1 = k2 = 0.6);
* ``pbvs`` (:mod:`percept.control.pbvs`): the same mask and features, the position-based law,
  eq. 9 (ka = kb = 0.6);
* ``hybrid_vs_threshold``: eq. 8 on a classical Otsu threshold mask
  (:mod:`percept.perception.ring_threshold`) instead of the U-Net.

What it uses: the eye-in-hand camera's RGB-D image, its intrinsics and believed hand-eye pose
``T_EC`` (Observation.calib), the measured T_BE, the wrist wrench (the final press) and the
desired-image file (``demo``: the desired image and D1, D2, d, captured once per task by
:mod:`percept.eval.hybrid_vs_demo`, the one step that used ground truth). It never reads
``T_BH_prior``. The desired features are extracted from the stored desired image by this
controller's own segmenter at reset, so the threshold variant compares like with like.

Camera alignment stage (one iteration = one "step" of the seed's Figs. 10 and 15): measure
the features on the current frame, form the error of the law, stop if every component is
below ``eps_mm`` / ``eps_tilt_deg`` / ``eps_deg`` (or after ``max_iterations``: see
``insert_tol_mm``), else command the camera motion
``gain * error`` (:func:`percept.control.hybrid_vs_law.camera_motion`, pivot ``pivot``) from the
measured T_BE, move there (``v_move`` / ``w_move``), wait ``settle_s`` and measure again.

Insertion stage: from the aligned pose, translate ``-D2`` along E's x (D2 is the capture shift,
signed), then ``D1 - d`` along E's -z (the approach), then the last ``d`` and the press on the
stop with the shared :class:`~percept.control.base.ScriptedInsertion` (goal: the aligned pose
moved by (-D2, 0, -D1) in E).

Additions to the seed (documented at their config keys, measured in the README): the
rotation about z refined by image registration near convergence (``rz_refine_deg``), the
groove match looked for near the rotation the last command should have left, the depth
averaged over ``depth_frames`` standing still, separate tilt threshold ``eps_tilt_deg``, and
no insertion after ``max_iterations`` beyond ``insert_tol_mm`` / ``insert_tol_deg``.

A frame without a usable ring raises :class:`~percept.perception.ring_features.NoRing`; the
harness records the episode as failed with that reason.

Trace (one entry per alignment iteration, believed, from the features): ``e_x_mm``,
``e_y_mm``, ``e_z_mm``, ``e_rx_deg``, ``e_ry_deg``, ``e_rz_deg``, ``e_pos_mm`` (norm of the
three), ``e_rot_deg`` (largest of the three), ``grooves_matched``, ``rz_refined`` (1: the
rotation came from the image registration, ``rz_refine_deg``); ``feature_ms`` per
measurement; ``converged_step`` once (the iteration at which all errors were below the
thresholds; absent if never); ``converged`` once at the end of the alignment (1, or 0: the
cap was reached; then the episode inserted only within ``insert_tol_mm`` / ``insert_tol_deg``,
else it failed with ``controller raised: NotConverged: ...``).
"""
from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from percept.control.base import Action, ScriptConfig, ScriptedInsertion, TaskKnowledge, register_controller
from percept.control.hybrid_vs_law import camera_motion, hybrid_error, pbvs_error
from percept.control.motion import step_toward
from percept.geometry.se3 import make_pose, pose_error
from percept.sim.observation import Command, Observation


@dataclass
class HybridVSConfig:
    """demo: the desired-image JSON (its ``image`` npz beside it); checkpoint: the U-Net.
    segmenter: "unet" or "threshold". law: "hybrid" (eq. 8) or "pbvs" (eq. 9). camera: the
    eye-in-hand camera's name. k1, k2: eq. 8 gains (image, Cartesian); ka, kb: eq. 9 gains
    (translation, rotation). pivot: "camera" (rotate about the camera centre) or "ring" (about
    the measured ring centre). eps_mm, eps_deg, eps_tilt_deg: convergence thresholds on
    every translation component, on the rotation about z and on the two tilts of the error
    (the tilts' own, tighter: a tilt of the camera is read as a shift of the ring too, and
    181 mm in front of the camera 0.015 deg is 0.05 mm, while the plane normal is measured to
    ~0.01 deg). max_iterations: alignment iterations at most. insert_tol_mm, insert_tol_deg:
    an episode not converged after ``max_iterations`` still inserts if every believed
    component is within these (well inside the ring's capture range, 0.5 mm / 2 deg; the trace
    records ``converged`` 0), else it stops with :class:`NotConverged`.
    settle_s: wait after the set-point arrived (s). depth_frames: the depth images of the last
    this many control periods standing still (from settle_s / 2 on) are averaged for the
    plane (the wait is extended to cover them); an addition to the seed: one frame's 0.2 mm depth noise tilts
    the fitted plane by ~0.03 deg, i.e. 0.08 mm at the ring. v_move, w_move: alignment speed limits
    (m/s, rad/s); v_transfer: speed of the D2 / D1 - d moves (m/s). d: the last insertion
    distance (m; the seed: 3 mm), None = the demo's. threads: torch threads of the U-Net.
    rz_refine_deg: hybrid law only, an addition to the seed: once the matched groove rotation
    is within this (deg), it is refined by registering the ring area of the desired image onto
    the current one (:func:`~percept.perception.ring_rotation.refine_rotation`); 0 = the
    seed's groove angles only. rz_refine_on: which images are registered, "probability" (the
    segmenter's map: as robust to lighting as the mask) or "grey" (the colour images' mean:
    no better under fixed lighting, fooled by varied lighting).
    feature: :class:`~percept.perception.ring_features.FeatureConfig` overrides. insert: the
    final descent and press (its approach_clearance is replaced by d - insertion depth)."""

    checkpoint_params = ("demo", "checkpoint")

    demo: str = "demos/hybrid_vs/ring_connector.json"
    checkpoint: str = "checkpoints/unet_ring.pt"
    segmenter: str = "unet"
    law: str = "hybrid"
    camera: str = "hand"
    k1: float = 0.6
    k2: float = 0.6
    ka: float = 0.6
    kb: float = 0.6
    pivot: str = "camera"
    eps_mm: float = 0.05
    eps_deg: float = 0.05
    eps_tilt_deg: float = 0.015
    max_iterations: int = 20
    insert_tol_mm: float = 0.3
    insert_tol_deg: float = 1.0
    settle_s: float = 0.3
    depth_frames: int = 8
    v_move: float = 0.03
    w_move: float = 0.3
    v_transfer: float = 0.05
    d: float | None = None
    threads: int | None = 1
    rz_refine_deg: float = 2.0
    rz_refine_on: str = "contrast"
    feature: dict = field(default_factory=dict)
    insert: ScriptConfig = field(default_factory=ScriptConfig)

    def __post_init__(self) -> None:
        if self.segmenter not in ("unet", "threshold"):
            raise ValueError(f"segmenter must be 'unet' or 'threshold', got {self.segmenter!r}")
        if self.law not in ("hybrid", "pbvs"):
            raise ValueError(f"law must be 'hybrid' or 'pbvs', got {self.law!r}")
        if self.rz_refine_on not in ("probability", "grey", "contrast"):
            raise ValueError(f"rz_refine_on must be 'probability', 'grey' or 'contrast', got {self.rz_refine_on!r}")
        if self.pivot not in ("camera", "ring"):
            raise ValueError(f"pivot must be 'camera' or 'ring', got {self.pivot!r}")
        if not all(0 < g <= 1 for g in (self.k1, self.k2, self.ka, self.kb)):
            raise ValueError("gains k1, k2, ka, kb must be in (0, 1]")
        if self.depth_frames < 1:
            raise ValueError("depth_frames must be >= 1")
        if self.max_iterations < 1 or min(self.eps_mm, self.eps_deg, self.eps_tilt_deg) <= 0:
            raise ValueError("need max_iterations >= 1, eps_mm > 0, eps_deg > 0, eps_tilt_deg > 0")


class NotConverged(RuntimeError):
    """The alignment did not converge within its iterations and is too far off to insert."""


@dataclass
class Desired:
    """The desired image and the offsets of the capture (:mod:`percept.eval.hybrid_vs_demo`):
    rgb (H, W, 3) uint8, depth (H, W) m, D1 (m, retreat along E's +z), D2 (m, shift along E's
    x, signed), d (m)."""

    rgb: np.ndarray
    depth: np.ndarray
    D1: float
    D2: float
    d: float
    meta: dict


def load_desired(path: str | Path, part: str) -> Desired:
    """Read a desired-image JSON and its npz; the JSON must be for ``part``."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"desired-image file {str(p)!r} does not exist; "
                                f"make it with: python -m percept.eval.hybrid_vs_demo")
    meta = json.loads(p.read_text())
    if meta.get("part") != part:
        raise ValueError(f"{p}: desired image of part {meta.get('part')!r}, this task's part is {part!r}")
    z = np.load(p.parent / meta["image"])
    return Desired(z["rgb"], z["depth"].astype(np.float64), float(meta["D1"]), float(meta["D2"]), float(meta["d"]), meta)


class HybridVSBase:
    """Camera alignment by eq. 8 or eq. 9, then the insertion by D1, D2, d."""

    requires_oracle = False
    Config = HybridVSConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: HybridVSConfig):
        from percept.perception.ring_features import FeatureConfig
        from percept.strict import from_dict

        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.desired = load_desired(cfg.demo, self.part.name)
        self.fcfg = from_dict(FeatureConfig, dict(cfg.feature), "controller.feature")
        if cfg.segmenter == "unet":
            from percept.perception.learned import RingSegmenter

            self.segment = RingSegmenter(cfg.checkpoint, camera_preset=self.desired.meta.get("camera_preset", "yan_gocator"),
                                         threads=cfg.threads)
        else:
            from percept.perception.ring_threshold import ThresholdSegmenter

            self.segment = ThresholdSegmenter()
        self.d = float(self.desired.d if cfg.d is None else cfg.d)
        self._trace: dict[str, list[float]] = {}

    # --- features ------------------------------------------------------------------
    def features(self, rgb: np.ndarray, depth: np.ndarray, K, rng=None):
        """Features of one frame with this controller's segmenter (raises NoRing)."""
        from percept.perception.ring_features import ring_features

        seg = self.segment(rgb)
        self._last_prob = seg.probability
        return ring_features(seg.probability, depth, K, self.fcfg, rng)

    @staticmethod
    def centre_point(depth: np.ndarray, uv: np.ndarray, K) -> np.ndarray:
        """Eq. 9's 3-D centre, read directly from the depth image at the pixel under ``uv``
        (the nearest valid depth in its 3 x 3 neighbourhood if that pixel has none)."""
        from percept.perception.ring_features import NoRing

        u, v = int(np.floor(uv[0])), int(np.floor(uv[1]))
        H, W = depth.shape
        for r in (0, 1):
            win = depth[max(0, v - r):v + r + 1, max(0, u - r):u + r + 1]
            ok = win[win > 0]
            if ok.size:
                z = float(np.median(ok))
                return np.array([(u + 0.5 - K.cx) * z / K.fx, (v + 0.5 - K.cy) * z / K.fy, z])
        raise NoRing(f"no depth at the ring centre pixel ({u}, {v})")

    def error(self, f, depth: np.ndarray, K, rgb: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """The law's error (6,) of features ``f`` against the desired ones, and grooves matched
        (the hybrid law's rotation refined on ``rgb`` near convergence, ``rz_refine_deg``)."""
        from percept.perception.ring_features import groove_points_3d, match_grooves
        from percept.perception.ring_rotation import local_contrast, refine_rotation

        if self.cfg.law == "hybrid":
            dz, n = match_grooves(f.groove_angles, self.des_f.groove_angles, near=self._rz_expected)
            self.refined = False
            if rgb is not None and abs(dz) < np.deg2rad(self.cfg.rz_refine_deg):
                cur, des = {"probability": lambda: (self._last_prob, self.des_prob),
                            "grey": lambda: (_grey(rgb), _grey(self.desired.rgb)),
                            "contrast": lambda: (local_contrast(_grey(rgb)), local_contrast(_grey(self.desired.rgb)))
                            }[self.cfg.rz_refine_on]()
                r = refine_rotation(cur, des, f, self.des_f, K, dz)
                if r is not None:
                    dz, self.refined = r, True
            return hybrid_error(f, self.des_f, K, dz), n
        a_cur, _ = groove_points_3d(f, K)
        dz, n = match_grooves(a_cur, self.des_grooves_3d)
        P = self.centre_point(depth, f.centre_uv, K)
        return pbvs_error(P, self.des_P, f, self.des_f, dz), n

    def gains(self) -> np.ndarray:
        c = self.cfg
        if c.law == "hybrid":
            return np.array([c.k1, c.k1, c.k2, c.k2, c.k2, c.k1])  # eq. 8: x, y, rz image; z, rx, ry Cartesian
        return np.array([c.ka, c.ka, c.ka, c.kb, c.kb, c.kb])

    # --- episode -----------------------------------------------------------------------
    def reset(self, obs: Observation) -> None:
        from percept.perception.ring_features import groove_points_3d

        cam = self.cfg.camera
        if cam not in obs.images or obs.images[cam].rgb is None or obs.images[cam].depth is None:
            raise ValueError(f"{self.name}: camera {cam!r} must be rendered as rgbd (rendered: {sorted(obs.images)})")
        cal = obs.calib[cam]
        if cal.mount != "hand":
            raise ValueError(f"{self.name}: camera {cam!r} is not an eye-in-hand camera")
        self.K, self.T_EC = cal.K, np.asarray(cal.T_EC, float)
        if self.desired.rgb.shape[:2] != (self.K.height, self.K.width):
            raise ValueError(f"{self.name}: desired image {self.desired.rgb.shape[:2]}, camera {self.K.height} x {self.K.width}")
        self.rng = np.random.default_rng(0)
        self.des_f = self.features(self.desired.rgb, self.desired.depth, self.K, self.rng)
        self.des_prob = self._last_prob
        self.des_grooves_3d, _ = groove_points_3d(self.des_f, self.K)
        self.des_P = self.centre_point(self.desired.depth, self.des_f.centre_uv, self.K)
        self._trace = {k: [] for k in ("e_x_mm", "e_y_mm", "e_z_mm", "e_rx_deg", "e_ry_deg", "e_rz_deg",
                                       "e_pos_mm", "e_rot_deg", "grooves_matched", "rz_refined", "feature_ms")}
        self.iteration = 0
        self.setpoint = obs.T_BE.copy()
        self.reference = self.setpoint.copy()
        self._reached_at: float | None = None
        self._depths: list[np.ndarray] = []
        self._rz_expected: float | None = None
        self.phase = "align"
        self.script: ScriptedInsertion | None = None
        self._measure(obs)

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}

    def _measure(self, obs: Observation) -> None:
        """One alignment iteration: features, error, then the next reference or the insertion."""
        im = obs.images[self.cfg.camera]
        depth = mean_depth(self._depths) if self._depths else im.depth
        self._depths = []
        t0 = time.perf_counter()
        f = self.features(im.rgb, depth, self.K, self.rng)
        self.refined = False
        e, n = self.error(f, depth, self.K, im.rgb)
        self._trace["feature_ms"].append(1e3 * (time.perf_counter() - t0))
        for key, v in zip(("e_x_mm", "e_y_mm", "e_z_mm"), 1e3 * e[:3]):
            self._trace[key].append(float(v))
        for key, v in zip(("e_rx_deg", "e_ry_deg", "e_rz_deg"), np.rad2deg(e[3:])):
            self._trace[key].append(float(v))
        self._trace["e_pos_mm"].append(float(1e3 * np.linalg.norm(e[:3])))
        self._trace["e_rot_deg"].append(float(np.rad2deg(np.abs(e[3:]).max())))
        self._trace["grooves_matched"].append(float(n))
        self._trace["rz_refined"].append(float(self.refined))
        eps = np.r_[[1e-3 * self.cfg.eps_mm] * 3, np.deg2rad([self.cfg.eps_tilt_deg] * 2 + [self.cfg.eps_deg])]
        converged = bool(np.all(np.abs(e) < eps))
        if converged and "converged_step" not in self._trace:
            self._trace["converged_step"] = [float(self.iteration)]
        if converged or self.iteration >= self.cfg.max_iterations:
            if not converged:
                tol = np.r_[[1e-3 * self.cfg.insert_tol_mm] * 3, [np.deg2rad(self.cfg.insert_tol_deg)] * 3]
                if not np.all(np.abs(e) < tol):
                    self._trace["converged"] = [0.0]
                    self.phase = "not_converged"
                    raise NotConverged(
                        f"not converged after {self.iteration} iterations: believed error "
                        f"{1e3 * np.linalg.norm(e[:3]):.2f} mm, {np.rad2deg(np.abs(e[3:]).max()):.2f} deg "
                        f"(rz {np.rad2deg(e[5]):.2f} deg, {n} grooves matched) > insertion tolerance "
                        f"{self.cfg.insert_tol_mm} mm / {self.cfg.insert_tol_deg} deg")
            self._trace["converged"] = [float(converged)]
            self._start_insertion(obs)
            return
        # what this command should leave of the rotation error: the next groove match looks
        # there first (the five grooves are nearly symmetric under ~230 deg; see match_grooves)
        self._rz_expected = float((1.0 - self.gains()[5]) * e[5]) if self.cfg.law == "hybrid" else None
        pivot = f.P_C if self.cfg.pivot == "ring" else None
        self.reference = camera_motion(obs.T_BE, self.T_EC, self.gains() * e, pivot)
        self.iteration += 1
        self._reached_at = None

    def _start_insertion(self, obs: Observation) -> None:
        D1, D2, d = self.desired.D1, self.desired.D2, self.d
        T_al = obs.T_BE.copy()
        self.waypoints = [T_al @ make_pose(t=[-D2, 0.0, 0.0]), T_al @ make_pose(t=[-D2, 0.0, -(D1 - d)])]
        self.goal = T_al @ make_pose(t=[-D2, 0.0, -D1])
        self.up = self.goal[:3, 2].copy()
        self.phase = "transfer"
        self.setpoint = obs.T_BE.copy()

    def act(self, obs: Observation) -> Action:
        c = self.cfg
        if self.phase == "align":
            self.setpoint = step_toward(self.setpoint, self.reference, self.k.dt, c.v_move, c.w_move)
            dist, ang = pose_error(self.setpoint, self.reference)
            if dist < 1e-9 and ang < 1e-9:
                self._reached_at = obs.t if self._reached_at is None else self._reached_at
                if obs.t - self._reached_at >= 0.5 * c.settle_s - 1e-9:  # the hand at rest
                    self._depths = (self._depths + [obs.images[c.camera].depth])[-c.depth_frames:]
                if obs.t - self._reached_at >= c.settle_s - 1e-9 and len(self._depths) >= c.depth_frames:
                    self._measure(obs)
            if self.phase == "align":
                return Action(Command(self.setpoint, 0.0), "align", False)
        if self.phase == "transfer":
            target = self.waypoints[0]
            self.setpoint = step_toward(self.setpoint, target, self.k.dt, c.v_transfer, c.w_move)
            if np.allclose(self.setpoint, target):
                self.waypoints.pop(0)
                if not self.waypoints:
                    self.phase = "insert"
                    sc = ScriptConfig(**{**vars(c.insert), "approach_clearance": self.d - self.part.insertion_depth})
                    self.script = ScriptedInsertion(sc, self.part.insertion_depth, self.k.dt, self.k.impedance.K_t)
                    self.script.reset(obs)
                    self.script.target = self.setpoint.copy()
            if self.phase == "transfer":
                return Action(Command(self.setpoint, 0.0), "transfer", False)
        remaining = float(self.up @ (obs.T_BE[:3, 3] - self.goal[:3, 3]))
        T, phase, done = self.script.step(obs, self.goal, self.up, remaining)
        return Action(Command(T, 0.0), phase, done)


def mean_depth(frames: list[np.ndarray]) -> np.ndarray:
    """(H, W) per-pixel mean of depth images (m) over the frames with a return (> 0); 0 where
    none has one."""
    D = np.stack([np.asarray(f, np.float64) for f in frames])
    ok = D > 0
    n = ok.sum(axis=0)
    return np.where(n > 0, np.where(ok, D, 0.0).sum(axis=0) / np.maximum(n, 1), 0.0)


def _grey(rgb: np.ndarray) -> np.ndarray:
    """(H, W) float32 mean of the colour channels (0-255)."""
    return np.asarray(rgb, np.float32).mean(axis=2)


@register_controller("hybrid_vs")
class HybridVSController(HybridVSBase):
    """Yan's hybrid visual servoing (eq. 8) on the U-Net mask, then the D1 / D2 / d insertion."""


@register_controller("hybrid_vs_threshold")
class HybridVSThreshold(HybridVSBase):
    """Eq. 8 on a classical Otsu threshold mask instead of the U-Net (the seed's motivation)."""

    def __init__(self, knowledge: TaskKnowledge, cfg: HybridVSConfig):
        if cfg.segmenter != "threshold":
            import dataclasses

            cfg = dataclasses.replace(cfg, segmenter="threshold")
        super().__init__(knowledge, cfg)
