"""Episode records (results.jsonl), Wilson intervals and per-cell summaries.

A record is one JSON object per line. Records are appended as episodes finish, so a
crash loses at most the last line; :func:`read_records` drops a truncated tail line.
"""
from __future__ import annotations

import json
import math
from collections import Counter
from pathlib import Path
from typing import Iterable

from percept.util.io import write_json_atomic, write_text_atomic

Z95 = 1.959963984540054

#: Per-record fields summarised by their median (record field -> summary field).
MEDIANS = {
    "pos_err_mm": "median_pos_err_mm",
    "rot_err_deg": "median_rot_err_deg",
    "lateral_err_mm": "median_lateral_err_mm",
    "depth_remaining_mm": "median_depth_remaining_mm",
    "insertion_depth_mm": "median_insertion_depth_mm",
    "sim_time_s": "median_sim_time_s",
    "wall_time_s": "median_wall_time_s",
    "control_steps": "median_control_steps",
    "peak_contact_force_N": "median_peak_contact_force_N",
    "peak_penetration_mm": "median_peak_penetration_mm",
}


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (95 % by default).

    >>> [round(x, 4) for x in wilson_interval(8, 10)]
    [0.4902, 0.9433]
    >>> [round(x, 4) for x in wilson_interval(0, 10)]
    [0.0, 0.2775]
    """
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    p = successes / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


def record_key(rec: dict) -> tuple[str, int]:
    return (rec["fingerprint"], int(rec["episode"]))


def read_records(path: str | Path, repair: bool = False) -> list[dict]:
    """All complete records in ``path`` (missing file: none). With ``repair``, a truncated
    last line is removed from the file (temporary file + rename)."""
    path = Path(path)
    if not path.exists():
        return []
    out, bad = [], False
    lines = path.read_text().splitlines()
    for i, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            if i < len(lines) - 1:
                raise ValueError(f"{path}: corrupt record on line {i + 1}") from None
            bad = True
    if bad and repair:
        write_text_atomic(path, "".join(record_line(r) for r in out))
    return out


def record_line(rec: dict) -> str:
    """One record as a results.jsonl line."""
    return json.dumps(rec, default=_json_default) + "\n"


def append_record(fh, rec: dict) -> None:
    fh.write(record_line(rec))
    fh.flush()


def _json_default(x):
    if hasattr(x, "tolist"):
        return x.tolist()
    if hasattr(x, "item"):
        return x.item()
    return str(x)


def failure_kind(reason: str | None) -> str:
    """``"diverged: warnings ..."`` -> ``"diverged"``."""
    return (reason or "").split(":", 1)[0]


def _median(xs: list[float]) -> float | None:
    xs = sorted(x for x in xs if x is not None and not (isinstance(x, float) and math.isnan(x)))
    if not xs:
        return None
    m = len(xs) // 2
    return float(xs[m]) if len(xs) % 2 else 0.5 * (xs[m - 1] + xs[m])


def summarize_cell(records: list[dict]) -> dict:
    n = len(records)
    k = sum(bool(r["success"]) for r in records)
    lo, hi = wilson_interval(k, n)
    r0 = records[0] if records else {}
    out = {
        "task": r0.get("task"), "controller": r0.get("controller"), "perturbation": r0.get("perturbation"),
        "fingerprint": r0.get("fingerprint"), "episodes": n, "successes": k,
        "success_rate": k / n if n else None, "wilson_low": lo, "wilson_high": hi,
    }
    for field, name in MEDIANS.items():
        out[name] = _median([r.get(field) for r in records])
    out["median_sim_time_success_s"] = _median([r.get("sim_time_s") for r in records if r["success"]])
    out["failures"] = dict(Counter(failure_kind(r.get("failure")) for r in records if not r["success"]))
    out["physics_violations"] = sum(is_physics_violation(r) for r in records)
    pens = [r.get("peak_penetration_mm") for r in records if r.get("peak_penetration_mm") is not None]
    out["max_peak_penetration_mm"] = max(pens) if pens else None
    lims = [r.get("penetration_limit_mm") for r in records if r.get("penetration_limit_mm") is not None]
    out["penetration_limit_mm"] = min(lims) if lims else None
    return out


def is_physics_violation(rec: dict) -> bool:
    """Whether an episode broke the honesty limit (its flag, or its failure reason in records
    that predate the flag)."""
    return bool(rec.get("physics_violation")) or failure_kind(rec.get("failure")) == "physics_violation"


def summarize(records: Iterable[dict], order: list[tuple] | None = None) -> list[dict]:
    """One summary per cell (records grouped by fingerprint), in ``order`` of
    (task, controller, perturbation) keys if given, else first appearance."""
    groups: dict[str, list[dict]] = {}
    for r in records:
        groups.setdefault(r["fingerprint"], []).append(r)
    cells = [summarize_cell(sorted(g, key=lambda r: r["episode"])) for g in groups.values()]
    if order:
        rank = {k: i for i, k in enumerate(order)}
        cells.sort(key=lambda c: rank.get((c["task"], c["controller"], c["perturbation"]), len(rank)))
    return cells


def write_json(path: str | Path, obj) -> None:
    """``obj`` as indented JSON, written atomically (numpy values converted)."""
    write_json_atomic(path, obj, default=_json_default, indent=2)
