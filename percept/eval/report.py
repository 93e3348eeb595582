"""Tables (markdown, printed and in report.md), seed-table reproductions, plots and the report.

Reports show mm and degrees; records already carry those units.
"""
from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from percept.eval.results import _median, summarize_cell
from percept.eval.specs import TableSpec
from percept.util.io import write_text_atomic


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


PENDING = "pending"  # an entry no episode of this run reached (its method is pending, or not run yet)

#: Perturbation effects after which the receptacle prior T_BH_prior is no longer exact.
PRIOR_EFFECTS = ("calibration_noise", "prior_noise", "yaw_offset", "moving_receptacle")


def _metric(records: list[dict], metric: str) -> str:
    if not records:
        return PENDING
    k, n = sum(r["success"] for r in records), len(records)
    if metric == "count":
        return f"{k}/{n}"
    if metric == "rate":
        return f"{k / n:.2f}"
    med = _median([r["sim_time_s"] for r in records if r["success"]])
    return "—" if med is None else f"{med:.1f}"


def reference_label(records: list[dict], effects: dict[str, list[str]] | None = None) -> str | None:
    """"Oracle (ground truth)" if every record is the oracle's; "Direct, exact prior" if every
    record is the direct baseline under perturbations that leave the receptacle prior exact
    (``effects``: perturbation name -> effect kinds; unknown names count as inexact); else
    None. Such entries are references of the harness, not competitors of a paper's method."""
    ctrls = {r["controller"] for r in records}
    if not records or len(ctrls) != 1:
        return None
    (ctrl,) = ctrls
    if ctrl == "oracle":
        return "Oracle (ground truth)"
    if ctrl == "direct" and effects is not None:
        perts = {r["perturbation"] for r in records}
        if all(p in effects and not set(effects[p]) & set(PRIOR_EFFECTS) for p in perts):
            return "Direct, exact prior"
    return None


def render_seed_table(table: TableSpec, records: list[dict],
                      effects: dict[str, list[str]] | None = None) -> tuple[str, list[dict]]:
    """The table in the seed's layout: label columns, then for every column ``paper`` and
    ``ours``. Entries without records say "pending"; reference entries (oracle, direct with
    an exact prior: :func:`reference_label`) carry their label so that they do not read as
    beating the paper."""
    from percept.eval.catalog import merge_selectors

    header = list(table.row_header)
    for col in table.columns:
        header += [f"{col.get('label', '')} (paper)", f"{col.get('label', '')} (ours)"]
    body, entries, refs = [], [], set()
    for ri, row in enumerate(table.rows):
        label = row.get("label", "")
        labels = [str(x) for x in (label if isinstance(label, list) else [label])]
        labels += [""] * (len(table.row_header) - len(labels))
        line = list(labels)
        for ci, col in enumerate(table.columns):
            paper = "—"
            if ri < len(table.published) and ci < len(table.published[ri]) and table.published[ri][ci] is not None:
                paper = str(table.published[ri][ci])
            parts, matched = [], []
            for s in (table.split or [{}]):
                sel = merge_selectors(row, col, s, where=table.title)
                recs = [r for r in records if "controller" in sel and _matches(sel, r)]
                parts.append(_metric(recs, table.metric))
                matched += recs
            ours = PENDING if all(p == PENDING for p in parts) else "/".join(parts)
            ref = reference_label(matched, effects)
            counts = {} if table.split else {"k": sum(bool(r["success"]) for r in matched), "n": len(matched)}
            if ref:
                refs.add(ref)
                ours = f"{ours} ({ref})"
            line += [paper, ours]
            entries.append({"row": labels, "column": col.get("label", ""), "paper": paper, "ours": ours,
                            "reference": ref, **counts})
        body.append(line)
    text = f"**{table.title}**" + (f" ({table.source})" if table.source else "") + "\n\n" + markdown_table(header, body)
    if refs:
        text += ("\n\nReference entries (" + "; ".join(sorted(refs)) + ") are upper bounds of this harness "
                 "(ground-truth poses, or an exact receptacle prior), not results comparable to the paper's.")
    if any(e["ours"] == PENDING for e in entries):
        text += f"\n\n\"{PENDING}\": no episode of this run for the entry (its method is not implemented yet)."
    if table.note:
        text += f"\n\n{table.note}"
    return text, entries


# --- plots --------------------------------------------------------------------------------
def colors(n: int) -> list:
    """``n`` distinct colours: tab10 up to 10, tab20 up to 20, then evenly spaced hues (no
    colour repeats, however many cells)."""
    import matplotlib

    if n <= 10:
        return [matplotlib.colormaps["tab10"](i) for i in range(n)]
    if n <= 20:
        return [matplotlib.colormaps["tab20"](i) for i in range(n)]
    return [matplotlib.colormaps["hsv"](i / n) for i in range(n)]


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
    for k, (ctrl, color) in enumerate(zip(ctrls, colors(len(ctrls)))):
        xs, ys, lo, hi = [], [], [], []
        for g, key in enumerate(groups):
            c = next((c for c in cells if (c["task"], c["perturbation"]) == key and c["controller"] == ctrl), None)
            if c is None or not c["episodes"]:
                continue
            xs.append(g + (k - (len(ctrls) - 1) / 2) * width)
            ys.append(c["success_rate"])
            lo.append(c["success_rate"] - c["wilson_low"])
            hi.append(c["wilson_high"] - c["success_rate"])
        ax.bar(xs, ys, width * 0.9, yerr=[lo, hi], capsize=3, label=ctrl, color=color)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels([f"{t}\n{p}" for t, p in groups], fontsize=7, rotation=20, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95 % Wilson)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _band(series: list[list[float]]) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """Median and interquartile band over episodes (each a list per control iteration),
    cut at the median length; None without episodes or for fewer than 2 iterations."""
    if not series:
        return None
    n = int(np.median([len(s) for s in series]))
    if n < 2:
        return None
    M = np.full((len(series), n), np.nan)
    for i, s in enumerate(series):
        M[i, : min(n, len(s))] = s[:n]
    # traces hold NaN where a value does not exist yet (no blob, no filter): an iteration with
    # none in any episode gives NaN, which the plot leaves blank, not a warning for the user
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanmedian(M, axis=0), np.nanpercentile(M, 25, axis=0), np.nanpercentile(M, 75, axis=0)


def _trace_row(name: str) -> int:
    """Row of a trace in the cell figure: 0 lateral / alignment errors, 1 depths."""
    return 1 if "depth" in name else 0


#: Trace figures drawn per report (one per cell, in cell order; a grid suite has hundreds).
MAX_TRACE_PLOTS = 24


def plot_table_map(title: str, entries: list[dict], path: Path) -> Path | None:
    """A seed table as a heat map: our success rate per row x column, each square labelled
    k/n and, where the paper has an entry, the paper's beneath. None when the entries carry
    no counts (split tables, or a metric other than success) or have no episodes."""
    if not entries or any("n" not in e for e in entries) or not any(e["n"] for e in entries):
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(dict.fromkeys(" ".join(x for x in e["row"] if x) for e in entries))
    cols = list(dict.fromkeys(e["column"] for e in entries))
    rate = np.full((len(rows), len(cols)), np.nan)
    fig, ax = plt.subplots(figsize=(1.0 + 0.85 * len(cols), 1.0 + 0.55 * len(rows)))
    for e in entries:
        i, j = rows.index(" ".join(x for x in e["row"] if x)), cols.index(e["column"])
        if e["n"]:
            rate[i, j] = e["k"] / e["n"]
            paper = "" if e["paper"] in ("—", "-", "") else f"\n({e['paper']})"
            ax.text(j, i, f"{e['k']}/{e['n']}{paper}", ha="center", va="center", fontsize=7)
    im = ax.imshow(rate, cmap="RdYlGn", vmin=0.0, vmax=1.0, aspect="auto")
    ax.set_xticks(range(len(cols)), cols, fontsize=7, rotation=45, ha="right")
    ax.set_yticks(range(len(rows)), rows, fontsize=7)
    fig.colorbar(im, ax=ax, label="success rate (ours)")
    ax.set_title(title if len(title) < 90 else title[:87] + "...", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_traces(records: list[dict], cells: list[dict], out_dir: Path, limit: int = MAX_TRACE_PLOTS) -> list[Path]:
    """One figure per cell, for the first ``limit`` cells with traces: successes (left) and
    failures (right), lateral errors (top) and depths (bottom) in mm vs control iteration,
    median and interquartile band over episodes. The harness's ground truth (``true_*``
    traces, solid) is drawn beside what the controller believed (its own traces, dashed);
    every trace name keeps one colour in all panels."""
    names = sorted({k for r in records for k, v in r.get("trace", {}).items() if v})
    if not names:
        return []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    color = dict(zip(names, colors(len(names))))
    paths = []
    for c in cells:
        if len(paths) >= limit:
            break
        recs = [r for r in records if r["fingerprint"] == c["fingerprint"] and r.get("trace")]
        if not recs:
            continue
        fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex="col", squeeze=False)
        drawn = False
        for col, (title, ok) in enumerate((("successes", True), ("failures", False))):
            group = [r for r in recs if bool(r["success"]) == ok]
            axes[0, col].set_title(f"{title} ({len(group)} episodes)", fontsize=9)
            for name in names:
                band = _band([r["trace"][name] for r in group if r["trace"].get(name)])
                if band is None:
                    continue
                med, q1, q3 = band
                ax = axes[_trace_row(name), col]
                it = np.arange(len(med))
                true = name.startswith("true_")
                ax.plot(it, med, lw=1.6 if true else 1.2, ls="-" if true else "--", color=color[name],
                        label=name + ("" if true else " (controller)"))
                ax.fill_between(it, q1, q3, alpha=0.15, color=color[name])
                drawn = True
        if not drawn:
            plt.close(fig)
            continue
        for (row, col), ax in np.ndenumerate(axes):
            ax.set_ylabel(("lateral / alignment error" if row == 0 else "depth") + " (mm)", fontsize=8)
            if row == 1:
                ax.set_xlabel("control iteration", fontsize=8)
            if ax.lines:
                ax.legend(fontsize=6)
        fig.suptitle(f"{c['controller']} | {c['task']} | {c['perturbation']}: true (solid) vs believed (dashed)",
                     fontsize=10)
        fig.tight_layout()
        p = out_dir / f"trace_{'_'.join((c['task'], c['controller'], c['perturbation'])).replace('+', '-')}.png"
        fig.savefig(p, dpi=100)
        plt.close(fig)
        paths.append(p)
    return paths


# --- report --------------------------------------------------------------------------------
#: Failures listed in full in report.md; the rest are counted.
MAX_FAILURES = 50


def failure_lines(records: list[dict], limit: int = MAX_FAILURES) -> list[str]:
    """One line per failed episode (cell, episode, seed, reason), the first ``limit`` of
    them, then "... and K more" if there are more."""
    fails = [r for r in records if not r["success"]]
    lines = []
    for r in fails[:limit]:
        detail = f" ({r['failure_detail']})" if r.get("failure_detail") else ""
        lines.append(f"- {r['controller']} | {r['task']} | {r['perturbation']} ep {r['episode']} (seed {r['seed']}): "
                     f"{' '.join(str(r.get('failure') or 'not_seated').split())}{detail}")
    if len(fails) > limit:
        lines.append(f"- ... and {len(fails) - limit} more (results.jsonl has every record)")
    return lines


def write_report(out_dir: str | Path, suite_name: str, cells: list[dict], records: list[dict],
                 tables: list[TableSpec], meta: dict, skipped: list[str] = (),
                 effects: dict[str, list[str]] | None = None) -> tuple[str, list[dict]]:
    """Write report.md (+ plots) into ``out_dir``; return the printed text and table entries.
    ``effects``: perturbation name -> effect kinds (to label reference entries)."""
    out = Path(out_dir)
    plots = out / "plots"
    plots.mkdir(parents=True, exist_ok=True)
    printed = [f"## {suite_name}: success per cell (k/n, rate [95 % Wilson])", "", pivot_table(cells)]
    rendered = []
    for t in tables:
        text, entries = render_seed_table(t, records, effects)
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
    for i, (t, r) in enumerate(zip(tables, rendered)):
        mp = plot_table_map(t.title, r["entries"], plots / f"table{i}.png")
        if mp:
            lines += [f"![{t.title}](plots/{mp.name})", ""]
    traced = plot_traces(records, cells, plots)
    for p in traced:
        lines += [f"![{p.stem}](plots/{p.name})", ""]
    if len(traced) == MAX_TRACE_PLOTS and len(cells) > MAX_TRACE_PLOTS:
        lines += [f"(Trace plots of the first {MAX_TRACE_PLOTS} cells only; the traces of all are in results.jsonl.)", ""]
    vids = sorted({r["video"] for r in records if r.get("video")})
    if vids:
        lines += ["## Videos", ""] + [f"- [{Path(v).name}]({os.path.relpath(v, out)})" for v in vids] + [""]
    fails = failure_lines(records)
    if fails:
        n = sum(not r["success"] for r in records)
        lines += [f"## Failures ({n} of {len(records)} episodes)", "", *fails, ""]
    write_text_atomic(out / "report.md", "\n".join(lines))
    return "\n".join(printed), rendered


__all__ = ["cell_table", "failure_lines", "pivot_table", "plot_table_map", "reference_label", "render_seed_table", "summarize_cell",
           "write_report"]
