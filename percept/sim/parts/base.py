"""Part-pair description shared by every part builder.

A :class:`PartPair` is everything the scene builder, the renderer, the
metrics and the dataset generators need to know about one insertion task:

* the insertion **object** (frame O) and the **receptacle** (frame H), each a
  :class:`PartBody` with visual meshes (trimesh, seen by cameras) and convex
  collision primitives (hidden from cameras, used by physics);
* the seated relative pose ``T_HO_seated`` and the insertion depth;
* clearance, symmetry, grasp and labelled 3-D keypoints.

Frame conventions (SI units, metres):

* H: origin at the centre of the receptacle's mating opening on its top
  surface, +z pointing out of the hole (up when the receptacle lies on a table).
* O: origin at the centre of the object's leading (bottom) face, +z pointing
  from that face back along the object (up when the object stands upright).
  When seated, ``T_HO_seated`` is usually a pure translation of
  ``-insertion_depth`` along H's z axis.
* Grasp: ``T_OG`` is the pose of the gripper tool-centre point G (between the
  finger pads; +z pointing away from the fingers, i.e. up for a top grasp,
  fingers closing along G's y axis) in frame O.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
import trimesh

#: A seated object is within this much (m) of its stop along the hole axis (fully mated).
SEAT_DEPTH_TOL = 0.2e-3

#: Segmentation class ids, one place. ``0`` is background.
CLASS_IDS: dict[str, int] = {
    "background": 0,
    "table": 1,
    "robot": 2,
    "object": 3,
    "receptacle": 4,
    "distractor": 5,
    # Sub-regions some datasets need (e.g. the ring face of connector B without
    # its grooves). Parts label their visual pieces with these names.
    "receptacle_feature": 6,
    "object_feature": 7,
}


class PartError(ValueError):
    """Invalid part name, dimension or mesh; the message names the culprit."""


@dataclass
class Primitive:
    """One convex collision primitive in its body's frame.

    kind: "box" | "cylinder" | "sphere" | "capsule" | "mesh".
    size: MuJoCo size semantics (half extents for boxes; radius, half length for
      cylinders/capsules; radius for spheres). Metres.
    pos: (3,) position in the body frame, metres. quat: (4,) orientation (w,x,y,z).
    mesh: for kind "mesh", a convex trimesh in the primitive's frame.
    """

    kind: str
    size: tuple[float, ...] = (0.0, 0.0, 0.0)
    pos: tuple[float, float, float] = (0.0, 0.0, 0.0)
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    mesh: trimesh.Trimesh | None = None

    def __post_init__(self) -> None:
        if self.kind not in ("box", "cylinder", "sphere", "capsule", "mesh"):
            raise PartError(f"unknown primitive kind {self.kind!r}")
        if self.kind == "mesh":
            if self.mesh is None or len(self.mesh.faces) < 4:
                raise PartError("mesh primitive needs a mesh with at least 4 faces")
        elif any(s < 0 for s in self.size) or self.size[0] <= 0:
            raise PartError(f"{self.kind} primitive has non-positive size {self.size}")


@dataclass
class VisualMesh:
    """A rendered (non-colliding) mesh in its body's frame.

    label: a key of :data:`CLASS_IDS` used by segmentation rendering.
    """

    name: str
    mesh: trimesh.Trimesh
    rgba: tuple[float, float, float, float] = (0.7, 0.7, 0.72, 1.0)
    label: str = "object"


@dataclass
class PartBody:
    """Visual + collision description of one rigid part (object or receptacle)."""

    visuals: list[VisualMesh]
    collision: list[Primitive]
    mass: float = 0.05  # kg; ignored for receptacles (they are fixed or mocap)
    friction: float = 0.3  # sliding friction of part surfaces (metal/plastic); 0.8 jams the chamfer

    def bounds(self) -> np.ndarray:
        """(2, 3) axis-aligned bounds of all visual meshes in the body frame (m)."""
        pts = np.concatenate([v.mesh.bounds for v in self.visuals], axis=0)
        return np.stack([pts.min(0), pts.max(0)])


@dataclass
class Grasp:
    """Where the gripper holds the object.

    T_OG: (4, 4) pose of the gripper tool-centre point in frame O.
    width: finger opening that just touches the object (m).
    """

    T_OG: np.ndarray
    width: float


@dataclass
class Mating:
    """Rigid 2-D cross-sections of the mating surfaces, in frame H's xy plane (m).

    peg: CCW (N, 2) polygons of the part that goes *in* (a plug's shell, a peg, or a
      shaft when the object is a gear), as they lie in H when seated.
    hole: CCW (N, 2) polygons of the openings it goes into (pocket, slots, bore).
    moving: "peg" when the object carries the peg outlines (a plug into a socket),
      "hole" when it carries the hole (a gear's bore onto a fixed shaft).

    The success test maps the moving outlines by the object's in-plane error (dx, dy,
    yaw) and requires the pegs to lie inside the holes (to a tolerance far below the
    clearance): a seated pose never needs rigid overlap. The rigid lateral and yaw
    limits reported with each part come from the same outlines.
    """

    peg: list[np.ndarray]
    hole: list[np.ndarray]
    moving: str = "peg"

    def __post_init__(self) -> None:
        if self.moving not in ("peg", "hole"):
            raise PartError(f"Mating.moving must be 'peg' or 'hole', got {self.moving!r}")
        self.peg = [np.asarray(p, float) for p in self.peg]
        self.hole = [np.asarray(h, float) for h in self.hole]
        for poly in (*self.peg, *self.hole):
            if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
                raise PartError(f"Mating outlines must be (N>=3, 2) arrays, got {poly.shape}")


@dataclass
class PartPair:
    """An insertion object, its receptacle and how they mate.

    clearance: nominal radial (per side) gap between mating surfaces, m.
    insertion_depth: how far O's origin travels below H's origin when seated, m.
    symmetry: rotational symmetry of the mating about H's z: an integer order n
      (the pair mates every 2*pi/n), or 0 for continuous symmetry (round).
    T_HO_seated: (4, 4) object pose in the receptacle frame when fully seated.
    keypoints_H: labelled 3-D keypoints in frame H (m): at least "hole_centre",
      "hole_axis" (a point 1 cm along +z above the centre) and "corner0".."corner3"
      (the corners of the receptacle's top face used for oriented boxes, counter-
      clockwise seen from above, corner0 at -x,-y).
    keypoints_O: labelled keypoints in frame O (at least "tip_centre").
    Success (:func:`percept.sim.success.is_seated`) needs no tolerances from the
      builder: it checks the rigid fit of ``mating``'s outlines, the depth against the
      stop (:data:`SEAT_DEPTH_TOL`) and the tilt against :attr:`tilt_limit`; the rigid
      limits :attr:`lateral_limit` and :attr:`yaw_limit` are reported from the same outlines.
    footprint: (2,) half extents in x, y of the receptacle on the table (m).
    mating: rigid 2-D outlines of peg and hole (:class:`Mating`) for the success test.
    flip: (4, 4) or None, a pose T_OO' of the object onto itself with its z axis reversed,
      for an object that is the same solid turned over (a plain spur gear: both faces flat,
      its bore straight through); the success test then accepts it seated either way up.
      None (every other part): upside down is never seated.
    """

    name: str
    obj: PartBody
    receptacle: PartBody
    clearance: float
    insertion_depth: float
    symmetry: int
    T_HO_seated: np.ndarray
    grasp: Grasp
    keypoints_H: dict[str, np.ndarray]
    keypoints_O: dict[str, np.ndarray]
    footprint: tuple[float, float]
    params: dict = field(default_factory=dict)
    notes: str = ""
    mating: Mating | None = None
    flip: np.ndarray | None = None

    def __post_init__(self) -> None:
        for key in ("hole_centre", "hole_axis", "corner0", "corner1", "corner2", "corner3"):
            if key not in self.keypoints_H:
                raise PartError(f"part {self.name!r}: keypoints_H lacks {key!r}")
        if self.clearance < 0:
            raise PartError(f"part {self.name!r}: negative clearance {self.clearance}")
        if self.insertion_depth <= 0:
            raise PartError(f"part {self.name!r}: insertion_depth must be > 0")
        if self.flip is not None:
            F = np.asarray(self.flip, float)
            if F.shape != (4, 4) or not np.allclose(F[:3, :3] @ F[:3, :3].T, np.eye(3), atol=1e-9) \
                    or not F[2, 2] < -0.999:
                raise PartError(f"part {self.name!r}: flip must be a (4, 4) pose that turns O's z over")

    @functools.cached_property
    def _limits(self) -> tuple[float, float]:
        from percept.sim.parts.mating import rigid_limits

        if self.mating is None:
            raise PartError(f"part {self.name!r} has no mating outlines; success cannot be judged")
        return rigid_limits(self.mating, self.symmetry)

    @property
    def lateral_limit(self) -> float:
        """Largest in-plane offset (m, worst direction, zero yaw) rigid outlines allow."""
        return self._limits[0]

    @property
    def yaw_limit(self) -> float:
        """Largest yaw (rad, zero offset) rigid outlines allow; pi for round pairs."""
        return self._limits[1]

    @property
    def tilt_limit(self) -> float:
        """Largest tilt (rad) of a fully inserted rigid part: 2 clearance / insertion depth."""
        return float(np.arctan2(2 * self.clearance, self.insertion_depth))

    @property
    def object_height(self) -> float:
        """Height of the object's visual bounds along O's z (m)."""
        b = self.obj.bounds()
        return float(b[1, 2] - b[0, 2])


def translation(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """(4, 4) pure translation."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def yaw_quat(angle: float) -> tuple[float, float, float, float]:
    """Quaternion (w, x, y, z) of a rotation by ``angle`` rad about +z."""
    return (float(np.cos(angle / 2)), 0.0, 0.0, float(np.sin(angle / 2)))


def require_positive(part: str, **dims: float) -> None:
    """Raise :class:`PartError` naming the first non-positive dimension."""
    for key, value in dims.items():
        if not np.isfinite(value) or value <= 0:
            raise PartError(f"part {part!r}: dimension {key}={value!r} must be a positive number (m)")


def top_corners(half_x: float, half_y: float, z: float = 0.0) -> dict[str, np.ndarray]:
    """The four corner keypoints of a rectangle, CCW from (-x, -y), at height z."""
    pts = [(-half_x, -half_y), (half_x, -half_y), (half_x, half_y), (-half_x, half_y)]
    return {f"corner{i}": np.array([x, y, z]) for i, (x, y) in enumerate(pts)}
