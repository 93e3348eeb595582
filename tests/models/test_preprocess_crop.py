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
