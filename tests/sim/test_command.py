"""The richer Command: optional task-space stiffness / damping and a wrench overlay, applied by
the env each control period; omitted fields keep the configured impedance exactly."""
from __future__ import annotations

import numpy as np
import pytest

from percept.geometry.so3 import rotation_angle
from percept.sim.env import EnvConfig, InsertionEnv
from percept.sim.observation import Command
from percept.sim.scene import SceneConfig

PART = "round_peg_round_hole"


# --- the dataclass ---------------------------------------------------------------------

@pytest.mark.parametrize("field, value", [
    ("stiffness_t", [500.0, 500.0]), ("stiffness_t", [500.0, np.inf, 500.0]), ("stiffness_t", [0.0, 1.0, 1.0]),
    ("stiffness_r", [100.0, 100.0]), ("stiffness_r", -1.0), ("damping_t", [1.0, -1.0, 1.0]),
    ("damping_r", np.nan), ("force", [1.0, 2.0]), ("force", "down"), ("torque", [0.0, np.nan, 0.0]),
    ("gripper", None), ("gripper", np.inf),
])
def test_invalid_fields_are_errors_naming_the_field(field, value):
    kw = {"T_BE": np.eye(4), "gripper": 0.0, field: value}
    with pytest.raises(ValueError, match=f"Command.{field}"):
        Command(**kw)


def test_invalid_pose_is_an_error_naming_the_field():
    T = np.eye(4)
    T[0, 3] = np.nan
    with pytest.raises(ValueError, match="Command.T_BE"):
        Command(T, 0.0)
    with pytest.raises(ValueError, match="Command.T_BE"):
        Command(np.eye(3), 0.0)


def test_gains_default_to_the_configured_ones_and_damping_follows_the_stiffness():
    conf = (np.array([500.0, 500.0, 500.0]), 100.0, np.array([1.0, 2.0, 3.0]), 4.0)
    K_t, K_r, D_t, D_r = Command(np.eye(4), 0.0).gains(*conf)
    assert np.array_equal(K_t, conf[0]) and K_r == 100.0 and np.array_equal(D_t, conf[2]) and D_r == 4.0
    K_t, K_r, D_t, D_r = Command(np.eye(4), 0.0, stiffness_t=(100.0, 400.0, 900.0), stiffness_r=25.0).gains(*conf)
    assert np.allclose(D_t, [20.0, 40.0, 60.0]) and D_r == pytest.approx(10.0)
    _, _, D_t, D_r = Command(np.eye(4), 0.0, stiffness_t=(100.0, 400.0, 900.0), damping_t=(7.0, 8.0, 9.0),
                             damping_r=0.5).gains(*conf)
    assert np.allclose(D_t, [7.0, 8.0, 9.0]) and D_r == 0.5
    assert not Command(np.eye(4), 0.0, force=(0.0, 0.0, -1.0)).sets_gains
    assert Command(np.eye(4), 0.0, damping_r=1.0).sets_gains


# --- in the env --------------------------------------------------------------------------

def _env(**kw) -> InsertionEnv:
    return InsertionEnv(EnvConfig(scene=SceneConfig(part=PART), **kw))


def _hold(env, T, n, **cmd):
    obs = None
    for _ in range(n):
        obs = env.step(Command(T, 0.0, **cmd))
    return obs


@pytest.fixture(scope="module")
def free_env():
    """The part in hand 5 cm above the opening: no contact but the grip."""
    env = _env(approach_height=0.05)
    yield env
    env.close()


def test_lower_stiffness_gives_proportionally_larger_deflection_under_an_overlay(free_env):
    env, F, tau = free_env, 2.0, 0.5
    defl, ang = {}, {}
    for K, K_r in ((500.0, 100.0), (250.0, 50.0)):
        obs = env.reset(0)
        T = obs.T_BE.copy()
        obs = _hold(env, T, 40, stiffness_t=(K, K, K), stiffness_r=K_r, force=(F, 0.0, 0.0), torque=(0.0, 0.0, tau))
        assert env.info().n_contacts == 0 or env.info().object_contact_force == 0.0
        defl[K] = obs.T_BE[0, 3] - T[0, 3]
        ang[K_r] = rotation_angle(T[:3, :3].T @ obs.T_BE[:3, :3])
        assert defl[K] == pytest.approx(F / K, rel=0.05)  # F = K dx at rest
        assert ang[K_r] == pytest.approx(tau / K_r, rel=0.05)  # tau = K_r dtheta
    assert defl[250.0] / defl[500.0] == pytest.approx(2.0, rel=0.03)
    assert ang[50.0] / ang[100.0] == pytest.approx(2.0, rel=0.03)


def test_gains_hold_for_one_period_and_then_the_configured_ones_return(free_env):
    env = free_env
    obs = env.reset(0)
    before = env.ee.gains()
    _hold(env, obs.T_BE.copy(), 2, stiffness_t=(50.0, 60.0, 70.0), damping_r=3.0)
    K_t, K_r, D_t, D_r = env.ee.gains()
    assert np.allclose(K_t, [50.0, 60.0, 70.0]) and np.allclose(D_t, 2 * np.sqrt([50.0, 60.0, 70.0]))
    assert K_r == before[1] and np.allclose(D_r, 3.0)
    _hold(env, obs.T_BE.copy(), 1)
    for a, b in zip(env.ee.gains(), before):
        assert np.array_equal(a, b)  # bit for bit
    _hold(env, obs.T_BE.copy(), 1, stiffness_t=(50.0, 60.0, 70.0))
    env.reset(1)  # a new episode starts with the configured impedance
    for a, b in zip(env.ee.gains(), before):
        assert np.array_equal(a, b)


def test_omitted_fields_keep_the_old_behaviour_exactly(free_env):
    """The same episode with plain commands, with explicit None fields, with gains equal to the
    configured ones and with a zero overlay: identical states, bit for bit."""
    env = free_env
    runs = []
    K, D_t = env.ee.configured_gains()[0], env.ee.configured_gains()[2]
    for extra in ({}, {"stiffness_t": None, "force": None, "torque": None},
                  {"stiffness_t": K, "damping_t": D_t}, {"force": (0.0, 0.0, 0.0), "torque": (0.0, 0.0, 0.0)}):
        obs = env.reset(3)
        T = obs.T_BE.copy()
        states = []
        for i in range(10):
            T[0, 3] += 0.001
            env.step(Command(T.copy(), 0.0, **extra))
            states.append(np.concatenate([env.data.qpos, env.data.qvel]))
        runs.append(np.array(states))
    for r in runs[1:]:
        assert np.array_equal(r, runs[0])


def test_commanded_force_adds_to_the_contact_force_on_a_seated_part():
    """Seat the peg with a light press, then push F N more along -z: the contact force on the
    object (Info.object_contact_force) and the wrist force grow by about F."""
    env = _env()
    try:
        obs = env.reset(0)
        T = obs.T_BE.copy()
        z_seat = T[2, 3] - env.cfg.approach_height - env.part.insertion_depth
        K_z = env.ee.configured_gains()[0][2]
        press = 2.0  # N from the spring: the set-point this far below the seated TCP
        while T[2, 3] > z_seat - press / K_z + 1e-12:
            T[2, 3] = max(T[2, 3] - 0.0005, z_seat - press / K_z)
            obs = env.step(Command(T.copy(), 0.0))
        obs = _hold(env, T, 20)
        assert env.info().seated

        def measure(**cmd):
            f, w = [], []
            for _ in range(10):
                o = env.step(Command(T.copy(), 0.0, **cmd))
                f.append(env.info().object_contact_force)
                w.append(o.wrench[2])
            return float(np.mean(f)), float(np.mean(w))

        for F in (5.0, 15.0):
            _hold(env, T, 10)
            c0, w0 = measure()
            _hold(env, T, 10, force=(0.0, 0.0, -F))
            c1, w1 = measure(force=(0.0, 0.0, -F))
            assert c0 > 0.5 * press  # it rests on the stop under the spring's press
            assert c1 - c0 == pytest.approx(F, rel=0.1), (F, c0, c1)
            assert abs(w1 - w0) == pytest.approx(F, rel=0.1), (F, w0, w1)
            assert env.info().seated and not env.info().physics_violation
    finally:
        env.close()
