"""Insert-One (seed 000): pick from the table, tracking-based alignment, then impedance search.

Three controllers share this class and one config:

* ``insert_one``: eq. 5 once, then the feedback law (eqs. 6-8, K_t = 1, K_R = 0.3) until
  e_c (eq. 4) < ``eps`` or ``max_iterations``; then the search stage
  (:mod:`percept.control.insert_one_search`).
* ``insert_one_wo_ics``: the same alignment, then a plain push down the believed hole axis
  (the shared :class:`~percept.control.base.ScriptedInsertion`), no search.
* ``insert_one_dc``: the paper's Direct Control: eq. 5 once, then the same search.

Start: with the fingers open (the measured gripper width wider than the part's grasp), the
part is on the table (the seed's setting): it is found by
:func:`~percept.perception.tracker_init.initialise_on_table`, grasped by eq. 3 and lifted
(:mod:`percept.control.insert_one_grasp`); a polarised part is then checked for having been
taken half a turn round (:mod:`percept.perception.tracker_polarity`, on the lifted part,
whose underside the cameras now see); the eq. 5 move then carries it over the receptacle
through a via pose ``transfer_clearance_m`` above the target, and eq. 5 itself re-estimates
the in-hand pose from the tracked object and the measured hand (eq. 2), as the slip of the
grasp requires. With the part already in the hand, the alignment starts at once.

What it uses (all in the Observation or known before the episode): the images of the world
camera(s) its env overrides render, their believed calibration, the measured T_BE and
wrench, the part's mesh (the tracker's model), the hole axis the demonstration showed
(:meth:`~percept.control.insert_one_align.Demo.insertion_axis`: in the robot's own frame,
so a wrong T_BC does not tilt the push; ``T_BH_prior`` is not used) and the
demonstration file (whose in-hand pose and end-effector pose give the tracker's first
guess, :meth:`~percept.control.insert_one_align.Demo.predicted_T_CO`, refined on the first frame) (:class:`~percept.control.insert_one_align.Demo`). No ground truth.

One alignment iteration: send the reference pose (rate-limited by ``v_move`` / ``w_move``),
wait ``settle_s`` after the set-point got there while tracking every control period, then
read T_CO from the tracker (T_CO = T_BC^-1 T_BO with the believed T_BC of the demo's
camera: the law is object-centric in that camera's frame, as in the paper) and compute e_c.
A lost track raises :class:`TrackLost`; the harness records the episode as failed with the
message (``controller raised: TrackLost: ...``).

Trace: ``e_c`` (eq. 4, rad + m) and ``e_c_trans_mm`` per alignment iteration (believed);
``drop_mm`` (the TCP drop seen in the search) once, if the search started; from a table
start also ``init_score`` (the table initialisation's tracker score) and ``grasp_shift_mm`` /
``grasp_shift_deg`` (the eq. 2 in-hand pose after the lift against the demonstrated T_EO_p),
and for a polarised part ``polarity_turned`` (1: the track was turned half a turn) and
``polarity_error_mm`` (the kept and the turned hypothesis's summed depth errors); with the
regrasp on, ``in_hand_depth_mm`` per check and ``regrasp`` (1 once the part was put down to
be picked again, :mod:`percept.control.insert_one_regrasp`; phases ``carry``, ``put_down``,
``release``, ``retreat``, then the table pick's); with the re-pick on, ``repick`` (the count)
and ``repick_t_s`` once a part fell out of the hand (phase ``go_home``, then the table
start's, :mod:`percept.control.insert_one_recover`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.control.base import Action, ScriptConfig, ScriptedInsertion, TaskKnowledge, register_controller, shifted
from percept.control.insert_one_align import Demo, direct_target, feedback_target, load_demo, pose_dist
from percept.control.insert_one_grasp import GraspConfig, RepickConfig, TableGrasp, grasp_pose, nearest_equivalent, part_dropped
from percept.control.insert_one_recover import Recoveries, TrackLost
from percept.control.insert_one_regrasp import RegraspConfig
from percept.control.insert_one_search import ImpedanceSearch, SearchConfig
from percept.control.motion import reached, step_toward
from percept.geometry.se3 import inv_pose, pose_error
from percept.perception.tracker_polarity import PolarityConfig
from percept.sim.observation import Command, Observation


@dataclass
class InsertOneConfig:
    """demo: the demonstration file (JSON, one entry per part; hashed into the cell
    fingerprint). cameras: world cameras to track with (empty: every world camera with
    images; the demo's camera must be among them). tracker: TrackerConfig overrides.
    init_updates: tracker updates on the first frame (from the nominal grasp).
    K_t, K_R: feedback gains (eqs. 7, 6). eps: e_c threshold (rad + m). max_iterations:
    alignment iterations (the eq. 5 move counts as the first). settle_s: wait after the
    set-point reached the reference before measuring (s). v_move, w_move: set-point
    speed limits (m/s, rad/s). search: the search stage. push: the plain push of
    ``insert_one_wo_ics`` (its approach_clearance is replaced by the demo's clearance).
    start: "auto" (the table start when the fingers are open at reset), "table" or
    "in_hand". grasp: the pick from the table. v_transfer: set-point speed (m/s) of the
    eq. 5 move after a pick, which first goes to a via pose ``transfer_clearance_m``
    (world z) above its target. self_filter: hide the pixels the robot's own hand covers
    from the tracker (:func:`~percept.perception.hand_mask.hand_mask`, from the measured
    T_BE and finger opening). grasp_through_demo: eq. 3 places the part found by the camera
    in the robot's frame through the demonstration's hand-eye relation
    (:meth:`~percept.control.insert_one_align.Demo.T_BC_demo`) instead of the believed
    T_BC, so a calibration error does not move the fingers off the part. polarity_check:
    for a polarised part (symmetry 1) picked from the table, once lifted, decide between the
    tracked pose and its ``polarity.turn_rad`` twin by the depth where the two differ
    (:func:`~percept.perception.tracker_polarity.check_polarity`); eq. 5 then turns the
    wrist as needed. regrasp: our addition, off by default (``depth_m`` 0): a part
    found (eq. 2, before eq. 5) sitting deeper between the fingers than demonstrated is put
    down on the table and picked again by eq. 3 (:mod:`percept.control.insert_one_regrasp`).
    pick_tracker: our addition, TrackerConfig overrides (on top of ``tracker``) while the
    part is found on the table and picked (phases ``locate`` and ``grasp``, the regrasp's
    pick and the polarity check after the lift included); empty: ``tracker`` throughout. repick: our addition, off by default
    (``max_repicks`` 0): a part whose track is lost while the fingers, commanded shut on
    it, have closed on nothing fell out of the hand: the hand opens, goes back to its start
    pose and the part is found on the table and picked again
    (:class:`~percept.control.insert_one_grasp.Retreat`)."""

    checkpoint_params = ("demo",)

    demo: str = "demos/insert_one.json"
    cameras: tuple[str, ...] = ()
    tracker: dict = field(default_factory=dict)
    init_updates: int = 3
    K_t: float = 1.0
    K_R: float = 0.3
    eps: float = 0.002
    max_iterations: int = 8
    settle_s: float = 0.3
    v_move: float = 0.03
    w_move: float = 0.5
    search: SearchConfig = field(default_factory=SearchConfig)
    push: ScriptConfig = field(default_factory=ScriptConfig)
    start: str = "auto"
    grasp: GraspConfig = field(default_factory=GraspConfig)
    v_transfer: float = 0.1
    transfer_clearance_m: float = 0.05
    self_filter: bool = True
    grasp_through_demo: bool = True
    polarity_check: bool = True
    polarity: PolarityConfig = field(default_factory=PolarityConfig)
    regrasp: RegraspConfig = field(default_factory=RegraspConfig)
    pick_tracker: dict = field(default_factory=dict)
    repick: RepickConfig = field(default_factory=RepickConfig)

    def __post_init__(self) -> None:
        if self.max_iterations < 1 or self.init_updates < 1 or self.eps <= 0:
            raise ValueError("InsertOneConfig: need max_iterations >= 1, init_updates >= 1, eps > 0")
        if self.start not in ("auto", "table", "in_hand"):
            raise ValueError(f"InsertOneConfig.start must be 'auto', 'table' or 'in_hand', got {self.start!r}")


_MODELS: dict[tuple, object] = {}


def _view_model(part):
    """The tracker's sparse viewpoint model of the part's object mesh (cached per mesh)."""
    from percept.perception.tracker_model import build_view_model, concat_meshes

    V, F = concat_meshes(part.obj.visuals)
    key = (part.name, V.shape, float(np.round(V.sum(), 9)), F.shape)
    if key not in _MODELS:
        _MODELS[key] = build_view_model(V, F)
    return _MODELS[key]


class InsertOneBase(Recoveries):
    """Shared alignment / finish logic; subclasses set ``feedback`` and ``finish``."""

    requires_oracle = False
    Config = InsertOneConfig
    feedback = True  # iterate eqs. 6-7 after eq. 5
    finish = "search"  # "search" or "push"

    def __init__(self, knowledge: TaskKnowledge, cfg: InsertOneConfig):
        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.demo: Demo = load_demo(cfg.demo, self.part.name)
        self.model = _view_model(self.part)
        self._trace: dict[str, list[float]] = {}

    # --- episode ---------------------------------------------------------------------
    def reset(self, obs: Observation) -> None:
        from percept.perception.tracker import Tracker, TrackerCamera, TrackerConfig

        names = list(self.cfg.cameras) or [n for n, c in obs.calib.items() if c.mount == "world" and n in obs.images]
        for n in names + [self.demo.camera]:
            cal = obs.calib.get(n)
            if cal is None or cal.mount != "world" or n not in obs.images:
                raise ValueError(f"{self.name}: camera {n!r} is not a rendered world camera of this observation "
                                 f"(rendered: {sorted(obs.images)}); set obs_cameras in the controller's env")
        if self.demo.camera not in names:
            raise ValueError(f"{self.name}: the demo's camera {self.demo.camera!r} is not among cameras {names}")
        cams = [TrackerCamera(n, obs.calib[n].K, obs.calib[n].T_BC) for n in names]
        self._tracker_cfg = TrackerConfig.from_dict(dict(self.cfg.tracker))
        self._pick_tracker_cfg = TrackerConfig.from_dict({**dict(self.cfg.tracker), **dict(self.cfg.pick_tracker)})
        self.tracker = Tracker(self.model, cams, self._tracker_cfg)
        self.T_BC = np.asarray(obs.calib[self.demo.camera].T_BC, float)
        self.up = self.demo.insertion_axis()
        self._trace = {"e_c": [], "e_c_trans_mm": []}
        self._T_BE_prev = obs.T_BE.copy()
        self.held = True
        self.via: np.ndarray | None = None
        self.iteration = 0
        self._reached_at: float | None = None
        self.search: ImpedanceSearch | None = None
        self.script: ScriptedInsertion | None = None
        self.put_down: PutDown | None = None
        self._regrasped = False
        self._T_BE_home = obs.T_BE.copy()
        self.retreat = None  # the re-pick's Retreat, once a drop started it
        self._repicks = 0
        on_table = self.cfg.start == "table" or (
            self.cfg.start == "auto" and obs.gripper_width > self.part.grasp.width + 0.005)
        self._picked = on_table  # the part was picked from the table in this episode
        if on_table:
            self._reset_table(obs)
            return
        # First guess: the object in the hand as demonstrated, placed in the camera by the
        # robot's motion since the demo (not by the believed T_BC, which may be centimetres
        # off at the object), then expressed in the tracker's (believed) world frame.
        self.tracker.set_pose(self.T_BC @ self.demo.predicted_T_CO(obs.T_BE))
        self.phase = "init"
        for _ in range(self.cfg.init_updates):
            self._track(obs)
        self.setpoint = obs.T_BE.copy()
        self.reference = self.setpoint.copy()
        self.phase = "align"
        self._begin_iteration(obs)

    def _reset_table(self, obs: Observation) -> None:
        from percept.perception.tracker_init import TableInitConfig, initialise_on_table

        self.phase = "locate"
        self.tracker.cfg = self._pick_tracker_cfg
        res = initialise_on_table(self.tracker, obs.images, TableInitConfig(n_yaw=self.cfg.grasp.n_yaw))
        if res.status != "ok":
            raise TrackLost(f"the part was not found on the table (best score {res.score:.2f})")
        self._trace["init_score"] = [float(res.score)]
        T_BO = self.tracker.T_BO
        if self.cfg.grasp_through_demo:  # what the camera sees, in the frame the robot moves in
            T_BO = self.demo.T_BC_demo() @ inv_pose(self.T_BC) @ T_BO
        T_g = grasp_pose(T_BO, self.demo.T_EO_p, self.demo.T_BE_p[:3, :3], self.part.symmetry)
        self.pick = TableGrasp(self.cfg.grasp, T_g, self.part.grasp.width, self.k.dt, obs.T_BE)
        self.held = False
        self.phase = "grasp"

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}

    def _track(self, obs: Observation) -> np.ndarray:
        """Update the tracker on ``obs``; the object pose T_CO in the demo camera's frame.
        While the part is found and picked the tracker runs with ``pick_tracker``: the
        depth-only final searches lean on the few depth points the closing fingers leave
        and lost a plug adapter during the lift (README, Insert-One)."""
        self.tracker.cfg = self._pick_tracker_cfg if self.phase in ("locate", "grasp") else self._tracker_cfg
        if self.held:  # the part moves with the hand: predict by the hand's measured motion
            self.tracker.move(obs.T_BE @ inv_pose(self._T_BE_prev))
        self._T_BE_prev = obs.T_BE.copy()
        r = self.tracker.update(obs.images, self._hand_masks(obs))
        if r.status != "ok":
            raise TrackLost(f"tracker lost the object at t = {obs.t:.2f} s in phase {self.phase!r} "
                            f"(score {r.score:.2f}, {r.n_depth} depth / {r.n_region} region residuals)")
        return self._T_CO()

    def _hand_masks(self, obs: Observation) -> dict | None:
        """The self-filter's ``{camera: (H, W) bool}`` hand pixels (None when it is off)."""
        if not self.cfg.self_filter:
            return None
        from percept.perception.hand_mask import hand_mask

        # The hand where the cameras see it: placed by the robot's own motion since the
        # demo (T_CE_p T_BE_p^-1 T_BE, as the seed tracks the hand's CAD), then put in the
        # believed frame the tracker's cameras share; through the believed T_BC alone, an
        # 8 deg calibration error would mask the wrong pixels.
        T_BE_seen = self.T_BC @ self.demo.predicted_T_CE(obs.T_BE)
        return {c.name: hand_mask(c.K, c.T_BC, T_BE_seen, obs.gripper_width) for c in self.tracker.cameras}

    def _check_polarity(self, obs: Observation) -> None:
        """Once a polarised part is lifted: keep the tracked pose or its half-turned twin,
        whichever the depth where they differ supports (trace ``polarity_turned`` 0 / 1 and
        ``polarity_error_mm``: the two hypotheses' summed depth errors there, mm)."""
        from percept.perception.tracker_model import concat_meshes
        from percept.perception.tracker_polarity import check_polarity

        V, F = concat_meshes(self.part.obj.visuals)
        res = check_polarity(self.tracker, V, F, obs.images, self._hand_masks(obs), self.cfg.polarity)
        self._trace["polarity_turned"] = [float(res.turned)]
        self._trace["polarity_error_mm"] = [1e3 * res.error_kept_m, 1e3 * res.error_turned_m]
        if res.turned:
            self.tracker.set_pose(res.T_BO, res.frames)

    def _T_CO(self) -> np.ndarray:
        """The tracked object pose in the demo camera's frame, as the symmetric equivalent
        nearest the demonstrated one (a round gear's yaw is no error to correct)."""
        return nearest_equivalent(inv_pose(self.T_BC) @ self.tracker.T_BO, self.demo.T_CO_p, self.part.symmetry)

    def _begin_iteration(self, obs: Observation) -> None:
        """Measure e_c on the current frame and pick the next reference, or leave the
        alignment stage."""
        T_CO = self._T_CO()
        e_c = pose_dist(T_CO, self.demo.T_CO_p)
        self._trace["e_c"].append(e_c)
        self._trace["e_c_trans_mm"].append(1e3 * float(np.linalg.norm(T_CO[:3, 3] - self.demo.T_CO_p[:3, 3])))
        if self._needs_regrasp(obs, T_CO):
            return
        last = self.iteration >= (self.cfg.max_iterations if self.feedback else 1)
        if self.iteration > 0 and (e_c < self.cfg.eps or last):
            self._start_finish(obs)
            return
        if self.iteration == 0:  # eq. 5 (Direct Control's only move)
            self.reference = direct_target(self.T_BC, self.demo.T_CO_p, T_CO, obs.T_BE)
            if self._picked:  # after a pick: eq. 2's in-hand pose, over a via pose
                d, a = pose_error(inv_pose(inv_pose(self.T_BC) @ obs.T_BE) @ T_CO, self.demo.T_EO_p)
                self._trace["grasp_shift_mm"] = [1e3 * d]
                self._trace["grasp_shift_deg"] = [float(np.rad2deg(a))]
                self.via = shifted(self.reference, self.up, self.cfg.transfer_clearance_m)
        else:  # eqs. 6-7 from the measured end-effector pose
            self.reference = feedback_target(self.T_BC, self.demo.T_CO_p, T_CO, obs.T_BE, self.cfg.K_t, self.cfg.K_R)
        self.iteration += 1
        self._reached_at = None

    def _start_finish(self, obs: Observation) -> None:
        # The surface, as the TCP height at which the object would touch it: the demo held
        # the object clearance_m above it at the pose just aligned to.
        z_surface = float(self.up @ self.setpoint[:3, 3]) - self.demo.clearance_m
        if self.finish == "search":
            self.phase = "search"
            self.search = ImpedanceSearch(self.cfg.search, self.setpoint, self.up, z_surface, self.k.dt, obs.t)
        else:
            self.phase = "push"
            pc = ScriptConfig(**{**vars(self.cfg.push), "approach_clearance": self.demo.clearance_m})
            self.script = ScriptedInsertion(pc, self.part.insertion_depth, self.k.dt, self.k.impedance.K_t)
            self.script.reset(obs)
            self._goal = shifted(self.setpoint, self.up, -(self.demo.clearance_m + self.part.insertion_depth))

    def act(self, obs: Observation) -> Action:
        try:
            return self._act(obs)
        except TrackLost:
            if not (self.held and self._repicks < self.cfg.repick.max_repicks
                    and part_dropped(obs.gripper_width, self.part.grasp.width, self.cfg.repick)):
                raise
        return self._start_repick(obs)

    def _act(self, obs: Observation) -> Action:
        if self.phase == "go_home":
            return self._step_retreat(obs)
        if self.phase == "put_down":
            return self._step_put_down(obs)
        if self.phase == "grasp":
            self._track(obs)
            cmd, done = self.pick.step(obs)
            self.held = self.pick.held
            if not done:
                return Action(cmd, self.pick.phase, False)
            self.setpoint = self.pick.setpoint.copy()
            # The check refines its two hypotheses with the pick's schedule, the one the track
            # followed: with the depth-final one it turned a correct track of Table I's plug
            # adapter -45 deg episode 19 (kept 390 mm of summed error against 178 mm; with
            # the pick's schedule 41 against 211, and 14 of 14 decided right, README).
            self.tracker.cfg = self._pick_tracker_cfg
            if self.cfg.polarity_check and self.part.symmetry == 1 and not self._regrasped:
                self._check_polarity(obs)
            self.phase = "align"
            self._begin_iteration(obs)
            return Action(Command(self.setpoint, 0.0), "align", False)
        if self.phase == "align" and self.via is not None:
            self._track(obs)
            self.setpoint = step_toward(self.setpoint, self.via, self.k.dt, self.cfg.v_transfer, self.cfg.w_move)
            if reached(self.setpoint, self.via, 1e-9, 1e-9):
                self.via = None
            return Action(Command(self.setpoint, 0.0), "transfer", False)
        if self.phase == "align":
            self._track(obs)
            self.setpoint = step_toward(self.setpoint, self.reference, self.k.dt, self.cfg.v_move, self.cfg.w_move)
            if reached(self.setpoint, self.reference, 1e-9, 1e-9):
                self._reached_at = obs.t if self._reached_at is None else self._reached_at
                if obs.t - self._reached_at >= self.cfg.settle_s:
                    self._begin_iteration(obs)
            if self.phase in ("align", "put_down"):
                return Action(Command(self.setpoint, 0.0), "align", False)
        if self.phase == "search":
            cmd, phase, done = self.search.step(obs)
            if self.search.drop_at is not None and "drop_mm" not in self._trace:
                self._trace["drop_mm"] = [1e3 * (self.search.z_ref - self.search.min_z)]
            return Action(cmd, phase, done)
        remaining = float(self.up @ (obs.T_BE[:3, 3] - self._goal[:3, 3]))
        T, phase, done = self.script.step(obs, self._goal, self.up, remaining)
        return Action(Command(T, 0.0, images=False), phase, done)  # the push does not look


@register_controller("insert_one")
class InsertOneController(InsertOneBase):
    """Insert-One: feedback alignment, then the impedance search."""


@register_controller("insert_one_wo_ics")
class InsertOneWithoutSearch(InsertOneBase):
    """Insert-One without the impedance control search: feedback alignment, then a plain push."""

    finish = "push"


@register_controller("insert_one_dc")
class InsertOneDirectControl(InsertOneBase):
    """The paper's Direct Control: eq. 5 once, then the same impedance search."""

    feedback = False
