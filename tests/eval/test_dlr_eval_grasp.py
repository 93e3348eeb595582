"""benchmarks/dlr_eval_grasp.py: the harness's true errors plus the in-hand pose of the held part
(analysis only): zero offset right after reset, growing when the part is pushed out of the grasp."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.scene import SceneConfig


def _module():
    path = Path(__file__).resolve().parents[2] / "benchmarks" / "dlr_eval_grasp.py"
    spec = importlib.util.spec_from_file_location("dlr_eval_grasp", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_grasp_traces_are_zero_after_reset_and_follow_a_push_into_the_hand():
    import percept.eval.runner as runner

    mod = _module()
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="round_peg_round_hole"), approach_height=0.002))
    try:
        env.reset(0)
        vals = mod.true_errors_with_grasp(env)
        assert len(vals) == len(runner.TRUE_TRACES) + len(mod.GRASP_KEYS)
        assert np.allclose(vals[:len(runner.TRUE_TRACES)], runner._true_errors(env))
        d_E, rot, d_B = np.array(vals[-7:-4]), vals[-4], np.array(vals[-3:])
        assert np.all(np.abs(d_E) < 0.5) and rot < 0.5 and np.all(np.abs(d_B) < 0.5)  # mm, deg: the nominal grasp
        # press the peg onto the rim off-centre with a stiff spring: it slides up in the fingers
        T = env.observe().T_BE.copy()
        T[0, 3] += 0.02
        T[2, 3] -= 0.04
        for _ in range(40):
            env.step(Command(T, 0.0, stiffness_t=(5000.0, 5000.0, 5000.0)))
        after = mod.true_errors_with_grasp(env)
        d_E, rot, d_B = np.array(after[-7:-4]), after[-4], np.array(after[-3:])
        assert abs(d_E[2]) > 1.0 or rot > 1.0, after  # the peg moved in the hand
        # the world-frame offset is the same vector turned by the hand's orientation
        assert np.allclose(d_B, np.asarray(env.ee.pose())[:3, :3] @ d_E, atol=1e-6) and np.linalg.norm(d_E) > 0.3
    finally:
        env.close()
    assert runner.TRUE_TRACES.keys() == mod._BASE.keys()  # importing it patches nothing
