"""Dataset images are as hard as a real cell's: gripper and held part in view, noisy depth,
every keypoint visibility case exercised (default configs, configs/dataset/*.yaml)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from percept.data.config import generate_config_from_dict, make_generator
from percept.data.labels import VIS_OCCLUDED, VIS_OUTSIDE, VIS_VISIBLE, u16_to_depth
from percept.sim.parts import CLASS_IDS

REPO = Path(__file__).resolve().parents[2]


def _generator(kind: str):
    from omegaconf import OmegaConf

    ds = OmegaConf.to_container(OmegaConf.load(REPO / "configs" / "dataset" / f"{kind}.yaml"), resolve=True)
    return make_generator(generate_config_from_dict({"dataset": ds, "n": 1}))


@pytest.mark.parametrize("kind", ["obb_keypoints", "pose_pairs"])
def test_gripper_and_held_part_are_drawn_in_most_frames(kind):
    gen = _generator(kind)
    rng = np.random.default_rng(0)
    try:
        shown = 0
        for i in range(12):
            gen.sample(rng, i)
            _, w = gen.world_for(i)
            f = w.render(depth=False, seg=True)
            robot = (f.seg == CLASS_IDS["robot"]).sum()
            held = np.isin(f.geom, w.obj_geoms).sum()
            shown += robot > 0 and held > 0
        assert shown >= 9, f"gripper and held part both seen in {shown} of 12 frames"
    finally:
        gen.close()


def test_obb_keypoints_exercise_every_visibility_case_and_noisy_depth():
    gen = _generator("obb_keypoints")
    rng = np.random.default_rng(0)
    try:
        assert gen.depth_noise.min_range_m == 0.12 and gen.depth_noise.dropout > 0 and gen.depth_noise.sigma_m > 0
        counts = np.zeros(3)
        close = holes = 0
        for i in range(90):
            s = gen.sample(rng, i)
            np.add.at(counts, s["keypoints_vis"].astype(int), 1)
            if i < 10:  # the stored depth is the sensor's: no return below 12 cm, random holes
                _, w = gen.world_for(i)
                exact = w.render(depth=True, seg=False).depth
                d = u16_to_depth(s["depth"])
                near = (exact > 0) & (exact < 0.12)
                close += near.sum()
                assert (d[near] == 0).all()
                far = exact > 0.12
                holes += (d[far] == 0).mean()
        assert close > 0  # the fingers are closer than the minimum range
        assert 0.005 < holes / 10 < 0.05
        frac = counts / counts.sum()
        for case, name in ((VIS_OUTSIDE, "outside"), (VIS_OCCLUDED, "occluded"), (VIS_VISIBLE, "visible")):
            assert frac[case] >= 0.05, f"{name}: {frac[case]:.3f} of keypoints"
    finally:
        gen.close()


def test_meta_records_the_camera_preset_and_depth_model():
    gen = _generator("pose_pairs")
    try:
        meta = gen.meta()
        cam, K = meta["camera"], meta["intrinsics"]
        assert (cam["preset"], cam["scale"], cam["mount"]) == ("d435_wrist", 1.0, "hand")
        assert (K["width"], K["height"]) == (640, 480) and K["fx"] != K["fy"]
        np.testing.assert_allclose(cam["T_EC"], gen.worlds[0].T_EC, atol=1e-12)
        assert meta["depth_noise"] == {"sigma_m": 0.001, "min_range_m": 0.12, "dropout": 0.02}
        import json

        json.dumps(meta)  # plain JSON all the way down
    finally:
        gen.close()


def test_dataset_camera_must_be_eye_in_hand():
    from percept.strict import ConfigError

    with pytest.raises(ConfigError, match="mounted on the hand"):
        generate_config_from_dict({"dataset": {"kind": "pose_pairs", "camera": {"preset": "front"}}})
    with pytest.raises(ConfigError, match="valid presets"):
        generate_config_from_dict({"dataset": {"kind": "pose_pairs", "camera": {"preset": "d435"}}})
