"""The symmetry-aware error metric (percept.sim.success.final_errors / rotation_error)."""
import numpy as np
import pytest

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x, rot_z
from percept.sim.parts import make_part
from percept.sim.success import final_errors, rotation_error


def _posed(part, R=np.eye(3), t=(0.0, 0.0, 0.0)):
    """The object pose T_HO: the seated pose moved by (R, t) in the seated-object frame."""
    return part.T_HO_seated @ make_pose(R, t)


@pytest.fixture(scope="module")
def square():
    p = make_part("square_peg_square_hole")
    assert p.symmetry == 4
    return p


@pytest.mark.parametrize("deg, expected", [(0, 0), (90, 0), (180, 0), (-90, 0), (45, 45), (30, 30), (60, 30), (100, 10)])
def test_four_fold_part_rotation_error_is_modulo_90_degrees(square, deg, expected):
    e = final_errors(square, _posed(square, rot_z(np.deg2rad(deg))))
    assert e["rot_err_deg"] == pytest.approx(expected, abs=1e-6)
    assert abs(e["yaw_err_deg"]) == pytest.approx(expected, abs=1e-6)
    assert e["pos_err_mm"] == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize("name", ["dsub_a1", "amp15"])
def test_polarised_part_is_not_symmetric(name):
    part = make_part(name)
    assert part.symmetry == 1
    for deg in (45, 90, 180):
        assert final_errors(part, _posed(part, rot_z(np.deg2rad(deg))))["rot_err_deg"] == pytest.approx(deg, abs=1e-6)


def test_round_part_counts_only_the_tilt():
    part = make_part("round_peg_round_hole")
    assert part.symmetry == 0
    assert final_errors(part, _posed(part, rot_z(1.0)))["rot_err_deg"] == pytest.approx(0, abs=1e-9)
    tilted = _posed(part, rot_z(0.7) @ rot_x(np.deg2rad(3.0)))
    assert np.rad2deg(rotation_error(part, tilted)) == pytest.approx(3.0, abs=1e-6)


def test_combined_tilt_and_yaw_on_a_four_fold_part(square):
    # Turned 90 deg (a symmetric copy) and tilted 2 deg: only the tilt is an error.
    T = _posed(square, rot_z(np.pi / 2) @ rot_x(np.deg2rad(2.0)))
    assert final_errors(square, T)["rot_err_deg"] == pytest.approx(2.0, abs=1e-6)


def test_translation_fields(square):
    e = final_errors(square, _posed(square, t=(0.003, -0.004, 0.002)))
    assert e["pos_err_mm"] == pytest.approx(np.sqrt(9 + 16 + 4))
    assert e["lateral_err_mm"] == pytest.approx(5.0)
    assert e["depth_remaining_mm"] == pytest.approx(2.0)
    assert e["insertion_depth_mm"] == pytest.approx(1e3 * square.insertion_depth - 2.0)


def test_runner_uses_the_sim_metric(square):
    from percept.eval import runner

    T = _posed(square, rot_z(np.deg2rad(100)), (0.001, 0.0, 0.0))
    assert runner.final_errors(square, T) == final_errors(square, T)


def test_gear_is_seated_either_way_up_and_nothing_else_upside_down():
    """PartPair.flip: the plain spur gear turned over is the same solid, so seated on its other
    face it is seated (errors zero); 1 mm high or 2 deg tilted that way up it is not; every
    part without a flip is never seated upside down."""
    from percept.geometry.se3 import inv_pose
    from percept.sim.parts import part_names
    from percept.sim.success import is_seated, upright

    gear = make_part("spur_gear_shaft")
    F = np.asarray(gear.flip)
    over = gear.T_HO_seated @ inv_pose(F)  # O on the top face, z down: the same solid where a seated gear is
    assert over[2, 2] < -0.999 and is_seated(gear, over)
    assert np.allclose(upright(gear, over), gear.T_HO_seated)
    e = final_errors(gear, over)
    assert e["pos_err_mm"] == pytest.approx(0, abs=1e-9) and e["rot_err_deg"] == pytest.approx(0, abs=1e-6)
    assert not is_seated(gear, over @ make_pose(t=[0.0, 0.0, -1e-3]))  # O's z points down: 1 mm high
    assert not is_seated(gear, gear.T_HO_seated @ make_pose(rot_x(np.deg2rad(2.0))) @ inv_pose(F))
    for name in part_names():
        part = make_part(name)
        if part.flip is None:
            assert not is_seated(part, part.T_HO_seated @ make_pose(rot_x(np.pi))), name
