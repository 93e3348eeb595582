"""The dataset world: camera placement, hand-eye transform, parked geoms left out of frames."""
import numpy as np

from percept.data.world import PartWorld
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x
from percept.sim.distractors import HIDDEN_GROUP
from percept.sim.randomize import Appearance
from percept.sim.scene import CameraSpec


def test_camera_goes_where_asked_and_parking_does_not_change_pixels():
    cam = CameraSpec(preset="d435_wrist", width=64, height=48)
    w = PartWorld("dsub_a2", cam, Appearance(), bank_seed=3, backgrounds=4)
    try:
        T_BC = make_pose(rot_x(np.pi) @ rot_x(0.2), [0.05, -0.02, 0.25])
        T_BE = w.set_camera(T_BC)
        w.set_receptacle(make_pose(t=[0.05, 0.02, w.scene.rest_z]))
        rng = np.random.default_rng(0)
        n = w.place_distractors(rng, 3, T_BC, np.array([0.05, 0.02, 0.0]), 0.03)
        assert 0 < n <= 3
        w.randomize_appearance(rng)
        w.forward()
        np.testing.assert_allclose(w.T_BC(), T_BC, atol=1e-9)
        np.testing.assert_allclose(w.ee.pose(), T_BE, atol=1e-12)
        parked = w.render(depth=True, seg=True)
        assert parked.rgb.shape == (48, 64, 3)
        hidden = w.model.geom_group == HIDDEN_GROUP
        assert hidden.sum() == 8 - n  # the unused distractor slots
        w.model.geom_group[hidden] = 1  # draw the parked distractors too (they sit below the table)
        full = w.render(depth=True, seg=True)
        for k in ("rgb", "depth", "geom"):
            assert np.array_equal(getattr(parked, k), getattr(full, k)), k
    finally:
        w.close()
