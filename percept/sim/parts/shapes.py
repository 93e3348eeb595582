"""Geometry helpers for parts: convex collision staves and trimesh visual meshes.

Collision rules (measured with mujoco 4.0.1; docs/conventions.md): a hole is a ring of
convex box *staves* whose inner faces are tangent to the hole outline, an entry
chamfer is a ring of tilted boxes, and pegs are cylinders/boxes/convex meshes.
All lengths in metres; frames as in :mod:`percept.sim.parts.base` (H origin at
the centre of the opening, +z up).
"""
from __future__ import annotations

import numpy as np
import trimesh

from percept.sim.parts.base import PartError, Primitive


def _quat_about(axis: np.ndarray, angle: float) -> tuple[float, float, float, float]:
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    s = np.sin(angle / 2)
    return (float(np.cos(angle / 2)), *(float(a * s) for a in axis))


def _quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )


def polygon_wall_staves(
    polygon: np.ndarray, depth: float, wall: float, z_top: float = 0.0
) -> list[Primitive]:
    """Box walls around a convex polygonal opening.

    polygon: (N, 2) vertices of the opening in the xy plane, counter-clockwise.
    depth: wall height below ``z_top`` (m). wall: wall thickness (m).
    Each edge becomes one box whose inner face lies on the edge; boxes are
    lengthened so neighbours overlap at the corners and leave no gap.
    """
    poly = np.asarray(polygon, float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise PartError(f"polygon must be (N>=3, 2), got {poly.shape}")
    area = 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1) - np.roll(poly[:, 0], -1) * poly[:, 1])
    if area <= 0:
        raise PartError("hole polygon must be counter-clockwise with positive area")
    staves = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        edge = b - a
        length = np.linalg.norm(edge)
        t = edge / length
        n_out = np.array([t[1], -t[0]])  # outward normal of a CCW polygon
        centre = 0.5 * (a + b) + n_out * wall / 2
        yaw = np.arctan2(t[1], t[0])
        staves.append(
            Primitive(
                "box",
                size=(length / 2 + wall, wall / 2, depth / 2),
                pos=(float(centre[0]), float(centre[1]), z_top - depth / 2),
                quat=_quat_about(np.array([0, 0, 1.0]), yaw),
            )
        )
    return staves


def regular_polygon(radius: float, n: int, phase: float = 0.0) -> np.ndarray:
    """(n, 2) CCW vertices of the regular n-gon whose *inscribed* circle has ``radius``."""
    r_vertex = radius / np.cos(np.pi / n)
    ang = phase + np.pi / n + 2 * np.pi * np.arange(n) / n
    return np.stack([r_vertex * np.cos(ang), r_vertex * np.sin(ang)], axis=1)


def round_hole_staves(radius: float, depth: float, wall: float, n: int = 16) -> list[Primitive]:
    """``n`` box staves whose inner faces are tangent to a circle of ``radius``."""
    return polygon_wall_staves(regular_polygon(radius, n), depth, wall)


def chamfer_staves(polygon: np.ndarray, chamfer: float, wall: float) -> list[Primitive]:
    """45-degree entry chamfer: one tilted box per polygon edge.

    The chamfer widens the opening by ``chamfer`` at the top surface and meets
    the straight wall ``chamfer`` below it. Boxes tilt outward about the edge.
    """
    if chamfer <= 0:
        return []
    poly = np.asarray(polygon, float)
    out = []
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        edge = b - a
        length = np.linalg.norm(edge)
        t = edge / length
        n_out = np.array([t[1], -t[0]])
        yaw = np.arctan2(t[1], t[0])
        # Inner face of the tilted box passes through the edge at z=-chamfer and
        # through the edge offset outward by chamfer at z=0.
        face_mid = np.array([*(0.5 * (a + b) + n_out * chamfer / 2), -chamfer / 2])
        normal_in = np.array([-n_out[0], -n_out[1], 1.0]) / np.sqrt(2)  # face normal into the hole/up
        thickness = wall
        centre = face_mid - normal_in * thickness / 2
        q = _quat_mul(_quat_about(np.array([0, 0, 1.0]), yaw), _quat_about(np.array([1.0, 0, 0]), np.pi / 4))
        out.append(
            Primitive(
                "box",
                size=(length / 2 + chamfer, thickness / 2, chamfer * np.sqrt(2) / 2),
                pos=tuple(float(c) for c in centre),
                quat=q,
            )
        )
    return out


#: Sides of a chamfer's frustum. Its end polygons are inscribed in the circles, so where a
#: frustum meets a cylinder of the same radius the cylinder's end face stands out along each
#: flat by the sagitta r (1 - cos(pi / n)), a ledge rigid parts lack: 0.14 mm at n = 24 on the
#: ring's insert, which hung on B's rim 1.4 mm in when pressed 0.5 mm off-centre, so the ring
#: uses 128 (0.005 mm). The DLR round peg keeps 24 (0.34 mm): pressed 0.3-2 mm off-centre it
#: seats either way, and 128 sides against its 16 staves cost 30 % of its physics speed.
FRUSTUM_SECTIONS = 24


def frustum_mesh(r_bottom: float, r_top: float, height: float, sections: int = FRUSTUM_SECTIONS) -> trimesh.Trimesh:
    """Convex truncated cone from z=0 (radius r_bottom) to z=height (r_top), ``sections``
    sides with their vertices on the two circles (see :data:`FRUSTUM_SECTIONS`)."""
    ang = 2 * np.pi * np.arange(sections) / sections
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    pts = np.concatenate(
        [np.c_[ring * r_bottom, np.zeros(sections)], np.c_[ring * r_top, np.full(sections, height)]]
    )
    return trimesh.convex.convex_hull(pts)


def prism_mesh(polygon: np.ndarray, z0: float, z1: float) -> trimesh.Trimesh:
    """Convex prism of a convex 2-D polygon between heights z0 < z1."""
    poly = np.asarray(polygon, float)
    pts = np.concatenate([np.c_[poly, np.full(len(poly), z0)], np.c_[poly, np.full(len(poly), z1)]])
    return trimesh.convex.convex_hull(pts)


# --- visual meshes ---------------------------------------------------------

def revolve_profile(profile: np.ndarray, sections: int = 64) -> trimesh.Trimesh:
    """Solid of revolution about z of a closed (r, z) profile polygon (CCW in r-z)."""
    prof = np.asarray(profile, float)
    return trimesh.creation.revolve(prof, sections=sections)


def extrude(polygon, height: float, z0: float = 0.0) -> trimesh.Trimesh:
    """Extrude a shapely polygon (or (N, 2) array) along +z from z0."""
    import shapely.geometry as sg

    shape = polygon if hasattr(polygon, "exterior") else sg.Polygon(np.asarray(polygon, float))
    mesh = trimesh.creation.extrude_polygon(shape, height)
    mesh.apply_translation([0, 0, z0])
    return mesh


def boolean_difference(a: trimesh.Trimesh, cutters: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """``a`` minus the union of ``cutters`` (manifold3d engine)."""
    try:
        return trimesh.boolean.difference([a, *cutters], engine="manifold")
    except Exception as exc:  # pragma: no cover - depends on mesh validity
        raise PartError(f"mesh boolean failed: {exc}") from exc


def block_with_opening(
    half_x: float, half_y: float, height: float, opening: trimesh.Trimesh
) -> trimesh.Trimesh:
    """A block with its top face at z=0 and an opening cut by ``opening``."""
    block = trimesh.creation.box(extents=(2 * half_x, 2 * half_y, height))
    block.apply_translation([0, 0, -height / 2])
    return boolean_difference(block, [opening])


# --- helpers added for the connector, ring, gear and user-mesh parts -------

def polygon_area(polygon: np.ndarray) -> float:
    """Signed area of a 2-D polygon (positive when counter-clockwise)."""
    p = np.asarray(polygon, float)
    return float(0.5 * np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]))


def offset_convex_polygon(polygon: np.ndarray, distance: float) -> np.ndarray:
    """Move every edge of a convex CCW polygon outward by ``distance`` (inward if < 0).

    The result keeps the edge directions (sharp corners), e.g. a D-sub pocket is
    the plug outline offset by the per-side clearance.
    """
    poly = np.asarray(polygon, float)
    if polygon_area(poly) <= 0:
        raise PartError("offset_convex_polygon needs a counter-clockwise polygon")
    n = len(poly)
    out = np.empty_like(poly)
    for i in range(n):
        # vertex i is where edge (i-1, i) meets edge (i, i+1)
        lines = []
        for a, b in ((poly[i - 1], poly[i]), (poly[i], poly[(i + 1) % n])):
            t = (b - a) / np.linalg.norm(b - a)
            nrm = np.array([t[1], -t[0]])
            lines.append((nrm, float(nrm @ a) + distance))
        A = np.stack([lines[0][0], lines[1][0]])
        out[i] = np.linalg.solve(A, [lines[0][1], lines[1][1]])
    if polygon_area(out) <= 0:
        raise PartError(f"offset by {distance} m collapses the polygon")
    return out


def outline_wall_staves(
    polygon: np.ndarray, depth: float, wall: float, z_top: float = 0.0, min_edge: float = 1e-5
) -> list[Primitive]:
    """Box walls around a simple, possibly non-convex, CCW opening outline.

    Like :func:`polygon_wall_staves`, each edge becomes one box whose inner face
    lies on the edge. A box is lengthened only at *convex* corners, by just what
    closes the gap to its neighbour (``wall * tan(turn / 2)``); at reflex corners
    (e.g. the mouth of a groove) it stops at the corner, so it does not reach into
    the opening.
    Edges shorter than ``min_edge`` are skipped.
    """
    poly = np.asarray(polygon, float)
    if poly.ndim != 2 or poly.shape[1] != 2 or len(poly) < 3:
        raise PartError(f"polygon must be (N>=3, 2), got {poly.shape}")
    if polygon_area(poly) <= 0:
        raise PartError("opening outline must be counter-clockwise with positive area")
    n = len(poly)

    def extension(p0, p1, p2) -> float:
        """How far to lengthen a box past corner p1 so it meets its neighbour without a gap."""
        e0, e1 = p1 - p0, p2 - p1
        turn = np.arctan2(e0[0] * e1[1] - e0[1] * e1[0], e0 @ e1)  # exterior angle, > 0 convex
        if turn <= 1e-9:
            return 0.0  # reflex or straight: the neighbours already overlap
        return float(wall * min(np.tan(turn / 2), 3.0))

    staves = []
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        length = float(np.linalg.norm(b - a))
        if length < min_edge:
            continue
        t = (b - a) / length
        n_out = np.array([t[1], -t[0]])
        ext_a = extension(poly[i - 1], a, b)
        ext_b = extension(a, b, poly[(i + 2) % n])
        s0, s1 = -ext_a, length + ext_b
        centre = a + t * (s0 + s1) / 2 + n_out * wall / 2
        staves.append(
            Primitive(
                "box",
                size=((s1 - s0) / 2, wall / 2, depth / 2),
                pos=(float(centre[0]), float(centre[1]), z_top - depth / 2),
                quat=_quat_about(np.array([0, 0, 1.0]), float(np.arctan2(t[1], t[0]))),
            )
        )
    return staves


def box_footprint(prim: Primitive) -> np.ndarray:
    """(4, 2) xy corners of a z-aligned (yaw-only) box primitive."""
    w, x, y, z = prim.quat
    yaw = 2 * np.arctan2(z, w)
    c, s = np.cos(yaw), np.sin(yaw)
    hx, hy = prim.size[0], prim.size[1]
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + np.asarray(prim.pos[:2])


def points_in_boxes(points: np.ndarray, prims: list[Primitive], tol: float = 0.0) -> np.ndarray:
    """(N,) bool: which 3-D points lie strictly inside any box primitive (shrunk by ``tol``)."""
    pts = np.asarray(points, float)
    inside = np.zeros(len(pts), bool)
    for p in prims:
        if p.kind != "box":
            continue
        w, x, y, z = p.quat
        R = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ])
        local = (pts - np.asarray(p.pos)) @ R
        inside |= np.all(np.abs(local) < np.asarray(p.size[:3]) - tol, axis=1)
    return inside


def chamfered_prism_mesh(polygon: np.ndarray, z0: float, z1: float, chamfer: float) -> trimesh.Trimesh:
    """Convex prism of a convex CCW polygon from z0 to z1 whose z0 end is chamfered
    (45 degrees, ``chamfer`` m): the leading face is the polygon inset by ``chamfer``."""
    poly = np.asarray(polygon, float)
    if chamfer <= 0:
        return prism_mesh(poly, z0, z1)
    if z1 - z0 <= chamfer:
        raise PartError(f"prism height {z1 - z0} must exceed its chamfer {chamfer}")
    inset = offset_convex_polygon(poly, -chamfer)
    pts = np.concatenate([
        np.c_[inset, np.full(len(inset), z0)],
        np.c_[poly, np.full(len(poly), z0 + chamfer)],
        np.c_[poly, np.full(len(poly), z1)],
    ])
    return trimesh.convex.convex_hull(pts)


def union_meshes(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    """Boolean union (manifold3d engine) of watertight meshes."""
    if len(meshes) == 1:
        return meshes[0]
    try:
        return trimesh.boolean.union(meshes, engine="manifold")
    except Exception as exc:  # pragma: no cover - depends on mesh validity
        raise PartError(f"mesh union failed: {exc}") from exc


def rounded_polygon(polygon: np.ndarray, radius: float):
    """Shapely polygon of a convex outline with its corners rounded by ``radius`` (visuals)."""
    import shapely.geometry as sg

    shape = sg.Polygon(np.asarray(polygon, float))
    if radius <= 0:
        return shape
    return shape.buffer(-radius, join_style="mitre").buffer(radius, quad_segs=8)


def block_fill(block_half: tuple[float, float], keep_out: list[tuple[float, float, float, float]],
               z_top: float, z_bottom: float) -> list[Primitive]:
    """Axis-aligned boxes filling a block's rectangle (half extents ``block_half``, centred
    on the origin) between heights ``z_bottom`` < ``z_top``, except the ``keep_out``
    rectangles (x0, y0, x1, y1): the solid top and outer walls of a receptacle around its
    openings. Openings that are not axis-aligned rectangles keep out their bounding
    rectangle and rely on their staves to close the gap (staves at least as thick as it).

    Grid decomposition: cells between all rectangle edges, merged along x, then rows with
    the same runs merged along y.
    """
    hx, hy = block_half
    xs = sorted({-hx, hx, *(float(np.clip(v, -hx, hx)) for r in keep_out for v in (r[0], r[2]))})
    ys = sorted({-hy, hy, *(float(np.clip(v, -hy, hy)) for r in keep_out for v in (r[1], r[3]))})

    def solid(x: float, y: float) -> bool:
        return not any(r[0] < x < r[2] and r[1] < y < r[3] for r in keep_out)

    rows = []  # (y0, y1, runs) with runs a tuple of (x0, x1)
    for y0, y1 in zip(ys[:-1], ys[1:]):
        runs, start = [], None
        for x0, x1 in zip(xs[:-1], xs[1:]):
            if solid(0.5 * (x0 + x1), 0.5 * (y0 + y1)):
                start = x0 if start is None else start
                end = x1
            elif start is not None:
                runs.append((start, end))
                start = None
        if start is not None:
            runs.append((start, end))
        if rows and rows[-1][2] == tuple(runs) and abs(rows[-1][1] - y0) < 1e-12:
            rows[-1] = (rows[-1][0], y1, tuple(runs))
        else:
            rows.append((y0, y1, tuple(runs)))
    h = z_top - z_bottom
    return [Primitive("box", size=((x1 - x0) / 2, (y1 - y0) / 2, h / 2),
                      pos=((x0 + x1) / 2, (y0 + y1) / 2, z_bottom + h / 2))
            for y0, y1, runs in rows for x0, x1 in runs if x1 - x0 > 1e-9 and y1 - y0 > 1e-9]


def bounding_rect(polygon: np.ndarray) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) of a 2-D polygon (m)."""
    p = np.asarray(polygon, float)
    return (float(p[:, 0].min()), float(p[:, 1].min()), float(p[:, 0].max()), float(p[:, 1].max()))
