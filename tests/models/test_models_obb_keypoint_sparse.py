"""The detector's sparse inference (regression heads at the peak cells only) gives forward's detections."""
import numpy as np
import pytest
import torch

from percept.models import make_model
from percept.models.obb_keypoint_sparse import sparse_outputs


def _net(class_head: bool, seed: int = 0):
    torch.manual_seed(seed)
    net = make_model("obb_keypoint", num_classes=3, width=8, stride=4, class_head=class_head)
    for mod in net.modules():  # non-trivial batch-norm statistics and point heads, so eval mode matters
        if isinstance(mod, torch.nn.BatchNorm2d):
            mod.running_mean.uniform_(-0.5, 0.5)
            mod.running_var.uniform_(0.5, 2.0)
            mod.weight.data.uniform_(0.5, 1.5)
            mod.bias.data.uniform_(-0.2, 0.2)
    for name in ("corners", "keypoints"):
        torch.nn.init.normal_(net.heads[name][-1].weight, std=0.3)
    return net.eval()


@pytest.mark.parametrize("class_head", [True, False])
def test_sparse_outputs_decode_to_forwards_detections(class_head):
    net = _net(class_head)
    x = torch.rand(2, 3, 64, 96)  # two images: the patches must come from each one's own maps
    x[1, :, :8] = 0.0  # peaks on the image border read the conv's zero padding
    with torch.no_grad():
        full = net.decode(net(x), score_threshold=0.0, max_detections=12)
        sparse = net.decode(sparse_outputs(net, x, 12), score_threshold=0.0, max_detections=12)
    assert [len(d) for d in full] == [len(d) for d in sparse] == [12, 12]
    spread = 0.0
    for a_img, b_img in zip(full, sparse):
        for a, b in zip(a_img, b_img):
            assert (a.class_id, a.score) == (b.class_id, b.score)
            np.testing.assert_array_equal(a.visibility, b.visibility)
            np.testing.assert_allclose(b.corners, a.corners, atol=1e-4)
            np.testing.assert_allclose(b.keypoints, a.keypoints, atol=1e-4)
            spread = max(spread, float(np.ptp(a.corners)))
    assert spread > 5.0  # the point heads are not all ~0, so the comparison has teeth


def test_sparse_outputs_at_the_peak_is_the_full_maps_value_at_that_cell():
    """Not a neighbour's value: the 3 x 3 patch is centred on the peak cell itself."""
    net = _net(True, seed=1)
    x = torch.rand(1, 3, 64, 96)
    with torch.no_grad():
        out = sparse_outputs(net, x, 1)
        cell = int(torch.sigmoid(out["heatmap"]).flatten().argmax())
        v = out["corners"].reshape(8, -1)[:, cell]
        f = net.neck_features(x)
        h, w = f.shape[-2:]
        i, j = divmod(cell, w)
        ref = net.heads["corners"](f)[0, :, i, j]
    np.testing.assert_allclose(v.numpy(), ref.numpy(), atol=1e-5)


def test_sparse_outputs_refuses_training_mode():
    net = _net(True).train()
    with pytest.raises(ValueError, match="eval"):
        sparse_outputs(net, torch.rand(1, 3, 32, 32), 3)
