"""Rigid in-plane fit of a part in its receptacle, from the 2-D outlines of :class:`Mating`.

All lengths in metres, angles in radians, in frame H's xy plane. The moving outlines
(the object's) are rotated by ``yaw`` about H's z axis through O's seated origin and
shifted by ``(dx, dy)``: the object's in-plane error against its seated pose.

:func:`overlap_depth` is how far rigid outlines would have to interpenetrate to be
there (0 when the peg fits); :func:`rigid_limits` bisects it for the largest lateral
offset (worst direction) and yaw the clearance allows.

>>> import numpy as np
>>> from percept.sim.parts.base import Mating
>>> sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
>>> m = Mating(peg=[sq * 0.010], hole=[sq * 0.0101])
>>> round(overlap_depth(m, 0.0, 0.0, 0.0) * 1e3, 3), round(overlap_depth(m, 0.0003, 0.0, 0.0) * 1e3, 3)
(0.0, 0.2)

A 20 mm square in a 20.2 mm one moves 0.1 mm sideways; turned by yaw its half-width
grows to 10 mm * (cos + sin), which reaches 10.1 mm at asin(1.01 / sqrt 2) - 45 deg = 0.576 deg:

>>> lat, yaw = rigid_limits(m, symmetry=4)
>>> round(lat * 1e3, 3), round(float(np.rad2deg(yaw)), 2)
(0.1, 0.58)
"""
from __future__ import annotations

import numpy as np
import shapely
import shapely.geometry as sg
from shapely.ops import unary_union

from percept.sim.parts.base import Mating

#: Vertices of the polygons that stand for round outlines (sagitta 0.003 mm at r = 40 mm).
CIRCLE_VERTICES = 256


def circle(radius: float, centre: tuple[float, float] = (0.0, 0.0), n: int = CIRCLE_VERTICES) -> np.ndarray:
    """(n, 2) CCW polygon with its vertices on a circle of ``radius`` (m)."""
    a = 2 * np.pi * np.arange(n) / n
    return np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)], axis=1)


def _moved(polys: list[np.ndarray], dx: float, dy: float, yaw: float) -> list[np.ndarray]:
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.array([[c, -s], [s, c]])
    return [p @ R.T + (dx, dy) for p in polys]


def overlap_depth(m: Mating, dx: float, dy: float, yaw: float) -> float:
    """Deepest rigid interpenetration (m) of peg and hole outlines at in-plane error
    (dx, dy m, yaw rad): the largest distance of a peg vertex outside the openings or of
    an opening vertex inside the pegs (reflex corners of grooves poke into keys)."""
    if m.moving == "peg":
        pegs, holes = _moved(m.peg, dx, dy, yaw), m.hole
    else:
        pegs, holes = m.peg, _moved(m.hole, dx, dy, yaw)
    hole_shape = unary_union([sg.Polygon(h) for h in holes])
    peg_shape = unary_union([sg.Polygon(p) for p in pegs])
    pv, hv = np.concatenate(pegs), np.concatenate(holes)
    depth = 0.0
    out = ~shapely.contains_xy(hole_shape, pv[:, 0], pv[:, 1])
    if out.any():
        depth = float(shapely.distance(hole_shape, shapely.points(pv[out])).max())
    inside = shapely.contains_xy(peg_shape, hv[:, 0], hv[:, 1])
    if inside.any():
        depth = max(depth, float(shapely.distance(peg_shape.boundary, shapely.points(hv[inside])).max()))
    return depth


def _bisect(fits, hi: float, iters: int = 24) -> float:
    """Largest x in [0, hi] with fits(x) (assumed monotone), by bisection."""
    if fits(hi):
        return hi
    lo = 0.0
    for _ in range(iters):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def rigid_limits(m: Mating, symmetry: int, tol: float = 0.0, directions: int = 24) -> tuple[float, float]:
    """(lateral m, yaw rad): the largest offset in the worst of ``directions`` in-plane
    directions (at zero yaw) and the largest yaw (at zero offset) at which the outlines
    overlap by at most ``tol``. Round pairs (symmetry 0) get yaw pi."""
    span = max(float(np.ptp(np.concatenate(m.hole), axis=0).max()), 1e-3)
    lateral = min(
        _bisect(lambda r, a=a: overlap_depth(m, r * np.cos(a), r * np.sin(a), 0.0) <= tol, 0.2 * span)
        for a in np.linspace(0, 2 * np.pi, directions, endpoint=False))
    if symmetry == 0:
        return lateral, float(np.pi)
    yaw_max = np.pi / max(symmetry, 1)
    yaw = min(_bisect(lambda y, s=s: overlap_depth(m, 0.0, 0.0, s * y) <= tol, yaw_max) for s in (1.0, -1.0))
    return lateral, yaw
