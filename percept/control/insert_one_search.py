"""Insert-One's search stage: task-space impedance along a planar pattern with drop detection.

After the visual alignment the object is roughly above the opening. The set-point goes
``depth_below_m`` below the receptacle surface (the object presses on it with the
commanded stiffness, eqs. 9-11: K_t = 500 N/m, K_R = 100 Nm/rad, D = 2 sqrt(K)), then moves
laterally along a search pattern (Fig. 2 of the seed: windmill, Archimedes spiral, square
spiral, raster) around the aligned position. The measured TCP height is watched: a drop of
more than ``drop_m`` below the height at which the object rested on the surface means the
tip has entered the opening; the set-point is then put ``push_m`` below the current height,
again and again whenever the TCP comes to rest near it, until the TCP rests well above the
set-point (the object is on its stop).

Why the depth and the drop threshold differ from the paper's (1 mm, > 2 mm): with a pure
spring the TCP cannot sink below its set-point once the object falls into the opening, so a
set-point ``d`` below the surface lets the TCP drop by at most ``d`` (less friction). A rule
"drop > 2 mm" with d = 1 mm never fires. Here d = 3 mm (a 1.5 N press at 500 N/m) and the
threshold is 1.5 mm: half of what the TCP can drop, and above the sub-millimetre dips of a
chamfered tip sliding over the opening's edge and the surface estimate's error.

Heights are along ``up`` (the believed hole axis, world), lateral offsets in the plane
normal to it; all lengths in metres, speeds in m/s, times in s.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.sim.observation import Command, Observation

PATTERNS = ("windmill", "archimedes", "square", "raster")


@dataclass
class SearchConfig:
    """pattern: one of PATTERNS. radius_m: half-width of the searched area. pitch_m: spacing
    of the spiral turns / raster lines / windmill blade lengths. blades: windmill directions
    per ring. speed: lateral set-point speed along the pattern. depth_below_m: set-point
    below the surface during the search. drop_m: TCP drop that counts as the tip in the
    opening. push_m: set-point below the current TCP height for the full insertion.
    v_descend: set-point speed down to the search height. settle_s: rest before the pattern
    starts, and the TCP rest that ends a push. stop_speed: axial TCP speed that counts as
    rest. seated_gap_m: the TCP resting this far above its set-point is on the stop.
    hold_s: final hold. K_t, K_r: commanded stiffness (eq. 10); damping 2 sqrt(K) (eq. 11).
    timeout_s: give up (the whole stage)."""

    pattern: str = "windmill"
    radius_m: float = 0.0025
    pitch_m: float = 0.0005
    blades: int = 8
    speed: float = 0.005
    depth_below_m: float = 0.003
    drop_m: float = 0.0015
    push_m: float = 0.005
    v_descend: float = 0.01
    settle_s: float = 0.3
    stop_speed: float = 0.002
    seated_gap_m: float = 0.002
    hold_s: float = 0.3
    K_t: float = 500.0
    K_r: float = 100.0
    timeout_s: float = 20.0

    def __post_init__(self) -> None:
        if self.pattern not in PATTERNS:
            raise ValueError(f"SearchConfig.pattern must be one of {PATTERNS}, got {self.pattern!r}")
        if not 0 < self.drop_m < self.depth_below_m:
            raise ValueError("SearchConfig: need 0 < drop_m < depth_below_m (the TCP cannot drop below its set-point)")
        if min(self.radius_m, self.pitch_m, self.speed, self.push_m, self.K_t, self.K_r) <= 0 or self.blades < 1:
            raise ValueError("SearchConfig: radius_m, pitch_m, speed, push_m, K_t, K_r must be > 0 and blades >= 1")


def pattern_points(pattern: str, radius: float, pitch: float, blades: int = 8) -> np.ndarray:
    """Waypoints (N, 2) of a search pattern around (0, 0), metres, starting at the centre.

    windmill: rings of ``blades`` out-and-back strokes from the centre, the blade length
      growing by ``pitch`` per ring up to ``radius`` and each ring turned by half a blade
      spacing (so the strokes of successive rings interleave);
    archimedes: r = pitch * theta / (2 pi), sampled every ~pitch / 4 of arc;
    square: a square spiral whose legs grow by ``pitch``;
    raster: lines ``pitch`` apart across the square of half-width ``radius``.

    >>> pattern_points("windmill", 0.001, 0.0005, 4)[:3].round(4).tolist()
    [[0.0, 0.0], [0.0005, 0.0], [0.0, 0.0]]
    """
    pts = [np.zeros(2)]
    if pattern == "windmill":
        n_rings = max(1, int(round(radius / pitch)))
        for k in range(1, n_rings + 1):
            r = min(k * pitch, radius)
            for b in range(blades):
                a = 2 * np.pi * b / blades + (np.pi / blades) * (k % 2 == 0)
                pts += [r * np.array([np.cos(a), np.sin(a)]), np.zeros(2)]
    elif pattern == "archimedes":
        theta, turns = 0.0, radius / pitch
        while theta < 2 * np.pi * turns:
            r = pitch * theta / (2 * np.pi)
            theta += (pitch / 4) / max(r, pitch / 4)
            r = pitch * theta / (2 * np.pi)
            pts.append(min(r, radius) * np.array([np.cos(theta), np.sin(theta)]))
    elif pattern == "square":
        p, d, i = np.zeros(2), np.array([1.0, 0.0]), 0
        while np.max(np.abs(p)) < radius:
            p = p + (i // 2 + 1) * pitch * d  # legs 1, 1, 2, 2, 3, 3, ... pitches long
            pts.append(np.clip(p, -radius, radius))
            d, i = np.array([-d[1], d[0]]), i + 1
    elif pattern == "raster":
        ys = np.arange(-radius, radius + 1e-12, pitch)
        for i, y in enumerate(ys):
            xs = (-radius, radius) if i % 2 == 0 else (radius, -radius)
            pts += [np.array([xs[0], y]), np.array([xs[1], y])]
    else:
        raise ValueError(f"unknown search pattern {pattern!r}; valid: {PATTERNS}")
    return np.array(pts)


def _plane_basis(up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([1.0, 0.0, 0.0]) if abs(up[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = a - (a @ up) * up
    u /= np.linalg.norm(u)
    return u, np.cross(up, u)


class ImpedanceSearch:
    """The search stage from an aligned pose. ``T_start``: the aligned end-effector set-point
    (world); ``z_surface``: the believed TCP height along ``up`` at which the object touches
    the receptacle surface; ``dt``: control period (s).

    Phases (what :meth:`step` reports): ``search_descend``, ``search``, ``insert``, ``hold``;
    the done step reports ``done`` (on the stop), ``search_exhausted`` (pattern ended with no
    drop) or ``search_timeout``. :attr:`drop_at` is the lateral offset (m) where it dropped."""

    def __init__(self, cfg: SearchConfig, T_start: np.ndarray, up: np.ndarray, z_surface: float, dt: float, t0: float):
        self.cfg, self.dt, self.t0 = cfg, dt, t0
        self.up = np.asarray(up, float) / np.linalg.norm(up)
        self.ex, self.ey = _plane_basis(self.up)
        self.T0 = np.array(T_start, float)
        self.centre = self.T0[:3, 3] - (self.up @ self.T0[:3, 3]) * self.up
        self.z_surface = float(z_surface)
        self.z_set = float(self.up @ self.T0[:3, 3])
        self.z_target = self.z_surface - cfg.depth_below_m
        self.path = pattern_points(cfg.pattern, cfg.radius_m, cfg.pitch_m, cfg.blades)
        self.seg, self.xy = 0, np.zeros(2)
        self.phase = "search_descend"
        self.z_ref = self.z_surface
        self._z_prev: float | None = None
        self._rest_since: float | None = None
        self._t_phase = t0
        self.drop_at: np.ndarray | None = None
        self.min_z = np.inf

    def _setpoint(self) -> np.ndarray:
        T = self.T0.copy()
        T[:3, 3] = self.centre + self.xy[0] * self.ex + self.xy[1] * self.ey + self.z_set * self.up
        return T

    def command(self, T: np.ndarray) -> Command:
        """The set-point with the search stiffness (damping: 2 sqrt(K), eq. 11)."""
        return Command(T, 0.0, stiffness_t=np.full(3, self.cfg.K_t), stiffness_r=self.cfg.K_r,
                       images=False)  # force-guided from here: the cameras are not read

    def _advance_pattern(self) -> bool:
        """Move the lateral set-point ``speed * dt`` along the path; False at its end."""
        left = self.cfg.speed * self.dt
        while left > 0 and self.seg < len(self.path) - 1:
            d = self.path[self.seg + 1] - self.xy
            n = float(np.linalg.norm(d))
            if n <= left:
                self.xy, left = self.path[self.seg + 1].copy(), left - n
                self.seg += 1
            else:
                self.xy, left = self.xy + d * (left / n), 0.0
        return self.seg < len(self.path) - 1

    def step(self, obs: Observation) -> tuple[Command, str, bool]:
        c, t = self.cfg, obs.t
        z = float(self.up @ obs.T_BE[:3, 3])
        speed = 0.0 if self._z_prev is None else abs(z - self._z_prev) / self.dt
        self._z_prev = z
        self.min_z = min(self.min_z, z)
        if t - self.t0 > c.timeout_s:
            return self.command(self._setpoint()), "search_timeout", True
        resting = speed <= c.stop_speed
        self._rest_since = (self._rest_since if self._rest_since is not None else t) if resting else None
        rested = self._rest_since is not None and t - self._rest_since >= c.settle_s
        if self.phase == "search_descend":
            self.z_set = max(self.z_set - c.v_descend * self.dt, self.z_target)
            if self.z_set <= self.z_target and rested:
                if z < self.z_surface - c.drop_m:  # already in the opening
                    self._start_insert(t, z)
                else:
                    self.phase, self.z_ref = "search", z  # the height it rests at on the surface
        elif self.phase == "search":
            if self.z_ref - z > c.drop_m:
                self._start_insert(t, z)
            elif not self._advance_pattern():
                return self.command(self._setpoint()), "search_exhausted", True
        elif self.phase == "insert":
            if rested and t - self._t_phase >= c.settle_s:
                if z - self.z_set > c.seated_gap_m:  # resting well above the set-point: on the stop
                    self.phase, self._t_phase = "hold", t
                else:  # came to rest near the set-point: push on
                    self.z_set, self._t_phase = z - c.push_m, t
        if self.phase == "hold" and t - self._t_phase >= c.hold_s:
            return self.command(self._setpoint()), "done", True
        return self.command(self._setpoint()), self.phase, False

    def _start_insert(self, t: float, z: float) -> None:
        self.phase, self._t_phase = "insert", t
        self.drop_at = self.xy.copy()
        self.z_set = z - self.cfg.push_m
