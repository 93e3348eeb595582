"""Capture range of the ring connector (issue 11 item 1): keyed A seats in grooved B from a
yaw error of 2 deg and a lateral error of 0.5 mm under a guarded 30 N press, while a key
over the wrong groove or a yaw past the keyway play stays on B's face. The table these
cases come from is in the docstring of :mod:`percept.sim.parts.ring`."""
from __future__ import annotations

import numpy as np
import pytest

from percept.sim.parts import make_part
from percept.sim.success import penetration_limit
from percept.sim.testing import press_down

FAR = 0.1  # m: set-point this far below the seated pose; the guard sets the force
slow = pytest.mark.slow


@pytest.fixture(scope="module")
def ring():
    return make_part("ring_connector")


def _press(dx_mm: float, dy_mm: float, yaw_deg: float, force: float = 30.0):
    return press_down("ring_connector", start_offset=(dx_mm * 1e-3, dy_mm * 1e-3, 0.0, np.deg2rad(yaw_deg)),
                      overtravel=FAR, max_force=force, hold_steps=20)


def test_keyway_play_covers_two_degrees(ring):
    # the rigid outlines themselves: keys 0.75 mm narrower per side than their grooves
    assert np.rad2deg(ring.yaw_limit) > 2.2
    assert ring.lateral_limit == pytest.approx(0.2e-3, abs=0.01e-3)  # the insert still locates to 0.2 mm


@pytest.mark.parametrize("dx,dy,yaw", [
    (0.0, 0.0, 2.0), (0.5, 0.0, 0.0),
    pytest.param(0.0, 0.0, -2.0, marks=slow), pytest.param(0.0, 0.5, 0.0, marks=slow),
    pytest.param(-0.5, 0.0, 0.0, marks=slow), pytest.param(0.0, -0.5, 0.0, marks=slow),
    pytest.param(1.0, 0.0, 0.0, marks=slow), pytest.param(0.5, 0.0, 2.0, marks=slow),
    pytest.param(0.0, 0.5, -2.0, marks=slow)])
def test_seats_within_capture_range(dx, dy, yaw, ring):
    # before the keyway play and the 128-sided chamfer: 2 deg and 0.5 mm both hung on B's face
    r = _press(dx, dy, yaw)
    assert r.seated and r.warnings == 0, str(r)
    assert r.max_penetration <= min(0.05e-3, 0.25 * ring.clearance), str(r)


@pytest.mark.parametrize("yaw", [36.0, pytest.param(28.8, marks=slow), pytest.param(10.0, marks=slow),
                                 pytest.param(3.0, marks=slow), pytest.param(-3.0, marks=slow)])
def test_wrong_groove_or_past_the_play_stays_on_the_face(yaw, ring):
    # 28.8 deg puts key 0 over groove 1; 36 deg is one groove spacing of a regular ring
    r = _press(0.0, 0.0, yaw, force=40.0)
    assert not r.seated and r.depth_remaining > 0.5 * ring.insertion_depth, str(r)
    assert r.max_penetration <= penetration_limit(ring), str(r)
