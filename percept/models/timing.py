"""CPU inference time of the three models at their input sizes: ``python -m percept.models.timing``.

Prints one JSON object: per model and thread count, the median and minimum wall time (ms)
of one batch-1, eval-mode, no-grad call (:func:`percept.models.base.time_inference`), the
parameter count and the load average (on a shared machine the minimum is the better
estimate of the uncontended cost). ``--unet-channels 4 6 8`` adds U-Net widths.
"""
from __future__ import annotations

import argparse
import json
import os

import torch

from percept.models.base import make_model, time_inference


def measure(unet_channels: tuple[int, ...] = (6,), threads: tuple[int, ...] = (1, 2), n: int = 50) -> dict:
    cases = []
    for c in unet_channels:
        for hw in ((128, 128), (96, 128)):
            cases.append((f"unet[base_channels={c}] {hw[0]}x{hw[1]}", make_model("unet", base_channels=c),
                          (torch.zeros(1, 3, *hw),)))
    cases.append(("obb_keypoint 120x160", make_model("obb_keypoint"), (torch.zeros(1, 3, 120, 160),)))
    cases.append(("siamese 128x128", make_model("siamese"), (torch.zeros(1, 3, 128, 128), torch.zeros(1, 3, 128, 128))))
    out = {}
    for name, model, inputs in cases:
        out[name] = {"params": sum(p.numel() for p in model.parameters()),
                     **{f"{t}_threads": time_inference(model, inputs, t, n) for t in threads}}
    out["load_average"] = os.getloadavg()[0]
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--unet-channels", type=int, nargs="+", default=[6])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("-n", type=int, default=50, help="timed calls per case")
    a = ap.parse_args(argv)
    print(json.dumps(measure(tuple(a.unet_channels), tuple(a.threads), a.n), sort_keys=True))


if __name__ == "__main__":
    main()
