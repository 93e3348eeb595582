"""Full-resolution crops of the Siamese input: the window sits on A's box, stays inside the
image, moves no pixel, and both images of a pair share it."""
import numpy as np
import pytest
import torch

from percept.models.preprocess import crop_image, crop_pair, crop_window


def box(cu, cv, hw=5.0):
    return np.array([[cu - hw, cv - hw], [cu + hw, cv - hw], [cu + hw, cv + hw], [cu - hw, cv + hw]])


def test_window_centred_on_the_box_and_clamped():
    assert crop_window(box(100.0, 60.0), (20, 30), (120, 160)) == (50, 85)
    assert crop_window(box(100.4, 60.6), (20, 30), (120, 160)) == (51, 85)
    assert crop_window(box(2.0, 3.0), (20, 30), (120, 160)) == (0, 0)
    assert crop_window(box(159.0, 119.0), (20, 30), (120, 160)) == (100, 130)
    with pytest.raises(ValueError, match="larger than"):
        crop_window(box(50, 50), (130, 30), (120, 160))
    with pytest.raises(ValueError, match="not finite"):
        crop_window(np.full((4, 2), np.nan), (20, 30), (120, 160))


def test_crop_moves_no_pixel_and_pairs_share_the_window():
    img = torch.arange(3 * 120 * 160, dtype=torch.float32).reshape(3, 120, 160)
    out = crop_image(img, (50, 85), (20, 30))
    assert out.shape == (3, 20, 30) and torch.equal(out, img[:, 50:70, 85:115])
    s = {"image_a": img, "image_b": img + 1, "mask_a": img[:1], "mask_b": img[:1],
         "corners_a": torch.tensor(box(100.0, 60.0), dtype=torch.float32),
         "corners_b": torch.tensor(box(10.0, 10.0), dtype=torch.float32)}
    crop_pair(s, (20, 30))
    assert tuple(s["window"].tolist()) == (50, 85)  # A's box decides, not B's
    assert torch.equal(s["image_b"], img[:, 50:70, 85:115] + 1)
    np.testing.assert_allclose(s["corners_a"].numpy(), box(15.0, 10.0))


def _det_sample(cu, cv, H=60, W=80):
    img = torch.rand(3, H, W)
    c = torch.tensor(box(cu, cv, 4.0), dtype=torch.float32)
    kp = torch.tensor([[cu, cv], [cu + 20.0, cv], [cu, cv + 4.0], [cu - 4.0, cv]], dtype=torch.float32)
    return {"image": img, "mask": torch.zeros(1, H, W), "corners": c, "keypoints": kp,
            "keypoints_vis": torch.tensor([2, 2, 1, 2])}


def test_object_crop_keeps_the_centre_and_moves_no_pixel():
    from percept.models.training.data import object_crop

    g = torch.Generator().manual_seed(0)
    seen, out1 = set(), 0
    for _ in range(40):
        s = _det_sample(50.0, 30.0)
        img = s["image"].clone()
        o = object_crop(dict(s), (24, 32), g)
        assert o["image"].shape == (3, 24, 32) and o["mask"].shape == (1, 24, 32)
        du, dv = (s["corners"] - o["corners"])[0].tolist()
        assert du == int(du) and dv == int(dv)  # a whole-pixel shift
        assert torch.equal(o["image"], img[:, int(dv):int(dv) + 24, int(du):int(du) + 32])
        cu, cv = o["corners"].mean(0).tolist()
        assert 0 <= cu < 32 and 0 <= cv < 24
        torch.testing.assert_close(o["keypoints"], s["keypoints"] - torch.tensor([du, dv]))
        # a keypoint the window leaves out becomes "out of the image" (0); kp1, 20 px right of
        # the centre, is left out by most windows
        u, v = o["keypoints"].unbind(1)
        inside = (u >= 0) & (u < 32) & (v >= 0) & (v < 24)
        assert o["keypoints_vis"].tolist() == torch.where(inside, torch.tensor([2, 2, 1, 2]), 0).tolist()
        out1 += int(not inside[1])
        seen.add((du, dv))
    assert len(seen) > 10  # the window is drawn, not fixed
    assert 0 < out1 < 40


def test_object_crop_refuses_a_crop_larger_than_the_input():
    from percept.models.training.data import object_crop

    with pytest.raises(ValueError, match="train_crop"):
        object_crop(_det_sample(10.0, 10.0), (70, 32))
