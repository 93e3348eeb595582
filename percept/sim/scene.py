"""Compose an insertion scene with ``mujoco.MjSpec`` (no XML templating).

World frame B: origin on the table top, +z up. The scene holds a table, the
receptacle on a mocap body (fixed, or moved along a path for the moving-hole
experiment), the insertion object as a free body, the floating end-effector
(:mod:`percept.sim.robot`), cameras, lights and distractors.

Collision geoms live in group 3 (hidden from cameras); visual meshes in groups
0-2 never collide. Frames and conventions: docs/conventions.md; each physics setting
below says what it was measured against.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from percept.geometry.camera import Intrinsics
from percept.sim.cameras import DepthNoise, fov_intrinsics, get_preset
from percept.sim.impacts import IMPACT_SINK, MAX_SUBSTEPS
from percept.sim.parts import CLASS_IDS, PartBody, PartPair, make_part
from percept.sim.randomize import add_background_bank
from percept.sim.robot import ImpedanceParams, add_end_effector

COLLISION_GROUP = 3
# Part and table contacts, rigid at the clearance scale (0.1-0.3 mm). In steady state a
# MuJoCo contact sinks by about (1 - d) / d^2 * F * timeconst^2 / m_eff (d: the solimp
# impedance, m_eff: the part's effective mass at the contact); timeconst 2 ms is the
# floor (2 x the 1 ms step) and d = 0.99 rising to 0.999 over 0.5 mm keeps a 30 g plug
# pressed at 40 N below 0.02 mm (the default (0.9, 0.95) sank 0.3-0.8 mm). Finger pads
# keep their own softer values (rubber) through geom priority.
SOLREF = (0.002, 1.0)
SOLIMP = (0.998, 0.9995, 0.0005, 0.5, 2.0)
MAX_DISTRACTORS = 8


_CUSTOM_DEFAULTS = dict(mount="world", pos=(0.35, 0.0, 0.35), lookat=(0.0, 0.0, 0.0), up=(0.0, 0.0, 1.0),
                        fovy=45.0, width=128, height=128)


@dataclass
class CameraSpec:
    """A pinhole camera, either a named preset (:mod:`percept.sim.cameras`) or given field by field.

    name: camera name in the scene (a preset's default: its ``camera``, e.g. "hand").
    mount: "world" (fixed) or "hand" (eye-in-hand, rigid on the end-effector).
    pos, lookat: camera position and a point it looks at, in the mount frame (m).
    up: approximate up direction of the image in the mount frame.
    fovy: vertical field of view, degrees. fovx: horizontal field of view, degrees, or None
      for square pixels. width, height: pixels.
    preset: a preset name; it fixes mount, pose and field of view (given values must agree)
      and the size is ``scale`` x its native resolution unless width/height are given.
    scale: fraction of the preset's native resolution (presets only).

    >>> c = CameraSpec(preset="d435_wrist", scale=0.2)
    >>> c.name, c.mount, c.width, c.height, c.fovx
    ('hand', 'hand', 128, 96, 87.0)
    >>> CameraSpec(preset="d436")  # doctest: +IGNORE_EXCEPTION_DETAIL
    Traceback (most recent call last):
    ValueError: unknown camera preset 'd436'; valid presets: d435_wrist, front, yan_gocator
    """

    # Its size and field of view are derived from preset and scale: a partial config
    # builds a camera from its own keys, never merged over a default camera's derived values.
    __config_merge__ = False

    name: str = ""
    mount: str | None = None
    pos: tuple[float, float, float] | None = None
    lookat: tuple[float, float, float] | None = None
    up: tuple[float, float, float] | None = None
    fovy: float | None = None
    width: int | None = None
    height: int | None = None
    fovx: float | None = None
    preset: str = ""
    scale: float | None = None

    def __post_init__(self) -> None:
        if self.preset:
            self._from_preset()
        else:
            if self.scale is not None:
                raise ValueError(f"camera {self.name!r}: scale needs a preset")
            for key, val in _CUSTOM_DEFAULTS.items():
                if getattr(self, key) is None:
                    setattr(self, key, val)
        if not self.name:
            raise ValueError("a camera needs a name (or a preset)")
        for key in ("pos", "lookat", "up"):
            setattr(self, key, tuple(float(x) for x in getattr(self, key)))
        if self.mount not in ("world", "hand"):
            raise ValueError(f"camera {self.name!r}: mount must be 'world' or 'hand', got {self.mount!r}")
        if not (0 < self.fovy < 180) or not (self.fovx is None or 0 < self.fovx < 180):
            raise ValueError(f"camera {self.name!r}: invalid fovy/fovx {self.fovy}/{self.fovx}")
        if int(self.width) != self.width or int(self.height) != self.height or self.width <= 0 or self.height <= 0:
            raise ValueError(f"camera {self.name!r}: width and height must be positive integers, "
                             f"got {self.width}x{self.height}")
        self.width, self.height = int(self.width), int(self.height)

    def _from_preset(self) -> None:
        try:
            p = get_preset(self.preset)
        except KeyError as exc:
            raise ValueError(exc.args[0]) from None
        fixed = dict(mount=p.mount, pos=p.pos, lookat=p.lookat, up=p.up, fovy=p.vfov_deg, fovx=p.hfov_deg)
        for key, val in fixed.items():
            given = getattr(self, key)
            same = given is None or (given == val if key == "mount" else
                                     np.allclose(np.asarray(given, float), np.asarray(val, float), rtol=0, atol=1e-9))
            if not same:
                raise ValueError(f"camera preset {self.preset!r} fixes {key} = {val!r}, got {given!r}; "
                                 "leave it out or describe a custom camera without 'preset'")
            setattr(self, key, val)
        self.name = self.name or p.camera
        w, h = p.size(1.0 if self.scale is None else self.scale)
        self.width = w if self.width is None else self.width
        self.height = h if self.height is None else self.height

    @property
    def square_pixels(self) -> bool:
        return self.fovx is None

    def intrinsics(self) -> Intrinsics:
        """Pinhole intrinsics of the rendered image (centred principal point)."""
        if self.fovx is None:
            return Intrinsics.from_fovy(self.fovy, self.width, self.height)
        return fov_intrinsics(self.fovx, self.fovy, self.width, self.height)

    def depth_noise(self) -> DepthNoise:
        """The preset's depth-sensor model (no noise for a custom camera)."""
        if not self.preset:
            return DepthNoise()
        p = get_preset(self.preset)
        return DepthNoise(sigma_m=p.depth_sigma_m, min_range_m=p.min_range_m, dropout=p.depth_dropout)


def default_cameras(hand_scale: float = 0.2, front_scale: float = 0.2) -> list[CameraSpec]:
    """The eye-in-hand D435-like camera ("hand", 128 x 96 at 0.2) plus the fixed "front" camera
    (128 x 128 at 0.2); see :mod:`percept.sim.cameras`."""
    return [CameraSpec(preset="d435_wrist", scale=hand_scale), CameraSpec(preset="front", scale=front_scale)]


@dataclass
class SceneConfig:
    """Everything needed to build one scene.

    part / part_dims: part-library name and dimension overrides.
    receptacle_pos: (3,) position of H's origin offset from resting on the table (m);
      z = 0 puts the receptacle on the table. receptacle_rpy: (3,) tilt (rad).
    object_start: "in_hand" (grasped above the receptacle) or "table" (standing on the table).
    cameras: the scene's cameras (default: :func:`default_cameras`, the "hand" and "front" presets).
    distractors: number of distractor slots (<= 8), placed at reset by
      :func:`percept.sim.distractors.place_distractors`.
    cone: "pyramidal" or "elliptic" friction cone; impratio, noslip_iterations as MuJoCo.
    impact_sink, max_substeps: adaptive sub-stepping of fast object motion (the sink, m, an
      impact may cause; 0 = off; :class:`percept.sim.impacts.ImpactStepper`).
    shadowsize, offsamples: render quality. shadowsize: the key light's shadow map (256, as in
      the datasets, about doubles the CPU render time of a small frame; 0 = no shadows).
      offsamples: multisampling (0 is several times faster on the CPU renderer).
    backgrounds: table materials added for appearance randomisation (:mod:`percept.sim.randomize`),
      drawn once from ``background_seed``.
    """

    part: str = "round_peg_round_hole"
    part_dims: dict = field(default_factory=dict)
    receptacle_pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    receptacle_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    object_start: str = "in_hand"
    table_half: tuple[float, float] = (0.8, 0.6)  # m; large enough that views rarely see past the edge
    cameras: list[CameraSpec] = field(default_factory=default_cameras)
    distractors: int = 0
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    timestep: float = 0.001
    cone: str = "elliptic"
    impratio: float = 100.0  # elliptic cone: grasped-part creep 0.04 mm/s (10 -> 0.4 mm/s; pyramidal 10 mm/s)
    noslip_iterations: int = 0
    impact_sink: float = IMPACT_SINK
    max_substeps: int = MAX_SUBSTEPS
    shadowsize: int = 256
    offsamples: int = 0
    backgrounds: int = 24
    background_seed: int = 0

    def __post_init__(self) -> None:
        if self.object_start not in ("in_hand", "table"):
            raise ValueError(f"object_start must be 'in_hand' or 'table', got {self.object_start!r}")
        if self.cone not in ("pyramidal", "elliptic"):
            raise ValueError(f"cone must be 'pyramidal' or 'elliptic', got {self.cone!r}")
        if self.impact_sink < 0 or self.max_substeps < 1:
            raise ValueError(f"impact_sink must be >= 0 and max_substeps >= 1, "
                             f"got {self.impact_sink}, {self.max_substeps}")
        if self.backgrounds < 0 or self.shadowsize < 0:
            raise ValueError(f"backgrounds and shadowsize must be >= 0, got {self.backgrounds}, {self.shadowsize}")
        if not 0 <= self.distractors <= MAX_DISTRACTORS:
            raise ValueError(f"distractors must be in [0, {MAX_DISTRACTORS}], got {self.distractors}")
        names = [c.name for c in self.cameras]
        if len(set(names)) != len(names):
            raise ValueError(f"duplicate camera names: {names}")


@dataclass
class Scene:
    """A compiled scene: the spec, the model and the indices the env needs."""

    config: SceneConfig
    part: PartPair
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    geom_class: np.ndarray  # (ngeom,) int segmentation class per geom (CLASS_IDS)
    rest_z: float  # height of H above the table when the receptacle rests on it, m

    def to_xml(self) -> str:
        """Viewer-loadable MJCF of this scene."""
        return self.spec.to_xml()


def _look_at_quat(pos, lookat, up) -> np.ndarray:
    """MuJoCo camera quaternion (camera looks along -z, image up = +y)."""
    from percept.geometry.so3 import mat_to_quat

    fwd = np.asarray(lookat, float) - np.asarray(pos, float)
    fwd /= np.linalg.norm(fwd)
    z = -fwd
    x = np.cross(np.asarray(up, float), z)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"camera up {up} is parallel to its viewing direction")
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return mat_to_quat(np.stack([x, y, z], axis=1))


def _add_mesh(spec: mujoco.MjSpec, name: str, mesh) -> str:
    spec.add_mesh(name=name, uservert=np.asarray(mesh.vertices, np.float32).ravel().tolist(),
                  userface=np.asarray(mesh.faces, np.int32).ravel().tolist())
    return name


def _add_part_body(spec, parent, name: str, part_body: PartBody, label: str, free: bool, mocap: bool):
    body = parent.add_body(name=name, mocap=mocap)
    if free:
        body.add_freejoint(name=f"{name}_free")
        import trimesh

        # Mass properties of all visual pieces together (each assumed a closed volume).
        pieces = [v.mesh for v in part_body.visuals if v.mesh.is_volume]
        mesh = trimesh.util.concatenate(pieces) if pieces else part_body.visuals[0].mesh
        vol = abs(mesh.volume) if pieces else None
        if vol:
            inertia = mesh.moment_inertia * (part_body.mass / vol)
            body.ipos = mesh.center_mass
            body.fullinertia = [inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2]]
        else:
            body.inertia = [1e-4, 1e-4, 1e-4]
        body.mass = part_body.mass
        body.explicitinertial = True
    for i, vis in enumerate(part_body.visuals):
        mname = _add_mesh(spec, f"{name}_vis{i}", vis.mesh)
        body.add_geom(name=f"{name}_vis{i}:{vis.label}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mname,
                      contype=0, conaffinity=0, group=0 if label == "object" else 1, rgba=list(vis.rgba))
    for i, prim in enumerate(part_body.collision):
        kw = dict(name=f"{name}_col{i}", pos=list(prim.pos), quat=list(prim.quat), group=COLLISION_GROUP,
                  contype=1, conaffinity=1, margin=0.0, solref=list(SOLREF), solimp=list(SOLIMP), rgba=[0.8, 0.2, 0.2, 0.3],
                  friction=[part_body.friction, 0.005, 0.0001])
        if prim.kind == "mesh":
            mname = _add_mesh(spec, f"{name}_colmesh{i}", prim.mesh)
            body.add_geom(type=mujoco.mjtGeom.mjGEOM_MESH, meshname=mname, **kw)
        else:
            gtype = {"box": mujoco.mjtGeom.mjGEOM_BOX, "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
                     "sphere": mujoco.mjtGeom.mjGEOM_SPHERE, "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE}[prim.kind]
            size = list(prim.size) + [0.0] * (3 - len(prim.size))
            body.add_geom(type=gtype, size=size, **kw)
    return body


def build_scene(cfg: SceneConfig, part: PartPair | None = None) -> Scene:
    """Compile the scene described by ``cfg`` (``part`` overrides ``cfg.part``)."""
    part = part or make_part(cfg.part, **cfg.part_dims)
    spec = mujoco.MjSpec()
    spec.modelname = f"percept_{part.name}"
    opt = spec.option
    opt.timestep = cfg.timestep
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if cfg.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    opt.impratio = cfg.impratio
    opt.noslip_iterations = cfg.noslip_iterations
    # Cylinders: libccd without multiccd (native CCD and multiccd both give fake 1.5-2 mm
    # contacts between cylinders and boxes). Otherwise native CCD with multiccd: a flat face
    # on an edge then gets several contact points, not one it can pivot about and slide off
    # (a plug 0.2 mm onto the rim slipped in at 25 N with one point).
    has_round = any(p.kind == "cylinder" for b in (part.obj, part.receptacle) for p in b.collision)
    disable = mujoco.mjtDisableBit.mjDSBL_MULTICCD | mujoco.mjtDisableBit.mjDSBL_NATIVECCD if has_round else 0
    opt.disableflags = int(disable)
    spec.visual.quality.shadowsize = cfg.shadowsize
    spec.visual.quality.offsamples = cfg.offsamples
    spec.visual.global_.offwidth = max([640] + [c.width for c in cfg.cameras])
    spec.visual.global_.offheight = max([480] + [c.height for c in cfg.cameras])
    spec.visual.map.znear = 0.005  # relative to extent; keeps near clipping below 1 cm

    tex = spec.add_texture(name="table_tex", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=256, height=256,
                           rgb1=[0.55, 0.5, 0.45], rgb2=[0.5, 0.45, 0.4])
    mat = spec.add_material(name="table_mat", texrepeat=[6, 6])
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    add_background_bank(spec, cfg.backgrounds, np.random.default_rng([cfg.background_seed, 7]))
    w = spec.worldbody
    hx, hy = cfg.table_half
    w.add_geom(name="table:table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, 0.02], pos=[0, 0, -0.02],
               material="table_mat", contype=1, conaffinity=1, group=1, margin=0, solref=list(SOLREF), solimp=list(SOLIMP))
    w.add_light(name="key_light", pos=[0.3, -0.3, 1.2], dir=[-0.25, 0.25, -1], diffuse=[0.7, 0.7, 0.7],
                specular=[0.2, 0.2, 0.2], castshadow=cfg.shadowsize > 0)
    w.add_light(name="fill_light", pos=[-0.4, 0.4, 1.0], dir=[0.3, -0.3, -1], diffuse=[0.3, 0.3, 0.3],
                castshadow=False)

    rest_z = -float(part.receptacle.bounds()[0, 2])
    rec = _add_part_body(spec, w, "receptacle", part.receptacle, "receptacle", free=False, mocap=True)
    rec.pos = [cfg.receptacle_pos[0], cfg.receptacle_pos[1], rest_z + cfg.receptacle_pos[2]]
    obj = _add_part_body(spec, w, "object", part.obj, "object", free=True, mocap=False)
    obj.pos = [0.2, 0.2, 0.1]
    add_end_effector(spec, cfg.impedance)

    for i in range(cfg.distractors):
        d = w.add_body(name=f"distractor{i}", mocap=True, pos=[0.3, 0.3 - 0.05 * i, 0.0])
        shape = mujoco.mjtGeom.mjGEOM_BOX if i % 2 == 0 else mujoco.mjtGeom.mjGEOM_CYLINDER
        d.add_geom(name=f"distractor{i}:distractor", type=shape, size=[0.015, 0.02, 0.015],
                   rgba=[0.6, 0.3, 0.2, 1], contype=1, conaffinity=1, group=1, margin=0)

    for cam in cfg.cameras:
        parent = w if cam.mount == "world" else spec.body("hand")
        mc = parent.add_camera(name=cam.name, pos=list(cam.pos), quat=list(_look_at_quat(cam.pos, cam.lookat, cam.up)),
                               fovy=cam.fovy)
        if not cam.square_pixels:
            # fx != fy: MuJoCo takes a sensor size (any length unit; here 1 per 1000 pixels),
            # the resolution and the focal lengths in pixels, and then ignores fovy.
            K = cam.intrinsics()
            mc.sensor_size = [cam.width * 1e-3, cam.height * 1e-3]
            mc.resolution = [cam.width, cam.height]
            mc.focal_pixel = [K.fx, K.fy]
            mc.principal_pixel = [0.0, 0.0]

    model = spec.compile()
    return Scene(cfg, part, spec, model, _geom_classes(model), rest_z)


def _geom_classes(model: mujoco.MjModel) -> np.ndarray:
    out = np.zeros(model.ngeom, np.int32)
    for g in range(model.ngeom):
        name = model.geom(g).name
        body = model.body(model.geom_bodyid[g]).name
        if ":" in name:
            out[g] = CLASS_IDS.get(name.rsplit(":", 1)[1], 0)
        elif body in ("ee", "hand") or body.startswith("finger"):
            out[g] = CLASS_IDS["robot"]
    return out
