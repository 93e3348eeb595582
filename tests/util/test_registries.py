"""The part registry is a percept.util Registry: one error style, registration and removal."""
import pytest

from percept.sim.parts import PARTS, PartError, make_part, part_names, register_part
from percept.sim.parts.dlr import round_peg_round_hole
from percept.util.registry import Registry


def test_parts_live_in_the_shared_registry():
    assert isinstance(PARTS, Registry)
    assert part_names() == PARTS.names()
    assert {"round_peg_round_hole", "dsub_a1", "ring_connector", "user_mesh"} <= set(part_names())
    with pytest.raises(KeyError, match=r"unknown part 'nope'; valid part names: .*dsub_a1.*round_peg_round_hole"):
        make_part("nope")


def test_register_part_adds_a_builder_and_refuses_a_second_one_under_its_name():
    def thin_peg(peg_diameter: float = 0.02):
        return round_peg_round_hole(peg_diameter=peg_diameter, hole_diameter=peg_diameter + 0.0004)

    register_part("thin_peg", thin_peg)
    try:
        register_part("thin_peg", thin_peg)  # the same builder again: a re-imported plug-in
        assert "thin_peg" in part_names()
        assert make_part("thin_peg", peg_diameter=0.018).clearance == pytest.approx(0.0002)
        with pytest.raises(PartError, match="peg_diametr"):
            make_part("thin_peg", peg_diametr=0.018)
        with pytest.raises(ValueError, match="part 'thin_peg' is already registered"):
            register_part("thin_peg", lambda: None)
        with pytest.raises(ValueError, match="already registered"):
            register_part("dsub_a1", thin_peg)
    finally:
        assert PARTS.remove("thin_peg") is thin_peg
    assert "thin_peg" not in part_names()
    with pytest.raises(KeyError, match="valid part names"):
        PARTS.remove("thin_peg")
