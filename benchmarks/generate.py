"""Dataset-generation throughput: labelled samples/s per kind with jobs=1 and jobs=2, bytes/sample.

    python benchmarks/generate.py            # default configs (configs/dataset/*.yaml), n=600 per run
    python benchmarks/generate.py --n 200    # quicker
    python benchmarks/generate.py --shadowsize 0  # the cost of shadows
    python benchmarks/generate.py --figures  # image figures of datasets/README.md instead (see figures())

"samples_per_s" counts rendering + labelling + writing: n divided by the span from the first
shard's start to the last shard's end (worker start-up and scene building excluded);
"samples_per_s_wall" includes them. "cpu_ms_per_sample" is the CPU time the generating
processes spent per sample: it does not depend on what else runs on the machine, and
1000 * jobs / cpu_ms_per_sample is the throughput on `jobs` otherwise idle cores. The
load average before/after is printed because wall-clock scaling needs idle cores.
The last line printed is one JSON object.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path

import percept  # noqa: F401  (first: it chooses the GL backend before mujoco loads)
REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from percept.data.config import generate_config_from_dict
from percept.data.format import load_meta
from percept.data.generate import generate

KINDS = ("ring_seg", "obb_keypoints", "pose_pairs")


def _dataset_yaml(kind: str) -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.load(REPO / "configs" / "dataset" / f"{kind}.yaml"), resolve=True)


def run(kind: str, n: int, jobs: int, shard_size: int, root: Path, shadowsize: int | None = None) -> dict:
    out = root / f"{kind}_j{jobs}"
    ds = _dataset_yaml(kind)
    if shadowsize is not None:
        ds["shadowsize"] = shadowsize
    cfg = generate_config_from_dict({"dataset": ds, "n": n, "shard_size": shard_size,
                                     "jobs": jobs, "out": str(out), "progress": False})
    rep = generate(cfg)
    assert rep.complete, f"{kind} jobs={jobs} did not complete"
    span = max(t[2] for t in rep.timings) - min(t[1] for t in rep.timings)
    cpu = sum(t[3] for t in rep.timings)
    meta = load_meta(out)
    total = sum(s["bytes"] for s in meta["shards"])
    k = meta["intrinsics"]
    return {"samples_per_s": round(n / span, 1), "samples_per_s_wall": round(n / rep.seconds, 1),
            "cpu_ms_per_sample": round(1000 * cpu / n, 2),
            "bytes_per_sample": round(total / n), "resolution": f"{k['width']}x{k['height']}",
            "checksums": [s["sha256"] for s in meta["shards"]]}


def figures(kind: str, n: int) -> dict:
    """Image figures of ``kind``'s default config over samples 0..n-1 of seed 0: frames that show
    the gripper or held part (pixels of the "robot" class or of the object's geoms), receptacle
    pixels and projected top-face size, keypoint visibility fractions, stored-depth holes, and
    the render cost of one RGB-D frame with and without shadows."""
    import time

    import numpy as np

    from percept.data.config import make_generator
    from percept.data.labels import u16_to_depth
    from percept.sim.parts import CLASS_IDS

    cfg = generate_config_from_dict({"dataset": _dataset_yaml(kind), "n": n, "progress": False})
    gen = make_generator(cfg)
    rng = np.random.default_rng(0)
    with_gripper, rec_px, extent_px, holes, vis, dist = 0, [], [], [], np.zeros(3), []
    for i in range(n):
        s = gen.sample(rng, i)
        _, w = gen.world_for(i)
        f = w.render(depth=True, seg=True)
        held = (f.seg == CLASS_IDS["robot"]).sum() + np.isin(f.geom, w.obj_geoms).sum()
        with_gripper += held > 0
        dist.append(float(s["T_CH"][2, 3]))
        rec_px.append(int((w.rec_geom[np.clip(f.geom, 0, None)] & (f.geom >= 0)).sum()))
        if "corners_uv" in s:  # top-face size: the corners' bounding-box diagonal / sqrt(2)
            c = s["corners_uv"]
            extent_px.append(float(np.linalg.norm(c.max(0) - c.min(0)) / np.sqrt(2)))
        else:  # ring: the outer ellipse's major axis
            extent_px.append(2.0 * float(max(s["ellipse_outer"][2:4])))
        if "depth" in s:
            holes.append(float((u16_to_depth(s["depth"]) == 0).mean() - (f.depth == 0).mean()))
        for key in ("keypoints_vis", "corners_vis"):
            if key in s:
                np.add.at(vis, s[key].astype(int), 1)
    w = gen.worlds[0]
    cost = {}
    for size in (0, 256, 512, 1024, 2048):
        w.model.vis.quality.shadowsize = size  # shadow maps are sized when the GL context is made
        w.renderer.close()
        w.model.light_castshadow[w.model.light("key_light").id] = size > 0
        w.render(depth=True, seg=False)
        t0 = time.perf_counter()
        for _ in range(50):
            w.render(depth=True, seg=False)
        cost[f"shadow{size}_ms"] = round(1e3 * (time.perf_counter() - t0) / 50, 2)
    K = gen.K
    out = {"camera": f"{gen.cfg.camera.preset} {K.width}x{K.height} fx={K.fx:.1f} fy={K.fy:.1f}",
           "frames_with_gripper_or_held_part": f"{with_gripper}/{n}",
           "receptacle_px_median": float(np.median(rec_px)),
           "receptacle_fraction_median": round(float(np.median(rec_px)) / (K.width * K.height), 4),
           "top_face_px_median": round(float(np.median(extent_px)), 1),
           "receptacle_depth_m_median": round(float(np.median(dist)), 3),
           "render_rgbd_ms": cost}
    if vis.sum():
        out["visibility_out_occluded_visible"] = (vis / vis.sum()).round(3).tolist()
    if holes:
        out["depth_holes_added_by_noise"] = round(float(np.mean(holes)), 4)
    gen.close()
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=600, help="samples per run")
    ap.add_argument("--shard-size", type=int, default=50)
    ap.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    ap.add_argument("--shadowsize", type=int, default=None, help="override the configs' shadow-map size")
    ap.add_argument("--figures", action="store_true", help="print the image figures (datasets/README.md) instead")
    args = ap.parse_args()
    if args.figures:
        for kind in args.kinds:
            print(json.dumps({kind: figures(kind, min(args.n, 150))}), flush=True)
        return
    load0 = os.getloadavg()[0]
    results = {}
    with tempfile.TemporaryDirectory(prefix="bench_generate_") as tmp:
        for kind in args.kinds:
            r1 = run(kind, args.n, 1, args.shard_size, Path(tmp), args.shadowsize)
            r2 = run(kind, args.n, 2, args.shard_size, Path(tmp), args.shadowsize)
            same = r1.pop("checksums") == r2.pop("checksums")
            results[kind] = {"jobs1_samples_per_s": r1["samples_per_s"], "jobs2_samples_per_s": r2["samples_per_s"],
                             "jobs1_samples_per_s_wall": r1["samples_per_s_wall"],
                             "jobs2_samples_per_s_wall": r2["samples_per_s_wall"],
                             "scaling_jobs2": round(r2["samples_per_s"] / r1["samples_per_s"], 2),
                             "cpu_ms_per_sample": r1["cpu_ms_per_sample"],
                             "cpu_ms_per_sample_jobs2": r2["cpu_ms_per_sample"],
                             "idle_2core_samples_per_s": round(2000 / r2["cpu_ms_per_sample"], 1),
                             "bytes_per_sample": r1["bytes_per_sample"], "resolution": r1["resolution"],
                             "jobs1_jobs2_identical": same}
            print(f"{kind}: {results[kind]}", flush=True)
    summary = {"benchmark": "generate", "n_per_run": args.n, "cpus": os.cpu_count(),
               "loadavg_before": round(load0, 2), "loadavg_after": round(os.getloadavg()[0], 2),
               "kinds": results,
               "min_jobs2_samples_per_s": min(r["jobs2_samples_per_s"] for r in results.values())}
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
