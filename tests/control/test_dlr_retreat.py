"""Retreat and retry of dlr_pf (percept/control/dlr_retreat.py): when it starts, where it goes,
when the path restarts."""
import numpy as np

from percept.control.dlr_retreat import Retreat, RetreatPolicy
from percept.geometry.se3 import make_pose


def _at(x, y, z):
    return make_pose(np.eye(3), [x, y, z])


def test_no_progress_before_the_last_segment_starts_one_retreat():
    home = _at(-0.12, 0.0, 0.25)
    r = Retreat(RetreatPolicy(after_s=3.0, max_retries=1), home, np.array([0.0, 0.0, 1.0]))
    stuck = _at(0.0, 0.0, 0.07)
    for k in range(10):  # advancing every step: never
        assert not r.progress(0.2 * k, k, False, stuck)
    t = 1.8  # index 9 first seen
    assert not r.progress(t + 2.9, 9, False, stuck)
    assert r.progress(t + 3.1, 9, False, stuck) and r.active and r.retries == 1
    # lift straight up the hole axis first, then home
    assert np.allclose(r.goal(stuck)[:3, 3], [0.0, 0.0, 0.10])
    assert np.allclose(r.goal(_at(0.0, 0.0, 0.098))[:3, 3], home[:3, 3])
    assert np.allclose(r.goal(stuck)[:3, 3], home[:3, 3])  # the lift is not revisited


def test_the_path_restarts_only_home_with_the_blob_seen_and_retries_are_capped():
    home = _at(-0.12, 0.0, 0.25)
    r = Retreat(RetreatPolicy(after_s=1.0, max_retries=1, blob_steps=3), home, np.array([0.0, 0.0, 1.0]))
    r.progress(0.0, 5, False, home)
    assert r.progress(1.5, 5, False, home)
    away = _at(-0.05, 0.0, 0.2)
    assert not r.observe(True, away, 1.7) and not r.observe(True, away, 1.9)  # not home yet
    assert not r.observe(True, home, 2.1) and not r.observe(False, home, 2.3)  # the streak breaks
    assert not r.observe(True, home, 2.5) and not r.observe(True, home, 2.7)
    assert r.observe(True, home, 2.9) and not r.active
    # the next stall: no retries left
    r.progress(3.0, 0, False, home)
    assert not r.progress(10.0, 0, False, home) and not r.active


def test_the_approach_and_the_last_segment_never_retreat():
    r = Retreat(RetreatPolicy(after_s=1.0), _at(0, 0, 0.2), np.array([0.0, 0.0, 1.0]))
    r.progress(0.0, 0, False, _at(0, 0, 0))  # the approach to the first frame takes seconds
    assert not r.progress(7.0, 0, False, _at(0, 0, 0))
    r.progress(8.0, 40, True, _at(0, 0, 0))
    assert not r.progress(28.0, 40, True, _at(0, 0, 0))
