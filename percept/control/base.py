"""The controller interface and registry.

A controller is built once per episode from what an integrator knows before the
episode starts (:class:`TaskKnowledge`: part CAD, control rate, the robot's
impedance gains) and its own config dataclass. It then sees only
:class:`~percept.sim.observation.Observation` objects::

    ctrl = make_controller("direct", knowledge, {"v_insert": 0.01})
    ctrl.reset(obs0)
    while True:
        action = ctrl.act(obs)          # Action(command, phase, done)
        if action.done: break
        obs = env.step(action.command)
    ctrl.trace()                        # optional: {"name": [per-iteration floats]}

What a controller commands is a :class:`~percept.sim.observation.Command`: the pose
set-point and the gripper, and optionally task-space stiffness / damping and a wrench
overlay for that control period; nothing else reaches the env's impedance.

Ground truth reaches a controller only if its class sets ``requires_oracle = True``;
then (and only then) :func:`make_controller` passes ``oracle_info``, a function
returning the current :class:`~percept.sim.observation.Info`. Such controllers must be
named "oracle..." (docs/conventions.md: ground truth only for metrics and oracle baselines).

This package imports neither mujoco nor trimesh: its types come from
:mod:`percept.sim.observation` (the part is only a type hint here).

``ScriptedInsertion`` is the approach / descend / push-down sequence shared by the
oracle and the direct baseline; they differ only in where they believe the goal is.
"""
from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, ClassVar, Mapping, Protocol, runtime_checkable

import numpy as np

from percept.control.motion import step_toward
from percept.geometry.se3 import pose_error
from percept.sim.observation import Command, ImpedanceParams, Info, Observation
from percept.strict import from_dict
from percept.util.registry import Registry

if TYPE_CHECKING:
    from percept.sim.parts import PartPair


def frozen_copy(obj: Any) -> Any:
    """A deep copy of ``obj`` in which every numpy array is read-only.

    Walks dataclasses, dicts, lists, tuples and trimesh meshes (vertices, faces). Attribute
    assignment on a plain dataclass cannot be blocked; the copy is what keeps such a
    mutation away from the original (the env's part and impedance)."""
    out = copy.deepcopy(obj)
    _freeze(out, set())
    return out


def _freeze(obj: Any, seen: set[int]) -> None:
    if id(obj) in seen or isinstance(obj, (str, bytes, int, float, complex, bool, type(None))):
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        obj.flags.writeable = False
    elif isinstance(obj, dict):
        for v in obj.values():
            _freeze(v, seen)
    elif isinstance(obj, (list, tuple, set, frozenset)):
        for v in obj:
            _freeze(v, seen)
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            _freeze(getattr(obj, f.name), seen)
    elif type(obj).__module__.startswith("trimesh") and hasattr(obj, "vertices"):
        for name in ("vertices", "faces"):
            arr = getattr(obj, name, None)
            if isinstance(arr, np.ndarray):
                arr.flags.writeable = False


@dataclass
class TaskKnowledge:
    """What a controller knows up front: part CAD (geometry, nominal grasp, seated pose),
    the control rate (Hz) and the configured impedance gains of the robot.

    ``part`` and ``impedance`` are deep copies of what the constructor is given, with every
    numpy array read-only (:func:`frozen_copy`): a controller cannot move the env's seated
    pose, tolerances or gains (the env and its success test keep their own objects)."""

    part: PartPair
    control_hz: float
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)

    def __post_init__(self) -> None:
        self.part = frozen_copy(self.part)
        self.impedance = frozen_copy(self.impedance)

    @property
    def dt(self) -> float:
        return 1.0 / self.control_hz


@dataclass
class Action:
    """One controller output: the command, a phase label (for traces/reports) and whether the
    controller considers the episode finished."""

    command: Command
    phase: str = ""
    done: bool = False


@runtime_checkable
class Controller(Protocol):
    """reset(first Observation); act(Observation) -> Action; optional trace()."""

    name: ClassVar[str]
    requires_oracle: ClassVar[bool]

    def reset(self, obs: Observation) -> None: ...

    def act(self, obs: Observation) -> Action: ...


# --- registry ------------------------------------------------------------------
#: Controller classes by name (one registry style across percept: :mod:`percept.util.registry`).
CONTROLLERS: Registry[type] = Registry("controller")


def register_controller(name: str):
    """Class decorator: register ``cls`` under ``name``. The class needs a ``Config`` dataclass
    and a constructor ``(knowledge, config)`` (plus ``oracle_info`` when ``requires_oracle``)."""

    def deco(cls: type) -> type:
        if not dataclasses.is_dataclass(getattr(cls, "Config", None)):
            raise TypeError(f"controller {name!r}: class {cls.__name__} needs a dataclass attribute 'Config'")
        if getattr(cls, "requires_oracle", False) and not name.startswith("oracle"):
            raise ValueError(f"controller {name!r} reads ground truth; its name must start with 'oracle'")
        CONTROLLERS.add(name, cls)  # a different class under a taken name is a ValueError
        cls.name = name
        cls.requires_oracle = bool(getattr(cls, "requires_oracle", False))
        return cls

    return deco


def controller_names() -> list[str]:
    """The registered controller names, sorted."""
    return CONTROLLERS.names()


def controller_class(name: str) -> type:
    """The class registered as ``name``; an unknown name is a KeyError listing the valid ones."""
    return CONTROLLERS.get(name)


def make_controller(name: str, knowledge: TaskKnowledge, params: Mapping[str, Any] | None = None,
                    oracle_info: Callable[[], Info] | None = None):
    """Build controller ``name``; unknown ``params`` keys raise a ConfigError naming them.
    ``oracle_info`` is handed over only to classes with ``requires_oracle = True``."""
    cls = controller_class(name)
    cfg = from_dict(cls.Config, params or {}, f"controller.{name}")
    if cls.requires_oracle:
        if oracle_info is None:
            raise ValueError(f"controller {name!r} requires oracle_info")
        return cls(knowledge, cfg, oracle_info=oracle_info)
    return cls(knowledge, cfg)


# --- motion helpers (step_toward lives in percept.control.motion) -----------------
def shifted(T: np.ndarray, up: np.ndarray, s: float) -> np.ndarray:
    """``T`` translated by ``s`` metres along the world direction ``up``."""
    out = T.copy()
    out[:3, 3] = out[:3, 3] + s * np.asarray(up, float)
    return out


@dataclass
class ScriptConfig:
    """Approach / descend / push / press timing shared by scripted controllers (SI units).

    approach_clearance: object tip height above the opening before descending (m).
    v_free, w_free: free-space speed limits (m/s, rad/s). v_insert: descent speed of the
      set-point (m/s).
    force_limit: while descending, the set-point stops going deeper whenever the wrist force
      magnitude exceeds this (N).
    depth_tol: the press phase begins once the (believed) remaining depth is below this (m).
    stall_s: done ("stalled") when, before the press phase, the depth has not improved by
      0.2 mm for this long after the set-point bottomed out (s).
    timeout_s: give up (s).

    Finishing against the stop (the believed seated depth is not the stop; the object must
    end on it): the set-point keeps going down, compliantly, to ``press_force / K`` below the
    believed seated pose (K: the impedance stiffness along the hole axis, N/m, so the press
    force is K times that travel; 10 N at 500 N/m is 20 mm), never more than
    ``max_press_force / K`` below the measured TCP. It is done once the wrist force along the
    axis differs from its free-air tare (taken when the descent starts) by at least
    ``contact_force`` and the measured TCP has moved slower than ``stop_speed`` along the
    axis for ``settle_s``, with the set-point at its bottom, after a final ``hold_s`` hold.

    press_force: nominal press on the stop (N). max_press_force: cap on the spring force of
      the set-point offset (N). v_press: set-point speed once contact is felt (m/s; before
      that it moves at v_insert). contact_force: axial wrist force change that counts as
      contact (N). stop_speed: axial TCP speed below which it counts as stopped (m/s).
    settle_s, hold_s: (s). press_timeout_s: done ("press_timeout") if the stop is not found
      within this long after the press began (s).
    """

    approach_clearance: float = 0.005
    v_free: float = 0.05
    w_free: float = 0.6
    v_insert: float = 0.01
    force_limit: float = 25.0
    depth_tol: float = 0.0005
    stall_s: float = 1.0
    timeout_s: float = 25.0
    press_force: float = 10.0
    max_press_force: float = 30.0
    v_press: float = 0.04
    contact_force: float = 3.0
    stop_speed: float = 0.001
    settle_s: float = 0.2
    hold_s: float = 0.3
    press_timeout_s: float = 3.0

    def __post_init__(self) -> None:
        if not 0 < self.press_force <= self.max_press_force:
            raise ValueError(f"need 0 < press_force <= max_press_force, got {self.press_force}, {self.max_press_force}")
        if self.contact_force <= 0 or self.stop_speed <= 0:
            raise ValueError("contact_force and stop_speed must be > 0")


class ScriptedInsertion:
    """Move above the (believed) seated end-effector pose, descend along the hole axis, push,
    then press on the stop until it is felt.

    The caller passes, every control period, the end-effector pose it believes is seated
    (``T_goal``, world), the hole axis ``up`` (world) and the remaining depth it believes
    (m); the script returns the next set-point, a phase name and ``done``. The descent is
    parametrised by the height ``s`` of the set-point above the goal along ``up``, so a
    moving goal is tracked laterally.

    Phases: ``approach`` (free space to ``approach_clearance`` above the opening), ``descend``
    (s > 0), ``push`` (s <= 0, the believed depth not yet reached), ``press`` (believed depth
    reached: keep pressing until contact is felt along the axis and the TCP stops),
    ``hold``; the done step reports ``done``, ``stalled``, ``press_timeout`` or ``timeout``.
    ``stiffness``: the robot's translational impedance K_t (N/m, world x, y, z).
    """

    def __init__(self, cfg: ScriptConfig, depth: float, dt: float,
                 stiffness: tuple[float, float, float] | np.ndarray = (500.0, 500.0, 500.0)):
        self.cfg, self.depth, self.dt = cfg, depth, dt
        self.K_t = np.asarray(stiffness, float)
        if self.K_t.shape != (3,) or np.any(self.K_t <= 0):
            raise ValueError(f"stiffness must be three positive N/m values, got {stiffness}")
        self.phase = "approach"
        self.t0 = 0.0
        self.target: np.ndarray | None = None
        self.s = 0.0
        self._best = np.inf
        self._best_t = 0.0
        self._f0 = 0.0
        self._z_prev: float | None = None
        self._t_press = self._t_hold = 0.0
        self._still_since: float | None = None
        self.axial_force = 0.0  # last axial wrist force minus the tare (N), for traces
        self.axial_speed = 0.0  # last measured axial TCP speed (m/s)

    def reset(self, obs: Observation) -> None:
        self.phase, self.t0, self.target = "approach", obs.t, obs.T_BE.copy()
        self._best, self._best_t = np.inf, obs.t
        self._f0, self._z_prev, self._still_since = 0.0, None, None
        self.axial_force = self.axial_speed = 0.0

    def axial_stiffness(self, up: np.ndarray) -> float:
        """Impedance stiffness along the unit world direction ``up`` (N/m)."""
        return float(self.K_t @ (up * up))

    @staticmethod
    def _axial_force(obs: Observation, up: np.ndarray) -> float:
        return float(up @ (obs.T_BE[:3, :3] @ np.asarray(obs.wrench[:3], float)))

    def step(self, obs: Observation, T_goal: np.ndarray, up: np.ndarray, remaining: float) -> tuple[np.ndarray, str, bool]:
        c, t = self.cfg, obs.t
        if t - self.t0 > c.timeout_s:
            return self.target, "timeout", True
        up = np.asarray(up, float)
        up = up / np.linalg.norm(up)
        s_pre = self.depth + c.approach_clearance
        if self.phase == "approach":
            pre = shifted(T_goal, up, s_pre)
            self.target = step_toward(self.target, pre, self.dt, c.v_free, c.w_free)
            d, a = pose_error(obs.T_BE, pre)
            if np.allclose(self.target, pre) and d < 1e-3 and a < np.deg2rad(0.5):
                self.phase, self.s = "descend", s_pre
                self._best, self._best_t = remaining, t
                self._f0 = self._axial_force(obs, up)  # free-air tare (the held part's weight)
                self._z_prev = float(up @ obs.T_BE[:3, 3])
            return self.target, "approach", False
        # Axial measurements: force change against the tare, TCP speed along the axis.
        z = float(up @ obs.T_BE[:3, 3])
        self.axial_speed = 0.0 if self._z_prev is None else abs(z - self._z_prev) / self.dt
        self._z_prev = z
        self.axial_force = self._axial_force(obs, up) - self._f0
        K = self.axial_stiffness(up)
        # Set-point floor: press_force / K below the believed seated pose, and never so far below
        # the measured TCP that the spring K * (TCP - set-point) exceeds max_press_force.
        s_tcp = float(up @ (obs.T_BE[:3, 3] - T_goal[:3, 3]))
        bottom = -c.press_force / K
        floor = max(bottom, s_tcp - c.max_press_force / K)
        if self.phase in ("descend", "push"):
            if remaining <= c.depth_tol:
                self.phase, self._t_press, self._still_since = "press", t, None
            else:
                force = float(np.linalg.norm(obs.wrench[:3]))
                if force < c.force_limit:
                    self.s = self.s - c.v_insert * self.dt
                self.s = max(self.s, floor)
                self.phase = "push" if self.s <= 0 else "descend"
                if remaining < self._best - 2e-4:
                    self._best, self._best_t = remaining, t
                bottomed = self.s <= floor + 1e-12 or force >= c.force_limit
                if bottomed and t - self._best_t > c.stall_s:
                    return self.target, "stalled", True
        if self.phase == "press":
            if t - self._t_press > c.press_timeout_s:
                return self.target, "press_timeout", True
            contact = abs(self.axial_force) >= c.contact_force
            v = c.v_press if contact else c.v_insert
            self.s = max(self.s - v * self.dt, floor)
            if contact and self.axial_speed <= c.stop_speed:
                self._still_since = t if self._still_since is None else self._still_since
            else:
                self._still_since = None
            if self._still_since is not None and t - self._still_since >= c.settle_s and self.s <= floor + 1e-9:
                self.phase, self._t_hold = "hold", t
        if self.phase == "hold" and t - self._t_hold >= c.hold_s:
            return self.target, "done", True
        self.target = shifted(T_goal, up, self.s)
        return self.target, self.phase, False


def hold(obs: Observation) -> Action:
    """Keep the current pose with the gripper closed (a safe no-op action)."""
    return Action(Command(obs.T_BE.copy(), 0.0), "hold", False)
