"""Insert-One's regrasp (our addition): the in-hand depth against the demonstration, and the
put-down's phases on a synthetic hand (no simulator: the measured T_BE follows the set-point
until it would pass below a table, where the wrist force rises like a spring)."""
from __future__ import annotations

import numpy as np
import pytest

from percept.control.insert_one_regrasp import PutDown, RegraspConfig, in_hand_depth
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x, rot_y
from percept.sim.observation import Observation


def test_in_hand_depth_is_along_the_parts_own_axis():
    T_EO_p = make_pose(rot_x(np.pi), [0.0, 0.0, 0.026])  # held tip down, as the demos hold parts
    deeper = T_EO_p @ make_pose(t=[0.0, 0.0, 0.005])  # 5 mm along its own axis, towards the palm
    sideways = T_EO_p @ make_pose(rot_y(0.1), [0.004, 0.0, 0.0])
    assert in_hand_depth(deeper, T_EO_p) == pytest.approx(0.005)
    assert abs(in_hand_depth(sideways, T_EO_p)) < 1e-12
    assert in_hand_depth(T_EO_p @ make_pose(t=[0.0, 0.0, -0.003]), T_EO_p) == pytest.approx(-0.003)


def test_config_is_validated_and_off_by_default():
    assert RegraspConfig().depth_m == 0.0
    with pytest.raises(ValueError):
        RegraspConfig(depth_m=-0.001)
    with pytest.raises(ValueError):
        RegraspConfig(contact_N=0.0)


def _obs(t: float, T_BE: np.ndarray, f_world: np.ndarray) -> Observation:
    w = np.zeros(6)
    w[:3] = T_BE[:3, :3].T @ f_world  # the sensor reads in E
    return Observation(t=t, T_BE=T_BE, wrench=w, gripper_width=0.0, images={}, calib={}, T_BH_prior=np.eye(4))


def test_put_down_carries_upright_lowers_to_contact_opens_and_retreats():
    dt, z_table, k = 0.02, 0.010, 500.0  # the part's tip touches at TCP z = z_table + 0.026
    cfg = RegraspConfig(depth_m=0.002, site_xy_m=(0.12, -0.07))
    T_EO = make_pose(rot_x(np.pi) @ rot_y(0.1), [0.0, 0.0, 0.026])  # tilted 0.1 rad in the hand
    T_BE0 = make_pose(t=[0.0, 0.0, 0.06])
    R_up = rot_x(np.pi)  # the demonstrated part orientation in the world
    pd = PutDown(cfg, T_BE0, T_EO, R_up, width=0.02, dt=dt)
    np.testing.assert_allclose((pd.T_above @ T_EO)[:3, :3], R_up, atol=1e-12)  # carried upright
    np.testing.assert_allclose((pd.T_above @ T_EO)[:2, 3], cfg.site_xy_m, atol=1e-12)
    T, t, phases, widths = T_BE0.copy(), 0.0, [], []
    for _ in range(3000):
        tip_z = (T @ T_EO)[2, 3] - 0.026 * np.cos(0.0)  # the part's tip, 26 mm below O along -z
        f = np.array([0.0, 0.0, -0.5 + k * max(0.0, z_table - tip_z)])  # weight, then the table
        cmd, done = pd.step(_obs(t, T, f))
        phases.append(pd.phase)
        widths.append(cmd.gripper)
        if done:
            break
        T = cmd.T_BE.copy()
        T[2, 3] = max(T[2, 3], z_table + 0.026 - 0.004)  # a stiff table: the hand cannot go through
        t += dt
    assert done
    order = [p for i, p in enumerate(phases) if i == 0 or phases[i - 1] != p]
    assert order == ["carry", "put_down", "release", "retreat"]
    assert not pd.held
    assert max(widths) == pytest.approx(0.02 + cfg.open_margin_m) and widths[0] == 0.0
    i_rel = phases.index("release")
    assert T[2, 3] > z_table + 0.026 + 0.05  # retreated up
    # released where it touched: within the 2 N / 500 N/m the spring needed to feel the table
    assert abs(cmd.T_BE[2, 3] - cfg.retreat_m - (z_table + 0.026)) < 0.006, i_rel
