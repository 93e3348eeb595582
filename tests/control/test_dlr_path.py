"""The tilt-and-align path (seed Table 1) and the adaptive executor of Algorithm 3."""
from __future__ import annotations

import numpy as np
import pytest

from percept.control.path import TILT_AND_ALIGN, AdaptivePathExecutor, interpolate_path, row_to_pose
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_z, rotation_angle


def test_interpolation_density_and_end_points():
    T = interpolate_path(TILT_AND_ALIGN)
    assert np.allclose(T[0], row_to_pose(TILT_AND_ALIGN[0])) and np.allclose(T[-1], row_to_pose(TILT_AND_ALIGN[-1]))
    for a, b in zip(T[:-1], T[1:]):
        assert np.linalg.norm(b[:3, 3] - a[:3, 3]) <= 2e-3 + 1e-12  # 0.5 points/mm
        # 1 point/deg per Euler angle: two angles changing together give at most sqrt(2) deg
        assert rotation_angle(a[:3, :3].T @ b[:3, :3]) <= np.deg2rad(np.sqrt(2.0)) + 1e-9
    # every table row is one of the frames
    for row in TILT_AND_ALIGN:
        assert min(np.abs(t - row_to_pose(row)).max() for t in T) < 1e-12
    assert len(interpolate_path(TILT_AND_ALIGN, points_per_mm=1.0)) > len(T)
    with pytest.raises(ValueError):
        interpolate_path([[0, 0, 0]])


def test_positive_tilt_lowers_the_minus_x_edge():
    T = row_to_pose([0, 0, 0, 0, 10, 0])
    r = 0.0395
    left, right = T[:3, :3] @ [-r, 0, 0], T[:3, :3] @ [r, 0, 0]
    assert left[2] == pytest.approx(-r * np.sin(np.deg2rad(10)))
    assert right[2] > 0
    # row 2: the lowest point of the tilted peg is inside the 79.1 mm hole, below the rim
    T2 = row_to_pose(TILT_AND_ALIGN[1])
    low = T2[:3, 3] + T2[:3, :3] @ [-r, 0, 0]
    assert abs(low[0]) < 0.0395 and low[2] < 0


def test_executor_waits_advances_and_stays_on_the_last_frame():
    path = interpolate_path(TILT_AND_ALIGN)
    ex = AdaptivePathExecutor(path, 5e-3, np.deg2rad(5))
    C = make_pose(rot_z(0.3), [0.1, -0.2, 0.05])  # an estimated hole frame, rotated
    far = C @ make_pose(t=[0.0, 0.0, 0.2])
    s = ex.step(C, far)
    assert s.index == 0 and not s.reached and np.allclose(s.T_BD, C @ path[0])
    s = ex.step(C, C @ path[0] @ make_pose(t=[0.004, 0.0, 0.0]))  # 4 mm off: reached
    assert s.reached and s.index == 1 and np.allclose(s.T_BD, C @ path[1])
    s = ex.step(C, C @ path[1] @ make_pose(t=[0.006, 0.0, 0.0]))  # 6 mm off: not reached
    assert not s.reached and s.index == 1
    for _ in range(len(path) + 5):
        s = ex.step(C, C @ path[ex.index])
    assert ex.at_end and s.index == len(path) - 1
    # the command follows the estimate: a moved hole estimate moves the target with it
    C2 = C @ make_pose(t=[0.003, 0.0, 0.0])
    assert np.allclose(ex.step(C2, C2 @ path[-1]).T_BD, C2 @ path[-1])


def test_executor_rotation_tolerance():
    path = interpolate_path(TILT_AND_ALIGN)
    ex = AdaptivePathExecutor(path, 5e-3, np.deg2rad(5))
    s = ex.step(np.eye(4), path[0] @ make_pose(rot_z(np.deg2rad(6))))
    assert not s.reached and s.d_R == pytest.approx(np.deg2rad(6))


def test_the_default_path_is_table_1_without_its_yaw():
    """dlr_pf's default path: Table 1's rows with alpha (yaw about the hole axis) zeroed and all
    else kept (percept/control/path.py says why)."""
    from percept.control.dlr import DlrConfig
    from percept.control.path import TILT_AND_ALIGN_NO_YAW

    assert [r[3] for r in TILT_AND_ALIGN] == [0.0, 0.0, -3.0, 3.0, 0.0]
    assert all(r[3] == 0.0 for r in TILT_AND_ALIGN_NO_YAW)
    for a, b in zip(TILT_AND_ALIGN, TILT_AND_ALIGN_NO_YAW):
        assert a[:3] == b[:3] and a[4:] == b[4:]
    assert DlrConfig().path == [list(r) for r in TILT_AND_ALIGN_NO_YAW]
