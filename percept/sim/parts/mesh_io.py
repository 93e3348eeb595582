"""Reading a user's mesh file for a part (STL, OBJ, ... through trimesh) with errors that name
the file and say what is wrong: missing, not parseable, truncated STL, not a closed volume, or
a size that says the file is in millimetres (metres are expected; ``mesh_scale`` converts)."""
from __future__ import annotations

import os

import trimesh

from percept.sim.parts.base import PartError

MAX_EXTENT = 0.3  # m; a bigger part is probably in millimetres


def _stl_problem(path: str) -> str | None:
    """Why ``path`` is not an STL file (None if it looks like one). trimesh reads a broken
    binary STL as text and then fails with an unrelated error (a missing text-decoding module)."""
    size = os.path.getsize(path)
    with open(path, "rb") as fh:
        head = fh.read(4096)
    n = int.from_bytes(head[80:84], "little") if len(head) >= 84 else 0
    if n > 0 and size == 84 + 50 * n:
        return None  # binary STL (trimesh needs the exact length too)
    try:
        if head.decode("ascii").lstrip().lower().startswith("solid"):
            return None  # ASCII STL
    except UnicodeDecodeError:
        pass
    if size < 84:
        return f"is not a valid STL file ({size} bytes: neither ASCII STL nor a binary STL header)"
    return (f"is not a valid STL file: not ASCII STL, and its binary header announces {n} triangles "
            f"({84 + 50 * n} bytes) but the file has {size} bytes (truncated or corrupt)")


def load_mesh(path: str | os.PathLike, scale: float = 1.0, what: str = "mesh") -> trimesh.Trimesh:
    """Read a closed mesh from ``path`` (scaled to metres); PartError names the file on failure."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise PartError(f"{what} file {path!r} does not exist")
    ext = os.path.splitext(path)[1].lower()
    problem = _stl_problem(path) if ext == ".stl" else None
    if problem:
        raise PartError(f"{what} file {path!r} {problem}")
    try:
        mesh = trimesh.load(path, force="mesh")
    except ImportError as exc:  # trimesh's lazy imports fail on input it cannot parse
        raise PartError(f"{what} file {path!r} could not be parsed as {ext or 'a mesh'} "
                        f"(corrupt, or not in that format)") from exc
    except Exception as exc:
        raise PartError(f"{what} file {path!r} could not be read: {exc}") from exc
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise PartError(f"{what} file {path!r} holds no triangles")
    mesh = mesh.copy()
    mesh.merge_vertices()
    if not mesh.is_volume:
        trimesh.repair.fix_normals(mesh)
        trimesh.repair.fill_holes(mesh)
    if not mesh.is_volume or mesh.volume <= 0:
        raise PartError(f"{what} file {path!r} is not a closed volume (watertight, consistently wound); "
                        "it cannot be approximated by convex pieces")
    mesh.apply_scale(scale)
    ext = mesh.extents
    if ext.max() > MAX_EXTENT:
        raise PartError(f"{what} file {path!r} is {ext.max():.3g} m across after mesh_scale={scale}; "
                        "millimetre files need mesh_scale=0.001")
    if ext.min() < 1e-3:
        raise PartError(f"{what} file {path!r} is thinner than 1 mm after mesh_scale={scale}")
    return mesh


__all__ = ["MAX_EXTENT", "load_mesh"]
