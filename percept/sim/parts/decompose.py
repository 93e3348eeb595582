"""Convex approximation of arbitrary closed meshes, for parts loaded from files.

MuJoCo collides convex shapes only, so a non-convex part is cut into convex
prisms: the mesh is sliced into z bands (at the heights where its vertices lie, so
prismatic CAD parts are reproduced exactly), each band's cross-section is split
into convex polygons (ear-clipping triangulation merged greedily into convex
pieces, Hertel-Mehlhorn) and every piece is extruded over its band.

>>> import trimesh
>>> box = trimesh.creation.box(extents=(0.02, 0.02, 0.01))
>>> len(convex_pieces_2d(section(box, 0.0)))
1
"""
from __future__ import annotations

import numpy as np
import shapely
import shapely.affinity
import shapely.geometry as sg
import trimesh

from percept.sim.parts.base import PartError, Primitive
from percept.sim.parts.shapes import polygon_area, prism_mesh

SIMPLIFY_TOL = 2e-5  # m: drops near-collinear outline vertices before decomposition


def section(mesh: trimesh.Trimesh, z: float):
    """Cross-section of ``mesh`` at height ``z`` as a shapely (Multi)Polygon (empty if none)."""
    path = mesh.section(plane_origin=[0.0, 0.0, z], plane_normal=[0.0, 0.0, 1.0])
    if path is None:
        return sg.Polygon()
    T = np.eye(4)
    T[2, 3] = -z
    planar, _ = path.to_2D(to_2D=T)
    # even-odd fill of the closed loops (nested loops are holes); avoids trimesh's rtree need
    region = sg.Polygon()
    for loop in planar.discrete:
        if len(loop) >= 3:
            ring = sg.Polygon(loop).buffer(0)
            if ring.area > 0:
                region = region.symmetric_difference(ring)
    return region.buffer(0)


def polygons_of(shape) -> list[sg.Polygon]:
    """The polygons of a shapely Polygon / MultiPolygon / collection."""
    if shape.is_empty:
        return []
    if isinstance(shape, sg.Polygon):
        return [shape]
    return [g for g in getattr(shape, "geoms", []) if isinstance(g, sg.Polygon) and g.area > 0]


def _is_convex(pts: np.ndarray, tol: float = 1e-12) -> bool:
    e = np.roll(pts, -1, axis=0) - pts
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    return bool(np.all(cross >= -tol))


def _drop_collinear(pts: np.ndarray, tol: float = 1e-14) -> np.ndarray:
    e0 = pts - np.roll(pts, 1, axis=0)
    e1 = np.roll(pts, -1, axis=0) - pts
    cross = e0[:, 0] * e1[:, 1] - e0[:, 1] * e1[:, 0]
    keep = np.abs(cross) > tol
    return pts[keep] if keep.sum() >= 3 else pts


def _rectangles(poly: sg.Polygon, tol: float = 1e-7) -> list[np.ndarray] | None:
    """Rectangles tiling a rectilinear polygon (edges along two perpendicular directions),
    or None if it is not rectilinear. Slabs are cut through every vertex along the
    direction giving fewer pieces, then stacked slabs of equal extent are merged."""
    rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
    edges = np.concatenate([np.diff(r, axis=0) for r in rings])
    edges = edges[np.linalg.norm(edges, axis=1) > tol]
    longest = edges[np.argmax(np.linalg.norm(edges, axis=1))]
    theta = float(np.arctan2(longest[1], longest[0]))
    c, s = np.cos(-theta), np.sin(-theta)
    e = edges @ np.array([[c, s], [-s, c]])
    if not np.all(np.minimum(np.abs(e[:, 0]), np.abs(e[:, 1])) <= tol * 10):
        return None
    local = shapely.set_precision(shapely.affinity.rotate(poly, -theta, origin=(0, 0), use_radians=True), tol)
    if local.is_empty or local.area <= 0:
        return None
    best = None
    for axis in (0, 1):
        coords = np.concatenate([np.asarray(local.exterior.coords)] +
                                [np.asarray(r.coords) for r in local.interiors])
        cuts = np.unique(np.round(coords[:, axis] / tol) * tol)
        minx, miny, maxx, maxy = local.bounds
        rects = []  # (lo_other, hi_other, lo_axis, hi_axis)
        for a, b in zip(cuts[:-1], cuts[1:]):
            slab = sg.box(a, miny - 1, b, maxy + 1) if axis == 0 else sg.box(minx - 1, a, maxx + 1, b)
            for g in polygons_of(local.intersection(slab)):
                gx0, gy0, gx1, gy1 = g.bounds
                if g.area < 1e-12:
                    continue
                if abs(g.area - (gx1 - gx0) * (gy1 - gy0)) > 1e-6 * g.area:
                    return None  # not rectilinear after all
                lo, hi = (gy0, gy1) if axis == 0 else (gx0, gx1)
                rects.append([lo, hi, a, b])
        merged = []
        for r in sorted(rects, key=lambda r: (r[0], r[1], r[2])):
            if merged and abs(merged[-1][0] - r[0]) < tol and abs(merged[-1][1] - r[1]) < tol \
                    and abs(merged[-1][3] - r[2]) < tol:
                merged[-1][3] = r[3]
            else:
                merged.append(list(r))
        if best is None or len(merged) < len(best[1]):
            best = (axis, merged)
    axis, merged = best
    out = []
    for lo, hi, a, b in merged:
        x0, x1, y0, y1 = (a, b, lo, hi) if axis == 0 else (lo, hi, a, b)
        rect = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        out.append(rect @ np.array([[np.cos(theta), np.sin(theta)], [-np.sin(theta), np.cos(theta)]]))
    return out


def convex_pieces_2d(shape, simplify: float = SIMPLIFY_TOL) -> list[np.ndarray]:
    """Split a shapely (Multi)Polygon, holes allowed, into convex CCW (N, 2) polygons
    (rectangles for rectilinear outlines, else merged ear-clipping triangles)."""
    out = []
    for poly in polygons_of(shape):
        poly = shapely.geometry.polygon.orient(poly.simplify(simplify, preserve_topology=True), 1.0)
        if poly.is_empty or poly.area <= 0:
            continue
        if not poly.interiors and poly.area >= poly.convex_hull.area * (1 - 1e-9):
            out.append(_drop_collinear(np.asarray(poly.exterior.coords)[:-1]))
            continue
        rects = _rectangles(poly)
        if rects is not None:
            out += rects
            continue
        verts, faces = trimesh.creation.triangulate_polygon(poly, engine="earcut")
        verts = np.asarray(verts, float)
        # merge duplicate vertices (earcut repeats ring start points)
        _, index, inverse = np.unique(np.round(verts / 1e-9).astype(np.int64), axis=0,
                                      return_index=True, return_inverse=True)
        verts, faces = verts[index], inverse.reshape(-1)[np.asarray(faces)]
        pieces = []
        for f in faces:
            if len(set(f.tolist())) < 3:
                continue
            f = list(f) if polygon_area(verts[f]) > 0 else list(f[::-1])
            pieces.append(f)
        out += [_drop_collinear(verts[p]) for p in _merge_convex(verts, pieces)]
    return [p for p in out if polygon_area(p) > 1e-12]


def _merge_convex(verts: np.ndarray, pieces: list[list[int]]) -> list[list[int]]:
    """Greedy Hertel-Mehlhorn: merge pieces across shared edges while the union stays convex."""
    alive = {i: p for i, p in enumerate(pieces)}
    merged = True
    while merged:
        merged = False
        edges = {}
        for pid, p in alive.items():
            for k in range(len(p)):
                edges[(p[k], p[(k + 1) % len(p)])] = pid
        for (a, b), pid in edges.items():
            other = edges.get((b, a))
            if other is None or other == pid or pid not in alive or other not in alive:
                continue
            A, B = alive[pid], alive[other]
            ia, ib = A.index(b), B.index(a)
            A_rot = A[ia:] + A[:ia]  # starts at b, ends at a
            B_rot = B[ib:] + B[:ib]  # starts at a, ends at b
            cand = A_rot + B_rot[1:-1]
            if len(set(cand)) == len(cand) and _is_convex(verts[cand]):
                alive[pid] = cand
                del alive[other]
                merged = True
                break
    return list(alive.values())


def band_levels(mesh: trimesh.Trimesh, max_bands: int = 12, min_band: float = 2e-4) -> np.ndarray:
    """z levels bounding the slicing bands: the distinct vertex heights of a prismatic part
    (exact: heights closer than ``min_band`` to the previous level merge into it), or
    ``max_bands`` even bands when the part is curved along z."""
    z0, z1 = (float(z) for z in mesh.bounds[:, 2])
    keep = [z0]
    for z in np.unique(mesh.vertices[:, 2]):
        if z - keep[-1] >= min_band and z1 - z >= min_band:
            keep.append(float(z))
    keep.append(z1)
    if len(keep) - 1 > max_bands:
        return np.linspace(z0, z1, max_bands + 1)
    return np.asarray(keep)


def band_sections(mesh: trimesh.Trimesh, levels: np.ndarray) -> list:
    """Cross-section of ``mesh`` in the middle of each band between consecutive ``levels``
    (what :func:`sliced_convex_primitives` extrudes over the band)."""
    return [section(mesh, 0.5 * (a + b)) for a, b in zip(levels[:-1], levels[1:])]


def _chamfer_contact(tip, material, chamfer: float, tol: float) -> float | None:
    """Height above the tip (m) at which a band whose lowest ``chamfer`` is bevelled at 45
    degrees (section ``tip`` inset by ``chamfer - h`` at height h) first overlaps ``material``;
    None if its full section does not."""
    def overlaps(inset: float) -> bool:
        a = tip.buffer(-inset - tol, join_style="mitre") if inset + tol > 0 else tip
        return not a.is_empty and a.intersects(material) and a.intersection(material).area > tol * tol

    if not overlaps(0.0):
        return None
    if overlaps(chamfer):
        return 0.0
    lo, hi = 0.0, chamfer  # overlaps(lo), not overlaps(hi): the material pokes in between lo and hi
    for _ in range(16):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if overlaps(mid) else (lo, mid)
    return chamfer - lo


def first_contact(obj_levels: np.ndarray, obj_sections: list, rec_levels: np.ndarray,
                  rec_sections: list, tol: float = 1e-5, chamfer: float = 0.0) -> tuple[float, int, int]:
    """How far an object sinks straight down into a receptacle before it meets material:
    (depth m, object band, receptacle band), or ``(inf, -1, -1)`` when it never does.

    obj_levels / obj_sections: the object's bands, heights above its tip (tip at 0), with
    their cross-sections. rec_levels / rec_sections: the receptacle's bands (z <= 0, its
    top face at 0) with the material's cross-sections; both in the same xy frame, as mated.
    The object's band i first overlaps receptacle band j when its bottom passes the band's
    top, at depth ``-rec_levels[j + 1] + obj_levels[i]``; the result is the smallest such
    depth over the pairs whose sections overlap (by more than ``tol``). ``inf``: the opening
    goes through and nothing on the object is too wide for it. ``chamfer``: the lowest band's
    45-degree lead-in (as :func:`sliced_convex_primitives` makes it), which lets the tip sink
    further where material pokes less than the chamfer into its section (a tapered wall).

    >>> import shapely.geometry as sg
    >>> peg, floor = sg.box(-1, -1, 1, 1), sg.box(-3, -3, 3, 3)
    >>> wall = floor.difference(sg.box(-1.2, -1.2, 1.2, 1.2))  # a 0.2 clearance around the peg
    >>> first_contact([0, 5], [peg], [-8, -6, 0], [floor, wall])  # the tip on the floor, 6 deep
    (6.0, 0, 0)
    >>> first_contact([0, 5], [peg], [-6, 0], [wall])  # a through-hole
    (inf, -1, -1)
    >>> narrow = floor.difference(sg.box(-0.9, -0.9, 0.9, 0.9))  # pokes 0.1 into the peg
    >>> d, i, j = first_contact([0, 5], [peg], [-8, -6, 0], [narrow, wall], chamfer=0.5)
    >>> round(d, 3), i, j  # the 45-degree tip goes 0.4 into the narrowing before it touches
    (6.4, 0, 0)
    """
    pairs = sorted((-float(rec_levels[j + 1]) + float(obj_levels[i]), i, j)
                   for i in range(len(obj_sections)) for j in range(len(rec_sections)))
    shrunk = [s.buffer(-tol) if not s.is_empty else s for s in obj_sections]
    best = (float("inf"), -1, -1)
    for depth, i, j in pairs:
        if depth >= best[0]:
            break
        a, b = shrunk[i], rec_sections[j]
        if a.is_empty or b.is_empty or not a.intersects(b):
            continue
        if i == 0 and chamfer > 0:
            h = _chamfer_contact(obj_sections[0], b, chamfer, tol)
            if h is not None and depth + h < best[0]:
                best = (depth + h, i, j)
        elif a.intersection(b).area > tol * tol:
            best = (depth, i, j)
    return best


def prism_primitive(polygon: np.ndarray, z0: float, z1: float) -> Primitive:
    """A convex prism as a collision primitive: a box when the polygon is a rectangle
    (box-box contacts give several contact points, e.g. against the finger pads), a
    cylinder when it is a polygonised circle, else a convex mesh."""
    p = np.asarray(polygon, float)
    if len(p) == 4:
        e = np.roll(p, -1, axis=0) - p
        lengths = np.linalg.norm(e, axis=1)
        dots = np.abs(np.sum(e * np.roll(e, -1, axis=0), axis=1)) / (lengths * np.roll(lengths, -1))
        if np.all(dots < 1e-6):
            yaw = float(np.arctan2(e[0, 1], e[0, 0]))
            c = p.mean(axis=0)
            return Primitive("box", size=(lengths[0] / 2, lengths[1] / 2, (z1 - z0) / 2),
                             pos=(float(c[0]), float(c[1]), 0.5 * (z0 + z1)),
                             quat=(float(np.cos(yaw / 2)), 0.0, 0.0, float(np.sin(yaw / 2))))
    if len(p) >= 16:  # a polygonised circle: a cylinder collides better than a many-sided prism
        c = p.mean(axis=0)
        r = np.linalg.norm(p - c, axis=1)
        if r.std() < 0.005 * r.mean():
            return Primitive("cylinder", size=(float(r.mean()), (z1 - z0) / 2),
                             pos=(float(c[0]), float(c[1]), 0.5 * (z0 + z1)))
    return Primitive("mesh", mesh=prism_mesh(p, z0, z1))


def sliced_convex_primitives(mesh: trimesh.Trimesh, levels: np.ndarray, chamfer: float = 0.0) -> list[Primitive]:
    """Convex prisms approximating ``mesh`` band by band (bands between ``levels``),
    as collision primitives (see :func:`prism_primitive`).

    chamfer > 0 adds a 45-degree lead-in at the lowest level: the first ``chamfer``
    of height uses the outline inset by ``chamfer`` at its bottom face.
    """
    levels = np.asarray(levels, float)
    if chamfer > 0:
        z_c = levels[0] + chamfer
        if z_c >= levels[-1]:
            raise PartError(f"chamfer {chamfer} is taller than the part")
        levels = np.unique(np.concatenate([levels[levels > z_c + 1e-5], [levels[0], z_c]]))
    out = []
    for i, (za, zb) in enumerate(zip(levels[:-1], levels[1:])):
        shape = section(mesh, 0.5 * (za + zb))
        pieces = convex_pieces_2d(shape)
        if i == 0 and chamfer > 0:
            inner = shape.buffer(-chamfer, join_style="mitre")
            for p in pieces:
                bottom = sg.Polygon(p).intersection(inner)
                if bottom.is_empty or bottom.area <= 0:  # piece thinner than the chamfer: a ridge
                    bottom_pts = np.asarray(sg.Polygon(p).centroid.coords)
                else:
                    bottom_pts = np.asarray(bottom.convex_hull.exterior.coords)[:-1]
                pts = np.concatenate([np.c_[bottom_pts, np.full(len(bottom_pts), za)],
                                      np.c_[p, np.full(len(p), zb)]])
                hull = trimesh.convex.convex_hull(pts)
                if len(hull.faces) >= 4 and hull.volume > 1e-12:
                    out.append(Primitive("mesh", mesh=hull))
        else:
            out += [prism_primitive(p, za, zb) for p in pieces]
    return out


def convex_with_chamfer(mesh: trimesh.Trimesh, chamfer: float) -> trimesh.Trimesh:
    """Convex hull of ``mesh`` with its lowest ``chamfer`` of height bevelled by 45 degrees."""
    hull = mesh.convex_hull
    if chamfer <= 0:
        return hull
    z0 = hull.bounds[0, 2]
    ring = polygons_of(section(hull, z0 + chamfer))
    if not ring:
        raise PartError(f"chamfer {chamfer} is taller than the part")
    outline = np.asarray(ring[0].exterior.coords)[:-1]
    inset = ring[0].buffer(-chamfer, join_style="mitre")
    bottom = (np.asarray(inset.convex_hull.exterior.coords)[:-1] if inset.area > 0
              else np.asarray(ring[0].centroid.coords))
    above = hull.vertices[hull.vertices[:, 2] >= z0 + chamfer]
    pts = np.concatenate([above, np.c_[outline, np.full(len(outline), z0 + chamfer)],
                          np.c_[bottom, np.full(len(bottom), z0)]])
    return trimesh.convex.convex_hull(pts)
