"""Peg-in-hole pairs of the DLR visual-tactile particle-filter seed (sec. 6).

Seed dimensions: chamfered pegs (2 mm edge), chamferless holes 60 mm deep;
round peg 78.9 mm in a 79.1 mm hole (0.1 mm radial clearance), square peg
79.8 mm in an 80 mm hole, and the round peg in the square hole. Kept at full
scale; the peg mass (0.3 kg) is that of a hollow/plastic peg so the gripper
holds it by friction.
"""
from __future__ import annotations

import numpy as np

from percept.sim.parts.base import (
    Grasp,
    Mating,
    PartBody,
    PartError,
    PartPair,
    Primitive,
    VisualMesh,
    require_positive,
    top_corners,
    translation,
)
from percept.sim.parts.mating import circle
from percept.sim.parts.shapes import (
    block_fill,
    block_with_opening,
    frustum_mesh,
    polygon_wall_staves,
    prism_mesh,
    revolve_profile,
    round_hole_staves,
)

PEG_RGBA = (0.75, 0.76, 0.78, 1.0)
BLOCK_RGBA = (0.35, 0.45, 0.6, 1.0)


TIP_PAD = 0.2e-3  # thickness of the box inside the peg's tip face


def _tip_pad(half: float) -> Primitive:
    """A thin box inside the peg's flat tip face (it adds no volume): box-on-floor contacts
    spread the seating load over four points, where the tip mesh alone gives one (and
    0.03 mm of penetration at 40 N)."""
    return Primitive("box", size=(half, half, TIP_PAD / 2), pos=(0, 0, TIP_PAD / 2))


def _round_peg_body(radius: float, length: float, chamfer: float, mass: float) -> PartBody:
    profile = np.array(
        [[0, 0], [radius - chamfer, 0], [radius, chamfer], [radius, length], [0, length]]
    )
    visual = revolve_profile(profile, sections=96)
    collision = [
        Primitive("mesh", mesh=frustum_mesh(radius - chamfer, radius, chamfer)),
        _tip_pad((radius - chamfer) / np.sqrt(2)),
        Primitive("cylinder", size=(radius, (length - chamfer) / 2), pos=(0, 0, (length + chamfer) / 2)),
    ]
    return PartBody([VisualMesh("peg", visual, PEG_RGBA, "object")], collision, mass=mass)


def _square_peg_body(side: float, length: float, chamfer: float, mass: float) -> PartBody:
    h = side / 2
    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    tip = prism_mesh(sq * (h - chamfer), 0.0, 1e-6)
    top = prism_mesh(sq * h, chamfer, length)
    visual = trimesh_union([tip, top])
    collision = [
        Primitive("mesh", mesh=trimesh_hull([tip, prism_mesh(sq * h, chamfer, chamfer + 1e-6)])),
        _tip_pad(h - chamfer),
        Primitive("box", size=(h, h, (length - chamfer) / 2), pos=(0, 0, (length + chamfer) / 2)),
    ]
    return PartBody([VisualMesh("peg", visual, PEG_RGBA, "object")], collision, mass=mass)


def trimesh_hull(meshes):
    import trimesh

    return trimesh.convex.convex_hull(np.concatenate([m.vertices for m in meshes]))


def trimesh_union(meshes):
    """Convex hull of pieces that together form a convex solid (pegs)."""
    return trimesh_hull(meshes)


def _hole_receptacle(shape: str, half: float, depth: float, wall: float, n_staves: int) -> tuple[PartBody, float]:
    """Block with a round (``half`` = radius) or square (``half`` = half side) hole."""
    import trimesh

    outer = half + wall
    base = 0.01
    if shape == "round":
        staves = round_hole_staves(half, depth, wall, n=n_staves)
        cutter = trimesh.creation.cylinder(radius=half, height=2 * depth, sections=96)
    else:
        poly = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
        staves = polygon_wall_staves(poly, depth, wall)
        cutter = trimesh.creation.box(extents=(2 * half, 2 * half, 2 * depth))
    floor = Primitive("box", size=(outer, outer, base / 2), pos=(0, 0, -depth - base / 2))
    # The solid block around the staves: bands beside the hole's bounding square, and for a
    # round hole four corner boxes from r / sqrt(2) (they touch the circle only at 45 deg),
    # where 15 mm staves would leave the square's corners open.
    solid = block_fill((outer, outer), [(-half, -half, half, half)], 0.0, -depth)
    if shape == "round":
        a = half / np.sqrt(2)
        solid += [Primitive("box", size=((outer - a) / 2, (outer - a) / 2, depth / 2),
                            pos=(sx * (outer + a) / 2, sy * (outer + a) / 2, -depth / 2))
                  for sx in (-1, 1) for sy in (-1, 1)]
    visual = block_with_opening(outer, outer, depth + base, cutter)
    body = PartBody([VisualMesh("block", visual, BLOCK_RGBA, "receptacle")], [*staves, *solid, floor])
    return body, outer


def _outline(shape: str, half: float) -> np.ndarray:
    """Rigid 2-D outline of a round (``half`` = radius) or square (half side) section."""
    if shape == "round":
        return circle(half)
    return np.array([[-half, -half], [half, -half], [half, half], [-half, half]])


def _make_pair(
    name: str,
    peg: PartBody,
    hole_shape: str,
    hole_half: float,
    peg_half: float,
    length: float,
    depth: float,
    wall: float,
    n_staves: int,
    symmetry: int,
    params: dict,
    peg_shape: str,
) -> PartPair:
    receptacle, outer = _hole_receptacle(hole_shape, hole_half, depth, wall, n_staves)
    T_OG = translation(0, 0, length - 0.02)
    return PartPair(
        name=name,
        obj=peg,
        receptacle=receptacle,
        clearance=hole_half - peg_half,
        insertion_depth=depth,
        symmetry=symmetry,
        T_HO_seated=translation(0, 0, -depth),
        grasp=Grasp(T_OG=T_OG, width=2 * peg_half),
        keypoints_H={
            "hole_centre": np.zeros(3),
            "hole_axis": np.array([0, 0, 0.01]),
            "hole_bottom": np.array([0, 0, -depth]),
            **top_corners(outer, outer),
            # EA-CTFVS Algorithm 1 keypoints: centre, then +x, +y, -x at the block's edge
            "kp0": np.zeros(3),
            "kp1": np.array([outer, 0.0, 0.0]),
            "kp2": np.array([0.0, outer, 0.0]),
            "kp3": np.array([-outer, 0.0, 0.0]),
        },
        keypoints_O={"tip_centre": np.zeros(3), "top_centre": np.array([0, 0, length])},
        footprint=(outer, outer),
        mating=Mating(peg=[_outline(peg_shape, peg_half)], hole=[_outline(hole_shape, hole_half)]),
        params=params,
    )


def _dlr_pair(name: str, peg: tuple[str, str, float], hole: tuple[str, str, float], length: float, depth: float,
              chamfer: float, wall: float, mass: float, n_staves: int, symmetry: int) -> PartPair:
    """Validate and build one DLR pair. peg / hole: (shape "round"|"square", dimension
    name for error messages, diameter or side in m)."""
    (peg_shape, peg_key, peg_size), (hole_shape, hole_key, hole_size) = peg, hole
    require_positive(name, **{peg_key: peg_size, hole_key: hole_size}, length=length, depth=depth,
                     chamfer=chamfer, wall=wall, mass=mass)
    if peg_size >= hole_size:
        raise PartError(f"part {name!r}: peg size {peg_size} must be smaller than hole size {hole_size}")
    if length <= depth:
        raise PartError(f"part {name!r}: peg length {length} must exceed hole depth {depth} to be grasped")
    if 2 * chamfer >= peg_size:
        raise PartError(f"part {name!r}: chamfer {chamfer} too large for peg {peg_size}")
    body = (_round_peg_body(peg_size / 2, length, chamfer, mass) if peg_shape == "round"
            else _square_peg_body(peg_size, length, chamfer, mass))
    params = {"peg": peg_size, "hole": hole_size, "length": length, "depth": depth, "chamfer": chamfer}
    return _make_pair(name, body, hole_shape, hole_size / 2, peg_size / 2, length, depth, wall,
                      n_staves, symmetry, params, peg_shape)


def round_peg_round_hole(peg_diameter: float = 0.0789, hole_diameter: float = 0.0791, length: float = 0.1,
                         depth: float = 0.06, chamfer: float = 0.002, wall: float = 0.015, mass: float = 0.3,
                         n_staves: int = 16) -> PartPair:
    """DLR round peg (78.9 mm) in round hole (79.1 mm), 60 mm deep."""
    return _dlr_pair("round_peg_round_hole", ("round", "peg_diameter", peg_diameter),
                     ("round", "hole_diameter", hole_diameter), length, depth, chamfer, wall, mass, n_staves, 0)


def square_peg_square_hole(peg_side: float = 0.0798, hole_side: float = 0.080, length: float = 0.1,
                           depth: float = 0.06, chamfer: float = 0.002, wall: float = 0.015,
                           mass: float = 0.3) -> PartPair:
    """DLR square peg (79.8 mm) in square hole (80 mm), 60 mm deep."""
    return _dlr_pair("square_peg_square_hole", ("square", "peg_side", peg_side),
                     ("square", "hole_side", hole_side), length, depth, chamfer, wall, mass, 4, 4)


def round_peg_square_hole(peg_diameter: float = 0.0789, hole_side: float = 0.080, length: float = 0.1,
                          depth: float = 0.06, chamfer: float = 0.002, wall: float = 0.015,
                          mass: float = 0.3) -> PartPair:
    """DLR round peg (78.9 mm) in the square hole (80 mm)."""
    return _dlr_pair("round_peg_square_hole", ("round", "peg_diameter", peg_diameter),
                     ("square", "hole_side", hole_side), length, depth, chamfer, wall, mass, 4, 0)
