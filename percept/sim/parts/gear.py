"""Spur gear onto a shaft (Insert-One seed, Fig. 5: Misumi GEABDM2.0-30-20 and a 14.6 mm shaft).

Gear: module 2, 30 teeth, 20 deg pressure angle (pitch diameter 60 mm, tip 64 mm,
root 55 mm), 20 mm face width, 15 mm bore, steel (0.4 kg). Shaft: 14.6 mm, so
0.2 mm radial clearance; it stands 24 mm above a 24 mm spacer (the shoulder the
gear seats on) on a 50 x 50 mm base block.

Here the roles are reversed: the **object** is the gear, whose bore is a ring of
16 box staves (as a hole always is); the **receptacle** is the shaft, a cylinder
with its 1 mm entry chamfer as a convex frustum at its tip (the chamfer lives on
whichever part is the peg). H is at the centre of the shaft's top face, O at the
centre of the gear's bottom face. The bore is round, so symmetry is 0; the gear is the same
solid either way up (``PartPair.flip``), so it is seated on either face. The teeth
are visual (involute flanks); for collision the web and rim are 16 convex
annular sectors out to the tip circle, where the fingers grip it.
"""
from __future__ import annotations

import numpy as np
import shapely.geometry as sg
import trimesh

from percept.sim.parts.base import Mating, PartBody, PartError, PartPair, Primitive, VisualMesh, require_positive, translation
from percept.sim.parts.mating import circle
from percept.sim.parts.common import hole_keypoints, top_grasp
from percept.sim.parts.shapes import extrude, frustum_mesh, polygon_wall_staves, regular_polygon, revolve_profile

GEAR_RGBA = (0.62, 0.63, 0.66, 1.0)
SHAFT_RGBA = (0.8, 0.81, 0.83, 1.0)
BASE_RGBA = (0.3, 0.32, 0.36, 1.0)
SEAT_RELIEF = 0.1e-3  # m


def involute_gear_outline(module: float, teeth: int, pressure_angle: float = np.deg2rad(20.0),
                          flank_points: int = 8) -> np.ndarray:
    """(N, 2) CCW outline of a standard spur gear (addendum m, dedendum 1.25 m)."""
    rp = module * teeth / 2
    ra, rf, rb = rp + module, rp - 1.25 * module, rp * np.cos(pressure_angle)

    def inv(a):
        return np.tan(a) - a

    def half_angle(r):
        return np.pi / (2 * teeth) + inv(pressure_angle) - inv(np.arccos(np.clip(rb / r, -1, 1)))

    if half_angle(ra) <= 0:
        raise PartError(f"gear with {teeth} teeth has pointed teeth at pressure angle {pressure_angle}")
    r_flank = np.linspace(max(rb, rf), ra, flank_points)
    pts = []
    for i in range(teeth):
        c = 2 * np.pi * i / teeth
        tooth = []
        if rf < rb:
            tooth.append((rf, c - half_angle(rb)))
        tooth += [(r, c - half_angle(r)) for r in r_flank]
        tooth += [(ra, c + t) for t in np.linspace(-half_angle(ra), half_angle(ra), 4)[1:-1]]
        tooth += [(r, c + half_angle(r)) for r in r_flank[::-1]]
        if rf < rb:
            tooth.append((rf, c + half_angle(rb)))
        gap_from, gap_to = c + half_angle(max(rb, rf)), c + 2 * np.pi / teeth - half_angle(max(rb, rf))
        tooth += [(rf, t) for t in np.linspace(gap_from, gap_to, 5)[1:-1]]
        pts += tooth
    pts = np.array(pts)
    return np.stack([pts[:, 0] * np.cos(pts[:, 1]), pts[:, 0] * np.sin(pts[:, 1])], axis=1)


def _sector_meshes(r_in: float, r_out: float, n: int, z0: float, z1: float) -> list[trimesh.Trimesh]:
    """``n`` convex annular sectors (straight inner chord, 4-point outer arc) between z0 and z1."""
    out = []
    for i in range(n):
        a0, a1 = 2 * np.pi * i / n, 2 * np.pi * (i + 1) / n
        arc = np.linspace(a0, a1, 4)
        xy = np.concatenate([np.c_[np.cos([a0, a1]), np.sin([a0, a1])] * r_in,
                             np.c_[np.cos(arc), np.sin(arc)] * r_out])
        out.append(trimesh.convex.convex_hull(np.concatenate([np.c_[xy, np.full(len(xy), z0)],
                                                              np.c_[xy, np.full(len(xy), z1)]])))
    return out


def spur_gear_shaft(
    module: float = 2.0e-3,
    teeth: int = 30,
    face_width: float = 20.0e-3,
    bore_diameter: float = 15.0e-3,
    shaft_diameter: float = 14.6e-3,
    shaft_length: float = 24.0e-3,
    chamfer: float = 1.0e-3,
    mass: float = 0.4,
    n_staves: int = 16,
) -> PartPair:
    """Misumi GEABDM2.0-30-20 spur gear (object) onto a 14.6 mm shaft (receptacle)."""
    name = "spur_gear_shaft"
    require_positive(name, module=module, face_width=face_width, bore_diameter=bore_diameter,
                     shaft_diameter=shaft_diameter, shaft_length=shaft_length, chamfer=chamfer, mass=mass)
    if not isinstance(teeth, (int, np.integer)) or teeth < 12:
        raise PartError(f"part {name!r}: teeth={teeth!r} must be an integer >= 12")
    if shaft_diameter >= bore_diameter:
        raise PartError(f"part {name!r}: shaft {shaft_diameter} must be thinner than the bore {bore_diameter}")
    r_bore, r_shaft = bore_diameter / 2, shaft_diameter / 2
    rf, ra = module * teeth / 2 - 1.25 * module, module * teeth / 2 + module
    wall = 3.0e-3
    if r_bore + wall + 2e-3 >= rf:
        raise PartError(f"part {name!r}: bore {bore_diameter} too large for the gear's root circle")
    if 2 * chamfer >= r_shaft:
        raise PartError(f"part {name!r}: chamfer {chamfer} too large for the shaft")
    if shaft_length <= chamfer + 2e-3:
        raise PartError(f"part {name!r}: shaft_length {shaft_length} too short")

    # --- gear (object): O at the centre of its bottom face ------------------------
    outline = involute_gear_outline(module, teeth)
    gear_shape = sg.Polygon(outline, [regular_polygon(r_bore, 64)[::-1]])
    gear_vis = extrude(gear_shape, face_width)
    # The bore staves stop SEAT_RELIEF above the gear's bottom face, so only the 16 rim sectors
    # land on the spacer: 16 contacts instead of 32 on the seated, pressed gear (raw physics
    # 15.9k -> 20.4k steps/s, CPU time).
    bore = polygon_wall_staves(regular_polygon(r_bore, n_staves), face_width - SEAT_RELIEF, wall, z_top=face_width)
    rim = _sector_meshes(r_bore + wall - 0.5e-3, ra, 16, 0.0, face_width)
    obj = PartBody([VisualMesh("gear", gear_vis, GEAR_RGBA, "object")],
                   [*bore, *(Primitive("mesh", mesh=m) for m in rim)], mass=mass)

    # --- shaft (receptacle): H at the centre of the shaft's top face ----------------
    spacer_r, spacer_h = 12.0e-3, 5.0e-3
    block_half, block_h = (25.0e-3, 25.0e-3), 15.0e-3
    z_spacer = -shaft_length  # top of the spacer: the gear's seat
    z_block = z_spacer - spacer_h
    shaft_vis = revolve_profile(np.array([[0, z_block], [r_shaft, z_block], [r_shaft, -chamfer],
                                          [r_shaft - chamfer, 0], [0, 0]]), sections=64)
    spacer = trimesh.creation.cylinder(radius=spacer_r, height=spacer_h, sections=64)
    spacer.apply_translation([0, 0, z_spacer - spacer_h / 2])
    block = trimesh.creation.box(extents=(2 * block_half[0], 2 * block_half[1], block_h))
    block.apply_translation([0, 0, z_block - block_h / 2])
    receptacle = PartBody(
        [VisualMesh("shaft", shaft_vis, SHAFT_RGBA, "receptacle"),
         VisualMesh("spacer", spacer, SHAFT_RGBA, "receptacle"),
         VisualMesh("base", block, BASE_RGBA, "receptacle")],
        [Primitive("mesh", mesh=frustum_mesh(r_shaft, r_shaft - chamfer, chamfer), pos=(0, 0, -chamfer)),
         Primitive("cylinder", size=(r_shaft, (shaft_length - chamfer) / 2), pos=(0, 0, -(shaft_length + chamfer) / 2)),
         Primitive("cylinder", size=(spacer_r, spacer_h / 2), pos=(0, 0, z_spacer - spacer_h / 2)),
         Primitive("box", size=(*block_half, block_h / 2), pos=(0, 0, z_block - block_h / 2))],
    )
    z_grasp = 12.0e-3
    grasp = top_grasp(name, z_grasp, 2 * ra, shaft_length, surface_z=z_block)  # pads pass beside the spacer
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=r_bore - r_shaft,
        insertion_depth=shaft_length,
        symmetry=0,
        T_HO_seated=translation(0, 0, -shaft_length),
        grasp=grasp,
        keypoints_H=hole_keypoints(block_half, kp_half=(r_shaft, r_shaft), corner_z=z_block,
                                   seat_centre=np.array([0.0, 0.0, z_spacer])),
        keypoints_O={"tip_centre": np.zeros(3), "top_centre": np.array([0.0, 0.0, face_width])},
        footprint=block_half,
        # the gear (object) carries the hole: its bore moves onto the fixed shaft
        mating=Mating(peg=[circle(r_shaft)], hole=[circle(r_bore)], moving="hole"),
        params={"module": module, "teeth": teeth, "pitch_diameter": module * teeth, "tip_diameter": 2 * ra,
                "root_diameter": 2 * rf, "face_width": face_width, "bore_diameter": bore_diameter,
                "shaft_diameter": shaft_diameter, "shaft_length": shaft_length, "chamfer": chamfer},
        notes="Misumi GEABDM2.0-30-20 spur gear onto a 14.6 mm shaft (Insert-One)",
        # turned over about x at mid-face the gear is the same solid (flat faces, straight bore;
        # the bore staves' 0.1 mm seat relief aside, which only changes which faces land)
        flip=_flip_over(face_width),
    )


def _flip_over(face_width: float) -> np.ndarray:
    """T_OO': the gear turned 180 deg about the x axis through its mid-face (O' at the top face)."""
    F = np.diag([1.0, -1.0, -1.0, 1.0])
    F[2, 3] = face_width
    return F
