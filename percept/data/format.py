"""On-disk dataset format: deterministic ``.npz`` shards, per-shard records, ``meta.json``.

A dataset is one folder (see ``datasets/README.md`` for the full description)::

    <root>/config.json          generator config (written first; guards resume against a changed config)
    <root>/shard_00000.npz      fixed-size shards: zip of .npy arrays, leading axis = sample
    <root>/shard_00000.json     per-shard record: sha256, bytes, sample count (written after the shard)
    <root>/meta.json            written last, atomically, once every shard exists: schema, checksums, ...

Every file is written to a temporary name and renamed (``os.replace``), so a file with a
final name is always complete; a crash leaves at most a ``*.tmp-<pid>`` file that readers
never look at. Zip entries carry a fixed timestamp and are written in sorted order, so the
same arrays always give the same bytes.

Errors about bad files are :class:`DatasetError` and name the file.
"""
from __future__ import annotations

import hashlib
import io
import json
import re
import struct
import zipfile
from pathlib import Path

import numpy as np

from percept.util.io import write_bytes_atomic, write_json_atomic  # noqa: F401 - write_json_atomic re-exported

#: Bump when the layout or the meaning of an array changes; readers refuse other versions.
SCHEMA_VERSION = 1
META_NAME = "meta.json"
CONFIG_NAME = "config.json"
SHARD_RE = re.compile(r"^shard_(\d{5})\.npz$")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


class DatasetError(RuntimeError):
    """A dataset file is missing, truncated, corrupt or of the wrong schema; the message names it."""


def shard_name(index: int) -> str:
    return f"shard_{index:05d}.npz"


def record_name(index: int) -> str:
    return f"shard_{index:05d}.json"


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def read_json(path: Path, what: str = "file") -> dict:
    path = Path(path)
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        raise DatasetError(f"{what} not found: {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise DatasetError(f"corrupt {what} {path}: {exc}") from None


def write_shard(path: Path, arrays: dict[str, np.ndarray], compress: bool = False) -> tuple[str, int]:
    """Write ``arrays`` as a deterministic ``.npz`` (temp name, then rename).

    compress: zip deflate (level 1) instead of stored entries. Returns (sha256, bytes).
    """
    path = Path(path)
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    blob = io.BytesIO()  # a shard is a few MB: built in memory, then one atomic write
    with zipfile.ZipFile(blob, "w", compression=method, allowZip64=True) as zf:
        for name in sorted(arrays):
            buf = io.BytesIO()
            np.lib.format.write_array(buf, np.ascontiguousarray(arrays[name]), allow_pickle=False)
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE)
            info.external_attr = 0o644 << 16
            info.create_system = 3
            zf.writestr(info, buf.getvalue(), compress_type=method, compresslevel=1 if compress else None)
    data = blob.getvalue()
    write_bytes_atomic(path, data)
    return hashlib.sha256(data).hexdigest(), len(data)


def _member_offset(f, info: zipfile.ZipInfo) -> int:
    """Byte offset of a stored zip member's data (after its local header)."""
    f.seek(info.header_offset)
    header = f.read(30)
    if len(header) != 30 or header[:4] != b"PK\x03\x04":
        raise ValueError(f"bad local header for {info.filename}")
    name_len, extra_len = struct.unpack("<HH", header[26:30])
    return info.header_offset + 30 + name_len + extra_len


def read_shard(path: Path, schema: dict[str, tuple[str, tuple[int, ...]]], n: int,
               mmap: bool = True) -> dict[str, np.ndarray]:
    """Read and validate one shard.

    schema: array name -> (dtype string, per-sample shape); every array must have shape
    ``(n, *per_sample)`` and that dtype, and no other arrays may be present.
    mmap: memory-map stored (uncompressed) members instead of reading them.
    Raises :class:`DatasetError` naming ``path`` on any problem.
    """
    path = Path(path)
    if not path.is_file():
        raise DatasetError(f"missing shard {path}")
    out: dict[str, np.ndarray] = {}
    try:
        with open(path, "rb") as f, zipfile.ZipFile(f) as zf:
            infos = {i.filename[:-4]: i for i in zf.infolist() if i.filename.endswith(".npy")}
            if set(infos) != set(schema):
                raise DatasetError(f"shard {path}: arrays {sorted(infos)} differ from the schema {sorted(schema)}")
            for name, info in infos.items():
                if mmap and info.compress_type == zipfile.ZIP_STORED:
                    off = _member_offset(f, info)
                    f.seek(off)
                    version = np.lib.format.read_magic(f)
                    read_header = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                                   else np.lib.format.read_array_header_2_0)
                    shape, fortran, dtype = read_header(f)
                    if fortran:
                        raise ValueError(f"{name}: Fortran-ordered arrays are not used by this format")
                    data_off = f.tell()
                    nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
                    if data_off + nbytes > off + info.file_size:
                        raise ValueError(f"{name}: array data runs past its zip entry")
                    arr = np.memmap(path, dtype=dtype, mode="r", offset=data_off, shape=shape) if nbytes else np.zeros(shape, dtype)
                else:
                    with zf.open(info) as fh:
                        arr = np.lib.format.read_array(fh, allow_pickle=False)
                out[name] = arr
    except DatasetError:
        raise
    except (zipfile.BadZipFile, ValueError, EOFError, OSError, struct.error) as exc:
        raise DatasetError(f"corrupt shard {path}: {exc}") from None
    for name, (dtype, shape) in schema.items():
        arr = out[name]
        want = (n, *shape)
        if arr.dtype != np.dtype(dtype) or tuple(arr.shape) != want:
            raise DatasetError(f"shard {path}: array {name!r} is {arr.dtype}{tuple(arr.shape)}, "
                               f"expected {np.dtype(dtype)}{want}")
    return out


def load_meta(root: Path) -> dict:
    """Read ``meta.json`` of the dataset at ``root`` and check its schema version."""
    root = Path(root)
    path = root / META_NAME
    if not path.is_file():
        hint = " (shards exist: generation was interrupted or is still running; rerun generate.py " \
               "with the same config to finish it)" if any(root.glob("shard_*.npz")) else ""
        raise DatasetError(f"{path} not found: not a complete dataset{hint}")
    meta = read_json(path, "meta.json")
    version = meta.get("schema_version")
    if version != SCHEMA_VERSION:
        raise DatasetError(f"{path}: schema version {version!r}, this reader supports {SCHEMA_VERSION}; "
                           "regenerate the dataset or use a matching percept version")
    for key in ("kind", "arrays", "shards", "counts"):
        if key not in meta:
            raise DatasetError(f"{path}: missing key {key!r}")
    return meta


def array_schema(meta: dict) -> dict[str, tuple[str, tuple[int, ...]]]:
    """meta["arrays"] -> {name: (dtype, per-sample shape)}."""
    return {k: (v["dtype"], tuple(v["shape"])) for k, v in meta["arrays"].items()}
