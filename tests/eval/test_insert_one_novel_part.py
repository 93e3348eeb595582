"""Insert-One on a novel part given only as mesh files (issue 12 item 8): a hexagonal peg (OBJ,
millimetres) and its socket (STL, 0.35 mm clearance, 10 mm deep), a shape no builder in
percept makes, go through the user-part path; the demo tool records the one-shot demo into a
tmp file and the unchanged ``insert_one`` controller inserts it through the harness from the
in-hand start moved 4 / 3 / 5 mm and 5.7 deg off the demo. Adversary: the socket turned 30 deg
about its axis (a hexagon's worst yaw, which the robot cannot know: the method copies the
demonstrated pose) must fail; turned 60 deg (the same hexagon) it must succeed again.
~30 s in all (the 30 deg episode searches until it gives up), hence slow."""
from __future__ import annotations

import numpy as np
import pytest
import shapely.geometry as sg
import trimesh

pytestmark = pytest.mark.slow

R_MM, HEIGHT_MM, GAP_MM, DEPTH_MM = 9.0, 36.0, 0.35, 10.0
START = [0.004, -0.003, 0.005, 0.1]  # m, m, m, rad: the in-hand start's offset from the demo pose


def _hexagon(r: float) -> sg.Polygon:
    return sg.Polygon([(r * np.cos(a), r * np.sin(a)) for a in np.arange(6) * np.pi / 3])


@pytest.fixture(scope="module")
def hex_task(tmp_path_factory):
    """(part dims, demo file) of the hexagonal peg and socket."""
    from percept.control.insert_one_align import save_demo
    from percept.eval.insert_one_demo import controller_tracker, demo_env_dict, record_demo
    from percept.eval.runner import deep_merge

    d = tmp_path_factory.mktemp("hex")
    peg = _hexagon(R_MM)
    trimesh.creation.extrude_polygon(peg, HEIGHT_MM).export(d / "hex_peg.obj")
    block = trimesh.creation.box(extents=(40.0, 40.0, 20.0))
    block.apply_translation([0.0, 0.0, -10.0])
    pocket = trimesh.creation.extrude_polygon(peg.buffer(GAP_MM, join_style="mitre"), DEPTH_MM + 1.0)
    pocket.apply_translation([0.0, 0.0, -DEPTH_MM])
    trimesh.boolean.difference([block, pocket], engine="manifold").export(d / "hex_socket.stl")
    dims = {"object_mesh": str(d / "hex_peg.obj"), "receptacle_mesh": str(d / "hex_socket.stl"),
            "mesh_scale": 0.001, "symmetry": 6}
    demo = record_demo(deep_merge(demo_env_dict("user_mesh"), {"scene": {"part_dims": dims}}),
                       tracker=controller_tracker("insert_one"))
    save_demo(d / "demo.json", demo)
    return dims, demo, str(d / "demo.json")


def _episode(dims: dict, demo_path: str, yaw_deg: float | None) -> dict:
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, episode_seed, run_episode

    cat = Catalog(tasks={"user_mesh": {"env": {"scene": {"part_dims": dims}, "start_offset": START}}},
                  controllers={"insert_one": {"params": {"demo": demo_path}}},
                  perturbations={"turned": {"effects": {"yaw_offset": {"deg": yaw_deg or 0.0}}}})
    pert = cat.perturb("turned" if yaw_deg is not None else "none")
    return run_episode(EpisodeJob(cat.task("user_mesh"), cat.controller("insert_one"), pert, 0,
                                  episode_seed(0, "user_mesh", 0), "fp"))


def test_the_meshes_make_the_part_and_the_demo(hex_task):
    from percept.sim.parts import make_part

    dims, demo, _ = hex_task
    part = make_part("user_mesh", **dims)
    assert part.clearance == pytest.approx(GAP_MM * 1e-3, abs=2e-5)  # measured from the meshes
    assert part.insertion_depth == pytest.approx(DEPTH_MM * 1e-3, abs=2e-4)
    assert demo.part == "user_mesh" and demo.score > 0.5
    assert 0.005 < demo.clearance_m < 0.02  # held above the opening, as the env's approach height


def test_insert_one_inserts_the_novel_part(hex_task):
    dims, _, path = hex_task
    rec = _episode(dims, path, None)
    assert rec["success"], rec["failure"]
    e_c = rec["trace"]["e_c"]
    assert e_c[0] > 0.05 and e_c[-1] < 0.2 * e_c[0]  # the alignment had work to do, and did it
    assert "drop_mm" in rec["trace"]


def test_a_socket_turned_by_half_a_hexagon_sector_fails_and_a_whole_sector_does_not(hex_task):
    dims, _, path = hex_task
    rec = _episode(dims, path, 30.0)
    assert not rec["success"] and rec["failure"] == "not_seated"
    rec = _episode(dims, path, 60.0)
    assert rec["success"], rec["failure"]
