"""Contacts stay rigid through impacts (issue 7 item 1): parts that land fast, that slip off a
rim under a 40 N guarded press and hit the walls, or that wedge and pivot in the grasp sink
no deeper than min(0.05 mm, clearance / 4). Each case is one that sank 0.05-0.6 mm with
whole 1 ms steps (:class:`percept.sim.impacts.ImpactStepper` splits them now); measured before
and after in the comments."""
from __future__ import annotations

import numpy as np
import pytest

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_y
from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.parts import make_part, part_names
from percept.sim.scene import SceneConfig
from percept.sim.testing import press_down

FAR = 0.1  # m: set-point this far below the seated pose; the guard (max_force) sets the force
slow = pytest.mark.slow


def _rated(name: str) -> float:
    return min(0.05e-3, 0.25 * make_part(name).clearance)


def _check(r, name: str) -> None:
    assert r.warnings == 0, str(r)
    assert r.max_penetration <= _rated(name), f"{r} (rated {_rated(name) * 1e3:.3f} mm)"


# 80 mm/s set-point, then 40 N: DLR pegs sank 0.047-0.049 mm (rated 0.025), the gear 0.056.
# Every part under -m slow; the default run has the square peg's landing, with and without
# sub-stepping, in test_substeps_only_where_fast.
@pytest.mark.parametrize("name", [pytest.param(n, marks=slow) for n in part_names()])
def test_landing_at_80mm_s(name):
    r = press_down(name, step=0.004, overtravel=FAR, max_force=40.0, hold_steps=20)
    assert r.seated, str(r)
    _check(r, name)


# The square peg pivoting in the grasp about the finger axis wedges in its hole at 4-24 deg
# and snaps: 0.123 / 0.088 / 0.095 mm before, against clearance / 4 = 0.025 mm
@pytest.mark.parametrize("tilt_deg,dx_mm", [(4.5, 1.0), pytest.param(6.0, 2.0, marks=slow),
                                            pytest.param(3.0, -2.0, marks=slow)])
def test_wedged_square_peg(tilt_deg, dx_mm):
    r = press_down("square_peg_square_hole", in_hand=make_pose(rot_y(np.deg2rad(tilt_deg)), [dx_mm * 1e-3, 0, 0]),
                   overtravel=FAR, max_force=40.0, hold_steps=20)
    assert not r.seated and r.depth_remaining > 0.03, str(r)  # a rigid peg jams there
    _check(r, "square_peg_square_hole")


# 0.5 deg past the rigid yaw limit the chamfer slips and the part falls into the pocket at
# 0.2-0.5 m/s, rattling between its walls: amp15 0.197 mm, dsub_a1 0.135 mm before
@pytest.mark.parametrize("name", ["amp15", pytest.param("dsub_a1", marks=slow), pytest.param("dsub_a3", marks=slow),
                                  pytest.param("square_peg_square_hole", marks=slow),
                                  pytest.param("nema_1_15", marks=slow)])
def test_pressed_past_the_yaw_limit(name):
    part = make_part(name)
    r = press_down(name, start_offset=(0.0, 0.0, 0.0, part.yaw_limit + np.deg2rad(0.5)), overtravel=FAR,
                   max_force=40.0, hold_steps=20)
    _check(r, name)


def test_substeps_only_where_fast():
    """A press at 10 mm/s runs (almost) whole steps; a landing at 80 mm/s splits, and with
    sub-stepping off (the old world) the same landing sinks past the rating."""
    def run(sink: float, step: float) -> tuple[int, float]:
        env = InsertionEnv(EnvConfig(scene=SceneConfig(part="square_peg_square_hole", impact_sink=sink)))
        try:
            obs = env.reset(0)
            T = obs.T_BE.copy()
            for _ in range(int(0.075 / step) + 10):  # 10 mm approach + 60 mm deep + 5 mm spring
                T[2, 3] -= step
                env.step(Command(T.copy(), 0.0))
            return env.stepper.substeps, env.info().peak_penetration
        finally:
            env.close()

    rated = _rated("square_peg_square_hole")
    n_slow, _ = run(1e-5, 0.0005)
    assert n_slow <= 20, n_slow  # of 8000 steps
    n_fast, pen = run(1e-5, 0.004)
    assert n_fast > 0 and pen <= rated, (n_fast, pen)
    n_off, pen_off = run(0.0, 0.004)
    assert n_off == 0 and pen_off > rated, pen_off  # 0.047 mm with whole steps


def test_invalid_sub_stepping_is_refused():
    with pytest.raises(ValueError, match="impact_sink"):
        SceneConfig(impact_sink=-1e-5)
    with pytest.raises(ValueError, match="max_substeps"):
        SceneConfig(max_substeps=0)
