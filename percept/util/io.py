"""Atomic file writes: write to a temporary name beside the target, fsync, rename.

A reader (or a rerun after a crash) sees either the old file or the complete new one,
never a half-written one. The temporary name carries the process id, so two processes
writing the same target do not clobber each other's temporary file.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> write_json_atomic(d / "a.json", {"b": 1, "a": [1.5]})
>>> (d / "a.json").read_text()
'{\\n "a": [\\n  1.5\\n ],\\n "b": 1\\n}\\n'
>>> sorted(p.name for p in d.iterdir())
['a.json']
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Callable


def tmp_path(path: str | Path) -> Path:
    """The temporary name :func:`write_bytes_atomic` writes ``path`` through."""
    path = Path(path)
    return path.with_name(f"{path.name}.tmp-{os.getpid()}")


def write_bytes_atomic(path: str | Path, data: bytes, fsync: bool = True) -> None:
    """Write ``data`` to ``path`` through a temporary name and a rename."""
    path = Path(path)
    tmp = tmp_path(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            if fsync:
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_text_atomic(path: str | Path, text: str) -> None:
    write_bytes_atomic(path, text.encode())


def dumps_json(obj: Any, default: Callable[[Any], Any] | None = None, indent: int = 1) -> str:
    """Canonical JSON (sorted keys, fixed indentation): equal objects give equal bytes.
    ``default`` converts values json cannot (numpy scalars, paths...)."""
    return json.dumps(obj, sort_keys=True, indent=indent, allow_nan=True, default=default) + "\n"


def write_json_atomic(path: str | Path, obj: Any, default: Callable[[Any], Any] | None = None,
                      indent: int = 1) -> None:
    write_bytes_atomic(path, dumps_json(obj, default, indent).encode())


def write_file_atomic(path: str | Path, write: Callable[[Path], None]) -> None:
    """Let ``write(tmp)`` create the file at a temporary path (e.g. a video encoder or
    ``np.savez``), then rename it onto ``path``. The temporary keeps ``path``'s suffix so
    writers that pick a format from the extension still work."""
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp-{os.getpid()}{path.suffix}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
