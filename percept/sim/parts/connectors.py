"""Connector pairs of the Insert-One seed (Fig. 5): AMP 15-pin plug into its header,
NEMA 1-15P power plug into a 1-15R receptacle.

``amp15``: the seed names an "AMP Connector PLUG (15-pin)" and its HEADER without
drawings; modelled on a 15-circuit (3 x 5) AMP/TE Mate-N-Lok style housing with
pins on a 6.35 mm grid: plug nose 33.0 x 20.3 mm with two 3 mm polarising corner
chamfers on its +y side (so it mates one way, symmetry 1), 10 mm mating depth,
a 36.0 x 23.3 mm rear shell that the gripper holds and that lands on the header's
shroud (the stop), 0.25 mm clearance per side, 1 mm entry chamfer on the nose.
Collision: the nose is one chamfered convex prism, the header pocket one box stave
per outline edge; the 15 pins (header) and contact cavities (plug) are visual only.

``nema_1_15``: NEMA 1-15P: two flat blades 1.5 mm thick, 15.9 mm long, 12.7 mm
apart; the hot blade is 6.35 mm wide and the (polarising) neutral blade 7.94 mm,
so the plug mates one way (symmetry 1). Slots are 0.3 mm larger per side; blade
tips have a 0.5 mm chamfer. Collision: each blade is a chamfered convex box, each
slot a ring of four staves; the plug face landing on the receptacle face is the stop.
"""
from __future__ import annotations

import numpy as np
import trimesh

from percept.sim.parts.base import Mating, PartBody, PartError, PartPair, Primitive, VisualMesh, require_positive, translation
from percept.sim.parts.common import hole_keypoints, pocket_receptacle, top_grasp
from percept.sim.parts.shapes import (
    boolean_difference,
    chamfered_prism_mesh,
    extrude,
    offset_convex_polygon,
    polygon_wall_staves,
    block_fill,
    bounding_rect,
    rounded_polygon,
)

HOUSING_RGBA = (0.93, 0.92, 0.86, 1.0)  # natural nylon
HEADER_RGBA = (0.9, 0.88, 0.8, 1.0)
PIN_RGBA = (0.85, 0.72, 0.35, 1.0)
PLUG_RGBA = (0.12, 0.12, 0.13, 1.0)
BLADE_RGBA = (0.8, 0.65, 0.4, 1.0)
OUTLET_RGBA = (0.94, 0.93, 0.88, 1.0)
FLOOR_GAP = 1.0e-3  # pockets/slots are this much deeper than the mating length


def polarised_outline(width: float, height: float, corner: float) -> np.ndarray:
    """(6, 2) CCW rectangle ``width`` x ``height`` with its two +y corners cut by ``corner``."""
    hx, hy = width / 2, height / 2
    return np.array([[-hx, -hy], [hx, -hy], [hx, hy - corner], [hx - corner, hy],
                     [-hx + corner, hy], [-hx, hy - corner]])


def amp15(
    width: float = 33.0e-3,
    height: float = 20.3e-3,
    corner: float = 3.0e-3,
    depth: float = 10.0e-3,
    clearance: float = 0.25e-3,
    chamfer: float = 1.0e-3,
    pitch: float = 6.35e-3,
    mass: float = 0.03,
) -> PartPair:
    """AMP 15-pin (3 x 5) plug into its shrouded header."""
    name = "amp15"
    require_positive(name, width=width, height=height, corner=corner, depth=depth, clearance=clearance,
                     chamfer=chamfer, pitch=pitch, mass=mass)
    if 4 * pitch + 2.4e-3 > width or 2 * pitch + 2.4e-3 > height:
        raise PartError(f"part {name!r}: a 3 x 5 pin grid of pitch {pitch} does not fit {width} x {height}")
    if corner >= height / 2 or 2 * chamfer >= 0.5 * height:
        raise PartError(f"part {name!r}: corner {corner} or chamfer {chamfer} too large")
    outline = polarised_outline(width, height, corner)
    pins = np.array([(i * pitch, j * pitch) for j in (-1, 0, 1) for i in (-2, -1, 0, 1, 2)])
    rear_h, rear_grow = 26.0e-3, 1.5e-3
    rw, rh = width / 2 + rear_grow, height / 2 + rear_grow

    # plug (object): nose with contact cavities, rear shell
    nose = extrude(rounded_polygon(outline, 0.5e-3), depth + 0.5e-3)
    cavities = []
    for x, y in pins:
        c = trimesh.creation.cylinder(radius=1.6e-3, height=2 * 9.0e-3, sections=16)
        c.apply_translation([x, y, 0.0])
        cavities.append(c)
    nose = boolean_difference(nose, cavities)
    rear = trimesh.creation.box(extents=(2 * rw, 2 * rh, rear_h))
    rear.apply_translation([0, 0, depth + rear_h / 2])
    latch = trimesh.creation.box(extents=(6e-3, 1.5e-3, 8e-3))
    latch.apply_translation([0, rh + 0.75e-3, depth + 6e-3])
    obj = PartBody(
        [VisualMesh("rear", rear, HOUSING_RGBA, "object"),
         VisualMesh("nose", nose, HOUSING_RGBA, "object"),
         VisualMesh("latch", latch, HOUSING_RGBA, "object")],
        [Primitive("mesh", mesh=chamfered_prism_mesh(outline, 0.0, depth + 0.5e-3, chamfer)),
         Primitive("box", size=(rw, rh, rear_h / 2), pos=(0, 0, depth + rear_h / 2))],
        mass=mass,
    )

    # header (receptacle): shrouded pocket with 15 pins standing in it
    pocket = offset_convex_polygon(outline, clearance)
    block_half = (rw + 2.5e-3, rh + 2.5e-3)
    pocket_depth = depth + FLOOR_GAP
    pin_meshes = []
    for x, y in pins:
        p = trimesh.creation.cylinder(radius=1.05e-3, height=8.0e-3, sections=12)
        p.apply_translation([x, y, -pocket_depth + 4.0e-3])
        pin_meshes.append(p)
    receptacle = pocket_receptacle(
        pocket, pocket_depth, block_half, pocket_depth + 5e-3, wall=4e-3, rgba=HEADER_RGBA,
        visual_opening=rounded_polygon(outline, 0.5e-3).buffer(clearance, quad_segs=8),
        extra_visuals=[VisualMesh("pins", trimesh.util.concatenate(pin_meshes), PIN_RGBA, "receptacle_feature")],
    )
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=clearance,
        insertion_depth=depth,
        symmetry=1,
        T_HO_seated=translation(0, 0, -depth),
        grasp=top_grasp(name, depth + 16.0e-3, 2 * rh, depth),
        keypoints_H=hole_keypoints(block_half, hole_bottom=np.array([0.0, 0.0, -pocket_depth])),
        keypoints_O={"tip_centre": np.zeros(3), "top_centre": np.array([0.0, 0.0, depth + rear_h])},
        footprint=block_half,
        mating=Mating(peg=[outline], hole=[pocket]),
        params={"outline": outline, "pocket": pocket, "pins": pins, "depth": depth, "chamfer": chamfer},
        notes="AMP 15-pin plug into its header (Insert-One)",
    )


def _blade_outlines(width_hot: float, width_neutral: float, thickness: float, spacing: float):
    """Blade rectangles (CCW): hot at +x, neutral at -x; blade planes are y-z."""
    out = []
    for cx, w in ((spacing / 2, width_hot), (-spacing / 2, width_neutral)):
        hx, hy = thickness / 2, w / 2
        out.append(np.array([[cx - hx, -hy], [cx + hx, -hy], [cx + hx, hy], [cx - hx, hy]]))
    return out


def nema_1_15(
    blade_width: float = 6.35e-3,
    neutral_width: float = 7.94e-3,
    blade_thickness: float = 1.5e-3,
    blade_length: float = 15.9e-3,
    blade_spacing: float = 12.7e-3,
    clearance: float = 0.3e-3,
    chamfer: float = 0.5e-3,
    mass: float = 0.05,
) -> PartPair:
    """NEMA 1-15P plug (polarised, two flat blades) into a 1-15R receptacle."""
    name = "nema_1_15"
    require_positive(name, blade_width=blade_width, neutral_width=neutral_width,
                     blade_thickness=blade_thickness, blade_length=blade_length, blade_spacing=blade_spacing,
                     clearance=clearance, chamfer=chamfer, mass=mass)
    if neutral_width <= blade_width + 2 * clearance:
        raise PartError(f"part {name!r}: neutral_width must exceed blade_width + 2 clearance to polarise")
    if 2 * chamfer >= blade_thickness:
        raise PartError(f"part {name!r}: chamfer {chamfer} too large for blade_thickness {blade_thickness}")
    if blade_spacing < blade_thickness + 2 * clearance + 8e-3:
        raise PartError(f"part {name!r}: blade_spacing {blade_spacing} leaves no wall between the slots")
    depth = blade_length
    body = (28e-3, 20e-3, 24e-3)
    blades = _blade_outlines(blade_width, neutral_width, blade_thickness, blade_spacing)

    # plug (object): blades with their hole, moulded body, cord stub
    blade_vis, blade_col = [], []
    for b in blades:
        cx = float(b[:, 0].mean())
        v = trimesh.convex.convex_hull(np.concatenate([
            np.c_[offset_convex_polygon(b, -chamfer * 0.6), np.zeros(4)],
            np.c_[b, np.full(4, chamfer)], np.c_[b, np.full(4, depth + 1e-3)]]))
        hole = trimesh.creation.cylinder(radius=1.6e-3, height=4e-3, sections=16)
        hole.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0]))
        hole.apply_translation([cx, 0, 4.0e-3])
        blade_vis.append(boolean_difference(v, [hole]))
        blade_col.append(Primitive("mesh", mesh=chamfered_prism_mesh(b, 0.0, depth + 1e-3, chamfer)))
    body_mesh = extrude(rounded_polygon(np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(body[:2]) / 2,
                                        3e-3), body[2], z0=depth)
    cord = trimesh.creation.cylinder(radius=3.5e-3, height=8e-3, sections=24)
    cord.apply_translation([0, 0, depth + body[2] + 4e-3 - 1e-3])
    obj = PartBody(
        [VisualMesh("body", body_mesh, PLUG_RGBA, "object"),
         VisualMesh("blades", trimesh.util.concatenate(blade_vis), BLADE_RGBA, "object_feature"),
         VisualMesh("cord", cord, PLUG_RGBA, "object")],
        [*blade_col, Primitive("box", size=(body[0] / 2, body[1] / 2, body[2] / 2), pos=(0, 0, depth + body[2] / 2))],
        mass=mass,
    )

    # receptacle: face block with two slots, contacts visible inside
    block_half, block_h = (22e-3, 20e-3), 25e-3
    slot_depth = depth + FLOOR_GAP
    slots = [offset_convex_polygon(b, clearance) for b in blades]
    staves = [s for slot in slots for s in polygon_wall_staves(slot, slot_depth, 4e-3)]
    floor = block_h - slot_depth
    staves.append(Primitive("box", size=(*block_half, floor / 2), pos=(0, 0, -slot_depth - floor / 2)))
    staves += block_fill(block_half, [bounding_rect(s) for s in slots], 0.0, -slot_depth)  # the solid face
    block = trimesh.creation.box(extents=(2 * block_half[0], 2 * block_half[1], block_h))
    block.apply_translation([0, 0, -block_h / 2])
    face = boolean_difference(block, [extrude(s, slot_depth + 2e-3, z0=-slot_depth) for s in slots])
    contacts = []
    for s in slots:
        c = trimesh.creation.box(extents=(0.3e-3, np.ptp(s[:, 1]) * 0.8, slot_depth - 4e-3))
        c.apply_translation([float(s[:, 0].max()) - 0.15e-3, 0, -slot_depth / 2 - 1e-3])
        contacts.append(c)
    receptacle = PartBody(
        [VisualMesh("face", face, OUTLET_RGBA, "receptacle"),
         VisualMesh("contacts", trimesh.util.concatenate(contacts), BLADE_RGBA, "receptacle")],
        staves,
    )
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=clearance,
        insertion_depth=depth,
        symmetry=1,
        T_HO_seated=translation(0, 0, -depth),
        grasp=top_grasp(name, depth + 16e-3, body[1], depth),
        keypoints_H=hole_keypoints(block_half, hot_slot=np.array([blade_spacing / 2, 0, 0]),
                                   neutral_slot=np.array([-blade_spacing / 2, 0, 0])),
        keypoints_O={"tip_centre": np.zeros(3), "face_centre": np.array([0.0, 0.0, depth]),
                     "hot_tip": np.array([blade_spacing / 2, 0, 0]),
                     "neutral_tip": np.array([-blade_spacing / 2, 0, 0])},
        footprint=block_half,
        mating=Mating(peg=blades, hole=slots),
        params={"blades": blades, "slots": slots, "depth": depth, "chamfer": chamfer},
        notes="NEMA 1-15P plug into 1-15R receptacle (Insert-One)",
    )
