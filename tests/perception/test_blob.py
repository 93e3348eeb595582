"""The hole blob detector: synthetic images (enclosed / open / occluded) and rendered frames
of the DLR blocks from the dlr_pf fixed camera, against the projected hole origin."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from percept.perception.blob import BlobDetector, BlobParams, far_wall_point_H
from percept.perception.contact_model import ContactModel, receptacle_mesh

TOP = (110, 142, 189)    # lit top face of the blue block (RGB, as rendered)
WALL = (50, 65, 87)      # shadowed far wall
TABLE = (150, 138, 125)


def _block(occlude: bool = False, open_rim: bool = False) -> np.ndarray:
    img = np.full((120, 160, 3), TABLE, np.uint8)
    cv2.rectangle(img, (40, 20), (120, 100), TOP, -1)
    cv2.ellipse(img, (80, 60), (25, 15), 0, 0, 360, WALL, -1)
    if open_rim:
        cv2.rectangle(img, (78, 20), (82, 60), WALL, -1)  # the dark region reaches the outside
    if occlude:
        cv2.rectangle(img, (60, 0), (100, 50), (120, 120, 120), -1)  # a grey peg over the rim
    return img


def test_enclosed_dark_region_is_found_at_its_centre():
    uv = BlobDetector().detect(_block())
    assert uv is not None and np.allclose(uv, [80.5, 60.5], atol=0.3)


@pytest.mark.parametrize("kw", [{"open_rim": True}, {"occlude": True}])
def test_open_or_occluded_hole_is_no_detection(kw):
    assert BlobDetector().detect(_block(**kw)) is None


def test_no_receptacle_and_wrong_colour_give_nothing():
    det = BlobDetector()
    assert det.detect(np.full((60, 80, 3), TABLE, np.uint8)) is None
    grey = cv2.cvtColor(cv2.cvtColor(_block(), cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)
    assert det.detect(grey) is None  # the same shapes without the receptacle's hue
    with pytest.raises(ValueError):
        det.detect(_block().astype(np.float32))
    with pytest.raises(ValueError, match="method"):
        BlobParams(method="hough")


def test_simple_method_on_a_dark_disk():
    img = np.full((100, 100), 230, np.uint8)
    cv2.circle(img, (40, 60), 12, 20, -1)
    uv = BlobDetector(BlobParams(method="simple")).detect(img)
    assert uv is not None and np.allclose(uv, [40.5, 60.5], atol=1.0)


@pytest.mark.parametrize("part", ["round_peg_round_hole", "square_peg_square_hole"])
def test_rendered_hole_is_detected_near_its_projection(part):
    """The dlr_pf camera (configs/controller/dlr_pf.yaml), the peg 12 cm beside and 10 cm
    above the opening (the suite's start): the blob lies within 6 px of the projected H
    (measured 3.0 / 4.7 px; sigma_v is 10 px)."""
    from percept.geometry.camera import project_points_world
    from percept.sim.env import EnvConfig, InsertionEnv
    from percept.sim.scene import CameraSpec, SceneConfig

    cam = CameraSpec(name="dlr", mount="world", pos=(0.05, -0.65, 0.72), lookat=(0.05, 0.0, 0.07),
                     up=(0.0, 0.0, 1.0), fovy=30.0, width=640, height=480)
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=part, cameras=[cam]), obs_cameras={"dlr": "rgb"},
                                 start_offset=(-0.12, 0.0, 0.09, 0.0)))
    try:
        obs = env.reset(0)
        c = obs.calib["dlr"]
        truth = project_points_world(env.info().T_BH[:3, 3][None], c.T_BC, c.K)[0]
        uv = BlobDetector().detect(obs.images["dlr"].rgb)
        assert uv is not None and np.linalg.norm(uv - truth) < 6.0, (uv, truth)
        # the far-wall point (from the CAD and the camera, no image) explains the rest:
        # measured 0.6 / 1.4 px (benchmarks/blob.py)
        T_BH = env.info().T_BH
        f_H = far_wall_point_H(receptacle_mesh(env.part), ContactModel.from_part(env.part).voxmap, T_BH, c.T_BC[:3, 3])
        wall = project_points_world((T_BH[:3, :3] @ f_H + T_BH[:3, 3])[None], c.T_BC, c.K)[0]
        assert np.linalg.norm(uv - wall) < 2.5 < np.linalg.norm(uv - truth), (uv, wall, truth)
    finally:
        env.close()


def test_far_wall_point_lies_on_the_far_wall_and_needs_an_oblique_view():
    from percept.sim.parts import dlr

    part = dlr.round_peg_round_hole()
    mesh, vm = receptacle_mesh(part), ContactModel.from_part(part).voxmap
    T_BH = np.eye(4)
    T_BH[2, 3] = 0.07
    f = far_wall_point_H(mesh, vm, T_BH, np.array([0.05, -0.65, 0.72]))  # the dlr_pf camera, from -y
    assert f[1] > 0.025 and -0.06 < f[2] < 0.0 and abs(f[0]) < 0.01, f  # behind H (+y), below the rim
    f2 = far_wall_point_H(mesh, vm, T_BH, np.array([0.65, 0.0, 0.72]))  # from +x: the -x wall
    assert f2[0] < -0.025 and abs(f2[1]) < 0.01, f2
    with pytest.raises(ValueError, match="no inner wall"):
        far_wall_point_H(mesh, vm, T_BH, np.array([0.0, 0.0, 10.0]))  # straight down the axis, far away
