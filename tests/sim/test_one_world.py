"""Evaluation episodes and datasets are one world: same camera presets, scene, appearance, distractors."""
from __future__ import annotations

import numpy as np
import pytest

from percept.data.world import PartWorld
from percept.geometry.se3 import inv_pose
from percept.sim.distractors import HIDDEN_GROUP
from percept.sim.env import EnvConfig, InsertionEnv
from percept.sim.randomize import Appearance
from percept.sim.scene import CameraSpec, SceneConfig


@pytest.mark.parametrize("preset,scale", [("d435_wrist", 0.2), ("yan_gocator", 0.1)])
def test_env_and_dataset_world_agree_on_intrinsics_and_hand_eye(preset, scale):
    cam = {"preset": preset, "scale": scale}
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="dsub_a2", cameras=[CameraSpec(**cam)])))
    world = PartWorld("dsub_a2", CameraSpec(**cam), Appearance(), bank_seed=0)
    try:
        obs = env.reset(0)
        calib = obs.calib["hand"]
        K_env, K_data = calib.K, world.K
        for k in ("fx", "fy", "cx", "cy", "width", "height"):
            assert getattr(K_env, k) == pytest.approx(getattr(K_data, k), abs=1e-9), k
        T_EC_env = inv_pose(env.ee.pose()) @ env.true_camera_pose("hand")
        np.testing.assert_allclose(T_EC_env, world.T_EC, atol=1e-9)
        np.testing.assert_allclose(calib.T_EC, world.T_EC, atol=1e-9)  # no calibration noise set
    finally:
        env.close()
        world.close()


def test_env_reset_uses_the_shared_appearance_and_distractors():
    env = InsertionEnv(EnvConfig(scene=SceneConfig(distractors=4), appearance=Appearance()))
    try:
        m = env.model
        env.reset(0)
        mat0 = m.geom_matid[m.geom("table:table").id]
        size0 = m.geom_size[m.geom("distractor0:distractor").id].copy()
        env.reset(1)
        assert m.material(int(m.geom_matid[m.geom("table:table").id])).name.startswith("bg_mat")
        assert (m.geom_matid[m.geom("table:table").id] != mat0
                or not np.array_equal(m.geom_size[m.geom("distractor0:distractor").id], size0))
        placed = m.geom_group[[m.geom(f"distractor{i}:distractor").id for i in range(4)]] != HIDDEN_GROUP
        assert placed.sum() >= 3  # 25 cm around the receptacle has room for them
    finally:
        env.close()
