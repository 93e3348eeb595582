"""Perturbations: plain functions that edit an EnvConfig dict before an episode, plus
runtime hooks that act on the running env (the knock after the grasp, the drop:
:mod:`percept.eval.perturb_runtime`).

Each effect kind has a parameter dataclass (unknown keys are errors). A perturbation is
an ordered list of ``[kind, params]``; perturbations compose by concatenating their
lists (a kind may appear only once). All randomness comes from the ``rng`` the runner
derives from the episode seed, so an episode is reproducible on any worker.

Units in configs follow the reports (mm, deg, mm/s); they are converted to SI here.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.eval.perturb_runtime import Drop, Knock
from percept.geometry.so3 import mat_to_euler_xyz, so3_exp
from percept.strict import ConfigError, from_dict
from percept.util.registry import Registry

#: effect kind -> its parameter dataclass (``configure(env, rng)`` and / or ``hook()``).
EFFECTS: Registry[type] = Registry("perturbation effect")


def _start_offset(env: dict) -> list[float]:
    return [float(v) for v in env.get("start_offset", (0.0, 0.0, 0.0, 0.0))]


# --- config-time effects ------------------------------------------------------------
@EFFECTS.register("calibration_noise")
@dataclass
class CalibrationNoise:
    """Gaussian noise on the believed camera poses T_BC / T_EC, ``sigma_mm`` in translation and
    ``sigma_deg`` in rotation (Insert-One: 8 mm, 8 deg). ``camera``: world camera through which the receptacle prior is located, so the noise
    reaches T_BH_prior (None keeps the prior exact)."""

    sigma_mm: float = 8.0
    sigma_deg: float = 8.0
    camera: str | None = "front"

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        env["calib_sigma"] = [self.sigma_mm * 1e-3, float(np.deg2rad(self.sigma_deg))]
        if self.camera is not None:
            env["prior_camera"] = self.camera


@EFFECTS.register("prior_noise")
@dataclass
class PriorNoise:
    """Gaussian noise directly on the told receptacle pose T_BH_prior: ``sigma_mm`` in
    translation, ``sigma_deg`` in rotation."""

    sigma_mm: float = 1.0
    sigma_deg: float = 1.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        env["prior_sigma"] = [self.sigma_mm * 1e-3, float(np.deg2rad(self.sigma_deg))]


@EFFECTS.register("in_hand_noise")
@dataclass
class InHandNoise:
    """Gaussian in-hand pose noise of the grasped object at reset, ``sigma_mm`` in translation
    and ``sigma_deg`` in rotation (T_EO differs from the nominal grasp the robot assumes)."""

    sigma_mm: float = 8.0
    sigma_deg: float = 8.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        env["in_hand_sigma"] = [self.sigma_mm * 1e-3, float(np.deg2rad(self.sigma_deg))]


@EFFECTS.register("yaw_offset")
@dataclass
class YawOffset:
    """Receptacle yaw the robot does not know (Insert-One Table I offsets: 0, +-30, +-45 deg):
    the receptacle stands rotated by the angle about its own z axis (``EnvConfig.receptacle_yaw``,
    added to any yaw already set) while the told pose T_BH_prior and the in-hand start pose
    still assume the configured one, so the angle shows up neither in the measured T_BE nor
    in the prior; only perception (or ground truth) can find it. ``deg``: a fixed angle;
    ``choices``: if given, one of these (deg) is drawn per episode instead. Symmetric
    mating (a round peg) is unaffected modulo its symmetry."""

    deg: float = 30.0
    choices: list | None = None

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        deg = float(rng.choice(self.choices)) if self.choices else self.deg
        env["receptacle_yaw"] = float(env.get("receptacle_yaw", 0.0)) + float(np.deg2rad(deg))


@EFFECTS.register("table_start")
@dataclass
class TableStart:
    """The object starts standing on the table instead of in the hand (Insert-One's
    setting, Table I): at ``center_mm`` (x, y in the world, mm) plus a uniform offset within
    +-``jitter_mm`` on each axis, turned ``yaw_deg`` (the published offset angle) plus a uniform
    +-``yaw_jitter_deg``. The robot knows none of it: it has to find and grasp the part."""

    center_mm: tuple[float, float] = (120.0, -70.0)
    jitter_mm: float = 20.0
    yaw_deg: float = 0.0
    yaw_jitter_deg: float = 0.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        x, y = (np.asarray(self.center_mm, float) + rng.uniform(-1.0, 1.0, 2) * self.jitter_mm) * 1e-3
        yaw = np.deg2rad(self.yaw_deg + rng.uniform(-1.0, 1.0) * self.yaw_jitter_deg)
        env["scene"] = {**env.get("scene", {}), "object_start": "table"}
        env["table_pose"] = [float(x), float(y), float(yaw)]


@EFFECTS.register("alignment_error")
@dataclass
class AlignmentError:
    """Initial alignment error (EA-CTFVS: 15 cm / 30 cm): the start pose is moved
    ``distance_mm * scale`` in a random horizontal direction and lifted ``lift_mm``, with a
    random yaw in +-``yaw_deg``. ``distance_mm``: the published distance; ``scale`` maps the
    seed's 30 x 20 cm task space onto a smaller workspace (our 0.8 x 0.6 m table holds the
    published distances at 1.0). ``face_receptacle``: the start yaw (before the +-``yaw_deg``
    jitter) turns the end-effector so that the receptacle lies along E's +y or -y (drawn),
    the wide (87 deg) image axis of the ``d435_wrist`` hand camera, whose image-up is E's x:
    EA-CTFVS starts with the receptacle in the camera's view; without it, a 15 cm offset
    along E's x leaves it outside the 58 deg axis."""

    distance_mm: float = 150.0
    lift_mm: float = 50.0
    yaw_deg: float = 0.0
    scale: float = 1.0
    face_receptacle: bool = False

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        phi = rng.uniform(-np.pi, np.pi)
        yaw = rng.uniform(-1.0, 1.0) * np.deg2rad(self.yaw_deg)
        if self.face_receptacle:
            # the receptacle is at -d (phi + pi) from the TCP; E's +y is at yaw0 + pi/2 once
            # the start pose is yawed by yaw0 (its nominal E x axis is world x)
            side = np.pi / 2 if rng.uniform() < 0.5 else -np.pi / 2
            yaw += float(np.angle(np.exp(1j * (phi + np.pi - side))))
        d = self.distance_mm * 1e-3 * self.scale
        off = _start_offset(env)
        off[0] += d * np.cos(phi)
        off[1] += d * np.sin(phi)
        off[2] += self.lift_mm * 1e-3
        off[3] += float(yaw)
        env["start_offset"] = [float(v) for v in off]


@EFFECTS.register("bottleneck_start")
@dataclass
class BottleneckStart:
    """EA-CTFVS's Table 1 start (the tolerance of its predefined move): the hand holds the
    part, nominally grasped, at the true bottleneck (the seated pose lifted ``height_mm`` along
    the receptacle's z; ``start_height``), with the end-effector origin shifted ``shift_mm``
    in a direction drawn uniformly in E's x-y plane (the plane across the tool axis, which is
    the hole axis there). The bottleneck error along the axis is left out: the move presses
    on to the stop, so it does not decide the outcome."""

    height_mm: float = 120.0
    shift_mm: float = 0.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        if self.height_mm < 0 or self.shift_mm < 0:
            raise ConfigError(f"bottleneck_start: height_mm and shift_mm must be >= 0, got {self.height_mm}, {self.shift_mm}")
        env["start_height"] = self.height_mm * 1e-3
        phi = rng.uniform(-np.pi, np.pi)
        d = self.shift_mm * 1e-3
        off = [float(v) for v in env.get("start_offset_E", (0.0,) * 6)]
        off[0] += d * float(np.cos(phi))
        off[1] += d * float(np.sin(phi))
        env["start_offset_E"] = off


@EFFECTS.register("start_tilt")
@dataclass
class StartTilt:
    """The in-hand start pose turned by ``deg`` about an axis drawn uniformly on the sphere
    through the end-effector's origin (roll, pitch and yaw together; with
    ``bottleneck_start``, EA-CTFVS's Table 1 rotation offsets). Composed into
    ``start_offset_E``'s rotation, which must be zero before it (a sum of Euler angles is not
    a composition of rotations)."""

    deg: float = 0.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        if self.deg < 0:
            raise ConfigError(f"start_tilt: deg must be >= 0, got {self.deg}")
        off = [float(v) for v in env.get("start_offset_E", (0.0,) * 6)]
        if any(off[3:]):
            raise ConfigError("start_tilt: start_offset_E already has a rotation; compose the tilts into one effect")
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = so3_exp(np.deg2rad(self.deg) * axis)
        off[3:] = [float(v) for v in mat_to_euler_xyz(R)]
        env["start_offset_E"] = off


@EFFECTS.register("distractors")
@dataclass
class Distractors:
    """``n`` distractor objects on the table (<= 8)."""

    n: int = 4

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        env.setdefault("scene", {})["distractors"] = int(self.n)


@EFFECTS.register("moving_receptacle")
@dataclass
class MovingReceptacle:
    """DLR moving hole: static for ``start_s``, then ``distance_mm`` at ``speed_mm_s`` along
    ``direction`` (world, normalised)."""

    start_s: float = 1.0
    speed_mm_s: float = 2.0
    distance_mm: float = 100.0
    direction: list = field(default_factory=lambda: [1.0, 0.0, 0.0])

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        u = np.asarray(self.direction, float)
        if u.shape != (3,) or not np.linalg.norm(u) > 0:
            raise ConfigError(f"moving_receptacle.direction must be a non-zero 3-vector, got {self.direction}")
        v = u / np.linalg.norm(u) * self.speed_mm_s * 1e-3
        env["receptacle_motion"] = {"start_s": self.start_s, "velocity": [float(x) for x in v],
                                    "distance": self.distance_mm * 1e-3}


@EFFECTS.register("depth_noise")
@dataclass
class DepthNoiseEffect:
    """Depth-sensor model: Gaussian noise ``sigma_mm``, no depth (0) closer than
    ``min_range_mm`` (EA-CTFVS: 12 cm) and a random ``dropout`` fraction of pixels."""

    sigma_mm: float = 1.0
    min_range_mm: float = 120.0
    dropout: float = 0.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        env["depth_noise"] = {"sigma_m": self.sigma_mm * 1e-3, "min_range_m": self.min_range_mm * 1e-3,
                              "dropout": self.dropout}


@EFFECTS.register("hvs_start")
@dataclass
class HybridVSStart:
    """Random initial poses of A and B for Yan's hybrid servoing cell (seed 002: "the poses of
    component A and component B were initialized randomly within a certain range"; the range is
    not given). B: its holder tilted uniformly in +-``holder_tilt_deg`` about world x and y,
    turned uniformly in +-180 deg about z, moved in +-``holder_xy_mm`` and lifted by
    ``holder_lift_mm`` (min, max) (``scene.receptacle_pos`` / ``receptacle_rpy``; the in-hand
    start follows B, at the task's capture pose). A relative to B: translated uniformly in
    +-``trans_mm`` along E's x and y and +-``depth_mm`` along E's z, tilted in +-``tilt_deg``
    about E's x and y (added to ``start_offset_E``), and B turned by +-``yaw_deg`` about its own
    axis where the start pose does not follow (``receptacle_yaw``), so the relative yaw turns
    the ring about its centre and keeps it in view."""

    holder_tilt_deg: float = 10.0
    holder_xy_mm: float = 20.0
    holder_lift_mm: list = field(default_factory=lambda: [40.0, 80.0])
    trans_mm: float = 5.0
    depth_mm: float = 10.0
    tilt_deg: float = 2.5
    yaw_deg: float = 30.0

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        sc = env.setdefault("scene", {})
        u = lambda a: float(rng.uniform(-a, a))  # noqa: E731
        lo, hi = (float(v) for v in self.holder_lift_mm)
        sc["receptacle_pos"] = [u(self.holder_xy_mm) * 1e-3, u(self.holder_xy_mm) * 1e-3, float(rng.uniform(lo, hi)) * 1e-3]
        sc["receptacle_rpy"] = [float(np.deg2rad(u(self.holder_tilt_deg))), float(np.deg2rad(u(self.holder_tilt_deg))),
                                float(rng.uniform(-np.pi, np.pi))]
        off = [float(v) for v in env.get("start_offset_E", (0.0,) * 6)]
        delta = [u(self.trans_mm) * 1e-3, u(self.trans_mm) * 1e-3, u(self.depth_mm) * 1e-3,
                 float(np.deg2rad(u(self.tilt_deg))), float(np.deg2rad(u(self.tilt_deg))), 0.0]
        env["start_offset_E"] = [a + b for a, b in zip(off, delta)]
        env["receptacle_yaw"] = float(env.get("receptacle_yaw", 0.0)) + float(np.deg2rad(u(self.yaw_deg)))


# --- runtime effects ------------------------------------------------------------------
# --- runtime effects (percept/eval/perturb_runtime.py) ---------------------------------
EFFECTS.register("knock")(Knock)
EFFECTS.register("drop")(Drop)


def _appearance(env: dict) -> dict:
    app = env.get("appearance")
    if app is None:
        app = env["appearance"] = {"table_texture": False, "colors": False, "lighting": False}
    return app


@EFFECTS.register("lighting")
@dataclass
class Lighting:
    """Seeded lighting randomisation at every reset (key-light direction and intensity,
    ambient, fill light) while ``enabled``, through the world's ``EnvConfig.appearance``."""

    enabled: bool = True

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        _appearance(env)["lighting"] = self.enabled


@EFFECTS.register("texture")
@dataclass
class Texture:
    """Seeded texture and colour randomisation at every reset: a new random table pattern
    (``table_texture``) and part / distractor tints (``colors``) within +-``color_jitter``
    (``EnvConfig.appearance``)."""

    table_texture: bool = True
    colors: bool = True
    color_jitter: float = 0.25

    def configure(self, env: dict, rng: np.random.Generator) -> None:
        app = _appearance(env)
        app.update(table_texture=self.table_texture, colors=self.colors, color_jitter=self.color_jitter)


def effect_names() -> list[str]:
    return EFFECTS.names()


def build_effect(kind: str, params: dict | None, where: str = ""):
    if kind not in EFFECTS:
        raise KeyError(f"unknown perturbation effect {kind!r}{' in ' + where if where else ''}; "
                       f"valid effects: {', '.join(effect_names())}")
    return from_dict(EFFECTS.get(kind), params or {}, f"{where or 'perturb'}.{kind}")


def validate_effects(effects: list, where: str = "") -> None:
    """Raise if a kind is unknown, repeated or has bad parameters."""
    seen = set()
    for kind, params in effects:
        if kind in seen:
            raise ConfigError(f"perturbation effect {kind!r} appears twice in {where or 'a composition'}")
        seen.add(kind)
        build_effect(kind, params, where)


def apply_effects(effects: list, env: dict, rng: np.random.Generator) -> tuple[dict, list]:
    """Edit ``env`` (a copy is returned) with every config-time effect; return it and the runtime
    hooks, in order."""
    import copy

    env = copy.deepcopy(env)
    hooks = []
    for kind, params in effects:
        eff = build_effect(kind, params)
        if hasattr(eff, "configure"):
            eff.configure(env, rng)
        if hasattr(eff, "hook"):
            hooks.append(eff.hook())
    return env, hooks
