"""Ship a trained model: copy its percept checkpoint into ``checkpoints/`` beside a model card.

    python -m percept.models.card run=outputs/train/unet_ring name=unet_ring \
        shifted=datasets/ring_seg_shifted [near=DATA] [out=checkpoints] [max_mb=10]

The card (``<out>/<name>.md``) says what the model was trained on (dataset kind, size, seed,
camera preset, checksum), the exact training command, the wall time and the machine, the
metrics on the run's test split (stored in the checkpoint) and on a shifted split (recomputed
here with :func:`percept.models.evaluate.evaluate_checkpoint`), and shows the validation metric
against wall-clock time (``<out>/<name>_val.png``). A checkpoint over ``max_mb`` is refused.
"""
from __future__ import annotations

import csv
import datetime as _dt
import json
import os
import platform
import shutil
import sys
from pathlib import Path

import torch

from percept.models.checkpoint import load_model
from percept.strict import to_plain
from percept.util.io import write_text_atomic

#: the validation metric each kind's best checkpoint is chosen by (training/modules.py)
MONITOR = {"unet": ("val/iou", "max"), "obb_keypoint": ("val/loss", "min"), "obb_refine": ("val/loss", "min"),
           "siamese": ("val/loss", "min")}


def read_val_curve(run: Path, metric: str) -> tuple[list[float], list[float], str]:
    """(wall seconds, metric values, how the time axis was obtained) of a run's validation
    epochs, from ``logs/version_*/metrics.csv``. Runs that logged ``time/wall_s`` give measured
    times; older runs get epochs spread evenly between the run's first and last file times
    (said so in the returned note)."""
    csvs = sorted(run.glob("logs/version_*/metrics.csv"))
    if not csvs:
        raise FileNotFoundError(f"{run}: no logs/version_*/metrics.csv")
    csvs.sort(key=lambda f: int(f.parent.name.split("_")[-1]) if f.parent.name.split("_")[-1].isdigit() else 0)
    # a resumed run logs into a new version whose time/wall_s restarts at 0: offset it by the
    # time the earlier sittings took; an epoch validated again after resuming keeps its last row
    by_epoch: dict = {}
    offset, measured = 0.0, True
    for f in csvs:
        last = 0.0
        for r in csv.DictReader(open(f)):
            if not r.get(metric):
                continue
            wall = r.get("time/wall_s")
            measured = measured and bool(wall)
            t = offset + float(wall) if wall else float("nan")
            last = max(last, float(wall)) if wall else last
            by_epoch[r.get("epoch", len(by_epoch))] = (t, float(r[metric]))
        offset += last
    rows = sorted(by_epoch.items(), key=lambda kv: int(kv[0]) if str(kv[0]).isdigit() else 0)
    values = [v for _, (_, v) in rows]
    if rows and measured:
        note = "measured (time/wall_s" + (f", {len(csvs)} sittings added up)" if len(csvs) > 1 else ")")
        return [t for _, (t, _) in rows], values, note
    t0 = (run / "config.yaml").stat().st_mtime
    t1 = max(p.stat().st_mtime for p in run.glob("checkpoints/*.ckpt"))
    n = max(1, len(values))
    return [(t1 - t0) * (i + 1) / n for i in range(len(values))], values, (
        "interpolated: epochs spread evenly between the run's start and its last checkpoint")


def plot_curve(t: list[float], v: list[float], metric: str, title: str, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot([x / 60 for x in t], v, marker="o", ms=3)
    ax.set_xlabel("wall-clock time (min)")
    ax.set_ylabel(metric)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _table(metrics: dict) -> str:
    rows = [f"| {k} | {v:.4g} |" for k, v in sorted(metrics.items()) if isinstance(v, (int, float))]
    return "\n".join(["| metric | value |", "|---|---|", *rows])


def _dataset_line(root: str | None) -> str:
    if not root or not (Path(root) / "meta.json").is_file():
        return f"`{root}` (meta.json not found here)"
    meta = json.loads((Path(root) / "meta.json").read_text())
    cam = meta.get("camera", {})
    try:
        root = str(Path(root).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        pass
    return (f"`{root}`: kind {meta.get('kind')}, n = {meta.get('counts', {}).get('samples')}, seed {meta.get('seed')}, "
            f"camera preset {cam.get('preset')} at {meta['intrinsics']['width']}x{meta['intrinsics']['height']}")


def _warm_line(init: dict | None) -> str:
    """The card's note on a warm start (train.py ``init=``): whose weights this run began from."""
    if not init:
        return ""
    wall = init.get("wall_s")
    took = f", {init.get('epochs')} epochs in {wall / 60:.1f} min" if wall else ""
    return (f"\n- **Warm start**: began from the weights of `{init.get('path')}` (trained by `{init.get('training_command')}`"
            f"{took}; its dataset checksum `{str(init.get('dataset_checksum'))[:16]}...`): the total training is both runs")


def write_card(run: str | Path, name: str, shifted: str | None = None, out: str | Path = "checkpoints",
               max_mb: float = 10.0, note: str = "", near: str | None = None) -> Path:
    """Copy ``run/model.pt`` to ``out/<name>.pt`` and write ``out/<name>.md`` (see module doc)."""
    from percept.models.evaluate import evaluate_checkpoint

    run, out = Path(run), Path(out)
    src = run / "model.pt"
    size_mb = src.stat().st_size / 2**20
    if size_mb > max_mb:  # checked again on the shipped file below
        raise ValueError(f"{src}: {size_mb:.1f} MB is over the {max_mb} MB a shipped checkpoint may take")
    model = load_model(src)
    meta = model.meta
    metric, _ = MONITOR[model.kind]
    t, v, how = read_val_curve(run, metric)
    out.mkdir(parents=True, exist_ok=True)
    dst = out / f"{name}.pt"
    shutil.copyfile(src, dst)
    plot = plot_curve(t, v, metric, f"{name}: validation {metric}", out / f"{name}_val.png")
    shifted_metrics = evaluate_checkpoint(dst, shifted) if shifted else {}
    near_metrics = evaluate_checkpoint(dst, near) if near else {}
    if shifted_metrics or near_metrics:  # stored in the shipped file too (benchmarks/train.py reads them back)
        from percept.models.checkpoint import save_checkpoint

        for key, m, root in (("shifted", shifted_metrics, shifted), ("near", near_metrics, near)):
            if m:
                meta.extra[f"{key}_metrics"] = {k: float(v) for k, v in m.items()}
                meta.extra[f"{key}_data"] = str(root)
        save_checkpoint(dst, model, meta)
    if model.kind == "siamese":  # the seed's Table 3 layout, the model beside predicting zero
        from percept.models.training.metrics import pose_table

        def table(m: dict) -> str:
            return pose_table(m) if m else "not measured"
    else:
        table = _table
    near_section = (f"\n## Near the bottleneck (`{near}`: every pair within about 1 mm / 1 deg)\n\n{table(near_metrics)}\n"
                    if near_metrics else "")
    cfg_text = (run / "config.yaml").read_text() if (run / "config.yaml").is_file() else ""
    data_root = next((ln.split(":", 1)[1].strip() for ln in cfg_text.splitlines()
                      if ln.strip().startswith("root:")), None)
    n_params = sum(p.numel() for p in model.parameters())
    text = f"""# {name}

{note}

- **Model**: `{model.kind}` ({n_params:,} parameters), config `{json.dumps(to_plain(model.config), default=str)}`
- **Input**: camera preset `{meta.camera_preset}`, {meta.input_size[0]} x {meta.input_size[1]} px (H x W), {meta.in_channels} channels
- **Training data**: {_dataset_line(data_root)}; dataset checksum `{meta.dataset_checksum[:16]}...`
- **Command**: `{meta.training_command}`
- **Wall time**: {t[-1] / 60 if t else float('nan'):.1f} min to the last validation epoch ({len(v)} epochs; time axis {how}){_warm_line(meta.extra.get("init_from"))}
- **Machine**: {platform.machine()} CPU, {os.cpu_count()} cores, torch {torch.__version__}, Python {platform.python_version()}; no GPU
- **File**: `{dst.name}`, {size_mb:.2f} MB; written {_dt.date.today().isoformat()}

## Test split (the run's own held-out images)

{table(meta.test_metrics)}

## Shifted split{f' (`{shifted}`)' if shifted else ''}

{table(shifted_metrics) if shifted_metrics else 'not measured'}
{near_section}
## Validation {metric} against wall-clock time

![validation curve]({plot.name})
"""
    card = out / f"{name}.md"
    write_text_atomic(card, text)
    return card


def main(argv: list[str] | None = None) -> int:
    args = dict(a.split("=", 1) for a in (sys.argv[1:] if argv is None else argv))
    unknown = set(args) - {"run", "name", "shifted", "out", "max_mb", "note", "near"}
    if unknown or not {"run", "name"} <= set(args):
        print(f"usage: python -m percept.models.card run=DIR name=NAME [shifted=DATA] [out=checkpoints] "
              f"[max_mb=10] [note=TEXT]; unknown: {sorted(unknown)}", file=sys.stderr)
        return 1
    card = write_card(args["run"], args["name"], args.get("shifted"), args.get("out", "checkpoints"),
                      float(args.get("max_mb", 10.0)), args.get("note", ""), args.get("near"))
    print(card)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
