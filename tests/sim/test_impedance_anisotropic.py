"""Anisotropic rotational stiffness of the impedance end-effector (DLR seed Table 1:
300/300/50 Nm/rad about the tool axes): the ball spring plus the extra torque term of
percept/sim/robot.py. Each stiffness is measured from the static deflection under a torque
overlay about one tool axis, with the set-point upright and tilted (so tool and world axes
differ); an isotropic command must stay isotropic."""
from __future__ import annotations

import numpy as np
import pytest

from percept.geometry.so3 import so3_log, rot_x
from percept.sim.env import EnvConfig, InsertionEnv
from percept.sim.observation import Command, ImpedanceParams
from percept.sim.scene import SceneConfig

K_ANISO = (300.0, 300.0, 50.0)


@pytest.fixture(scope="module")
def env():
    e = InsertionEnv(EnvConfig(scene=SceneConfig(part="round_peg_round_hole"), approach_height=0.05))
    yield e
    e.close()


def _deflection(env, T, K_r, tau_tool: np.ndarray | None, n: int = 30) -> np.ndarray:
    """Rotation vector (3,) of the measured tool frame relative to the set-point T, in the
    tool frame, after n control periods holding T with rotational stiffness K_r and a torque
    overlay tau_tool (tool frame, Nm; applied in world as R tau)."""
    env.reset(0)
    torque = None if tau_tool is None else T[:3, :3] @ tau_tool
    obs = None
    for _ in range(n):
        obs = env.step(Command(T, 0.0, stiffness_r=K_r, torque=torque))
    return so3_log(T[:3, :3].T @ obs.T_BE[:3, :3])


@pytest.mark.parametrize("tilt_deg", [0.0, 30.0])
def test_three_rotational_stiffnesses_are_measured_about_the_tool_axes(env, tilt_deg):
    T = env.reset(0).T_BE.copy()
    T[:3, :3] = T[:3, :3] @ rot_x(np.deg2rad(tilt_deg))
    base = _deflection(env, T, K_ANISO, None)  # the held peg's weight twists a tilted tool
    tau = 0.4
    for i, K in enumerate(K_ANISO):
        t = np.zeros(3)
        t[i] = tau
        d = _deflection(env, T, K_ANISO, t) - base
        assert tau / d[i] == pytest.approx(K, rel=0.05), (i, d)
        off = np.delete(d, i)
        assert np.all(np.abs(off) < 0.05 * abs(d[i])), (i, d)  # no coupling into the other axes


def test_isotropic_command_and_configured_anisotropy(env):
    T = env.reset(0).T_BE.copy()
    d = _deflection(env, T, 60.0, np.array([0.0, 0.0, 0.3]))
    assert 0.3 / d[2] == pytest.approx(60.0, rel=0.05)
    # the gains in force report the anisotropy; the next plain command restores the configured ones
    env.step(Command(T, 0.0, stiffness_r=K_ANISO))
    K_t, K_r, D_t, D_r = env.ee.gains()
    assert np.allclose(K_r, K_ANISO) and np.allclose(D_r, 2 * np.sqrt(K_ANISO))
    env.step(Command(T, 0.0))
    assert env.ee.gains()[1] == ImpedanceParams().K_r


def test_anisotropic_gains_in_the_configuration():
    e = InsertionEnv(EnvConfig(scene=SceneConfig(part="round_peg_round_hole", impedance=ImpedanceParams(K_r=K_ANISO)),
                               approach_height=0.05))
    try:
        T = e.reset(0).T_BE.copy()
        d = _deflection(e, T, None, np.array([0.0, 0.0, 0.2]))
        assert 0.2 / d[2] == pytest.approx(50.0, rel=0.05)
        assert np.allclose(e.ee.configured_gains()[1], K_ANISO)
    finally:
        e.close()


def test_invalid_rotational_gains_name_the_field():
    for bad in ([1.0, 2.0], [1.0, -1.0, 1.0], "stiff"):
        with pytest.raises(ValueError, match="Command.stiffness_r"):
            Command(np.eye(4), 0.0, stiffness_r=bad)
