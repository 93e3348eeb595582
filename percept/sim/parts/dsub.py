"""D-sub plug pairs A1, A2, A3 of the EA-CTFVS seed (sec. 4: "three different shapes of
D-sub plugs", 0.6 mm tolerance).

The seed gives no drawings, so the three pairs use the standard D-sub shell sizes
E, A and B (DE-9, DA-15, DB-25 of MIL-DTL-24308; values rounded from common
datasheets): D-shaped trapezoid with 10-degree side slopes, long side 16.92 /
25.25 / 38.96 mm, D height 7.9 mm (the "~8 mm shell height"), flange 30.81 /
39.14 / 53.04 mm x 12.55 mm with mounting holes 24.99 / 33.32 / 47.04 mm apart,
pins on a 2.77 mm pitch in two rows 2.84 mm apart. The seed's 0.6 mm tolerance is
read as total clearance: the pocket is the plug outline offset by 0.3 mm per side.
Mating length 6 mm.

As in the seed (a male plug on the end-effector, a female plug on a 3D-printed base),
the **object** is the male plug: its D-shaped shell is the peg (collision: one
chamfered convex prism, 0.8 mm chamfer) on a flange and a back shell (hood) that
the gripper holds across its 14 mm thickness. The **receptacle** is the female
D-shaped pocket in the base (collision: one box stave per trapezoid edge plus a
floor). Pins and socket holes are visual only. The trapezoid mates one way, so
symmetry is 1. Frames: x along the long side, +y towards the wide side of the D.
"""
from __future__ import annotations

import numpy as np
import trimesh

from percept.sim.parts.base import (Mating, PartBody, PartError, PartPair, Primitive, VisualMesh, require_positive,
                                    translation)
from percept.sim.parts.common import hole_keypoints, pocket_receptacle, top_grasp
from percept.sim.parts.shapes import (
    boolean_difference,
    chamfered_prism_mesh,
    extrude,
    offset_convex_polygon,
    rounded_polygon,
)

SHELL_RGBA = (0.78, 0.79, 0.8, 1.0)
HOOD_RGBA = (0.16, 0.16, 0.18, 1.0)
INSULATOR_RGBA = (0.1, 0.1, 0.12, 1.0)
PIN_RGBA = (0.85, 0.7, 0.3, 1.0)
BASE_RGBA = (0.2, 0.45, 0.75, 1.0)

PIN_PITCH = 2.77e-3
ROW_SPACING = 2.84e-3
FLANGE_HEIGHT = 12.55e-3
FLANGE_THICKNESS = 1.0e-3
HOOD_THICKNESS = 14e-3
HOOD_HEIGHT = 30e-3
FLOOR_GAP = 1.0e-3  # the pocket is this much deeper than the shell: the flange is the stop


def d_outline(long_side: float, height: float, side_angle: float) -> np.ndarray:
    """(4, 2) CCW trapezoid: long side at +y, sides sloped ``side_angle`` from the y axis."""
    short = long_side - 2 * height * np.tan(side_angle)
    if short <= 0:
        raise PartError(f"D outline: side angle {side_angle} too steep for height {height}")
    return np.array([[-short / 2, -height / 2], [short / 2, -height / 2],
                     [long_side / 2, height / 2], [-long_side / 2, height / 2]])


def pin_positions(n_top: int) -> np.ndarray:
    """(2 n_top - 1, 2) pin centres: n_top pins in the wide row, one fewer below."""
    top = [((i - (n_top - 1) / 2) * PIN_PITCH, ROW_SPACING / 2) for i in range(n_top)]
    bottom = [((i - (n_top - 2) / 2) * PIN_PITCH, -ROW_SPACING / 2) for i in range(n_top - 1)]
    return np.array(top + bottom)


def _plug(outline, shell_len, flange_width, mount, pins, chamfer, mass) -> PartBody:
    corner_r = 1.0e-3
    outer = rounded_polygon(outline, corner_r)
    inner = outer.buffer(-0.4e-3)
    shell = extrude(outer.difference(inner), shell_len)
    recess = 3.0e-3  # insulator face this far back from the shell tip
    insulator = extrude(inner, shell_len - recess, z0=recess)
    pin_meshes = []
    for x, y in pins:
        pin = trimesh.creation.cylinder(radius=0.5e-3, height=recess - 1.0e-3, sections=12)
        pin.apply_translation([x, y, (recess + 1.0e-3) / 2])
        pin_meshes.append(pin)
    z_f = shell_len
    flange = trimesh.creation.box(extents=(flange_width, FLANGE_HEIGHT, FLANGE_THICKNESS))
    flange.apply_translation([0, 0, z_f + FLANGE_THICKNESS / 2])
    holes = []
    for sx in (-1, 1):
        h = trimesh.creation.cylinder(radius=1.6e-3, height=3 * FLANGE_THICKNESS, sections=16)
        h.apply_translation([sx * mount / 2, 0, z_f + FLANGE_THICKNESS / 2])
        holes.append(h)
    flange = boolean_difference(flange, holes)
    z_h = z_f + FLANGE_THICKNESS
    hood = trimesh.creation.box(extents=(flange_width - 2e-3, HOOD_THICKNESS, HOOD_HEIGHT))
    hood.apply_translation([0, 0, z_h + HOOD_HEIGHT / 2])
    visuals = [
        VisualMesh("hood", hood, HOOD_RGBA, "object"),  # first: sets the inertia
        VisualMesh("shell", shell, SHELL_RGBA, "object"),
        VisualMesh("insulator", insulator, INSULATOR_RGBA, "object"),
        VisualMesh("pins", trimesh.util.concatenate(pin_meshes), PIN_RGBA, "object_feature"),
        VisualMesh("flange", flange, SHELL_RGBA, "object"),
    ]
    collision = [
        Primitive("mesh", mesh=chamfered_prism_mesh(outline, 0.0, shell_len, chamfer)),
        Primitive("box", size=(flange_width / 2, FLANGE_HEIGHT / 2, FLANGE_THICKNESS / 2),
                  pos=(0, 0, z_f + FLANGE_THICKNESS / 2)),
        Primitive("box", size=(flange_width / 2 - 1e-3, HOOD_THICKNESS / 2, HOOD_HEIGHT / 2),
                  pos=(0, 0, z_h + HOOD_HEIGHT / 2)),
    ]
    return PartBody(visuals, collision, mass=mass)


def _dsub(name: str, shell: str, n_top: int, mount: float, *, shell_width: float, shell_height: float,
          flange_width: float, depth: float, clearance: float, chamfer: float, side_angle: float,
          mass: float) -> PartPair:
    require_positive(name, shell_width=shell_width, shell_height=shell_height, flange_width=flange_width,
                     depth=depth, clearance=clearance, chamfer=chamfer, side_angle=side_angle, mass=mass)
    if flange_width < shell_width + 4e-3:
        raise PartError(f"part {name!r}: flange_width {flange_width} must exceed shell_width + 4 mm")
    if 2 * chamfer >= 0.5 * shell_height:
        raise PartError(f"part {name!r}: chamfer {chamfer} too large for shell_height {shell_height}")
    if side_angle >= np.deg2rad(30):
        raise PartError(f"part {name!r}: side_angle {side_angle} rad is not a D shape (< 30 deg)")
    outline = d_outline(shell_width, shell_height, side_angle)
    shell_len = depth
    obj = _plug(outline, shell_len, flange_width, mount, pin_positions(n_top), chamfer, mass)

    pocket = offset_convex_polygon(outline, clearance)
    block_half = (flange_width / 2 + 5e-3, FLANGE_HEIGHT / 2 + 6e-3)
    base_height = depth + 9e-3
    visual_pocket = rounded_polygon(outline, 1.0e-3).buffer(clearance, quad_segs=8)
    sockets = []
    for x, y in pin_positions(n_top):
        s = trimesh.creation.cylinder(radius=0.6e-3, height=4e-3, sections=12)
        s.apply_translation([x, y, -depth - FLOOR_GAP])
        sockets.append(s)
    rim_outer = visual_pocket.buffer(0.6e-3, quad_segs=8)
    rim = extrude(rim_outer.difference(visual_pocket), depth, z0=-depth)
    receptacle = pocket_receptacle(
        pocket, depth + FLOOR_GAP, block_half, base_height, wall=5e-3, rgba=BASE_RGBA, visual_opening=rim_outer,
        extra_visuals=[VisualMesh("shell_rim", rim, SHELL_RGBA, "receptacle")],
    )
    # Socket holes in the pocket floor (visual): recut the base block.
    base = receptacle.visuals[0]
    base.mesh = boolean_difference(base.mesh, sockets)

    z_grasp = shell_len + FLANGE_THICKNESS + HOOD_HEIGHT / 2
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=clearance,
        insertion_depth=depth,
        symmetry=1,
        T_HO_seated=translation(0, 0, -depth),
        grasp=top_grasp(name, z_grasp, HOOD_THICKNESS, depth),
        keypoints_H=hole_keypoints(block_half, hole_bottom=np.array([0.0, 0.0, -depth])),
        keypoints_O={"tip_centre": np.zeros(3), "flange_centre": np.array([0.0, 0.0, shell_len]),
                     "top_centre": np.array([0.0, 0.0, shell_len + FLANGE_THICKNESS + HOOD_HEIGHT])},
        footprint=block_half,
        mating=Mating(peg=[outline], hole=[pocket]),
        params={"shell": shell, "pins": 2 * n_top - 1, "outline": outline, "pocket": pocket,
                "shell_width": shell_width, "shell_height": shell_height, "flange_width": flange_width,
                "depth": depth, "chamfer": chamfer, "side_angle": side_angle, "mount_spacing": mount},
        notes=f"D-sub {shell}-shell ({2 * n_top - 1} pins), male plug into female pocket",
    )


def dsub_a1(shell_width: float = 16.92e-3, shell_height: float = 7.9e-3, flange_width: float = 30.81e-3,
            depth: float = 6e-3, clearance: float = 0.3e-3, chamfer: float = 0.8e-3,
            side_angle: float = np.deg2rad(10.0), mass: float = 0.03) -> PartPair:
    """EA-CTFVS A1: DE-9 (shell E) male plug into its female pocket."""
    return _dsub("dsub_a1", "E", 5, 24.99e-3, shell_width=shell_width, shell_height=shell_height,
                 flange_width=flange_width, depth=depth, clearance=clearance, chamfer=chamfer,
                 side_angle=side_angle, mass=mass)


def dsub_a2(shell_width: float = 25.25e-3, shell_height: float = 7.9e-3, flange_width: float = 39.14e-3,
            depth: float = 6e-3, clearance: float = 0.3e-3, chamfer: float = 0.8e-3,
            side_angle: float = np.deg2rad(10.0), mass: float = 0.035) -> PartPair:
    """EA-CTFVS A2: DA-15 (shell A) male plug into its female pocket."""
    return _dsub("dsub_a2", "A", 8, 33.32e-3, shell_width=shell_width, shell_height=shell_height,
                 flange_width=flange_width, depth=depth, clearance=clearance, chamfer=chamfer,
                 side_angle=side_angle, mass=mass)


def dsub_a3(shell_width: float = 38.96e-3, shell_height: float = 7.9e-3, flange_width: float = 53.04e-3,
            depth: float = 6e-3, clearance: float = 0.3e-3, chamfer: float = 0.8e-3,
            side_angle: float = np.deg2rad(10.0), mass: float = 0.045) -> PartPair:
    """EA-CTFVS A3: DB-25 (shell B) male plug into its female pocket."""
    return _dsub("dsub_a3", "B", 13, 47.04e-3, shell_width=shell_width, shell_height=shell_height,
                 flange_width=flange_width, depth=depth, clearance=clearance, chamfer=chamfer,
                 side_angle=side_angle, mass=mass)
