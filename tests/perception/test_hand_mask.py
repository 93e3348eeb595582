"""The self-filter: the hand's CAD boxes match the simulated hand, and their projection
covers every pixel the rendered hand changes (and little else)."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_z
from percept.perception.hand_mask import hand_mask
from percept.perception.tracker_testing import show, tracking_env
from percept.sim.hand import hand_boxes


@pytest.fixture(scope="module")
def env():
    e = tracking_env("amp15", n_cameras=2, size=160)
    yield e
    e.close()


def test_hand_boxes_are_the_simulated_hand(env):
    T_BE = make_pose(rot_z(0.4), [0.15, -0.1, 0.1])
    width = 0.03
    show(env, make_pose(t=[0.6, 0.5, 0.0]), T_BE, width)
    m, d = env.model, env.data
    boxes = hand_boxes(width)
    names = ["pad_left", "link_left", "pad_right", "link_right", "palm", "flange"]
    for name, (c, h) in zip(names, boxes):
        g = m.geom(name).id
        c_E = inv_pose(T_BE) @ np.append(d.geom_xpos[g], 1.0)
        assert c_E[:3] == pytest.approx(c, abs=1e-6), name
        size = m.geom_size[g]
        want = [size[0], size[0], size[1]] if name == "flange" else size
        assert h == pytest.approx(want, abs=1e-9), name


def test_mask_covers_every_pixel_the_hand_changes(env):
    T_BO = make_pose(rot_z(0.3), [0.15, -0.1, 0.0])
    T_BE = make_pose(rot_z(0.3), [0.15, -0.1, 0.026])
    width = env.part.grasp.width
    bare, _ = show(env, T_BO, make_pose(t=[0.6, 0.5, 0.5]), width)
    held, _ = show(env, T_BO, T_BE, width)
    for name, cal in held.calib.items():
        if cal.mount != "world":
            continue
        changed = np.abs(held.images[name].depth - bare.images[name].depth) > 1e-4
        mask = hand_mask(cal.K, env.true_camera_pose(name), T_BE, width)
        assert changed.sum() > 50, name  # the hand is in view
        assert not (changed & ~mask).any(), f"{name}: hand pixels outside the mask"
        assert mask.sum() < 2.5 * changed.sum(), f"{name}: the mask is far larger than the hand"
        # a mask drawn for the hand somewhere else misses it: the test can fail
        away = hand_mask(cal.K, env.true_camera_pose(name), T_BE @ make_pose(t=[0.0, 0.0, 0.05]), width)
        assert (changed & ~away).any()
