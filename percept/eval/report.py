"""Tables (markdown, printed and in report.md), seed-table reproductions, plots and the report.

Reports show mm and degrees; records already carry those units.
"""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from percept.eval.results import _median, summarize_cell
from percept.eval.specs import TableSpec


def _fmt(x, digits: int = 2) -> str:
    return "—" if x is None else f"{x:.{digits}f}"


def _rate(c: dict) -> str:
    if not c["episodes"]:
        return "—"
    return f"{c['successes']}/{c['episodes']} ({100 * c['success_rate']:.0f}% [{100 * c['wilson_low']:.0f}, {100 * c['wilson_high']:.0f}])"


def markdown_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return "\n".join(lines)


def pivot_table(cells: list[dict]) -> str:
    """Rows task x perturbation, one column per controller: k/n (rate [95 % Wilson])."""
    ctrls = list(dict.fromkeys(c["controller"] for c in cells))
    rows: dict[tuple, dict] = {}
    for c in cells:
        rows.setdefault((c["task"], c["perturbation"]), {})[c["controller"]] = c
    body = [[t, p] + [_rate(r[k]) if k in r else "—" for k in ctrls] for (t, p), r in rows.items()]
    return markdown_table(["task", "perturbation"] + ctrls, body)


def _penetration(c: dict) -> str:
    """Deepest object-receptacle penetration of the cell against its honesty limit (mm)."""
    if c.get("max_peak_penetration_mm") is None:
        return "—"
    lim = c.get("penetration_limit_mm")
    return f"{c['max_peak_penetration_mm']:.3f}" + ("" if lim is None else f" / {lim:.3f}")


def cell_table(cells: list[dict]) -> str:
    """One row per cell: success, median errors and times, the deepest penetration against the
    honesty limit ("max / limit" mm), physics violations (episodes failed by the limit) and
    failure counts."""
    header = ["task", "controller", "perturbation", "success", "pos err mm", "rot err deg", "inserted mm",
              "sim s", "wall s", "steps", "peak F N", "peak pen mm", "physics violations", "failures"]
    body = []
    for c in cells:
        fails = ", ".join(f"{k} x{v}" for k, v in sorted(c["failures"].items())) or "—"
        body.append([c["task"], c["controller"], c["perturbation"], _rate(c), _fmt(c["median_pos_err_mm"]),
                     _fmt(c["median_rot_err_deg"]), _fmt(c["median_insertion_depth_mm"], 1),
                     _fmt(c["median_sim_time_s"], 1), _fmt(c["median_wall_time_s"], 2),
                     _fmt(c["median_control_steps"], 0), _fmt(c["median_peak_contact_force_N"], 1),
                     _penetration(c), str(c.get("physics_violations", 0)), fails])
    return markdown_table(header, body)


# --- seed tables -------------------------------------------------------------------------
def _matches(sel: dict, rec: dict) -> bool:
    for key, field in (("task", "task"), ("controller", "controller"), ("perturb", "perturbation")):
        want = sel.get(key, "none" if key == "perturb" else "*")
        want = want if isinstance(want, list) else [want]
        if "*" not in want and rec[field] not in [str(w) for w in want]:
            return False
    return True


def _metric(records: list[dict], metric: str) -> str:
    if not records:
        return "—"
    k, n = sum(r["success"] for r in records), len(records)
    if metric == "count":
        return f"{k}/{n}"
    if metric == "rate":
        return f"{k / n:.2f}"
    med = _median([r["sim_time_s"] for r in records if r["success"]])
    return "—" if med is None else f"{med:.1f}"


def render_seed_table(table: TableSpec, records: list[dict]) -> tuple[str, list[dict]]:
    """The table in the seed's layout: label columns, then for every column ``paper`` and ``ours``."""
    from percept.eval.catalog import merge_selectors

    header = list(table.row_header)
    for col in table.columns:
        header += [f"{col.get('label', '')} (paper)", f"{col.get('label', '')} (ours)"]
    body, entries = [], []
    for ri, row in enumerate(table.rows):
        label = row.get("label", "")
        labels = [str(x) for x in (label if isinstance(label, list) else [label])]
        labels += [""] * (len(table.row_header) - len(labels))
        line = list(labels)
        for ci, col in enumerate(table.columns):
            paper = "—"
            if ri < len(table.published) and ci < len(table.published[ri]) and table.published[ri][ci] is not None:
                paper = str(table.published[ri][ci])
            parts = []
            for s in (table.split or [{}]):
                sel = merge_selectors(row, col, s, where=table.title)
                recs = [r for r in records if "controller" in sel and _matches(sel, r)]
                parts.append(_metric(recs, table.metric))
            ours = "—" if all(p == "—" for p in parts) else "/".join(parts)
            line += [paper, ours]
            entries.append({"row": labels, "column": col.get("label", ""), "paper": paper, "ours": ours})
        body.append(line)
    text = f"**{table.title}**" + (f" ({table.source})" if table.source else "") + "\n\n" + markdown_table(header, body)
    if table.note:
        text += f"\n\n{table.note}"
    return text, entries


# --- plots --------------------------------------------------------------------------------
def plot_success(cells: list[dict], path: Path) -> Path | None:
    if not cells:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = list(dict.fromkeys((c["task"], c["perturbation"]) for c in cells))
    ctrls = list(dict.fromkeys(c["controller"] for c in cells))
    width = 0.8 / len(ctrls)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.1 * len(groups) * max(1, len(ctrls)) / 2 + 3), 4.2))
    for k, ctrl in enumerate(ctrls):
        xs, ys, lo, hi = [], [], [], []
        for g, key in enumerate(groups):
            c = next((c for c in cells if (c["task"], c["perturbation"]) == key and c["controller"] == ctrl), None)
            if c is None or not c["episodes"]:
                continue
            xs.append(g + (k - (len(ctrls) - 1) / 2) * width)
            ys.append(c["success_rate"])
            lo.append(c["success_rate"] - c["wilson_low"])
            hi.append(c["wilson_high"] - c["success_rate"])
        ax.bar(xs, ys, width * 0.9, yerr=[lo, hi], capsize=3, label=ctrl)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels([f"{t}\n{p}" for t, p in groups], fontsize=7, rotation=20, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95 % Wilson)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_traces(records: list[dict], cells: list[dict], out_dir: Path) -> list[Path]:
    """One figure per trace name: median (and interquartile band) over episodes vs iteration."""
    names = sorted({k for r in records for k in r.get("trace", {})})
    if not names:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    for name in names:
        fig, ax = plt.subplots(figsize=(7, 4))
        drawn, lo, hi = False, np.inf, 0.0
        for c in cells:
            series = [r["trace"][name] for r in records if r["fingerprint"] == c["fingerprint"] and r.get("trace", {}).get(name)]
            if not series:
                continue
            n = int(np.median([len(s) for s in series]))
            if n < 2:
                continue
            M = np.full((len(series), n), np.nan)
            for i, s in enumerate(series):
                M[i, : min(n, len(s))] = s[:n]
            med = np.nanmedian(M, axis=0)
            q1, q3 = np.nanpercentile(M, 25, axis=0), np.nanpercentile(M, 75, axis=0)
            it = np.arange(n)
            ax.plot(it, med, label=f"{c['controller']} | {c['task']} | {c['perturbation']}", lw=1.2)
            ax.fill_between(it, q1, q3, alpha=0.15)
            drawn = True
            lo, hi = min(lo, float(np.nanmin(med))), max(hi, float(np.nanmax(med)))
        if not drawn:
            plt.close(fig)
            continue
        ax.set_xlabel("control iteration")
        ax.set_ylabel(name)
        if lo > 0 and hi / lo > 100:
            ax.set_yscale("log")
            ax.set_ylim(bottom=max(lo, 1e-3 * hi, 1e-4))
        ax.legend(fontsize=6)
        fig.tight_layout()
        p = out_dir / f"trace_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


# --- report --------------------------------------------------------------------------------
def write_report(out_dir: str | Path, suite_name: str, cells: list[dict], records: list[dict],
                 tables: list[TableSpec], meta: dict, skipped: list[str] = ()) -> tuple[str, list[dict]]:
    """Write report.md (+ plots) into ``out_dir``; return the printed text and table entries."""
    out = Path(out_dir)
    plots = out / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    printed = [f"## {suite_name}: success per cell (k/n, rate [95 % Wilson])", "", pivot_table(cells)]
    rendered = []
    for t in tables:
        text, entries = render_seed_table(t, records)
        printed += ["", text]
        rendered.append({"title": t.title, "metric": t.metric, "entries": entries})
    lines = [f"# Evaluation report: {suite_name}", ""]
    lines += [f"- {k}: {v}" for k, v in meta.items()]
    lines += ["", *printed, "", "## Cells (medians over episodes)", "", cell_table(cells), ""]
    if skipped:
        lines += ["## Skipped (pending names)", ""] + [f"- {s}" for s in skipped] + [""]
    lines += ["## Plots", ""]
    sp = plot_success(cells, plots / "success.png")
    if sp:
        lines += [f"![success per cell](plots/{sp.name})", ""]
    for p in plot_traces(records, cells, plots):
        lines += [f"![{p.stem}](plots/{p.name})", ""]
    vids = sorted({r["video"] for r in records if r.get("video")})
    if vids:
        lines += ["## Videos", ""] + [f"- [{Path(v).name}]({os.path.relpath(v, out)})" for v in vids] + [""]
    fails = [r for r in records if r.get("failure") and not r["success"]]
    if fails:
        lines += ["## Failure examples", ""]
        seen = set()
        for r in fails:
            key = (r["fingerprint"], r["failure"].split(":", 1)[0])
            if key in seen:
                continue
            seen.add(key)
            detail = f" ({r['failure_detail']})" if r.get("failure_detail") else ""
            lines.append(f"- {r['controller']} | {r['task']} | {r['perturbation']} ep {r['episode']} (seed {r['seed']}): "
                         f"{r['failure']}{detail}")
        lines.append("")
    tmp = out / "report.md.tmp"
    tmp.write_text("\n".join(lines))
    os.replace(tmp, out / "report.md")
    return "\n".join(printed), rendered


__all__ = ["cell_table", "pivot_table", "render_seed_table", "summarize_cell", "write_report"]
