"""Inference of the ``obb_keypoint`` detector with its regression heads run only where a box can be.

:func:`~percept.models.obb_keypoint.decode` reads the corner, keypoint, visibility, polarity
and class maps only at the ``max_detections`` strongest heat-map peaks, yet ``forward`` runs
those five heads (a 3 x 3 conv, batch norm, ReLU and a 1 x 1 conv each) over every cell: on
the EA-CTFVS tracking window (160 x 128 px, 40 x 32 cells) that is 2 ms of the detector's 7.
:func:`sparse_outputs` runs the heat-map head everywhere, picks the same peaks ``decode``
will, and runs the other heads on the 3 x 3 neighbourhood of each peak only (all a head's
value at a cell depends on), so ``decode`` gives the same detections; the values differ from
``forward``'s by float rounding only (the summation order of a conv on a 3 x 3 patch is not
that of the whole map's; tested to 1e-4 px)."""
from __future__ import annotations

import torch
import torch.nn.functional as F


@torch.no_grad()
def sparse_outputs(model, x: torch.Tensor, max_detections: int) -> dict[str, torch.Tensor]:
    """``model(x)``'s maps (N, K, h, w) for an ObbKeypointNet in eval mode, with every head
    but the heat map zero outside the ``max_detections`` peak cells that decode reads."""
    if model.training:
        raise ValueError("sparse_outputs is inference only: call model.eval() first (batch norm)")
    f = model.neck_features(x)  # (N, c, h, w)
    heat = model.heads["heatmap"](f)
    n, C, h, w = heat.shape
    p = torch.sigmoid(heat.float())
    peaks = p * (F.max_pool2d(p, 3, 1, 1) == p)  # decode's own choice of cells, on the same map
    k = min(int(max_detections), C * h * w)
    cell = peaks.reshape(n, -1).topk(k, dim=1).indices % (h * w)  # (N, k)
    rows, cols = cell // w, cell % w
    fp = F.pad(f, (1, 1, 1, 1))  # the zero padding the heads' 3 x 3 convs see at the border
    di = torch.arange(3)
    ii = (rows[..., None, None] + di[:, None]).expand(n, k, 3, 3)  # (N, k, 3, 3) rows of each patch
    jj = (cols[..., None, None] + di[None, :]).expand(n, k, 3, 3)
    b = torch.arange(n)[:, None, None, None].expand(n, k, 3, 3)
    patches = fp.permute(0, 2, 3, 1)[b, ii, jj].reshape(n * k, 3, 3, -1).permute(0, 3, 1, 2)  # (N k, c, 3, 3)
    out = {"heatmap": heat}
    for name, head in model.heads.items():
        if name == "heatmap":
            continue
        v = head(patches)[:, :, 1, 1].reshape(n, k, -1)  # the centre of a padded 3 x 3 conv: the cell's value
        full = torch.zeros(n, v.shape[-1], h * w, dtype=v.dtype)
        full.scatter_(2, cell[:, None, :].expand(-1, v.shape[-1], -1), v.permute(0, 2, 1))
        out[name] = full.reshape(n, -1, h, w)
    return out


__all__ = ["sparse_outputs"]
