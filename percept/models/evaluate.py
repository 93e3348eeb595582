"""Evaluate a percept checkpoint on any dataset of its kind.

    python -m percept.models.evaluate ckpt=outputs/train/unet_ring/model.pt data=datasets/ring_seg_shifted
    python -m percept.models.evaluate ckpt=.../model.pt data=datasets/pose_pairs_near max_pairs=4000 json=near.json
    python -m percept.models.evaluate ckpt=.../model.pt data=datasets/pose_pairs split=test

Keys: ckpt, data (required); split (all | train | val | test; default all -- a split other
than all needs the checkpoint's own training dataset, recognised by its checksum, and cuts
it exactly as training did); batch_size (16); max_pairs (pose_pairs: seeded random pairs
with A != B, 0 = all; default 2000); json (also write the metrics there); refine (a detector
only: an obb_refine checkpoint applied to every detection first). Unknown keys are errors
naming them.

The metrics (:mod:`percept.models.training.metrics`): unet -- iou, dice; obb_keypoint --
detection_rate (right class), obb_iou, angle_err_deg_median / _p95, kp_err_px_median / _p95
(dataset pixels), and the detection rates over the views showing at least half the receptacle
(``*_visible50``); obb_refine -- polarity_right, class_right, box / corner / keypoint errors on
the true boxes jittered as in validation (seeded); siamese -- median |error| per axis (mm) and roll / pitch / yaw (deg) in the
bottleneck frame E*, over the whole range (``all_*``) and near the bottleneck (``near_*``:
true offset within +-1 mm / +-1 deg), with (``*_distr_*``) and without (``*_clean_*``)
distractors, each beside the predict-zero baseline (``*_zero_*``); printed as the seed's
Table 3. Images of another camera preset or size than the checkpoint's are refused.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, Subset

from percept.models.checkpoint import CheckpointError, load_model
from percept.models.training import metrics as M
from percept.models.training.config import DATA_KIND, OptimConfig
from percept.models.training.crops import BoxCrops
from percept.models.training.data import (DATASETS, PairSplit, Prepared, dataset_info, eval_pairs,
                                          split_indices)
from percept.models.training.modules import MODULES
from percept.strict import ConfigError

KEYS = {"ckpt": str, "data": str, "split": str, "batch_size": int, "max_pairs": int, "json": str, "refine": str}


def _dataset(model, info: dict, root: str, split: str, max_pairs: int):
    meta = model.meta
    kind = DATA_KIND[model.kind]
    n_img = int(info["meta"]["counts"]["samples"])
    if split == "all":
        images = np.arange(n_img)
    else:
        if info["checksum"] != meta.dataset_checksum:
            raise ValueError(f"split={split} needs the checkpoint's training dataset; {root} has another checksum "
                             f"(use split=all on other datasets)")
        sp = meta.extra.get("split") or {}
        images = split_indices(n_img, sp.get("val_fraction", 0.1), sp.get("test_fraction", 0.1),
                               sp.get("split_seed", 0))[split]
    size = tuple(meta.extra.get("network_input_size") or meta.input_size)
    masked = meta.extra.get("masked")
    masked = True if masked is None else bool(masked)
    if kind == "pose_pairs":
        base = eval_pairs(PairSplit(root, images, apply_mask=masked), max_pairs, [0, 7])
    else:
        base = Subset(DATASETS[kind](root), images.tolist())
    if model.kind == "obb_refine":  # the true boxes, jittered as in validation (seeded per sample)
        return BoxCrops(base, model.config, None, seeded=True), size
    return Prepared(base, size, None, masked, crop=bool(meta.extra.get("crop"))), size


def evaluate_checkpoint(path: str | Path, data_root: str | Path, split: str = "all", batch_size: int = 16,
                        max_pairs: int = 2000, refine: str | Path | None = None) -> dict[str, float]:
    """Metrics of the checkpoint ``path`` on the dataset ``data_root`` (see the module docstring).
    refine: for a detector, an obb_refine checkpoint whose second stage re-judges every
    detection first (the metrics are then those of the two stages together).
    Raises CheckpointError (bad file) or ValueError (a dataset of another kind, preset or size)."""
    if split not in ("all", "train", "val", "test"):
        raise ValueError(f"split must be all, train, val or test, got {split!r}")
    model = load_model(path)
    meta, root = model.meta, str(data_root)
    info = dataset_info(root)
    want = DATA_KIND[model.kind]
    if info["kind"] != want:
        raise ValueError(f"{root}: a {info['kind']!r} dataset; the {model.kind!r} model of {path} needs {want!r}")
    if info["camera_preset"] != meta.camera_preset:
        raise ValueError(f"{root}: images of camera preset {info['camera_preset']!r}; {path} was trained on "
                         f"{meta.camera_preset!r}")
    ref = None if refine is None else load_model(refine, expect_kind="obb_refine", camera_preset=meta.camera_preset)
    if model.kind == "obb_keypoint" and ref is not None and tuple(info["image_size"]) != tuple(meta.input_size):
        return _two_stage(model, ref, root, split, batch_size)
    if tuple(info["image_size"]) != tuple(meta.input_size):
        raise ValueError(f"{root}: images of {info['image_size'][0]}x{info['image_size'][1]} px (HxW); {path} takes "
                         f"{meta.input_size[0]}x{meta.input_size[1]}")
    ds, size = _dataset(model, info, root, split, max_pairs)
    cls = MODULES[model.kind]
    if model.kind == "obb_keypoint":
        (h0, w0), (h, w) = info["image_size"], size
        module = cls(model, OptimConfig(), 1, scale=(w0 / w, h0 / h))
        module.refine = ref
    elif model.kind == "siamese":
        from percept.data.readers import DatasetReader

        T_star = np.array([c["T_HE_bottleneck"] for c in info["meta"]["classes"]])
        groups = DatasetReader(root, kind="pose_pairs").column("distractor_group").astype(bool)
        module = cls(model, OptimConfig(), 1, T_star, groups)
    else:
        module = cls(model, OptimConfig(), 1)
    if refine is not None and model.kind != "obb_keypoint":
        raise ValueError(f"refine= is for detector (obb_keypoint) checkpoints; {path} is a {model.kind!r} model")
    records, losses = [], []
    with torch.inference_mode():
        for batch in DataLoader(ds, batch_size=batch_size):
            loss, rec = module.step(batch, True)
            records.append(rec)
            losses.append(float(loss) * len(next(iter(batch.values()))))
    out = module.summarise(M.concat_records(records))
    out["loss"] = float(np.sum(losses) / len(ds))
    return out


def _two_stage(det, ref, root: str, split: str, batch_size: int) -> dict[str, float]:
    """The detector on frames at the refiner's size binned 2 x 2 to its own (as the EA-CTFVS
    controller feeds it), each detection refined on the full frame; metrics in the binned
    frame's pixels scaled to the dataset's."""
    from torch.nn import functional as F

    H, W = ref.meta.input_size
    h, w = det.meta.input_size
    if split != "all":
        raise ValueError("split= other than all: a two-stage evaluation runs on a dataset at the refiner's size")
    if (H, W) != (2 * h, 2 * w) or tuple(dataset_info(root)["image_size"]) != (H, W):
        raise ValueError(f"{root}: a two-stage evaluation needs images of the refiner's {H}x{W}, twice the "
                         f"detector's {h}x{w}")
    if tuple(det.meta.extra.get("network_input_size") or (h, w)) != (h, w):
        raise ValueError("a two-stage evaluation needs a detector that runs at its images' own size")
    records = []
    with torch.inference_mode():
        for batch in DataLoader(DATASETS["obb_keypoints"](root), batch_size=batch_size):
            full = batch["image"]
            small = {"image": F.avg_pool2d(full, 2), "mask": batch["mask"][..., ::2, ::2],
                     "corners": batch["corners"] / 2, "keypoints": batch["keypoints"] / 2,
                     "keypoints_vis": batch["keypoints_vis"], "class_id": batch["class_id"]}
            records.append(M.det_records(det, det(small["image"]), small, (2.0, 2.0), ref, full))
    return M.summarise_det(M.concat_records(records))


def format_metrics(kind: str, m: dict, title: str = "") -> str:
    """A readable block: the Table 3 layout for Siamese, ``name value`` lines otherwise."""
    if kind == "siamese":
        return M.pose_table(m, title)
    lines = [title] if title else []
    width = max([24] + [len(k) + 2 for k in m])
    lines += [f"  {k:<{width}}{v:.4f}" for k, v in m.items()]
    return "\n".join(lines)


def parse_args(argv: list[str]) -> dict:
    """``key=value`` tokens -> a dict (unknown or malformed keys raise ConfigError naming them)."""
    out: dict = {"split": "all", "batch_size": 16, "max_pairs": 2000, "json": None}
    for tok in argv:
        key, sep, val = tok.partition("=")
        key = key.lstrip("-")
        if not sep:
            raise ConfigError(f"argument {tok!r} is not key=value; keys: {sorted(KEYS)}")
        if key not in KEYS:
            raise ConfigError(f"unknown key {key!r}; valid keys: {sorted(KEYS)}")
        try:
            out[key] = KEYS[key](val)
        except ValueError:
            raise ConfigError(f"{key} must be {KEYS[key].__name__}, got {val!r}") from None
    missing = [k for k in ("ckpt", "data") if k not in out]
    if missing:
        raise ConfigError(f"missing key(s) {missing}: python -m percept.models.evaluate ckpt=<model.pt> data=<dataset>")
    return out


def main(argv: list[str] | None = None) -> int:
    try:
        args = parse_args(sys.argv[1:] if argv is None else argv)
        m = evaluate_checkpoint(args["ckpt"], args["data"], args["split"], args["batch_size"], args["max_pairs"],
                                args.get("refine"))
        kind = load_model(args["ckpt"]).kind
    except (ConfigError, CheckpointError, ValueError) as exc:
        print(f"evaluate: error: {exc}", file=sys.stderr)
        return 1
    print(format_metrics(kind, m, f"{args['ckpt']} on {args['data']} (split {args['split']})"))
    if args["json"]:
        Path(args["json"]).write_text(json.dumps(m, indent=1, sort_keys=True))
    return 0


if __name__ == "__main__":
    sys.exit(main())
