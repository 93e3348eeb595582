"""Compliance centre of the impedance end-effector (``Command.compliance_centre``): the
translational spring acting at a point of the hand frame (the held peg's tip) instead of the
TCP. A lateral force at the tip then shifts the peg without turning it; with the TCP centre the
same force turns it by |c| F / K_r. Unset, the law is the joints' alone (the centre's actuators
carry exactly zero force)."""
from __future__ import annotations

import numpy as np
import pytest

from percept.geometry.se3 import inv_pose
from percept.geometry.so3 import rotation_angle
from percept.sim.env import EnvConfig, InsertionEnv
from percept.sim.observation import Command
from percept.sim.scene import SceneConfig

PART = "round_peg_round_hole"
K_T, K_R, F = 2000.0, 100.0, 4.0


@pytest.fixture(scope="module")
def free_env():
    """The peg in hand 5 cm above the opening: no contact but the grip."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=PART), approach_height=0.05))
    yield env
    env.close()


def _tip_E(env) -> np.ndarray:
    """The held peg's tip (O's origin, the centre of its leading face) in E (m), nominal grasp."""
    return inv_pose(np.asarray(env.part.grasp.T_OG, float))[:3, 3]


def _hold(env, centre, force_at_tip: float, n: int = 40):
    """Hold the start pose n periods with a force (N, world x) applied at the peg tip (as a
    force and its moment at the TCP); returns (rotation rad, tip displacement (3,) m)."""
    obs = env.reset(0)
    T = obs.T_BE.copy()
    r = T[:3, :3] @ _tip_E(env)  # TCP -> tip, world
    f = np.array([force_at_tip, 0.0, 0.0])
    for _ in range(n):
        obs = env.step(Command(T, 0.0, stiffness_t=(K_T, K_T, K_T), stiffness_r=K_R, force=f,
                               torque=np.cross(r, f), compliance_centre=centre))
    tip0 = T[:3, 3] + r
    tip = obs.T_BE[:3, 3] + obs.T_BE[:3, :3] @ _tip_E(env)
    return rotation_angle(T[:3, :3].T @ obs.T_BE[:3, :3]), tip - tip0


def test_lateral_force_at_the_tip_shifts_without_turning_with_the_centre_at_the_tip(free_env):
    env = free_env
    c = _tip_E(env)
    assert np.linalg.norm(c) > 0.05  # the tip is far below the TCP: the case that matters
    rot0_tcp, d0_tcp = _hold(env, None, 0.0)  # the held peg's weight alone
    rot0_tip, d0_tip = _hold(env, c, 0.0)
    rot_tcp, d_tcp = _hold(env, None, F)
    rot_tip, d_tip = _hold(env, c, F)
    # TCP centre: the force at the tip is a moment |c| F about the TCP -> rotation |c| F / K_r
    assert rot_tcp - rot0_tcp == pytest.approx(np.linalg.norm(c) * F / K_R, rel=0.1)
    # tip centre: (near) no rotation, the tip moves F / K_t along the force
    assert abs(rot_tip - rot0_tip) < 0.05 * (rot_tcp - rot0_tcp)
    assert (d_tip - d0_tip)[0] == pytest.approx(F / K_T, rel=0.05)
    assert np.all(np.abs((d_tip - d0_tip)[1:]) < 0.05 * F / K_T)
    # the TCP centre's tip moves further: the same shift plus the turn times the lever
    assert (d_tcp - d0_tcp)[0] == pytest.approx(F / K_T + np.linalg.norm(c) * (rot_tcp - rot0_tcp), rel=0.05)


def test_gains_in_force_do_not_depend_on_the_centre(free_env):
    env = free_env
    T = env.reset(0).T_BE.copy()
    before = env.ee.gains()
    env.step(Command(T, 0.0, stiffness_t=(K_T, 2 * K_T, 3 * K_T), compliance_centre=_tip_E(env)))
    K_t, _, D_t, _ = env.ee.gains()
    assert np.allclose(K_t, [K_T, 2 * K_T, 3 * K_T]) and np.allclose(D_t, 2 * np.sqrt(K_t))
    assert np.allclose(env.ee.compliance_centre(), _tip_E(env))
    env.step(Command(T, 0.0))  # unset: back to the joints, bit for bit
    assert env.ee.compliance_centre() is None
    for a, b in zip(env.ee.gains(), before):
        assert np.array_equal(a, b)
    assert np.all(env.model.actuator_biasprm[env.ee.cc_act] == 0.0)


def test_unset_centre_leaves_the_law_to_the_joints_and_a_centre_at_the_tcp_matches_it():
    """Pressing the peg down into the hole (contact): with the option unset the centre's
    actuators carry exactly zero force at every step; a centre at the TCP itself realises the
    same law through the actuators (same trajectory within numerical noise)."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=PART), control_hz=20))
    try:
        runs = []
        for centre in (None, np.zeros(3)):
            obs = env.reset(0)
            T = obs.T_BE.copy()
            T[0, 3] += 0.001
            states = []
            for _ in range(60):
                T = T.copy()
                T[2, 3] -= 0.0006
                env.step(Command(T, 0.0, compliance_centre=centre))
                if centre is None:
                    assert np.all(env.data.actuator_force[env.ee.cc_act] == 0.0)
                states.append(env.data.qpos[:3].copy())
            runs.append(np.array(states))
        assert env.info().peak_contact_force > 5.0  # the test did touch the hole
        assert np.max(np.abs(runs[0] - runs[1])) < 2e-5
    finally:
        env.close()


@pytest.mark.parametrize("value", [[0.0, 0.1], [0.0, np.nan, 0.0], "tip"])
def test_invalid_centre_is_an_error_naming_the_field(value):
    with pytest.raises(ValueError, match="Command.compliance_centre"):
        Command(np.eye(4), 0.0, compliance_centre=value)
