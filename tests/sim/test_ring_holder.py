"""The ring connector's B stands in a fixture whose jaws are solid: a part swung wide lands
on a jaw instead of sinking through it to the table."""
from percept.sim.parts import make_part
from percept.sim.parts.ring import HOLDER_DROP, JAW_T
from percept.sim.testing import press_down


def test_holder_is_drawn_and_in_the_footprint():
    part = make_part("ring_connector")
    labels = [v.name for v in part.receptacle.visuals]
    assert "holder" in labels
    r_out = part.params["ring_outer_radius"]
    assert part.footprint[0] >= r_out + JAW_T - 1e-9  # distractors keep clear of the jaws


def test_part_over_a_jaw_lands_on_it():
    part = make_part("ring_connector")
    r_out = part.params["ring_outer_radius"]
    # A's tip centre over the outer edge of the +x jaw: A misses B entirely (its insert
    # radius is below 17 mm) and meets only the jaw top, HOLDER_DROP below B's face.
    r = press_down("ring_connector", start_offset=(r_out + JAW_T + 14e-3, 0.0, 0.0, 0.0), overtravel=0.02,
                   max_force=20.0, hold_steps=10)
    assert not r.seated, str(r)
    expected = part.insertion_depth - HOLDER_DROP  # tip resting on the jaw top
    assert abs(r.depth_remaining - expected) < 0.5e-3, str(r)
    assert r.peak_force > 10.0, str(r)  # it pressed on something solid
