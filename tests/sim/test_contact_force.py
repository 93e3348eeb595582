"""Info.object_contact_force measures real loads: the weight of a part at rest, the press of
the impedance spring on a seated part, and nothing in free air.

The expected values come from outside the contact solver: m g from the part's mass, and
the press from the end-effector's spring, K_z times how far the measured TCP stands above
its set-point (the hand is weightless under gravcomp and the payload compensation cancels
the part's weight, so at rest the spring force is all that pushes the part onto its stop).
"""
from __future__ import annotations

import numpy as np
import pytest

from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.scene import SceneConfig

G = 9.81
# A heavy peg that stops on its flange (0.3 kg) and a light plug (30 g).
PARTS = ["round_peg_round_hole", "dsub_a1"]


def _settle(env: InsertionEnv, T_BE: np.ndarray, gripper: float, steps: int):
    obs = None
    for _ in range(steps):
        obs = env.step(Command(T_BE.copy(), gripper))
    return obs


@pytest.mark.parametrize("part", PARTS)
def test_part_standing_on_the_table_bears_its_weight(part):
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=part, object_start="table")))
    try:
        obs = env.reset(0)
        _settle(env, obs.T_BE, 0.1, 10)  # open hand 0.3 m up: nothing but the table touches the part
        weight = env.part.obj.mass * G
        force = env.info().object_contact_force
        assert force == pytest.approx(weight, rel=0.02), f"{part}: {force:.4f} N on the table, weight {weight:.4f} N"
    finally:
        env.close()


@pytest.mark.parametrize("part", PARTS)
def test_press_onto_the_stop_equals_the_spring_force_and_free_air_is_zero(part):
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=part)))
    try:
        obs = env.reset(0)
        info = env.info()
        # Held 10 mm above the opening: only the pads touch the part, and they do not count.
        assert info.finger_contact
        assert info.object_contact_force == 0.0
        f0 = obs.wrench[2]
        K_z = env.cfg.scene.impedance.K_t[2]
        T = obs.T_BE.copy()
        z_seated = T[2, 3] - env.cfg.approach_height - env.part.insertion_depth
        forces = []
        for press in (0.004, 0.010):  # set-point this far below the seated TCP height: 2 N and 5 N
            target = z_seated - press
            while T[2, 3] > target + 1e-12:  # 10 mm/s, as a guarded move would go
                T[2, 3] = max(T[2, 3] - 0.0005, target)
                env.step(Command(T.copy(), 0.0))
            obs = _settle(env, T, 0.0, 20)
            info = env.info()
            assert info.seated, f"{part} did not seat (depth remaining {info.depth_remaining * 1e3:.2f} mm)"
            spring = K_z * (obs.T_BE[2, 3] - T[2, 3])
            assert spring == pytest.approx(K_z * press, rel=0.05)  # the part stands where it should
            force = info.object_contact_force
            assert force == pytest.approx(spring, rel=0.03), f"{part}: {force:.3f} N vs spring {spring:.3f} N"
            # The wrist sensor sees the same load, as the change of its z force since free air.
            assert f0 - obs.wrench[2] == pytest.approx(force, rel=0.03)
            assert info.peak_contact_force >= force
            forces.append(force)
        assert forces[1] > 2 * forces[0]
    finally:
        env.close()
