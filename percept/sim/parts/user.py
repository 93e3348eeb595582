"""A user part from mesh files (STL, OBJ, PLY, ... anything trimesh reads).

``user_mesh(object_mesh=path, receptacle_mesh=None, clearance=None, insertion_depth=None, ...)``;
``None`` for any dimension means its default (configs/task/user_mesh.yaml declares them all
as null, so that ``task.user_mesh.env.scene.part_dims.<key>=...`` overrides work).

Conventions for the files: the insertion axis is the mesh's +z and the object's
lower end enters first; the receptacle's opening is at its top (max z). Both
meshes are modelled in the same x/y orientation (as mated, apart from the
insertion travel). ``mesh_scale`` converts file units (0.001 for millimetre files).

Frames: O is at the area centroid of the object's footprint (the projection of its
lower ``insertion_depth``) on its lowest face; H is at the centroid of the opening
(the largest hole in the receptacle's top face) on that face (for a generated
receptacle: the footprint centroid).

Depth and clearance:
* no ``receptacle_mesh``: ``insertion_depth`` defaults to 10 mm and ``clearance`` to
  0.3 mm; the receptacle is made to match them (below).
* with ``receptacle_mesh`` both are measured from the meshes, the object centred in the
  opening, from the same band cross-sections the collision prisms are made of: the seated
  depth is where the object moving straight down first meets the receptacle (its tip on the
  pocket's floor, or a shoulder on the top face); the clearance is the smallest per-side
  gap between the object's footprint and the opening's cross-section (the free part of the
  opening over the whole insertion depth, so a chamfered entry does not count). A declared
  value must agree within 0.05 mm (:data:`MATCH_TOL`), else :class:`PartError` names both.
  A through-hole (nothing stops the object) needs a declared ``insertion_depth``, at most
  the hole's length: a 2 mm stop plate filling the opening is added at that depth (collision
  and visual; it hangs below the receptacle when the depth is within 2 mm of its bottom).
  The seated object must not poke out of the receptacle's bottom (the table would stop it).

Collision:
* object: convex prisms from :mod:`percept.sim.parts.decompose` (boxes for
  rectangular pieces, cylinders for round ones, convex meshes otherwise), or the
  convex hull when the part is nearly convex (volume within 3 % of its hull) but
  not a prism (e.g. tapered); a ``chamfer`` (default 0.5 mm) is added at the tip
  so the part finds the hole.
* receptacle from the footprint (no ``receptacle_mesh``): the footprint grown by
  ``clearance`` is cut ``insertion_depth`` deep into a block, with one box stave
  per outline edge and a floor (the object's tip is the stop); if the object has a
  shoulder just above ``insertion_depth`` the pocket is 1 mm deeper so the shoulder
  lands on the block instead.
* receptacle from ``receptacle_mesh``: convex prisms as for the object (+ the stop plate).

``mating`` (:class:`~percept.sim.parts.base.Mating`): the footprint's outlines as the peg,
the grown footprint (generated receptacle) or the opening's cross-section (mesh) as the hole.

A file that cannot be read (missing, corrupt, not a mesh), is empty, or is not a closed
volume raises :class:`PartError` naming the file. Without ``object_mesh`` the builder uses a
built-in example (a 40 mm tall T-section key, non-convex) so the registry always
builds.
"""
from __future__ import annotations

import os

import numpy as np
import shapely
import shapely.affinity
import shapely.geometry as sg
import trimesh
from shapely.ops import unary_union

from percept.sim.parts.base import (Mating, PartBody, PartError, PartPair, Primitive, VisualMesh, require_positive,
                                    translation)
from percept.sim.parts.common import PAD_HALF_HEIGHT, FINGER_CLEARANCE, hole_keypoints, top_grasp
from percept.sim.parts.decompose import (
    band_levels,
    band_sections,
    convex_pieces_2d,
    convex_with_chamfer,
    first_contact,
    polygons_of,
    prism_primitive,
    section,
    sliced_convex_primitives,
)
from percept.sim.parts.mesh_io import load_mesh
from percept.sim.parts.shapes import boolean_difference, extrude, outline_wall_staves

OBJECT_RGBA = (0.85, 0.55, 0.2, 1.0)
RECEPTACLE_RGBA = (0.35, 0.5, 0.4, 1.0)
NEARLY_CONVEX = 0.97
FLOOR_GAP = 1.0e-3
#: Defaults of the dimensions that may be given as None.
DEFAULTS = {"clearance": 0.3e-3, "insertion_depth": 0.01, "mesh_scale": 1.0, "chamfer": 0.5e-3, "mass": 0.05,
            "symmetry": 1, "wall": 5e-3}
#: A declared clearance or insertion depth must agree with the meshes to this much (m).
MATCH_TOL = 0.05e-3
#: Thickness of the stop plate added in a through-hole (m).
STOP_THICKNESS = 2e-3
#: Seated deeper than this (m) or not at all: the object does not go in.
MIN_DEPTH = 1e-3


def example_mesh() -> trimesh.Trimesh:
    """Built-in example object: a T-section key, 24 x 20 mm, 40 mm tall (metres)."""
    t = sg.box(-0.004, -0.010, 0.004, 0.004).union(sg.box(-0.012, 0.004, 0.012, 0.010))
    return trimesh.creation.extrude_polygon(t, 0.04)


def _convex_collision(mesh: trimesh.Trimesh, chamfer: float) -> list[Primitive]:
    levels = band_levels(mesh)
    if len(levels) > 2 and mesh.volume >= NEARLY_CONVEX * mesh.convex_hull.volume:
        return [Primitive("mesh", mesh=convex_with_chamfer(mesh, chamfer))]  # convex, not a prism
    return sliced_convex_primitives(mesh, levels, chamfer)


def _footprint(mesh: trimesh.Trimesh, depth: float):
    """Union of the cross-sections of the lowest ``depth`` of ``mesh`` (lowest face at z=0)."""
    levels = band_levels(mesh)
    mids = 0.5 * (levels[:-1] + levels[1:])
    zs = np.concatenate([np.linspace(1e-5, depth - 1e-5, 9), mids, levels - 1e-5])
    zs = zs[(zs > 0) & (zs < depth)]  # a shoulder starting at exactly ``depth`` is not footprint
    shape = unary_union([section(mesh, float(z)) for z in zs]).buffer(0)
    if shape.is_empty or shape.area <= 0:
        raise PartError("object has no cross-section over its insertion depth")
    return shape


def _ccw_ring(coords) -> np.ndarray:
    pts = np.asarray(coords, float)[:-1]
    ring = shapely.geometry.polygon.orient(sg.Polygon(pts), 1.0)
    return np.asarray(ring.exterior.coords)[:-1]


def _outlines(shape) -> list[np.ndarray]:
    """CCW exterior outlines of a shape's polygons (as the collision staves see them)."""
    return [_ccw_ring(p.simplify(1e-5, preserve_topology=True).exterior.coords) for p in polygons_of(shape)]


def _centroid(shape) -> np.ndarray:
    return np.asarray(shape.centroid.coords)[0]


def _footprint_receptacle(grown, depth: float, wall: float) -> tuple[PartBody, tuple[float, float]]:
    polys = polygons_of(grown)
    minx, miny, maxx, maxy = grown.bounds
    hx = max(abs(minx), abs(maxx)) + wall + 3e-3
    hy = max(abs(miny), abs(maxy)) + wall + 3e-3
    staves = []
    for outline in _outlines(grown):  # islands inside the footprint (tubes) are left out: the pocket is their hull
        staves += outline_wall_staves(outline, depth, wall)
    height = depth + 5e-3
    floor = height - depth
    staves.append(Primitive("box", size=(hx, hy, floor / 2), pos=(0, 0, -depth - floor / 2)))
    block = trimesh.creation.box(extents=(2 * hx, 2 * hy, height))
    block.apply_translation([0, 0, -height / 2])
    filled = unary_union([sg.Polygon(p.exterior) for p in polys])
    visual = boolean_difference(block, [extrude(g, depth + 2e-3, z0=-depth) for g in polygons_of(filled)])
    return PartBody([VisualMesh("block", visual, RECEPTACLE_RGBA, "receptacle")], staves), (hx, hy)


class _MeshReceptacle:
    """A receptacle mesh in frame H (opening centroid at the origin, top face at z=0), its
    band levels and material cross-sections, and its top opening (holes minus islands)."""

    def __init__(self, mesh: trimesh.Trimesh, path: str):
        self.path = path
        z_top = mesh.bounds[1, 2]
        top = section(mesh, z_top - 2e-4)
        rings = [sg.Polygon(r) for p in polygons_of(top) for r in p.interiors]
        if not rings:
            raise PartError(f"receptacle file {path!r} has no opening in its top face")
        c = _centroid(max(rings, key=lambda h: h.area))
        self.mesh = mesh.copy()
        self.mesh.apply_translation([-c[0], -c[1], -z_top])
        ring = shapely.affinity.translate(max(rings, key=lambda h: h.area), -c[0], -c[1])
        self.opening = ring.difference(section(self.mesh, -2e-4)).buffer(0)
        self.levels = band_levels(self.mesh)
        self.sections = band_sections(self.mesh, self.levels)
        self.thickness = -float(self.levels[0])

    def cross_section(self, depth: float):
        """The free part of the opening over depths [0, depth] (what the footprint must fit in)."""
        free = self.opening
        for j, material in enumerate(self.sections):
            if -self.levels[j + 1] < depth - 1e-9:
                free = free.difference(material)
        return free.buffer(0)

    def seat(self, obj: trimesh.Trimesh, depth: float | None, src: str, chamfer: float) -> tuple[float, str, bool]:
        """(seated depth m, what stops the object, stop plate needed) for ``obj`` (tip at z=0,
        not yet centred, ``chamfer`` at its tip) moving straight down, centred by the footprint
        over that depth."""
        o_levels = band_levels(obj)
        o_sections = band_sections(obj, o_levels)
        height = float(o_levels[-1])

        def contact(c):
            moved = [shapely.affinity.translate(s, -c[0], -c[1]) for s in o_sections]
            return first_contact(o_levels, moved, self.levels, self.sections, chamfer=chamfer)

        if depth is not None:
            stop, i, j = contact(_centroid(_footprint(obj, min(depth, height))))
        else:
            c = _centroid(o_sections[0])
            for _ in range(4):  # the footprint's centroid depends on the depth: iterate to a fixed point
                stop, i, j = contact(c)
                if not np.isfinite(stop) or stop < MIN_DEPTH:
                    break
                c_new = _centroid(_footprint(obj, min(stop, height)))
                if np.linalg.norm(c_new - c) < 1e-7:
                    break
                c = c_new
        name = f"part 'user_mesh': receptacle file {self.path!r}"
        if not np.isfinite(stop):
            if depth is None:
                raise PartError(f"{name}: its opening goes through ({self.thickness * 1e3:.2f} mm) and nothing stops "
                                f"object {src}; declare insertion_depth (m, at most {self.thickness:.6g}): a stop "
                                f"plate is added at that depth")
            if depth > self.thickness + MATCH_TOL:
                raise PartError(f"{name}: insertion_depth={depth * 1e3:.3f} mm is deeper than its through-hole "
                                f"({self.thickness * 1e3:.3f} mm long)")
            return depth, "stop plate added at insertion_depth", True
        if i > 0:
            what = f"the object's shoulder {o_levels[i] * 1e3:.3f} mm above its tip meets it"
        elif self.opening.difference(self.sections[j]).area < 1e-12:
            what = "the object's tip rests on the opening's floor"
        else:
            what = "the object's tip meets a narrowing of the opening"
        if stop < MIN_DEPTH:
            raise PartError(f"{name}: object {src} does not go into its opening (it stops {stop * 1e3:.3f} mm deep: "
                            f"{what}); is the object wider than the opening, or are the meshes not in the same "
                            f"x/y orientation?")
        if depth is not None and abs(depth - stop) > MATCH_TOL:
            raise PartError(f"{name}: declared insertion_depth={depth * 1e3:.3f} mm, but the meshes seat object {src} "
                            f"at {stop * 1e3:.3f} mm ({what}); declare insertion_depth={stop:.6g} or leave it out")
        if stop > self.thickness + 1e-6:
            raise PartError(f"{name}: seated at {stop * 1e3:.3f} mm ({what}), object {src} pokes "
                            f"{(stop - self.thickness) * 1e3:.3f} mm out of the receptacle's bottom; the table "
                            f"would stop it first")
        return stop, what, False

    def body(self, depth: float, plate: bool) -> tuple[PartBody, tuple[float, float]]:
        visuals = [VisualMesh("receptacle", self.mesh, RECEPTACLE_RGBA, "receptacle")]
        collision = sliced_convex_primitives(self.mesh, self.levels)
        if plate:
            free = self.cross_section(depth)
            z0 = -depth - STOP_THICKNESS
            collision += [prism_primitive(p, z0, -depth) for p in convex_pieces_2d(free)]
            stop = trimesh.util.concatenate([extrude(g, STOP_THICKNESS, z0=z0) for g in polygons_of(free)])
            visuals.append(VisualMesh("stop", stop, RECEPTACLE_RGBA, "receptacle"))
        b = self.mesh.bounds
        half = (float(max(abs(b[0, 0]), abs(b[1, 0]))), float(max(abs(b[0, 1]), abs(b[1, 1]))))
        return PartBody(visuals, collision), half


def _measured_clearance(foot, free, src: str, path: str, depth: float) -> float:
    """Smallest per-side gap (m) between the centred footprint and the opening's cross-section."""
    name = f"part 'user_mesh': object {src} in receptacle file {path!r}"
    outside = foot.difference(free)
    if outside.area > 1e-12:
        pts = np.concatenate([np.asarray(p.exterior.coords) for p in polygons_of(outside)])
        over = float(shapely.distance(free, shapely.points(pts)).max())
        raise PartError(f"{name}: the object's footprint over insertion_depth={depth * 1e3:.3f} mm does not fit "
                        f"the opening (it overlaps the wall by up to {over * 1e3:.3f} mm)")
    gap = float(free.boundary.distance(foot))
    if gap < 1e-6:
        raise PartError(f"{name}: the footprint touches the opening's wall (gap {gap * 1e3:.4f} mm); "
                        "the parts need a clearance")
    return gap


def _default(value, key: str):
    return DEFAULTS[key] if value is None else value


def user_mesh(
    object_mesh: str | None = None,
    receptacle_mesh: str | None = None,
    clearance: float | None = None,
    insertion_depth: float | None = None,
    mesh_scale: float = 1.0,
    chamfer: float = 0.5e-3,
    mass: float = 0.05,
    symmetry: int = 1,
    wall: float = 5e-3,
) -> PartPair:
    """A part pair from mesh files (see the module docstring for conventions). ``clearance``
    and ``insertion_depth``: None = 0.3 mm / 10 mm for a generated receptacle, measured from
    a ``receptacle_mesh``; a declared value is checked against that mesh."""
    name = "user_mesh"
    mesh_scale, chamfer, mass = _default(mesh_scale, "mesh_scale"), _default(chamfer, "chamfer"), _default(mass, "mass")
    symmetry, wall = _default(symmetry, "symmetry"), _default(wall, "wall")
    declared = {k: v for k, v in (("clearance", clearance), ("insertion_depth", insertion_depth)) if v is not None}
    require_positive(name, **declared, mesh_scale=mesh_scale, mass=mass, wall=wall)
    if not np.isfinite(chamfer) or chamfer < 0:
        raise PartError(f"part {name!r}: chamfer={chamfer!r} must be >= 0")
    if not isinstance(symmetry, (int, np.integer)) or symmetry < 0:
        raise PartError(f"part {name!r}: symmetry={symmetry!r} must be an integer >= 0")
    src = "built-in example" if object_mesh is None else repr(os.fspath(object_mesh))
    mesh = example_mesh() if object_mesh is None else load_mesh(object_mesh, mesh_scale, "object")
    mesh = mesh.copy()
    mesh.apply_translation([0, 0, -mesh.bounds[0, 2]])
    height = float(mesh.extents[2])

    rec = plate = None
    if receptacle_mesh is None:
        depth = _default(insertion_depth, "insertion_depth")
        depth_from = "declared" if insertion_depth is not None else "default"
    else:
        rec = _MeshReceptacle(load_mesh(receptacle_mesh, mesh_scale, "receptacle"), os.fspath(receptacle_mesh))
        depth, depth_from, plate = rec.seat(mesh, insertion_depth, src, chamfer)
    if depth >= height - 5e-3:
        raise PartError(f"part {name!r}: object {src} ({height * 1e3:.1f} mm tall) must stand at least 5 mm "
                        f"above insertion_depth={depth} to be held")
    try:
        foot = _footprint(mesh, depth)
    except PartError as exc:
        raise PartError(f"part {name!r}: object {src}: {exc}") from exc
    c = _centroid(foot)
    mesh.apply_translation([-c[0], -c[1], 0.0])
    foot = shapely.affinity.translate(foot, -c[0], -c[1])
    if chamfer > 0 and chamfer >= 0.25 * min(np.ptp(np.asarray(foot.bounds).reshape(2, 2), axis=0)):
        raise PartError(f"part {name!r}: chamfer {chamfer} too large for the object's footprint")
    collision = _convex_collision(mesh, chamfer)
    obj = PartBody([VisualMesh("object", mesh, OBJECT_RGBA, "object")], collision, mass=mass)

    if rec is None:
        clearance = _default(clearance, "clearance")
        measured = clearance
        grown = foot.buffer(clearance, join_style="mitre", mitre_limit=4.0)
        above = section(mesh, depth + 0.5e-3)
        shoulder = not above.is_empty and above.difference(grown).area > 1e-7
        receptacle, half = _footprint_receptacle(grown, depth + (FLOOR_GAP if shoulder else 0.0), wall)
        hole_outlines = _outlines(grown)
    else:
        free = rec.cross_section(depth - chamfer)  # where the object's full section (above its chamfer) goes
        measured = _measured_clearance(foot, free, src, rec.path, depth)
        if clearance is not None and abs(clearance - measured) > MATCH_TOL:
            raise PartError(f"part {name!r}: declared clearance={clearance * 1e3:.3f} mm, but the meshes leave "
                            f"{measured * 1e3:.3f} mm per side between the footprint of object {src} and the opening "
                            f"of receptacle file {rec.path!r}; declare clearance={measured:.6g} or leave it out")
        clearance = measured if clearance is None else clearance
        receptacle, half = rec.body(depth, plate)
        hole_outlines = [o for o, p in zip(_outlines(free), polygons_of(free)) if p.intersects(foot)]
    mating = Mating(peg=_outlines(foot), hole=hole_outlines)

    # grasp: fingertips FINGER_CLEARANCE above the receptacle, palm clear of the object's top
    z_grasp = max(depth + FINGER_CLEARANCE + PAD_HALF_HEIGHT + 1e-4, height - 0.03)
    at = section(mesh, min(z_grasp, height - 1e-4))
    if at.is_empty:
        raise PartError(f"part {name!r}: object {src} has nothing to hold at {z_grasp * 1e3:.1f} mm")
    # fingers close along y, centred on the part's y extent at that height, and in x on the
    # overlap of the two faces they touch (so the grip puts no torque on the part)
    minx, miny, maxx, maxy = at.bounds
    band = 0.5e-3
    top = at.intersection(sg.box(minx - 1, maxy - band, maxx + 1, maxy + 1)).bounds
    bottom = at.intersection(sg.box(minx - 1, miny - 1, maxx + 1, miny + band)).bounds
    lo, hi = max(top[0], bottom[0]), min(top[2], bottom[2])
    grasp_xy = (0.5 * (lo + hi) if hi > lo else 0.5 * (minx + maxx), 0.5 * (miny + maxy))
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=float(clearance),
        insertion_depth=float(depth),
        symmetry=int(symmetry),
        T_HO_seated=translation(0, 0, -depth),
        grasp=top_grasp(name, z_grasp, maxy - miny, depth, xy=grasp_xy),
        keypoints_H=hole_keypoints(half),
        keypoints_O={"tip_centre": np.zeros(3), "top_centre": np.array([0.0, 0.0, height])},
        footprint=half,
        mating=mating,
        params={"object_mesh": None if object_mesh is None else os.fspath(object_mesh),
                "receptacle_mesh": None if receptacle_mesh is None else os.fspath(receptacle_mesh),
                "footprint_polygon": np.asarray(polygons_of(foot.simplify(1e-5))[0].exterior.coords)[:-1],
                "n_object_pieces": len(collision), "mesh_scale": mesh_scale, "chamfer": chamfer,
                "insertion_depth_from": depth_from, "measured_clearance": float(measured),
                "stop_plate": bool(plate)},
        notes=f"user part from {src}",
    )
