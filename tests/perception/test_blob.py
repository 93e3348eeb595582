"""The hole blob detector: synthetic images (enclosed / open / occluded) and rendered frames
of the DLR blocks from the dlr_pf fixed camera, against the projected hole origin."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from percept.perception.blob import BlobDetector, BlobParams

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
    finally:
        env.close()
