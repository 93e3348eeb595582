"""DLR likelihood modalities (seed 001, Figs. 12 and 14-16) from an eval run of the dlr_modalities suite.

    python benchmarks/dlr_modalities.py outputs/eval/dlr_modalities/results.jsonl [--plots DIR]

For every dlr_pf-kind controller (visual-tactile ``dlr_pf``, ``dlr_pf_tactile``, ``dlr_pf_visual``)
and hole (static / moving) it reads the controller trace (one entry per control step: the
weighted-mean estimate ``est_*_mm`` and the weighted sample spread ``spread_*_mm``, world
axes) and the true hole origin (``benchmarks/dlr_estimate.py``: H 70 mm above the table at
x = 0, the moving hole 2 mm/s along +x after 1 s, at most 100 mm). Prints one JSON object: per
cell the successes, the final estimate error (Euclidean mm: mean / max), the error and the
spread (norm of the per-axis spreads) at the first contact-phase step (path index >= 1) and
over the last 5 s (mean), and the share of filter steps with a blob.

With ``--plots DIR`` it writes ``error_spread_<hole>.png`` (Figs. 14-16: estimate error and
spread over time, one line per episode, one colour per modality) and
``samples_per_axis_<controller>_<hole>.png`` (Fig. 12: per axis the weighted sample mean with a
+-1 spread band against the truth, episode 0; the trace holds the weighted mean and spread,
not the 320 samples themselves, so this is the band the seed's sample cloud would fill).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from collections import defaultdict

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from dlr_estimate import true_hole_mm  # noqa: E402

LABELS = {"dlr_pf": "visual-tactile", "dlr_pf_tactile": "tactile", "dlr_pf_visual": "visual"}
COLOURS = {"dlr_pf": "tab:blue", "dlr_pf_tactile": "tab:red", "dlr_pf_visual": "tab:green"}


def episode_series(r: dict, z_H_mm: float = 70.0) -> dict:
    """Per control step: t (s), estimate and truth (n, 3) mm, spread (n, 3) mm, path index, blob seen."""
    tr = r["trace"]
    est = np.stack([np.asarray(tr[f"est_{a}_mm"], float) for a in "xyz"], axis=1)
    spr = np.stack([np.asarray(tr[f"spread_{a}_mm"], float) for a in "xyz"], axis=1)
    n = len(est)
    t = np.arange(n) * (float(r["sim_time_s"]) / max(n, 1))
    moving = r["perturbation"] == "moving"
    truth = np.stack([true_hole_mm(ti, moving, z_H_mm) for ti in t])
    return {"t": t, "est": est, "truth": truth, "spread": spr, "path_index": np.asarray(tr["path_index"], float),
            "blob": np.isfinite(np.asarray(tr["blob_u_px"], float))}


def summarise(rows: list[dict]) -> dict:
    fin, first_err, first_spr, last_err, last_spr, blob = [], [], [], [], [], []
    for r in rows:
        s = episode_series(r)
        ok = np.isfinite(s["est"]).all(axis=1)
        if not ok.any():
            continue
        err = np.linalg.norm(s["est"] - s["truth"], axis=1)
        spr = np.linalg.norm(s["spread"], axis=1)
        fin.append(err[ok][-1])
        on_path = np.nonzero(ok & (np.nan_to_num(s["path_index"], nan=-1) >= 1))[0]
        if len(on_path):
            first_err.append(err[on_path[0]])
            first_spr.append(spr[on_path[0]])
        late = ok & (s["t"] >= s["t"][-1] - 5.0)
        last_err.append(float(err[late].mean()))
        last_spr.append(float(spr[late].mean()))
        blob.append(float(s["blob"][ok].mean()))

    def m(v):
        return round(float(np.mean(v)), 2) if v else None

    return {"episodes": len(rows), "successes": sum(bool(r["success"]) for r in rows),
            "final_err_mm_mean": m(fin), "final_err_mm_max": round(float(np.max(fin)), 2) if fin else None,
            "err_mm_at_path_start": m(first_err), "spread_mm_at_path_start": m(first_spr),
            "err_mm_last_5s": m(last_err), "spread_mm_last_5s": m(last_spr), "blob_share": m(blob),
            "failures": sorted({str(r.get("failure")) for r in rows if not r["success"]})}


def plot(cells: dict, out_dir: str) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    os.makedirs(out_dir, exist_ok=True)
    written = []
    for hole in sorted({h for _, h in cells}):
        fig, ax = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for (ctrl, h), rows in sorted(cells.items()):
            if h != hole:
                continue
            for i, r in enumerate(rows):
                s = episode_series(r)
                kw = dict(color=COLOURS.get(ctrl, "k"), alpha=0.8, lw=1.0,
                          label=f"{LABELS.get(ctrl, ctrl)}" if i == 0 else None,
                          ls="-" if r["success"] else "--")
                ax[0].plot(s["t"], np.linalg.norm(s["est"] - s["truth"], axis=1), **kw)
                ax[1].plot(s["t"], np.linalg.norm(s["spread"], axis=1), **kw)
        ax[0].set_ylabel("estimate error (mm)")
        ax[1].set_ylabel("sample spread (mm)")
        ax[1].set_xlabel("t (s)  (dashed: failed episode)")
        for a in ax:
            a.set_yscale("log")
            a.grid(True, alpha=0.3)
        # a step after which all samples were copies of one (n_eff 1) has a spread of ~0: the axis
        # stops at 0.01 mm instead of stretching to 1e-19
        ax[1].set_ylim(bottom=1e-2)
        ax[0].legend()
        ax[0].set_title(f"dlr_pf, round peg, {hole} hole (cf. seed Figs. 14-16)")
        path = os.path.join(out_dir, f"error_spread_{hole}.png")
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    for (ctrl, hole), rows in sorted(cells.items()):
        s = episode_series(rows[0])
        fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
        for k, a in enumerate("xyz"):
            m, sd = s["est"][:, k], s["spread"][:, k]
            ax[k].fill_between(s["t"], m - sd, m + sd, color=COLOURS.get(ctrl, "k"), alpha=0.25, label="+-1 spread")
            ax[k].plot(s["t"], m, color=COLOURS.get(ctrl, "k"), lw=1.0, label="weighted mean")
            ax[k].plot(s["t"], s["truth"][:, k], "k--", lw=1.0, label="truth")
            ax[k].set_ylabel(f"{a} (mm)")
            ax[k].grid(True, alpha=0.3)
        ax[0].legend(loc="best", fontsize=8)
        ax[0].set_title(f"{LABELS.get(ctrl, ctrl)}, {hole} hole, episode 0 "
                        f"({'success' if rows[0]['success'] else 'failed'}; cf. seed Fig. 12)")
        ax[2].set_xlabel("t (s)")
        path = os.path.join(out_dir, f"samples_per_axis_{ctrl}_{hole}.png")
        fig.tight_layout()
        fig.savefig(path, dpi=90)
        plt.close(fig)
        written.append(path)
    return written


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results")
    ap.add_argument("--plots", default=None, help="folder for the PNG figures")
    a = ap.parse_args()
    cells: dict = defaultdict(list)
    for line in open(a.results):
        r = json.loads(line)
        if "est_x_mm" not in r.get("trace", {}):
            continue
        cells[(r["controller"], r["perturbation"])].append(r)
    for rows in cells.values():
        rows.sort(key=lambda r: r["episode"])
    out = {f"{c}/{h}": summarise(rows) for (c, h), rows in sorted(cells.items())}
    if a.plots:
        out["plots"] = plot(cells, a.plots)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
