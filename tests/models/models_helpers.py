"""Shared helpers of tests/models: synthetic detector labels and outputs that encode given targets."""
import torch


def det_labels(n, H, W, g):
    """n random boxes of 12-20 px side at random centres and yaws, one per image."""
    c = torch.rand(n, 2, generator=g) * torch.tensor([W - 24.0, H - 24.0]) + 12
    half = torch.rand(n, 1, generator=g) * 4 + 6
    yaw = torch.rand(n, generator=g) * 6.28
    base = torch.tensor([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    R = torch.stack([torch.stack([yaw.cos(), -yaw.sin()], -1), torch.stack([yaw.sin(), yaw.cos()], -1)], -2)
    corners = c[:, None] + half[:, :, None] * (base[None] @ R.transpose(1, 2))
    kps = torch.stack([c, (corners[:, 1] + corners[:, 2]) / 2, (corners[:, 2] + corners[:, 3]) / 2,
                       (corners[:, 3] + corners[:, 0]) / 2], 1)
    return {"class_id": torch.randint(0, 3, (n,), generator=g), "corners": corners, "keypoints": kps,
            "keypoints_vis": torch.randint(0, 3, (n, 4), generator=g)}


def outputs_from_targets(tg, num_classes, h, w, offset_scale):
    """Network outputs that encode exactly the targets (heat-map logits of the target map,
    offsets written at each object's centre cell)."""
    n, m = tg["ind"].shape
    heat = torch.logit(tg["heatmap"].clamp(1e-4, 1 - 1e-4))
    corners = torch.zeros(n, 8, h * w)
    kps = torch.zeros(n, 8, h * w)
    vis = torch.zeros(n, 12, h * w)
    for b in range(n):
        for k in range(m):
            i = tg["ind"][b, k]
            corners[b, :, i] = tg["corners"][b, k] / offset_scale
            kps[b, :, i] = tg["keypoints"][b, k] / offset_scale
            for j in range(4):
                vis[b, 3 * j + int(tg["visibility"][b, k, j]), i] = 5.0
    shape = (n, -1, h, w)
    return {"heatmap": heat, "corners": corners.reshape(shape), "keypoints": kps.reshape(shape),
            "visibility": vis.reshape(shape)}
