"""Perception-model benchmark: training throughput, inference time, shipped-checkpoint metrics.

    python benchmarks/train.py [--steps 3] [--calls 30] [--checkpoints checkpoints]
                               [--verify --data datasets/ring_seg datasets/ring_seg_shifted ...]

For each experiment (unet_ring, obb_keypoint, siamese_ei, siamese_whole):

* ``train``: samples (pose pairs for Siamese) per second of training steps -- a batch drawn
  from the training split with the experiment's augmentation (:class:`PerceptDataModule`),
  forward, loss, backward and the AdamW step of the experiment's Lightning module, timed
  over ``--steps`` steps after one warm-up step. ``samples_per_s`` counts the whole step
  (data included, as an epoch with ``num_workers=0`` does); ``compute_samples_per_s`` the
  model part alone. The data are a small dataset rendered once into ``--work`` (cached) at
  the shipped checkpoint's image size when a checkpoint of the experiment exists, else at
  the dataset config's default size; the model is the checkpoint's config or else the
  experiment's default, at the experiment's batch size.
* ``inference``: ms per call of the inference API (:mod:`percept.perception.learned`,
  batch 1, CPU, preprocessing included) with one thread and with all threads: median and
  minimum of ``--calls`` calls (on a shared machine the minimum is the better estimate of the
  uncontended cost), on the shipped checkpoint or a freshly initialised model of the same size.
* ``checkpoint`` (only where ``checkpoints/*.pt`` holds one of the experiment, by its
  ``meta.extra["experiment"]`` or else the file name, e.g. ``checkpoints/unet_ring.pt``): its stored test
  metrics (``meta.test_metrics``) and shifted-split metrics (``meta.extra["shifted_metrics"]``),
  read from the file. ``--verify`` recomputes them with :func:`evaluate_checkpoint` on the
  dataset folders given by ``--data``: the folder whose meta.json checksum is the
  checkpoint's training dataset gives ``split=test``, a folder of the same kind whose
  dataset name ends in ``_shifted`` gives the shifted split (all of it).

Progress goes to stderr; the last line of stdout is one JSON object. The default run took 1.5-2.5
minutes on this project's two shared cores (load average 3-5 beside a background training),
about 40 s of it rendering the small datasets the first time; figures taken on a loaded
machine are lower bounds of throughput, and its all-threads times are dominated by contention.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import percept  # noqa: F401  (first: sets MUJOCO_GL before mujoco loads)
import numpy as np
import torch

from percept.data.format import load_meta
from percept.data.readers import DatasetReader
from percept.data.testing import tiny_dataset
from percept.models import make_model, read_checkpoint, save_checkpoint
from percept.models.evaluate import evaluate_checkpoint
from percept.models.training.config import DATA_KIND, train_config_from_dict
from percept.models.training.data import dataset_info
from percept.models.training.run import build_module, data_module, input_size
from percept.perception.learned import BoxKeypointDetector, BoxRefiner, PoseOffsetEstimator, RingSegmenter

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ("unet_ring", "obb_keypoint", "obb_refine", "siamese_ei", "siamese_whole")
PREDICTORS = {"unet": RingSegmenter, "obb_keypoint": BoxKeypointDetector, "obb_refine": BoxRefiner,
              "siamese": PoseOffsetEstimator}
#: images of each small benchmark dataset (the train split gets ~80 %; batches repeat images)
N_IMAGES = 10


def log(*a) -> None:
    print(*a, file=sys.stderr, flush=True)


def compose(experiment: str, overrides: list[str]) -> dict:
    """configs/train.yaml composed with ``experiment`` and ``overrides`` (as train.py does)."""
    from hydra import compose as h_compose, initialize_config_dir
    from omegaconf import OmegaConf

    with initialize_config_dir(config_dir=str(ROOT / "configs"), version_base="1.3"):
        cfg = h_compose("train", overrides=[f"experiment={experiment}", *overrides])
    out = OmegaConf.to_container(cfg, resolve=True)
    out.pop("hydra", None)
    return out


def shipped(ckpt_dir: Path) -> dict[str, Path]:
    """experiment -> checkpoint file, for ``ckpt_dir/*.pt``: the experiment recorded in the
    file's meta (``extra.experiment``, written by training), else the file's stem."""
    out: dict[str, Path] = {}
    for p in sorted(ckpt_dir.glob("*.pt")) if ckpt_dir.is_dir() else []:
        exp = read_checkpoint(p)["meta"].extra.get("experiment") or p.stem
        if exp in out:
            raise SystemExit(f"{p} and {out[exp]} are both checkpoints of experiment {exp!r}")
        out[str(exp)] = p
    return out


def bench_dataset(work: Path, kind: str, image_size: tuple[int, int] | None) -> Path:
    """A small ``kind`` dataset under ``work`` at ``image_size`` (H, W) (None: the config default)."""
    cam = {} if image_size is None else {"height": int(image_size[0]), "width": int(image_size[1])}
    if image_size is None:
        from percept.data.config import generate_config_from_dict

        c = generate_config_from_dict({"dataset": {"kind": kind}, "n": 1, "out": str(work / "_probe")}).dataset.camera
        cam = {"height": c.height, "width": c.width}
    sub = work / f"{kind}_{cam['height']}x{cam['width']}"
    return tiny_dataset(kind, sub, n=N_IMAGES, shard_size=N_IMAGES, camera=cam)


def train_config(experiment: str, root: Path, ckpt: Path | None):
    over = [f"data.root={root}", "trainer.progress_bar=false", "data.num_workers=0"]
    values = compose(experiment, over)
    if ckpt is not None:
        obj = read_checkpoint(ckpt)
        values["model"] = {"name": obj["kind"], **obj["config"]}
        size, crop = obj["meta"].extra.get("network_input_size"), obj["meta"].extra.get("crop")
        if crop:
            values["data"]["crop"] = list(crop)
        elif size:
            values["data"]["image_size"] = list(size)
    return train_config_from_dict({**values, "command": "benchmarks/train.py"})


def time_training(cfg, steps: int) -> dict:
    """Samples/s of ``steps`` training steps of ``cfg`` (after one warm-up step)."""
    torch.manual_seed(0)
    info = dataset_info(cfg.data.root)
    dm = data_module(cfg, info)
    dm.setup("fit")
    module = build_module(cfg, dm).train()
    opt = module.configure_optimizers()
    opt = opt["optimizer"] if isinstance(opt, dict) else opt
    ds, bs = dm.sets["train"], cfg.data.batch_size
    rng = np.random.default_rng(0)
    from torch.utils.data import default_collate

    total, compute = [], []
    for k in range(steps + 1):
        t0 = time.perf_counter()
        batch = default_collate([ds[int(i)] for i in rng.integers(0, len(ds), bs)])  # as the sampler draws
        t1 = time.perf_counter()
        loss, _ = module.step(batch, False)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        t2 = time.perf_counter()
        if k:  # the first step warms up allocators and kernels
            total.append(t2 - t0)
            compute.append(t2 - t1)
    return {"batch_size": bs, "network_input": list(dm.size), "image_size": list(info["image_size"]),
            "params": sum(p.numel() for p in module.net.parameters()), "steps": steps,
            "samples_per_s": round(bs * steps / sum(total), 2),
            "compute_samples_per_s": round(bs * steps / sum(compute), 2)}


def fresh_checkpoint(cfg, work: Path, experiment: str) -> Path:
    """A freshly initialised model of ``cfg`` saved as a percept checkpoint of its dataset."""
    info = dataset_info(cfg.data.root)
    size = input_size(cfg, info["image_size"])
    kw = {k: v for k, v in vars(cfg.model).items()}
    if cfg.model_name == "siamese":
        kw["input_size"] = tuple(size)
    model = make_model(cfg.model_name, **kw)
    meta = {"camera_preset": info["camera_preset"], "input_size": list(info["image_size"]),
            "extra": {"network_input_size": list(size), "masked": cfg.data.masked if cfg.model_name == "siamese" else None,
                      "crop": list(cfg.data.crop) if cfg.data.crop else None}}
    return save_checkpoint(work / f"fresh_{experiment}.pt", model, meta)


def _time(fn, calls: int, budget_s: float) -> dict:
    """{"median", "min"} ms and n of up to ``calls`` calls of ``fn`` (after 3 warm-up calls),
    stopping early once ``budget_s`` seconds are spent (a contended machine can make one
    call take half a second)."""
    for _ in range(3):
        fn()
    ts: list[float] = []
    t_end = time.perf_counter() + budget_s
    while len(ts) < calls and (len(ts) < 3 or time.perf_counter() < t_end):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    ts.sort()
    return {"median": round(1000 * ts[len(ts) // 2], 3), "min": round(1000 * ts[0], 3), "n": len(ts)}


def time_api(path: Path, root: Path, calls: int, threads: int, budget_s: float = 3.0) -> dict:
    """{"median", "min", "n"} ms of one inference-API call with ``threads`` torch threads, and
    ``network_only_*``: the model's forward alone on the prepared input (the API's overhead
    is the difference: uint8 conversion, OBB mask, resize, decoding)."""
    obj = read_checkpoint(path)
    pred = PREDICTORS[obj["kind"]](path, obj["meta"].camera_preset, threads=threads)
    reader = DatasetReader(root, kind=DATA_KIND[obj["kind"]])
    s, s_ref = reader[0], reader[1]
    rgb = s["rgb"]
    if obj["kind"] == "siamese":
        corners = s["corners_uv"]  # M_ei masks with them; a crop model (M_ei or M_whole) places its window by them
        ref = pred.reference(s_ref["rgb"], s_ref["corners_uv"])
        call = lambda: pred(ref, rgb, corners)  # noqa: E731
        inputs = (ref.input, pred.reference(rgb, corners).input)  # the prepared tensors (Reference.input)
    elif obj["kind"] == "obb_refine":  # one detection: the sample's true box
        from percept.models.obb_keypoint import Detection
        from percept.models.obb_refine import crop_images, crop_transform
        from percept.models.preprocess import image_to_tensor

        det = Detection(int(s["class_id"]), 1.0, s["corners_uv"].astype(np.float64), s["keypoints_uv"].astype(np.float64),
                        s["keypoints_vis"].astype(np.int64))
        call = lambda: pred(rgb, [det])  # noqa: E731
        A = crop_transform(torch.as_tensor(det.corners[None], dtype=torch.float32), pred.model.config)
        inputs = (crop_images(image_to_tensor(rgb), A, pred.model.config.crop_size),)
    else:
        call = lambda: pred(rgb)  # noqa: E731
        inputs = (pred.prepare(rgb),)
    api = _time(call, calls, budget_s)  # the API sets the thread count itself
    with torch.no_grad():
        net = _time(lambda: pred.model(*inputs), calls, budget_s)
    return {**api, "network_only_median": net["median"], "network_only_min": net["min"]}


def stored_metrics(path: Path) -> dict:
    meta = read_checkpoint(path)["meta"]
    return {"test": dict(meta.test_metrics), "shifted": dict(meta.extra.get("shifted_metrics") or {}),
            "camera_preset": meta.camera_preset, "dataset_checksum": meta.dataset_checksum}


def verify(path: Path, data: list[Path]) -> dict:
    """Recomputed test / shifted metrics of ``path`` on the matching folders of ``data``."""
    obj = read_checkpoint(path)
    meta, kind = obj["meta"], DATA_KIND[obj["kind"]]
    out = {}
    for root in data:
        m = load_meta(root)
        if m["kind"] != kind:
            continue
        info = dataset_info(root)
        if info["checksum"] == meta.dataset_checksum:
            log(f"  verify {path.name}: test split of {root}")
            out["test"] = evaluate_checkpoint(path, root, split="test")
        elif str(m.get("name", root.name)).endswith("_shifted") or root.name.endswith("_shifted"):
            log(f"  verify {path.name}: shifted split {root}")
            out["shifted"] = evaluate_checkpoint(path, root, split="all")
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiments", nargs="+", default=list(EXPERIMENTS), choices=EXPERIMENTS)
    ap.add_argument("--steps", type=int, default=3, help="timed training steps per experiment")
    ap.add_argument("--calls", type=int, default=30, help="timed inference calls per model and thread count")
    ap.add_argument("--checkpoints", type=Path, default=ROOT / "checkpoints")
    ap.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()) / "percept_bench_train",
                    help="cache of the small rendered datasets")
    ap.add_argument("--verify", action="store_true", help="recompute the checkpoints' metrics on --data")
    ap.add_argument("--data", type=Path, nargs="*", default=[], help="dataset folders for --verify")
    a = ap.parse_args(argv)
    if a.verify and not a.data:
        ap.error("--verify needs the dataset folders: --data <training dataset> <shifted dataset> ...")
    all_threads = os.cpu_count() or 1
    a.work.mkdir(parents=True, exist_ok=True)
    out: dict = {"threads_all": all_threads, "load_average_start": round(os.getloadavg()[0], 2), "experiments": {}}
    t_start = time.time()
    ckpts = shipped(a.checkpoints)
    threads_before = torch.get_num_threads()  # the API calls below set it process-wide
    for exp in a.experiments:
        ckpt = ckpts.get(exp)
        kind = DATA_KIND[compose(exp, ["data.root=x"])["model"]["name"]]
        image_size = tuple(read_checkpoint(ckpt)["meta"].input_size) if ckpt else None
        log(f"{exp}: dataset {kind} {image_size or 'default size'}")
        root = bench_dataset(a.work, kind, image_size)
        cfg = train_config(exp, root, ckpt)
        old = torch.get_num_threads()
        torch.set_num_threads(all_threads)
        try:
            log(f"{exp}: {a.steps} training steps")
            rec = {"train": time_training(cfg, a.steps)}
        finally:
            torch.set_num_threads(old)
        path = ckpt or fresh_checkpoint(cfg, a.work, exp)
        log(f"{exp}: inference on {'the shipped checkpoint' if ckpt else 'a fresh model'}")
        rec["inference_ms"] = {"model": "shipped" if ckpt else "fresh",
                               **{f"{t}_threads": time_api(path, root, a.calls, t) for t in sorted({1, all_threads})}}
        if ckpt:
            rec["checkpoint"] = {"path": str(ckpt), **stored_metrics(ckpt)}
            if a.verify:
                rec["checkpoint"]["verified"] = verify(ckpt, list(a.data))
        out["experiments"][exp] = rec
        torch.set_num_threads(threads_before)
    out["wall_s"] = round(time.time() - t_start, 1)
    out["load_average_end"] = round(os.getloadavg()[0], 2)
    print(json.dumps(out, sort_keys=True))
    return out


if __name__ == "__main__":
    main()
