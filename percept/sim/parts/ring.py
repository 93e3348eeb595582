"""Grooved ring connector of the hybrid visual-servoing seed (Yan et al.).

Seed: two metal connectors of about 43 mm outer diameter; component B has five
groove areas on its inner side whose positions and sizes are unevenly
distributed (extracted angles 10.26, 39.06, 138.60, 174.96, 270.54 deg);
component A has five matching protrusions, so A mates B in one rotation only.

Here B is the **receptacle** (a cup-shaped ring on the holder, H at the centre of
its top face) and A the **object** (held by its shank). Chosen dimensions (the
seed gives only the outer diameter and the angles): B outer radius 21.5 mm,
bore radius 17 mm, grooves 2 mm deep with chord widths 4.0, 2.5, 5.0, 3.0 and
2.0 mm (uneven, as in the seed's figure), 8 mm mating depth; A's insert is
0.2 mm smaller per side than the bore (radially also than the groove floors), with a 1 mm
chamfer; its keys start 1.5 mm above the tip (above the chamfer), so the insert centres
first and the keys then have to find their grooves. A seats when its 43 mm collar lands
on B's face (B's floor is 1 mm deeper than A's tip).

Capture range. As on real keyed circular connectors, the keys are polarising, not
locating: each key is ``key_clearance`` = 0.75 mm narrower per side than its groove (the
2 mm groove takes a 0.5 mm key) while the round insert locates A radially to 0.2 mm. So A
seats anywhere within the rigid yaw play, +-2.29 deg, and the keys' tips carry a 0.1 mm
lead-in on both flanks. Lead-ins cannot turn the part much further: the wrist holds yaw
at 100 Nm/rad, so 1 deg of turn costs 1.7 Nm, about 90 N on a key at 19 mm, while a key
flank pressed at 40 N gives at most tan(45 - 16.7 deg) x 40 = 21 N (friction 0.3), and
the work the press does down a 0.4 mm lead-in (16 mJ at 40 N) is less than the 30 mJ
of wrist spring energy that 1.4 deg stores. With 0.4 mm lead-ins and 0.2 mm keyway
play the keys entered only within 0.6 deg; 0.4 mm lead-ins with the wider play wound the
wrist up at 2.5 deg and snapped in with 0.23 mm of penetration (whole 1 ms steps), 0.1 mm ones
do not.
Measured with :func:`percept.sim.testing.press_down` (in-hand start, guarded press at
30 N, ``tests/sim/test_ring_capture.py``): dx, dy offsets (mm) and yaw (deg) of the start,
1 = seated (final yaw within the play), 0 = stays on B's face (6.4 mm short); the deepest
penetration was <= 0.007 mm in every case:

=================================  ======================================
start                              result
=================================  ======================================
yaw +-1, +-2, +2.2                 1
yaw +2.5 / -2.5                    1 (ends at -1.8 / -2.0 deg: A turned in the grasp)
yaw +-3, +4                        0
dx or dy +-0.5, +1.0 (yaw 0)       1
0.5 mm and +-2 deg, 1.0 mm and 2   1
wrong groove: yaw 10, 28.8, 36     0
turned round: yaw 180              0
=================================  ======================================

Collision: B's bore is a ring of box staves along the grooved outline (lands
split into <= 18 deg staves, ~20 around; each groove adds two side staves and
a floor stave moved out by the groove depth), plus a floor. The staves end 0.1 mm
below B's face (three flat stop pads on the widest lands carry A's collar, which collides
as three boxes over them) and 0.1 mm above the seated tip's chamfer: only that chamfer,
inside A's cylinder, ever goes lower. A is a chamfered cylinder (the chamfer a 128-sided
convex mesh: with 24 sides the cylinder's face stood out of it as a 0.14 mm ledge that
hung on B's rim, :data:`percept.sim.parts.shapes.FRUSTUM_SECTIONS`) plus one convex key
per protrusion, its tip chamfered 0.4 mm radially and by the lead-in on its flanks.

Holder: in the seed B is held by a gripping device on a second arm. Here B stands in a
fixture: a base plate under it and two jaws clamping its outer wall from +-x, their tops
``HOLDER_DROP`` below B's face so A's collar (as wide as B) never reaches them when it
lands on the face; the jaws collide (a part swung wide hits them), the plate does not (B's
base covers it). It belongs to the receptacle body and is labelled "receptacle".

Visual: B's top layer (0.5 mm) is its own mesh labelled "receptacle_feature": the
annular face without the grooves, which the seed's U-Net segments; the rest of B
is "receptacle". ``params`` holds ``groove_angles`` (rad), ``groove_widths`` (m),
``groove_depth``, ``ring_inner_radius`` and ``ring_outer_radius``.
"""
from __future__ import annotations

import numpy as np
import shapely.geometry as sg
import trimesh

from percept.sim.parts.base import Mating, PartBody, PartError, PartPair, Primitive, VisualMesh, require_positive, translation
from percept.sim.parts.mating import circle
from percept.sim.parts.common import hole_keypoints, top_grasp
from percept.sim.parts.shapes import extrude, frustum_mesh, outline_wall_staves, union_meshes

GROOVE_ANGLES_DEG = (10.26, 39.06, 138.60, 174.96, 270.54)
GROOVE_WIDTHS = (4.0e-3, 2.5e-3, 5.0e-3, 3.0e-3, 2.0e-3)
RING_RGBA = (0.72, 0.7, 0.66, 1.0)
FACE_RGBA = (0.8, 0.78, 0.72, 1.0)
A_RGBA = (0.62, 0.64, 0.68, 1.0)
KEY_RGBA = (0.55, 0.57, 0.62, 1.0)
HOLDER_RGBA = (0.16, 0.17, 0.19, 1.0)  # black anodised fixture, so the bright ring stands out as on the real cell
FLOOR_GAP = 1.0e-3  # B's floor lies this far below A's tip when seated
FEATURE_LAYER = 0.5e-3  # thickness of B's top layer mesh labelled receptacle_feature


def grooved_bore_outline(r_in: float, angles: np.ndarray, widths: np.ndarray, depth: float,
                         max_step: float = np.deg2rad(11.25)) -> np.ndarray:
    """(N, 2) CCW outline of a round bore with rectangular grooves cut outward.

    Land chords are tangent to the circle ``r_in`` (vertices on the circumscribed
    radius); each groove is a slot of chord width ``widths[i]`` centred on the ray
    at ``angles[i]`` whose floor is the line at distance ``r_in + depth``.
    """
    order = np.argsort(angles)
    ang, wid = np.asarray(angles, float)[order], np.asarray(widths, float)[order]
    n = len(ang)
    lands = []  # (vertex radius, start angle, end angle, number of staves) of the land after groove i
    for i in range(n):
        a0, w0 = ang[i], wid[i]
        a1, w1 = ang[(i + 1) % n] + (2 * np.pi if i == n - 1 else 0.0), wid[(i + 1) % n]
        R = r_in  # fixed point of R = r_in / cos(step / 2): land chords tangent to r_in
        for _ in range(30):
            if w0 / 2 >= R or w1 / 2 >= R:
                raise PartError("ring groove wider than the bore")
            s0, s1 = a0 + np.arcsin(w0 / 2 / R), a1 - np.arcsin(w1 / 2 / R)
            if s1 <= s0:
                raise PartError("ring grooves overlap: widen the angle between grooves or narrow them")
            k = max(1, int(np.ceil((s1 - s0) / max_step)))
            R = r_in / np.cos((s1 - s0) / k / 2)
        lands.append((R, s0, s1, k))
    pts = []
    for i in range(n):
        a, w = ang[i], wid[i]
        u, v = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        R_prev = lands[i - 1][0]
        # slot side from the previous land's end vertex out to the floor, across, and back
        pts.append(u * np.sqrt(R_prev ** 2 - (w / 2) ** 2) - v * w / 2)
        pts += [u * (r_in + depth) - v * w / 2, u * (r_in + depth) + v * w / 2]
        R, s0, s1, k = lands[i]
        pts += [R * np.array([np.cos(t), np.sin(t)]) for t in np.linspace(s0, s1, k + 1)[:-1]]
    return np.array(pts)


def _bore_shape(r_in: float, angles, widths, depth: float):
    """Shapely visual bore: circle plus rectangular slots."""
    shape = sg.Point(0, 0).buffer(r_in, quad_segs=32)
    for a, w in zip(angles, widths):
        u, v = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        slot = [u * 0.5 * r_in - v * w / 2, u * (r_in + depth) - v * w / 2,
                u * (r_in + depth) + v * w / 2, u * 0.5 * r_in + v * w / 2]
        shape = shape.union(sg.Polygon(slot))
    return shape


def _key_mesh(angle: float, r_from: float, r_to: float, half_w: float, z0: float, z1: float,
              chamfer: float, lead_in: float | None = None) -> trimesh.Trimesh:
    """Convex key: a radial box from r_from to r_to, +-half_w wide, z0..z1, its z0 end
    chamfered by ``chamfer`` radially and ``lead_in`` (default: ``chamfer``) on both flanks,
    each over a height of ``chamfer``."""
    lead_in = chamfer if lead_in is None else lead_in
    u, v = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
    def ring(r_out, hw, z):
        return [np.r_[u * r_from - v * hw, z], np.r_[u * r_out - v * hw, z],
                np.r_[u * r_out + v * hw, z], np.r_[u * r_from + v * hw, z]]
    pts = ring(r_to - chamfer, half_w - lead_in, z0) + ring(r_to, half_w, z0 + chamfer) + ring(r_to, half_w, z1)
    return trimesh.convex.convex_hull(np.array(pts))


def _key_rect(angle: float, r_from: float, r_to: float, half_w: float) -> np.ndarray:
    """(4, 2) CCW section of a key above its chamfer (as :func:`_key_mesh`)."""
    u, v = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
    return np.array([u * r_from - v * half_w, u * r_to - v * half_w, u * r_to + v * half_w, u * r_from + v * half_w])


def _keyed_outline(r_a: float, keys: list[np.ndarray]) -> np.ndarray:
    """(N, 2) CCW outline of A's insert: its round section with the keys standing out."""
    shape = sg.Polygon(circle(r_a)).union(sg.MultiPolygon([sg.Polygon(k) for k in keys])).buffer(0)
    return np.asarray(sg.polygon.orient(shape, 1.0).exterior.coords)[:-1]


HOLDER_DROP = 2.0e-3  # jaw tops this far below B's face
JAW_T, JAW_W, PLATE_T = 10.0e-3, 30.0e-3, 6.0e-3  # jaw thickness (radial) and width, plate thickness


def _holder(outer_radius: float, z_bottom: float) -> tuple[list[trimesh.Trimesh], list[Primitive], tuple[float, float]]:
    """B's fixture below ``z_bottom`` (B's base) and around its outer wall: visual meshes,
    the jaws' collision boxes and the fixture's (x, y) half extents (its footprint)."""
    jaw_h = -HOLDER_DROP - z_bottom + PLATE_T
    x_c = outer_radius + JAW_T / 2
    z_c = -HOLDER_DROP - jaw_h / 2
    plate_half = (outer_radius + JAW_T, outer_radius + 4.0e-3)
    plate = trimesh.creation.box(extents=(2 * plate_half[0], 2 * plate_half[1], PLATE_T))
    plate.apply_translation([0, 0, z_bottom - PLATE_T / 2])
    meshes, boxes = [plate], []
    for sx in (-1.0, 1.0):
        # A jaw's inner face is a V, approximated by a flat face touching B's outer wall.
        jaw = trimesh.creation.box(extents=(JAW_T, JAW_W, jaw_h))
        jaw.apply_translation([sx * x_c, 0, z_c])
        meshes.append(jaw)
        boxes.append(Primitive("box", size=(JAW_T / 2, JAW_W / 2, jaw_h / 2), pos=(sx * x_c, 0.0, z_c)))
    return meshes, boxes, plate_half


WALL_CLEAR = 0.1e-3  # bore walls end this far above the seated chamfer's top
STOP_RELIEF = 0.1e-3  # bore staves end this far below B's face, so A's collar lands on the pads only


def _stop_pads(inner_radius: float, outer_radius: float, angles: np.ndarray) -> list[Primitive]:
    """Three flat boxes on B's face, centred on the three widest lands: A's collar rests on
    them (3 contacts instead of one per bore stave, ~2x faster physics once seated)."""
    a = np.sort(np.mod(angles, 2 * np.pi))
    gaps = np.diff(np.r_[a, a[0] + 2 * np.pi])
    mids = (a + gaps / 2)[np.argsort(gaps)[-3:]]
    r0, r1 = inner_radius + 0.3e-3, outer_radius
    pads = []
    for m in mids:
        c = (r0 + r1) / 2
        pads.append(Primitive("box", size=((r1 - r0) / 2, 3.0e-3, 1.0e-3), pos=(c * np.cos(m), c * np.sin(m), -1.0e-3),
                              quat=(float(np.cos(m / 2)), 0.0, 0.0, float(np.sin(m / 2)))))
    return pads


def ring_connector(
    outer_radius: float = 21.5e-3,
    inner_radius: float = 17.0e-3,
    groove_depth: float = 2.0e-3,
    depth: float = 8.0e-3,
    clearance: float = 0.2e-3,
    chamfer: float = 1.0e-3,
    key_start: float = 1.5e-3,
    floor: float = 3.0e-3,
    shank_radius: float = 15.0e-3,
    mass: float = 0.1,
    n_staves: int = 20,  # 20 vs 32: same seating and yaw keying in the tests, ~25% faster physics
    key_clearance: float = 0.75e-3,
    key_lead_in: float = 0.1e-3,
) -> PartPair:
    """Yan's grooved ring B (receptacle) and keyed component A (object)."""
    name = "ring_connector"
    require_positive(name, outer_radius=outer_radius, inner_radius=inner_radius, groove_depth=groove_depth,
                     depth=depth, clearance=clearance, chamfer=chamfer, key_start=key_start, floor=floor,
                     shank_radius=shank_radius, mass=mass, key_clearance=key_clearance, key_lead_in=key_lead_in)
    if inner_radius + groove_depth >= outer_radius - 1e-3:
        raise PartError(f"part {name!r}: inner_radius + groove_depth must stay 1 mm inside outer_radius")
    if key_start < chamfer or key_start >= depth - 1e-3:
        raise PartError(f"part {name!r}: key_start must lie between the chamfer and depth - 1 mm")
    if n_staves < 12:
        raise PartError(f"part {name!r}: n_staves={n_staves} too few for a round bore (>= 12)")
    angles = np.deg2rad(np.array(GROOVE_ANGLES_DEG))
    widths = np.array(GROOVE_WIDTHS)
    if np.any(widths / 2 - key_clearance < 0.25e-3):
        raise PartError(f"part {name!r}: key_clearance {key_clearance} leaves the narrowest key under 0.5 mm")

    # --- B: receptacle ------------------------------------------------------
    outline = grooved_bore_outline(inner_radius, angles, widths, groove_depth, 2 * np.pi / n_staves)
    pocket = depth + FLOOR_GAP
    bore = _bore_shape(inner_radius, angles, widths, groove_depth)
    annulus = sg.Point(0, 0).buffer(outer_radius, quad_segs=32).difference(bore)
    face = extrude(annulus, FEATURE_LAYER, z0=-FEATURE_LAYER)
    wall = extrude(annulus, pocket - FEATURE_LAYER, z0=-pocket)
    base = trimesh.creation.cylinder(radius=outer_radius, height=floor, sections=96)
    base.apply_translation([0, 0, -pocket - floor / 2])
    holder_meshes, jaws, holder_half = _holder(outer_radius, -pocket - floor)
    receptacle = PartBody(
        [VisualMesh("ring", union_meshes([wall, base]), RING_RGBA, "receptacle"),
         VisualMesh("ring_face", face, FACE_RGBA, "receptacle_feature"),
         VisualMesh("holder", trimesh.util.concatenate(holder_meshes), HOLDER_RGBA, "receptacle")],
        # The bore walls end just above where the seated tip's chamfer begins: below that only
        # A's chamfer ever is, and it lies inside A's cylinder, which meets the walls first. So
        # the seated, pressed part does not test its chamfer mesh against every stave (the
        # costliest pairs: 14k -> 20k+ steps/s).
        [*outline_wall_staves(outline, depth - chamfer - WALL_CLEAR - STOP_RELIEF, 3.0e-3, z_top=-STOP_RELIEF),
         *_stop_pads(inner_radius, outer_radius, angles),
         Primitive("box", size=(outer_radius, outer_radius, floor / 2), pos=(0, 0, -pocket - floor / 2)),
         *jaws],
    )

    # --- A: object ------------------------------------------------------------
    r_a = inner_radius - clearance
    insert_len = depth  # the collar lands on B's face (the stop); B's floor is FLOOR_GAP deeper
    collar_t, shank_h = 3.0e-3, 26.0e-3
    z_collar, z_shank = insert_len, insert_len + collar_t
    profile = np.array([[0, 0], [r_a - chamfer, 0], [r_a, chamfer], [r_a, insert_len],
                        [outer_radius, insert_len], [outer_radius, z_shank], [shank_radius, z_shank],
                        [shank_radius, z_shank + shank_h], [0, z_shank + shank_h]])
    body_vis = trimesh.creation.revolve(profile, sections=96)
    keys_2d = [_key_rect(a, r_a - 1.0e-3, inner_radius + groove_depth - clearance, w / 2 - key_clearance)
               for a, w in zip(angles, widths)]
    keys = [_key_mesh(a, r_a - 1.0e-3, inner_radius + groove_depth - clearance, w / 2 - key_clearance,
                      key_start, insert_len, 0.4e-3, min(key_lead_in, (w / 2 - key_clearance) / 2))
            for a, w in zip(angles, widths)]
    obj = PartBody(
        [VisualMesh("component_a", body_vis, A_RGBA, "object"),
         VisualMesh("protrusions", trimesh.util.concatenate(keys), KEY_RGBA, "object_feature")],
        [Primitive("mesh", mesh=frustum_mesh(r_a - chamfer, r_a, chamfer, sections=128)),
         Primitive("cylinder", size=(r_a, (insert_len - chamfer) / 2), pos=(0, 0, (insert_len + chamfer) / 2)),
         *[Primitive("mesh", mesh=k) for k in keys],
         # The collar collides as three boxes over B's stop pads (visual collar stays round):
         # box-box pairs use MuJoCo's native collider, cylinder-box pairs the slower libccd.
         *[Primitive("box", size=(p.size[0], p.size[1], collar_t / 2), pos=(p.pos[0], p.pos[1], z_collar + collar_t / 2),
                     quat=p.quat) for p in _stop_pads(inner_radius, outer_radius, angles)],
         Primitive("cylinder", size=(shank_radius, shank_h / 2), pos=(0, 0, z_shank + shank_h / 2))],
        mass=mass,
    )
    z_grasp = z_shank + shank_h / 2
    return PartPair(
        name=name,
        obj=obj,
        receptacle=receptacle,
        clearance=clearance,
        insertion_depth=depth,
        symmetry=1,
        T_HO_seated=translation(0, 0, -depth),
        grasp=top_grasp(name, z_grasp, 2 * shank_radius, depth),
        keypoints_H=hole_keypoints((outer_radius, outer_radius),
                                   **{f"groove{i}": np.array([np.cos(a), np.sin(a), 0.0]) * inner_radius
                                      for i, a in enumerate(angles)}),
        keypoints_O={"tip_centre": np.zeros(3), "collar_centre": np.array([0.0, 0.0, z_collar]),
                     "top_centre": np.array([0.0, 0.0, z_shank + shank_h])},
        footprint=holder_half,
        mating=Mating(peg=[_keyed_outline(r_a, keys_2d)], hole=[outline]),
        params={"groove_angles": angles, "groove_angles_deg": np.array(GROOVE_ANGLES_DEG),
                "groove_widths": widths, "groove_depth": groove_depth,
                "ring_inner_radius": inner_radius, "ring_outer_radius": outer_radius,
                "depth": depth, "chamfer": chamfer, "key_start": key_start, "bore_outline": outline,
                "key_clearance": key_clearance, "key_lead_in": key_lead_in},
        notes="Yan et al. grooved ring connector: keyed component A into grooved ring B",
    )
