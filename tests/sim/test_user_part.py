"""User parts from mesh files: clear errors for bad files, clearance and seated depth checked
against the meshes, a stop in through-holes, mating outlines, and the documented Hydra override."""
from __future__ import annotations

import inspect
import re

import numpy as np
import pytest
import shapely.geometry as sg
import trimesh
import yaml

from percept.eval.catalog import CONFIG_ROOT
from percept.sim.parts import PartError, make_part
from percept.sim.parts import decompose, user
from percept.sim.testing import press_down

KEY = sg.box(-10, -10, 10, 10)  # mm: a 20 mm square key, 35 mm tall


def _socket(hole, depth: float, thick: float = 20.0, through: bool = False) -> trimesh.Trimesh:
    """A 40 x 40 mm block ``thick`` tall (top at z=0) with ``hole`` cut ``depth`` deep (or through)."""
    block = trimesh.creation.box(extents=(40, 40, thick))
    block.apply_translation([0, 0, -thick / 2])
    h = thick + 2 if through else depth
    cutter = trimesh.creation.extrude_polygon(hole, h + 1)
    cutter.apply_translation([0, 0, -h])
    return trimesh.boolean.difference([block, cutter], engine="manifold")


@pytest.fixture
def files(tmp_path):
    trimesh.creation.extrude_polygon(KEY, 35.0).export(tmp_path / "key.stl")
    opening = KEY.buffer(0.3, join_style="mitre")
    _socket(opening, 10.0).export(tmp_path / "blind.stl")
    _socket(opening, 0.0, thick=12.0, through=True).export(tmp_path / "through.stl")
    return tmp_path


def _dims(files, receptacle=None, **kw):
    d = {"object_mesh": str(files / "key.stl"), "mesh_scale": 0.001, **kw}
    if receptacle:
        d["receptacle_mesh"] = str(files / receptacle)
    return d


# --- files -------------------------------------------------------------------------

@pytest.mark.parametrize("content", [b"\x00" * 300, bytes(range(256)) * 9, b""], ids=["truncated", "binary", "empty"])
def test_corrupt_stl_names_the_file_and_the_fault(tmp_path, content):
    good = trimesh.creation.box(extents=(0.02, 0.02, 0.04)).export(file_type="stl")
    path = tmp_path / "broken.stl"
    path.write_bytes(good[:84] + content if content else b"")
    with pytest.raises(PartError) as e:
        make_part("user_mesh", object_mesh=str(path))
    msg = str(e.value)
    assert "broken.stl" in msg and "not a valid STL" in msg
    assert "module" not in msg and "charset" not in msg


def test_valid_stl_files_still_load(tmp_path):
    box = trimesh.creation.box(extents=(0.02, 0.02, 0.04))
    box.export(tmp_path / "bin.stl")
    (tmp_path / "ascii.stl").write_bytes(box.export(file_type="stl_ascii").encode())
    for name in ("bin.stl", "ascii.stl"):
        assert user.load_mesh(tmp_path / name).volume == pytest.approx(0.02 * 0.02 * 0.04)


# --- clearance ------------------------------------------------------------------------

def test_declared_clearance_is_checked_against_the_meshes(files):
    with pytest.raises(PartError, match=r"clearance=5\.000 mm.*0\.300 mm per side") as e:
        make_part("user_mesh", **_dims(files, "blind.stl", clearance=0.005))
    assert "blind.stl" in str(e.value) and "key.stl" in str(e.value)
    part = make_part("user_mesh", **_dims(files, "blind.stl", clearance=0.0003))
    assert part.clearance == pytest.approx(0.0003)
    measured = make_part("user_mesh", **_dims(files, "blind.stl"))  # undeclared: measured
    assert measured.clearance == pytest.approx(0.0003, abs=1e-6)


def test_object_wider_than_the_opening_raises(files):
    _socket(KEY.buffer(-0.2, join_style="mitre"), 10.0).export(files / "tight.stl")
    with pytest.raises(PartError, match="does not go into its opening"):
        make_part("user_mesh", **_dims(files, "tight.stl"))


def test_chamfered_entry_does_not_count_as_clearance(files):
    block = _socket(KEY.buffer(0.3, join_style="mitre"), 10.0)
    lead = trimesh.creation.extrude_polygon(KEY.buffer(1.5, join_style="mitre"), 1.5)
    lead.apply_translation([0, 0, -1.0])
    trimesh.boolean.difference([block, lead], engine="manifold").export(files / "counterbored.stl")
    part = make_part("user_mesh", **_dims(files, "counterbored.stl"))
    assert part.clearance == pytest.approx(0.0003, abs=1e-6)


# --- seated depth -------------------------------------------------------------------

def test_through_hole_needs_a_declared_depth(files):
    with pytest.raises(PartError, match=r"goes through.*declare insertion_depth") as e:
        make_part("user_mesh", **_dims(files, "through.stl"))
    assert "through.stl" in str(e.value)
    with pytest.raises(PartError, match="deeper than its through-hole"):
        make_part("user_mesh", **_dims(files, "through.stl", insertion_depth=0.02))


def test_through_hole_gets_a_stop_at_the_declared_depth(files):
    dims = _dims(files, "through.stl", insertion_depth=0.008)
    r = press_down("user_mesh", part_dims=dims, overtravel=0.003)  # pushed on: the stop holds it at 8 mm
    assert r.seated and r.max_penetration < 1e-4, str(r)
    part = make_part("user_mesh", **dims)
    assert part.insertion_depth == pytest.approx(0.008) and part.params["stop_plate"]
    assert [v.name for v in part.receptacle.visuals] == ["receptacle", "stop"]
    assert part.receptacle.visuals[1].mesh.bounds[1, 2] == pytest.approx(-0.008)


def test_blind_pocket_depth_is_measured_and_checked(files):
    part = make_part("user_mesh", **_dims(files, "blind.stl"))
    assert part.insertion_depth == pytest.approx(0.010, abs=1e-6)
    with pytest.raises(PartError, match=r"insertion_depth=6\.000 mm.*at 10\.000 mm"):
        make_part("user_mesh", **_dims(files, "blind.stl", insertion_depth=0.006))
    assert "floor" in part.params["insertion_depth_from"]


def test_shoulder_on_the_top_face_is_the_stop(files):
    flanged = trimesh.creation.extrude_polygon(KEY, 35.0).union(
        trimesh.creation.extrude_polygon(sg.box(-14, -14, 14, 14), 29.0).apply_translation([0, 0, 6.0]))
    flanged.export(files / "flanged.stl")
    dims = {**_dims(files, "blind.stl"), "object_mesh": str(files / "flanged.stl")}
    part = make_part("user_mesh", **dims)
    assert part.insertion_depth == pytest.approx(0.006, abs=1e-6)
    assert "shoulder" in part.params["insertion_depth_from"]
    with pytest.raises(PartError, match="declared insertion_depth=10.000 mm"):
        make_part("user_mesh", **dims, insertion_depth=0.010)


def test_tip_chamfer_rests_on_a_narrowing(files):
    # the pocket narrows 10 mm down by 0.2 mm per side (into the key, less than its 0.5 mm
    # chamfer): the bevelled tip goes 0.3 mm past the step before it touches
    pocket = _socket(KEY.buffer(0.3, join_style="mitre"), 10.0)
    lower = trimesh.creation.extrude_polygon(KEY.buffer(-0.2, join_style="mitre"), 6.0)
    lower.apply_translation([0, 0, -15.0])
    trimesh.boolean.difference([pocket, lower], engine="manifold").export(files / "stepped.stl")
    dims = _dims(files, "stepped.stl")
    part = make_part("user_mesh", **dims)
    assert part.insertion_depth == pytest.approx(0.0103, abs=2e-5)  # to the 0.01 mm overlap tolerance
    assert "narrowing" in part.params["insertion_depth_from"]
    assert part.clearance == pytest.approx(0.0003, abs=1e-6)  # measured above the narrowing
    r = press_down("user_mesh", part_dims=dims)
    assert r.seated and r.max_penetration < 1e-4, str(r)


def test_band_levels_keep_exact_heights():
    # a 10.1 mm step: the levels (and so the collision prisms and the seated depth) keep it
    step = trimesh.creation.extrude_polygon(sg.box(-0.01, -0.01, 0.01, 0.01), 0.0101).union(
        trimesh.creation.extrude_polygon(sg.box(-0.005, -0.005, 0.005, 0.005), 0.03))
    np.testing.assert_allclose(decompose.band_levels(step), [0.0, 0.0101, 0.03], atol=1e-12)


# --- mating outlines ------------------------------------------------------------------

def _inside_with_gap(mating, gap):
    peg = sg.MultiPolygon([sg.Polygon(p) for p in mating.peg]).buffer(0)
    hole = sg.MultiPolygon([sg.Polygon(h) for h in mating.hole]).buffer(0)
    assert peg.within(hole)
    assert hole.boundary.distance(peg) == pytest.approx(gap, abs=2e-6)
    for p in (*mating.peg, *mating.hole):
        assert sg.LinearRing(p).is_ccw


def test_mating_outlines_for_generated_and_mesh_receptacles(files):
    example = make_part("user_mesh")
    assert example.mating is not None and example.mating.moving == "peg"
    _inside_with_gap(example.mating, example.clearance)
    t = sg.Polygon(example.params["footprint_polygon"])
    assert sg.Polygon(example.mating.peg[0]).symmetric_difference(t).area < 1e-9
    mesh = make_part("user_mesh", **_dims(files, "blind.stl"))
    _inside_with_gap(mesh.mating, 0.0003)
    assert sg.Polygon(mesh.mating.hole[0]).area == pytest.approx(0.0206 ** 2, rel=1e-4)


# --- configs/task/user_mesh.yaml ------------------------------------------------------

TASK_YAML = CONFIG_ROOT / "task" / "user_mesh.yaml"


def test_task_file_declares_every_dimension():
    dims = yaml.safe_load(TASK_YAML.read_text())["env"]["scene"]["part_dims"]
    assert set(dims) == set(inspect.signature(user.user_mesh).parameters)
    assert all(v is None for v in dims.values())
    make_part("user_mesh", **dims)  # null = the builder's default


def test_documented_override_works_as_written(files):
    from hydra import compose, initialize_config_dir

    from percept.eval.catalog import Catalog
    from percept.eval.cli import resolve_suite
    from percept.sim.config import env_config_from_dict

    comments = " ".join(line for line in TASK_YAML.read_text().splitlines() if line.startswith("#"))
    args = ["suite=adhoc", "cell.task=user_mesh"] + re.findall(r"(\+suite\.tasks\.user_mesh\.\S+=\S+)", comments)
    assert "suite=adhoc cell.task=user_mesh" in comments, comments
    assert any(a.startswith("+suite.tasks.user_mesh.env.scene.part_dims.object_mesh=") for a in args), comments
    args = [a.replace("/path/part.stl", str(files / "key.stl")) for a in args]
    with initialize_config_dir(config_dir=str(CONFIG_ROOT), version_base="1.3"):
        cfg = compose(config_name="eval", overrides=args)
    (cell,) = resolve_suite(cfg, Catalog()).cells
    scene = env_config_from_dict(cell.task.env).scene
    assert scene.part_dims["object_mesh"] == str(files / "key.stl")
    part = make_part(scene.part, **scene.part_dims)
    assert part.params["object_mesh"] == str(files / "key.stl") and part.params["mesh_scale"] == 0.001
