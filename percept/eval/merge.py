"""Combine result folders (shards, machines, multirun jobs) into one summary.

    python -m percept.eval.merge outputs/eval/default/shard-0of2 outputs/eval/default/shard-1of2 \
        --out outputs/eval/default/merged

Records are deduplicated by (cell fingerprint, episode); the suite (for table layouts
and cell order) is taken from the first input folder that has a ``suite.json``.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
from pathlib import Path

from percept.eval.report import write_report
from percept.eval.results import read_records, record_key, record_line, summarize, write_json
from percept.eval.specs import Suite
from percept.util.io import write_text_atomic


def merge(dirs: list[str | Path], out: str | Path) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    records: dict[tuple, dict] = {}
    suite = None
    for d in dirs:
        d = Path(d)
        if not (d / "results.jsonl").exists():
            raise FileNotFoundError(f"{d}: no results.jsonl")
        for r in read_records(d / "results.jsonl"):
            records.setdefault(record_key(r), r)
        if suite is None and (d / "suite.json").exists():
            suite = Suite.from_plain(json.loads((d / "suite.json").read_text()))
    recs = sorted(records.values(), key=lambda r: (r["task"], r["controller"], r["perturbation"], r["episode"]))
    write_text_atomic(out / "results.jsonl", "".join(record_line(r) for r in recs))
    order = [c.key for c in suite.cells] if suite else None
    if suite is not None:
        fps = {c.fingerprint for c in suite.cells}
        stale = [r for r in recs if r["fingerprint"] not in fps]
        recs = [r for r in recs if r["fingerprint"] in fps] or recs
        if stale:
            print(f"note: {len(stale)} records from other cell configurations are kept in results.jsonl but not summarised")
        write_json(out / "suite.json", suite.to_plain())
    cells = summarize(recs, order)
    name = suite.name if suite else "merged"
    meta = {"suite": name, "merged_from": ", ".join(str(d) for d in dirs), "out": str(out),
            "created": _dt.datetime.now().isoformat(timespec="seconds"), "episodes": len(recs)}
    text, tables = write_report(out, name, cells, recs, suite.tables if suite else [], meta,
                                suite.skipped if suite else [], suite.effect_kinds() if suite else None)
    summary = {**meta, "cells": cells, "tables": tables, "skipped": suite.skipped if suite else []}
    write_json(out / "summary.json", summary)
    print(text)
    return summary


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m percept.eval.merge", description=__doc__.split("\n\n")[0])
    ap.add_argument("dirs", nargs="+", help="result folders (each with results.jsonl)")
    ap.add_argument("--out", required=True, help="folder for the merged results.jsonl, summary.json, report.md")
    args = ap.parse_args(argv)
    merge(args.dirs, args.out)


if __name__ == "__main__":
    main()
