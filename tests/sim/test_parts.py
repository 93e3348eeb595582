"""Every registered part builds, compiles, steps without warnings, seats when pressed
straight down from the aligned pose, and does not seat from outside its chamfer."""
from __future__ import annotations

import doctest

import numpy as np
import pytest
import shapely
import shapely.geometry as sg
import shapely.ops
import trimesh

from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.parts import CLASS_IDS, PartError, make_part, part_names
from percept.sim.testing import CORE_PARTS
from percept.sim.parts import decompose
from percept.sim.parts.shapes import outline_wall_staves, points_in_boxes
from percept.sim.scene import SceneConfig, build_scene
from percept.sim.testing import press_down

PARTS = part_names()
YAW_KEYED = ["dsub_a1", "dsub_a2", "dsub_a3", "ring_connector"]
POLARISED = ["amp15", "nema_1_15"]
KEYPOINTS_H = ["hole_centre", "hole_axis", "corner0", "corner1", "corner2", "corner3", "kp0", "kp1", "kp2", "kp3"]


@pytest.fixture(scope="module")
def parts():
    return {name: make_part(name) for name in PARTS}


@pytest.mark.parametrize("name", PARTS)
def test_part_is_complete_and_compiles(name, parts):
    part = parts[name]
    for key in KEYPOINTS_H:
        assert np.asarray(part.keypoints_H[key]).shape == (3,), key
    kp = part.keypoints_H
    np.testing.assert_allclose(kp["kp0"], kp["hole_centre"])
    # Algorithm 1 recovers H's axes from kp0->kp1 (x) and kp0->kp2 (y)
    x, y = kp["kp1"] - kp["kp0"], kp["kp2"] - kp["kp0"]
    np.testing.assert_allclose(x / np.linalg.norm(x), [1, 0, 0], atol=1e-9)
    np.testing.assert_allclose(y / np.linalg.norm(y), [0, 1, 0], atol=1e-9)
    assert kp["kp3"][0] < 0
    corners = np.stack([kp[f"corner{i}"] for i in range(4)])[:, :2]
    assert corners[0, 0] < 0 and corners[0, 1] < 0
    assert shapely.geometry.polygon.LinearRing(corners).is_ccw
    assert "tip_centre" in part.keypoints_O
    assert 0 < part.grasp.width < 0.106
    np.testing.assert_allclose(part.T_HO_seated[:3, :3], np.eye(3))
    assert part.T_HO_seated[2, 3] == pytest.approx(-part.insertion_depth)
    assert part.symmetry >= 0 and part.clearance > 0
    assert part.mating is not None
    assert 0 < part.lateral_limit <= 3 * part.clearance and 0 < part.yaw_limit and 0 < part.tilt_limit < 0.2
    for body in (part.obj, part.receptacle):
        assert all(v.label in CLASS_IDS for v in body.visuals)
        assert body.visuals and body.collision
    assert part.obj.visuals[0].mesh.is_volume  # sets the inertia
    scene = build_scene(SceneConfig(part=name), part)
    assert scene.model.ngeom > 0


@pytest.mark.parametrize("name", [n if n in CORE_PARTS else pytest.param(n, marks=pytest.mark.slow) for n in PARTS])
def test_random_commands_without_warnings(name):
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=name), control_hz=50.0, settle_s=0.05))
    rng = np.random.default_rng(1)
    try:
        obs = env.reset(0)
        for _ in range(5):  # 0.1 s
            T = obs.T_BE.copy()
            T[:3, 3] += rng.uniform(-0.01, 0.01, 3)
            a = rng.uniform(-0.1, 0.1, 3)
            R = trimesh.transformations.euler_matrix(*a)[:3, :3]
            T[:3, :3] = R @ T[:3, :3]
            obs = env.step(Command(T, float(rng.uniform(0.0, 0.11))))
        assert not env.data.warning.number.any()
        assert np.isfinite(env.data.qpos).all()
    finally:
        env.close()


@pytest.mark.parametrize("name", [n if n in CORE_PARTS else pytest.param(n, marks=pytest.mark.slow) for n in PARTS])
def test_aligned_press_seats(name):
    r = press_down(name)
    assert r.finger_contact, str(r)
    assert r.seated, str(r)
    assert r.max_penetration < 1e-4, str(r)
    assert r.warnings == 0


@pytest.mark.parametrize("name", [n if n in CORE_PARTS else pytest.param(n, marks=pytest.mark.slow) for n in PARTS])
def test_lateral_offset_beyond_chamfer_does_not_seat(name, parts):
    part = parts[name]
    dx = part.params.get("chamfer", 0.0) + part.clearance + 0.001
    r = press_down(name, start_offset=(dx, 0.0, 0.0, 0.0))
    assert not r.seated, str(r)


@pytest.mark.parametrize("name", YAW_KEYED)
def test_yaw_offset_does_not_seat(name):
    r = press_down(name, start_offset=(0.0, 0.0, 0.0, np.deg2rad(20.0)))
    assert not r.seated, str(r)


@pytest.mark.parametrize("name", POLARISED)
def test_polarised_plug_mates_one_way(name):
    r = press_down(name, start_offset=(0.0, 0.0, 0.0, np.pi))
    assert not r.seated, str(r)


# --- geometry checks -----------------------------------------------------------

def _clear_and_closed(outline: np.ndarray, prims, z: float) -> None:
    """No point of the opening lies in a stave; the wall band around it is covered."""
    poly = sg.Polygon(outline)
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(poly.bounds[:2]) - 3e-3, np.asarray(poly.bounds[2:]) + 3e-3
    pts = rng.uniform(lo, hi, (60000, 2))
    inside = shapely.contains_xy(poly.buffer(-1e-6), pts[:, 0], pts[:, 1])
    assert not points_in_boxes(np.c_[pts[inside], np.full(inside.sum(), z)], prims).any()
    band = poly.buffer(1.5e-3, join_style="mitre").difference(poly.buffer(1e-6))
    wall = shapely.contains_xy(band, pts[:, 0], pts[:, 1])
    assert points_in_boxes(np.c_[pts[wall], np.full(wall.sum(), z)], prims).all()


@pytest.mark.parametrize("name,key", [("dsub_a1", "pocket"), ("dsub_a3", "pocket"), ("amp15", "pocket"),
                                      ("ring_connector", "bore_outline"), ("user_mesh", None)])
def test_staves_leave_the_opening_clear(name, key, parts):
    part = parts[name]
    if key is None:  # user part: the footprint grown by the clearance
        outline = np.asarray(sg.Polygon(part.params["footprint_polygon"]).buffer(
            part.clearance, join_style="mitre").exterior.coords)[:-1]
    else:
        outline = part.params[key]
    _clear_and_closed(outline, part.receptacle.collision, -0.5 * part.insertion_depth)


def test_outline_staves_on_a_grooved_outline():
    # a square with a notch: reflex corners must not push boxes into the opening
    outline = np.array([[-5, -5], [5, -5], [5, -1], [7, -1], [7, 1], [5, 1], [5, 5], [-5, 5]], float) * 1e-3
    _clear_and_closed(outline, outline_wall_staves(outline, 0.01, 3e-3), -0.005)


def test_ring_connector_labels_and_params(parts):
    part = parts["ring_connector"]
    p = part.params
    np.testing.assert_allclose(np.rad2deg(p["groove_angles"]), [10.26, 39.06, 138.60, 174.96, 270.54])
    assert len(p["groove_widths"]) == 5 and len(set(np.round(p["groove_widths"], 6))) == 5  # uneven
    assert p["ring_outer_radius"] == pytest.approx(0.0215)
    assert p["ring_inner_radius"] < p["ring_outer_radius"]
    feats = [v for v in part.receptacle.visuals if v.label == "receptacle_feature"]
    assert len(feats) == 1 and any(v.label == "receptacle" for v in part.receptacle.visuals)
    V = feats[0].mesh.vertices
    r = np.hypot(V[:, 0], V[:, 1])
    assert V[:, 2].max() == pytest.approx(0.0, abs=1e-9)
    assert r.max() == pytest.approx(p["ring_outer_radius"], rel=1e-3)
    # the face excludes the grooves: no face area at a groove centre, face area between grooves
    region = decompose.section(feats[0].mesh, -1e-4)
    r_mid = p["ring_inner_radius"] + 0.5 * p["groove_depth"]
    for a in p["groove_angles"]:
        assert not region.contains(sg.Point(r_mid * np.cos(a), r_mid * np.sin(a)))
    assert region.contains(sg.Point(r_mid * np.cos(1.5), r_mid * np.sin(1.5)))
    assert len(part.receptacle.collision) >= 32 + 1


def test_gear_dimensions(parts):
    p = parts["spur_gear_shaft"]
    assert p.symmetry == 0
    assert p.params["pitch_diameter"] == pytest.approx(0.060)
    assert p.params["tip_diameter"] == pytest.approx(0.064)
    assert p.clearance == pytest.approx(0.0002)
    assert p.grasp.width == pytest.approx(0.064)


def test_nema_blades(parts):
    p = parts["nema_1_15"]
    widths = sorted(float(np.ptp(b[:, 1])) for b in p.params["blades"])
    assert widths[0] == pytest.approx(6.35e-3) and widths[1] > widths[0]  # polarised
    assert all(float(np.ptp(b[:, 0])) == pytest.approx(1.5e-3) for b in p.params["blades"])
    assert p.insertion_depth == pytest.approx(15.9e-3)


@pytest.mark.parametrize("name,dims", [
    ("dsub_a1", {"clearance": -1e-3}), ("dsub_a2", {"chamfer": 5e-3}), ("ring_connector", {"groove_depth": 0.01}),
    ("amp15", {"depth": 0.0}), ("nema_1_15", {"neutral_width": 5e-3}), ("spur_gear_shaft", {"shaft_diameter": 0.016}),
    ("spur_gear_shaft", {"teeth": 5}), ("user_mesh", {"insertion_depth": 0.05}), ("user_mesh", {"clearance": float("nan")}),
])
def test_bad_dimensions_raise(name, dims):
    with pytest.raises(PartError, match=name):
        make_part(name, **dims)


def test_unknown_dimension_raises():
    with pytest.raises(PartError, match="no dimension"):
        make_part("ring_connector", groove_count=4)


# --- user meshes ------------------------------------------------------------------

def test_user_mesh_from_files(tmp_path):
    # an L-section key in millimetres, and a block with its pocket
    L = sg.box(-10, -10, 10, -2).union(sg.box(-10, -10, -2, 10))
    obj = trimesh.creation.extrude_polygon(L, 35.0)
    obj.export(tmp_path / "key.stl")
    block = trimesh.creation.box(extents=(40, 40, 20))
    block.apply_translation([0, 0, -10])
    cutter = trimesh.creation.extrude_polygon(L.buffer(0.3, join_style="mitre"), 22.0)
    cutter.apply_translation([0, 0, -10])
    rec = trimesh.boolean.difference([block, cutter], engine="manifold")
    rec.apply_translation([5, -3, 2])  # anywhere: H is found at the opening
    rec.export(tmp_path / "socket.obj")
    dims = {"object_mesh": str(tmp_path / "key.stl"), "mesh_scale": 0.001}
    part = make_part("user_mesh", **dims)
    assert part.params["n_object_pieces"] >= 3  # non-convex: cut into convex pieces
    assert {p.kind for p in part.obj.collision} >= {"box"}
    r = press_down("user_mesh", part_dims=dims)
    assert r.seated and r.max_penetration < 1e-4, str(r)
    dims["receptacle_mesh"] = str(tmp_path / "socket.obj")
    r = press_down("user_mesh", part_dims=dims)
    assert r.seated and r.max_penetration < 1e-4, str(r)
    r = press_down("user_mesh", part_dims=dims, start_offset=(0.0018, 0.0, 0.0, 0.0))
    assert not r.seated, str(r)


def test_user_mesh_round_part_uses_a_cylinder(tmp_path):
    trimesh.creation.cylinder(radius=0.01, height=0.04, sections=48).export(tmp_path / "pin.stl")
    part = make_part("user_mesh", object_mesh=str(tmp_path / "pin.stl"), symmetry=0)
    assert "cylinder" in {p.kind for p in part.obj.collision}
    assert part.symmetry == 0


def test_user_mesh_bad_files_raise(tmp_path):
    missing = tmp_path / "missing.stl"
    with pytest.raises(PartError, match="missing.stl"):
        make_part("user_mesh", object_mesh=str(missing))
    garbage = tmp_path / "garbage.stl"
    garbage.write_text("this is not a mesh")
    with pytest.raises(PartError, match="garbage.stl"):
        make_part("user_mesh", object_mesh=str(garbage))
    sheet = trimesh.Trimesh(vertices=[[0, 0, 0], [0.02, 0, 0], [0.02, 0.02, 0], [0, 0.02, 0]], faces=[[0, 1, 2], [0, 2, 3]])
    sheet.export(tmp_path / "sheet.stl")
    with pytest.raises(PartError, match="sheet.stl"):
        make_part("user_mesh", object_mesh=str(tmp_path / "sheet.stl"))
    trimesh.creation.box(extents=(20, 20, 40)).export(tmp_path / "mm.stl")
    with pytest.raises(PartError, match="mesh_scale=0.001"):
        make_part("user_mesh", object_mesh=str(tmp_path / "mm.stl"))
    solid = tmp_path / "solid.stl"
    trimesh.creation.box(extents=(0.02, 0.02, 0.04)).export(solid)
    with pytest.raises(PartError, match="no opening"):
        make_part("user_mesh", object_mesh=str(solid), receptacle_mesh=str(solid))


def test_decompose_doctests():
    assert doctest.testmod(decompose).failed == 0


def test_convex_pieces_cover_the_shape():
    shapes = [sg.box(-1, -1, 1, -0.2).union(sg.box(-1, -1, -0.2, 1)),  # L (rectilinear)
              sg.Point(0, 0).buffer(1.0).difference(sg.Point(0, 0).buffer(0.5)),  # ring (hole)
              sg.Polygon([(0, 0), (2, 0), (1, 0.5), (2, 1), (0, 1)])]  # notched, not rectilinear
    for shape in shapes:
        pieces = decompose.convex_pieces_2d(shape, simplify=0.0)
        polys = [sg.Polygon(p) for p in pieces]
        assert all(p.area == pytest.approx(p.convex_hull.area) for p in polys)
        assert sum(p.area for p in polys) == pytest.approx(shape.area, rel=1e-9)
        assert shapely.ops.unary_union(polys).symmetric_difference(shape).area < 1e-9
