"""EA-CTFVS (seed 004): coarse open-loop move, Siamese fine servo (Algorithm 2), fixed insertion.

Stages, all from the hand camera's images (``camera``, RGB-D at 640 x 480, the
``d435_wrist`` preset) and the robot's own pose; no ground truth:

1. ``detect`` / ``coarse`` (skipped by ``end_to_end``): the detector
   (:class:`~percept.perception.learned.BoxKeypointDetector`, on the frame binned 2 x 2 to its
   320 x 240 training size, :func:`~percept.control.ea_ctfvs_coarse.bin2`) finds the task's
   receptacle class; its box gives the keypoint frame ``T_CK``
   (:mod:`percept.control.ea_ctfvs_coarse`); with the believed hand-eye calibration and the
   bottleneck file's ``T_KE`` the coarse bottleneck pose ``T_BE = T_BE_now T_EC T_CK T_KE``
   is reached in one open-loop move. No detection in ``detect_attempts`` frames: the episode
   fails with :class:`ReceptacleNotDetected` (a recorded reason, not a crash). Then, once,
   the polarity test (``polarity_check``, :mod:`percept.control.ea_ctfvs_polarity`): a second
   look from the coarse pose turned half a turn about the receptacle's face normal, keeping
   the view that matches the bottleneck image better.
2. ``fine`` (Algorithm 2): once the end-effector has settled, the live image (OBB-masked by
   the detector's box for M_ei) and the stored bottleneck image go through the Siamese net
   (:class:`~percept.perception.learned.PoseOffsetEstimator`), whose offset ``D`` is the
   bottleneck pose in the live end-effector frame; the next set-point is ``T_BE D`` (the seed's
   ``R = dR R, t = dt + t``, written in E) until the predicted offset is under
   ``t_threshold`` and ``r_threshold_deg`` or ``max_iterations`` moves were made; then it
   inserts (the trace says which). The per-iteration offsets are the trace.
3. ``insert``: the predefined move, down by the bottleneck height, vision-free. The seed goes
   "12 cm downward along the Z-axis from the world frame" (``descend="world"``): it takes
   the hole axis to be where it was at the demonstration. ``descend="taught"`` (the default)
   makes the same assumption about the axis but first turns the hand, about the Siamese net's
   pivot (the receptacle as the net places it), so that the tool axis is the taught
   bottleneck's (``Bottleneck.T_BE``, the robot's own pose at the demonstration), then goes
   down it; ``descend="tool"`` goes down the tool axis as the servo left it. Why: the net
   estimates the receptacle's position in the hand frame well and the hand's tilt about the
   receptacle poorly (:mod:`percept.models.siamese`, regression frame), so the servo ends
   with the receptacle on the tool axis and the hand tilted by up to a degree or two; world z
   then misses the hole by 2.4 mm per degree of tilt (13.6 cm lever), the tool axis meets it
   centred but tilted, and the turn about the pivot meets it centred and straight. Our robot
   is impedance-controlled (500 N/m), not position-stiff like the seed's arm, so the move is the
   shared scripted descent (:class:`~percept.control.base.ScriptedInsertion`: the set-point
   goes on past the believed seated pose and presses the plug onto its stop).

Controllers: ``ea_ctfvs`` (M_ei), ``ea_ctfvs_whole`` (M_whole net), ``end_to_end`` (the fine
controller alone from the start pose). The bottleneck file is made once per part by
``python -m percept.eval.ea_ctfvs_capture`` (the one step that uses ground truth, standing
in for the seed's demonstration).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.control.base import Action, ScriptedInsertion, TaskKnowledge, register_controller
from percept.control.ea_ctfvs_align import box_shift_E, damp_tilt, ecc_turn_deg
from percept.control.ea_ctfvs_bottleneck import Bottleneck, load_bottleneck
from percept.control.ea_ctfvs_coarse import CoarseFailure, bin2, keypoint_frame, polarity_check
from percept.control.ea_ctfvs_config import EaCtfvsConfig
from percept.control.ea_ctfvs_fixed import DESCENDS, fixed_move, turn_axis_about  # noqa: F401 (re-export)
from percept.control.ea_ctfvs_polarity import box_aligned_ncc, image_rotation
from percept.control.motion import step_toward
from percept.geometry.se3 import interpolate_pose, inv_pose, make_pose, pose_error
from percept.geometry.so3 import rot_z
from percept.sim.observation import Command, Observation


class ReceptacleNotDetected(RuntimeError):
    """No detection of the task's receptacle class (the coarse or fine stage cannot go on)."""


def detector_class(detector, part: str) -> int:
    """The class id of ``part`` in a detector checkpoint (``meta.extra["classes"]``, the
    training dataset's parts in class order); a part it was not trained on is a ValueError."""
    classes = list(detector.meta.extra.get("classes") or [])
    if part not in classes:
        raise ValueError(f"{detector.path}: trained on classes {classes}, not on part {part!r}")
    return classes.index(part)


def select_box(detections: list, class_id: int, any_class: bool):
    """The detection to use: the best-scoring one (detections come sorted by score) of class
    ``class_id``, or of any class when ``any_class``; None when there is none."""
    for d in detections:
        if any_class or d.class_id == class_id:
            return d
    return None


def _edge_angle(corners: np.ndarray) -> float:
    """Image angle (rad, atan2(dv, du)) of a box's corner0 -> corner1 edge."""
    d = np.asarray(corners[1], float) - np.asarray(corners[0], float)
    return float(np.arctan2(d[1], d[0]))


def _box_turn_deg(corners: np.ndarray, ref_corners: np.ndarray) -> float:
    """The live box's image angle against the stored box's (deg, folded into [-90, 90): a box
    and its half-turned self read the same)."""
    return float((np.rad2deg(_edge_angle(corners) - _edge_angle(ref_corners)) + 90.0) % 180.0 - 90.0)


@register_controller("ea_ctfvs")
class EaCtfvsController:
    requires_oracle = False
    Config = EaCtfvsConfig
    _last_box = None  # set per episode by reset (subclasses with their own reset start without)
    n_detector = 0

    def __init__(self, knowledge: TaskKnowledge, cfg: EaCtfvsConfig):
        from percept.perception.learned import BoxKeypointDetector, BoxRefiner, PoseOffsetEstimator

        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.bn: Bottleneck = load_bottleneck(cfg.bottleneck, self.part.name)
        self.detector = BoxKeypointDetector(cfg.detector, self.bn.camera_preset, threads=cfg.threads)
        self.refiner = BoxRefiner(cfg.refiner, self.bn.camera_preset, threads=cfg.threads) if cfg.refiner else None
        self.siamese = PoseOffsetEstimator(cfg.siamese, self.bn.camera_preset, threads=cfg.threads)
        self.class_id = detector_class(self.detector, self.part.name)
        self.reference = self.siamese.reference(self.bn.rgb, self.bn.corners)
        # the receptacle as the net places it, in E (m); a net regressed about E's origin
        # (pivot None) leaves it at the bottleneck height below the tool
        pivot = self.siamese.model.config.pivot
        self.pivot_E = np.asarray(pivot if pivot is not None else (0.0, 0.0, -self.bn.height), float)
        self._trace: dict[str, list[float]] = {}

    # --- perception -----------------------------------------------------------------
    def _frame(self, obs: Observation):
        img = obs.images.get(self.cfg.camera)
        if img is None or img.rgb is None:
            raise ValueError(f"{self.name}: no RGB image of camera {self.cfg.camera!r} (rendered: {sorted(obs.images)}); "
                             "the controller's env must render it")
        return img

    def _detect(self, rgb: np.ndarray, T_BE: np.ndarray | None = None) -> np.ndarray | None:
        """The box corners (4, 2) px of the full frame (the best box, of the task's class unless
        ``any_class``), or None. T_BE: the measured hand pose of this frame; given, and
        ``track_box`` on, the detector looks only in a window around the last box when the hand
        has moved little since (config), and over the whole frame when it finds nothing there."""
        size = (rgb.shape[0] // 2, rgb.shape[1] // 2)
        window = self._track_window(size, T_BE)
        best = None
        if window is not None:
            # the detector reads only the window's pixels (learned.py: a slice of the input, per-pixel
            # scaling), so only they are binned: the same values, a quarter of bin2's 1.0 ms
            r, c, h, w = window
            small = np.zeros((*size, 3), np.uint8)
            small[r:r + h, c:c + w] = bin2(rgb[2 * r:2 * (r + h), 2 * c:2 * (c + w)])
            best = self._best_box(rgb, small, window)
        if best is None:
            best = self._best_box(rgb, bin2(rgb))
            self.n_detector += 1
        self._last_box = None if best is None or T_BE is None else (best.corners.copy(), T_BE.copy())
        return None if best is None else 2.0 * best.corners  # bin2 halved the pixels (continuous coordinates scale exactly)

    def _best_box(self, rgb: np.ndarray, small: np.ndarray, window: tuple[int, int, int, int] | None = None):
        """The selected Detection (320 x 240 px) of the detector on ``small`` (in ``window`` when
        given) and the refiner on the full frame ``rgb``, or None."""
        kw = {} if window is None else {"window": window}  # a plain detector callable takes no window
        dets = self.detector(small, self.cfg.score_threshold, **kw)
        if self.refiner is not None and dets:
            dets = self.refiner(rgb, dets, small.shape[:2])
        return select_box(dets, self.class_id, self.cfg.any_class)

    def _track_window(self, size: tuple[int, int], T_BE: np.ndarray | None) -> tuple[int, int, int, int] | None:
        """(row, col, h, w) of the detector's window around the last box (320 x 240 px), or None
        when tracking does not apply (off, no last box, or the hand moved too far since)."""
        c = self.cfg
        if not c.track_box or T_BE is None or self._last_box is None:
            return None
        corners, T_last = self._last_box
        d, a = pose_error(T_BE, T_last)
        if 1e3 * d > c.track_max_mm or np.rad2deg(a) > c.track_max_deg:
            return None
        (H, W), (h, w) = size, c.track_window
        u, v = corners.mean(0)
        return (int(np.clip(round(v - h / 2), 0, H - h)), int(np.clip(round(u - w / 2), 0, W - w)), h, w)

    # --- episode --------------------------------------------------------------------
    def reset(self, obs: Observation) -> None:
        self.script = ScriptedInsertion(self.cfg, self.part.insertion_depth, self.k.dt, self.k.impedance.K_t)
        self.setpoint = obs.T_BE.copy()
        self.goal = obs.T_BE.copy()
        self._last_box = None  # (corners in 320 x 240 px, the hand pose of their frame) for track_box
        self.n_detector = 0  # frames whose detector ran over the whole frame (the rest in a window)
        self.phase = "detect" if self.cfg.coarse else "fine"
        self.iteration = self.attempts = 0
        self._reached_at: float | None = None
        self.converged = False
        self.T_BK: np.ndarray | None = None
        self.polarity_done = not (self.cfg.coarse and self.cfg.polarity_check != "off")
        self._pol_first: tuple[float, np.ndarray] | None = None  # two_views: (score, T_BK) of the first view
        self._trace = {"pred_t_mm": [], "pred_r_deg": [], "pred_dx_mm": [], "pred_dy_mm": [], "pred_dz_mm": [],
                       "polarity_ncc": [], "polarity_ncc_turned": []}

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}

    def _move(self, obs: Observation) -> bool:
        """Step the set-point toward ``goal``; True once it is there and the robot has settled."""
        self.setpoint = step_toward(self.setpoint, self.goal, self.k.dt, self.cfg.v_servo, self.cfg.w_servo)
        d, _ = pose_error(obs.T_BE, self.goal)
        if not (np.allclose(self.setpoint, self.goal) and d < self.cfg.settle_tol):
            self._reached_at = None
            return False
        if self._reached_at is None:
            self._reached_at = obs.t
        return obs.t - self._reached_at >= self.cfg.settle_s

    def _hold(self, phase: str) -> Action:
        return Action(Command(self.setpoint.copy(), 0.0), phase, False)

    def act(self, obs: Observation) -> Action:
        if self.phase == "detect":
            return self._coarse(obs)
        if self.phase in ("coarse", "fine", "yaw", "align"):
            if not self._move(obs):
                return self._hold(self.phase)
            if self.phase == "yaw":
                return self._yaw(obs)
            if self.phase == "align":
                return self._align(obs)
            self.phase = "fine"
            return self._fine(obs)
        return self._insert(obs)

    def _coarse(self, obs: Observation) -> Action:
        img = self._frame(obs)
        corners = self._detect(img.rgb, obs.T_BE)
        if corners is None:
            self.attempts += 1
            if self.attempts >= self.cfg.detect_attempts:
                raise ReceptacleNotDetected(f"no {self.part.name} box in {self.attempts} frames (coarse stage)")
            return self._hold("detect")
        if img.depth is None:
            raise ValueError(f"{self.name}: camera {self.cfg.camera!r} gives no depth; the coarse stage needs RGB-D")
        calib = obs.calib[self.cfg.camera]
        try:
            kf = keypoint_frame(corners, img.depth, calib.K)
        except CoarseFailure as exc:
            raise ReceptacleNotDetected(f"coarse stage: {exc}") from exc
        self.T_BK = obs.T_BE @ calib.T_EC @ kf.T_CK
        self.goal = self.T_BK @ self.bn.T_KE
        self.phase = "coarse"
        return self._hold("coarse")

    def _fine(self, obs: Observation) -> Action:
        c = self.cfg
        rgb = self._frame(obs).rgb
        corners = self._detect(rgb, obs.T_BE)
        if corners is None and (self.siamese.masked or not self.polarity_done):
            self.attempts += 1
            if self.attempts >= c.detect_attempts:
                raise ReceptacleNotDetected(f"no {self.part.name} box in the live image (fine stage, iteration {self.iteration})")
            self._reached_at = obs.t  # wait one more settle period and look again
            return self._hold("fine")
        if not self.polarity_done:
            action = self._polarity(rgb, corners)
            if action is not None:
                return action
        off = self.siamese(self.reference, rgb, corners)
        t_mm = 1e3 * float(np.linalg.norm(off.t))
        r_deg = float(np.rad2deg(2 * np.arccos(np.clip(abs(off.q[0]), 0.0, 1.0))))
        scale = 1.0
        if self.iteration >= 2 and (t_mm > c.max_step_mm or r_deg > c.max_step_deg):
            scale = min(c.max_step_mm / max(t_mm, 1e-9), c.max_step_deg / max(r_deg, 1e-9))
            self._trace.setdefault("clipped_t_mm", []).append(t_mm)
        for key, v in zip(("pred_dx_mm", "pred_dy_mm", "pred_dz_mm"), 1e3 * off.t):
            self._trace[key].append(float(v))
        self._trace["pred_t_mm"].append(t_mm)
        self._trace["pred_r_deg"].append(r_deg)
        if (t_mm < 1e3 * c.t_threshold and r_deg < c.r_threshold_deg) or self.iteration >= c.max_iterations:
            self.converged = t_mm < 1e3 * c.t_threshold and r_deg < c.r_threshold_deg
            if c.align_refine > 0:  # onto the taught axis first, then look
                self.phase, self.align_steps, self._reached_at = "align", 0, None
                self.goal = turn_axis_about(obs.T_BE, self._taught_up(), self.pivot_E)
                return self._hold("align")
            self.phase, self.yaw_steps = "yaw", 0
            return self._yaw(obs)
        f = c.gain * scale
        D = damp_tilt(off.T_delta, self.pivot_E, c.servo_tilt_gain)
        D = D if f == 1 else interpolate_pose(np.eye(4), D, f)
        self.goal = obs.T_BE @ D
        self.iteration += 1
        self._reached_at = None
        return self._hold("fine")

    def _turn_to(self, T_BK: np.ndarray) -> Action:
        """Move (open loop, as the coarse move) to the bottleneck pose of keypoint frame T_BK."""
        self.T_BK = T_BK
        self.goal = self.T_BK @ self.bn.T_KE
        self.phase, self._reached_at = "coarse", None
        return self._hold("coarse")

    def _polarity(self, rgb: np.ndarray, corners: np.ndarray) -> Action | None:
        """The polarity test (``polarity_check``): an Action to move for it, or None to go on servoing."""
        half = make_pose(rot_z(np.pi))  # half a turn about K's z (the face normal) through its origin
        if self.cfg.polarity_check == "turned_reference":
            self.polarity_done = True
            turned, ncc, ncc_t = polarity_check(rgb, corners, self.bn.rgb, self.bn.corners)
            self._trace["polarity_ncc"].append(ncc)
            self._trace["polarity_ncc_turned"].append(ncc_t)
            return self._turn_to(self.T_BK @ half) if turned else None
        score = box_aligned_ncc(rgb, corners, self.bn.rgb, self.bn.corners)
        score = score if np.isfinite(score) else -np.inf
        if self._pol_first is None:  # first view taken: look from the half-turned pose
            self._pol_first = (score, self.T_BK.copy())
            self._trace["polarity_ncc"].append(score)
            return self._turn_to(self.T_BK @ half)
        self.polarity_done = True
        self._trace["polarity_ncc_turned"].append(score)
        first_score, first_T_BK = self._pol_first
        return None if score > first_score else self._turn_to(first_T_BK)

    def _yaw(self, obs: Observation) -> Action:
        """One yaw-only correction from the image (``yaw_refine``), or the insertion."""
        if self.yaw_steps >= self.cfg.yaw_refine:
            return self._start_insert(obs)
        rgb = self._frame(obs).rgb
        if self.cfg.yaw_source == "box":  # the (refined) box's image angle against the stored box's
            corners = self._detect(rgb)
            if corners is None:
                return self._start_insert(obs)
            angle = _box_turn_deg(corners, self.bn.corners)
        else:
            angle, _ = image_rotation(rgb, self.bn.rgb, self.bn.corners)
        self._trace.setdefault("yaw_image_deg", []).append(float(angle))
        if abs(angle) < self.cfg.yaw_tol_deg:
            return self._start_insert(obs)
        self.yaw_steps += 1
        self.goal = obs.T_BE @ self._turn_about_pivot(-angle)
        self._reached_at = None
        return self._hold("yaw")

    def _turn_about_pivot(self, deg: float) -> np.ndarray:
        """(4, 4) in E: a turn by ``deg`` about E's z axis through the Siamese pivot."""
        Tp = make_pose(t=self.pivot_E)
        return Tp @ make_pose(rot_z(np.deg2rad(deg))) @ inv_pose(Tp)

    def _taught_up(self) -> np.ndarray:
        return self.bn.T_BE[:3, 2] / np.linalg.norm(self.bn.T_BE[:3, 2])

    def _align(self, obs: Observation) -> Action:
        """One look of the final alignment (``align_refine``), or the insertion."""
        if self.align_steps >= self.cfg.align_refine:
            return self._start_insert(obs)
        img = self._frame(obs)
        corners = self._detect(img.rgb, obs.T_BE)
        if corners is None or img.depth is None:
            return self._start_insert(obs)
        c = self.cfg
        try:
            d_E = box_shift_E(corners, self.bn.corners, img.depth, obs.calib[c.camera],
                              ref_origin_E=inv_pose(self.bn.T_KE)[:3, 3], stride=c.align_stride)
        except CoarseFailure:
            d_E = np.zeros(3)
        turn = (ecc_turn_deg(img.rgb, self.bn.rgb, self.bn.corners, img.depth, iterations=c.align_ecc_iterations)
                if c.align_turn == "ecc" else None)
        if turn is None:
            turn = _box_turn_deg(corners, self.bn.corners)
        self._trace.setdefault("align_shift_mm", []).append(float(1e3 * np.linalg.norm(d_E)))
        self._trace.setdefault("align_turn_deg", []).append(float(turn))
        if 1e3 * np.linalg.norm(d_E) < self.cfg.align_tol_mm and abs(turn) < self.cfg.yaw_tol_deg:
            return self._start_insert(obs)
        self.align_steps += 1
        self.goal = obs.T_BE @ make_pose(t=d_E) @ self._turn_about_pivot(-turn)
        self._reached_at = None
        return self._hold("align")

    def _start_insert(self, obs: Observation) -> Action:
        self.T_seated, self.up = fixed_move(obs.T_BE, self.bn.height, self.cfg.descend, self.bn.T_BE, self.pivot_E)
        self.script.reset(obs)
        self.phase = "insert"
        return self._insert(obs)

    def _insert(self, obs: Observation) -> Action:
        remaining = float(self.up @ (obs.T_BE[:3, 3] - self.T_seated[:3, 3]))
        T, phase, done = self.script.step(obs, self.T_seated, self.up, remaining)
        return Action(Command(T, 0.0), phase, done)


@dataclass
class EaCtfvsWholeConfig(EaCtfvsConfig):
    """EA-CTFVS with the whole-image Siamese net (M_whole) in place of M_ei."""

    siamese: str = "checkpoints/siamese_whole.pt"


@register_controller("ea_ctfvs_whole")
class EaCtfvsWholeController(EaCtfvsController):
    Config = EaCtfvsWholeConfig


@dataclass
class EndToEndConfig(EaCtfvsConfig):
    """The fine controller alone (the seed's end-to-end baseline): no coarse stage."""

    coarse: bool = False
    max_iterations: int = 30


@register_controller("end_to_end")
class EndToEndController(EaCtfvsController):
    Config = EndToEndConfig


__all__ = ["EaCtfvsConfig", "EaCtfvsController", "EaCtfvsWholeController", "EndToEndController",
           "ReceptacleNotDetected"]
