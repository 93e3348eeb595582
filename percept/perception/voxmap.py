"""Signed-distance voxel maps and point shells (the two halves of the voxelmap-pointshell
contact model, :mod:`percept.perception.contact_model`), built from watertight meshes.

Metres throughout; a voxel map lives in its solid's frame (the receptacle's H), a point
shell in its body's frame (the peg's O).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy import ndimage

@dataclass(frozen=True)
class VoxelMap:
    """Signed distance of a solid sampled on a regular grid.

    sdf: (nx, ny, nz) float32, metres, > 0 outside the solid, < 0 inside.
    origin: (3,) position of voxel (0, 0, 0)'s centre in the solid's frame, metres.
    pitch: voxel edge, metres.
    """

    sdf: np.ndarray
    origin: np.ndarray
    pitch: float

    @property
    def lo(self) -> np.ndarray:
        """(3,) lowest point where trilinear lookup is defined (first voxel centre)."""
        return self.origin

    @property
    def hi(self) -> np.ndarray:
        """(3,) highest point where trilinear lookup is defined (last voxel centre)."""
        return self.origin + (np.array(self.sdf.shape) - 1) * self.pitch

    def lookup(self, p: np.ndarray) -> np.ndarray:
        """Trilinear signed distance at points ``p`` (..., 3) in the solid's frame (m).
        Points outside the grid read the nearest border value (the grid's ``margin``
        beyond the solid: free space, no penetration). float32, shape ``p.shape[:-1]``."""
        g = (np.asarray(p, np.float32) - self.origin.astype(np.float32)) / np.float32(self.pitch)
        return self.lookup_grid(*(np.ascontiguousarray(g[..., k]) for k in range(3)))

    def lookup_grid(self, gx: np.ndarray, gy: np.ndarray, gz: np.ndarray) -> np.ndarray:
        """:meth:`lookup` at grid coordinates (voxel units from voxel (0, 0, 0)'s centre),
        one float32 array per axis, all of one shape (separate contiguous arrays: strided
        views of an (..., 3) array make every elementwise pass slower); they are clipped
        and overwritten with the fractions in place."""
        n = self.sdf.shape
        sy, sx = n[2], n[1] * n[2]
        base = None
        for g, nk, stride in ((gx, n[0], sx), (gy, n[1], sy), (gz, n[2], 1)):
            np.clip(g, 0, np.float32(nk - 1.0001), out=g)
            i = g.astype(np.intp)  # floor: g >= 0; intp so take() need not convert
            g -= i  # the fraction, float32 in place
            if stride != 1:
                i *= stride
            base = i if base is None else base + i
        flat = self.sdf.reshape(-1)

        def edge(off):  # interpolate along z (adjacent in memory); shifted views, no index sums
            v0 = flat[off:].take(base)
            return v0 + gz * (flat[off + 1:].take(base) - v0)

        c00, c01 = edge(0), edge(sy)
        c10, c11 = edge(sx), edge(sx + sy)
        c0 = c00 + gy * (c01 - c00)
        c1 = c10 + gy * (c11 - c10)
        return c0 + gx * (c1 - c0)

    def lookup_nearest_grid(self, gx: np.ndarray, gy: np.ndarray, gz: np.ndarray) -> np.ndarray:
        """The value of the nearest voxel centre (the seed's voxmap query, McNeely's VPS: one
        read instead of the eight of :meth:`lookup_grid`), same arguments (left unchanged);
        off the grid the nearest border voxel. float32, their shape."""
        n = self.sdf.shape
        base = None
        for g, nk, stride in ((gx, n[0], n[1] * n[2]), (gy, n[1], n[2]), (gz, n[2], 1)):
            i = np.clip(g + np.float32(0.5), 0, np.float32(nk - 1)).astype(np.intp)
            if stride != 1:
                i *= stride
            base = i if base is None else base + i
        return self.sdf.reshape(-1).take(base)

    def at_most_nearest_grid(self, gx: np.ndarray, gy: np.ndarray, gz: np.ndarray, level: float) -> np.ndarray:
        """``lookup_nearest_grid(gx, gy, gz) <= level`` (bool, their shape), about four times
        faster: the index is formed in float32 (exact: the grid has far fewer than 2^24
        voxels) and read from a cached one-byte mask of the grid instead of the float map.
        The bridge test's invalid-class query, ten calls per filter step."""
        n = self.sdf.shape
        if int(np.prod(n)) >= 1 << 24:
            return self.lookup_nearest_grid(gx, gy, gz) <= level
        cache = self.__dict__.setdefault("_masks", {})  # frozen dataclass: no attribute assignment
        mask = cache.get(float(level))
        if mask is None:
            mask = cache[float(level)] = np.ascontiguousarray((self.sdf <= level).reshape(-1))
        f = [np.floor(np.clip(g + np.float32(0.5), 0, np.float32(nk - 1))) for g, nk in zip((gx, gy, gz), n)]
        f[0] *= np.float32(n[1] * n[2])
        f[1] *= np.float32(n[2])
        f[0] += f[1]
        f[0] += f[2]
        return mask.take(f[0].astype(np.int32))

    def lipschitz(self) -> float:
        """A Lipschitz constant of the trilinear lookup (per unit length, dimensionless):
        within a cell each partial derivative is an interpolation of the cell's edge
        differences / pitch, so the largest neighbour difference per axis bounds it (about 1
        for a true distance field; the map's band seams make it somewhat larger)."""
        d = [float(np.max(np.abs(np.diff(self.sdf, axis=k)))) / self.pitch for k in range(3)]
        return float(np.sqrt(sum(v * v for v in d)))


@dataclass(frozen=True)
class PointShell:
    """Points on a body's surface with inward unit normals, in the body frame.

    points: (P, 3) metres. normals_in: (P, 3) unit vectors pointing into the body.
    """

    points: np.ndarray
    normals_in: np.ndarray


# --------------------------------------------------------------------------- building
def _point_triangle_distance(P: np.ndarray, A: np.ndarray, B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """(M, T) Euclidean distance from points P (M, 3) to triangles (A, B, C) (T, 3) each."""
    AB, BC, CA = B - A, C - B, A - C
    n = np.cross(AB, -CA)
    nn = np.linalg.norm(n, axis=1)
    nhat = n / np.maximum(nn, 1e-30)[:, None]
    PA = P[:, None, :] - A[None]
    PB = P[:, None, :] - B[None]
    PC = P[:, None, :] - C[None]
    plane = np.einsum("mtk,tk->mt", PA, nhat)
    inside = ((np.einsum("mtk,tk->mt", np.cross(AB[None], PA), n) >= 0)
              & (np.einsum("mtk,tk->mt", np.cross(BC[None], PB), n) >= 0)
              & (np.einsum("mtk,tk->mt", np.cross(CA[None], PC), n) >= 0)
              & (nn[None] > 1e-20))

    def seg(Q, E):
        t = np.clip(np.einsum("mtk,tk->mt", Q, E) / np.maximum(np.einsum("tk,tk->t", E, E), 1e-30), 0, 1)
        return np.linalg.norm(Q - t[..., None] * E[None], axis=2)

    d_edge = np.minimum(np.minimum(seg(PA, AB), seg(PB, BC)), seg(PC, CA))
    return np.where(inside, np.abs(plane), d_edge)


def _occupancy(mesh: trimesh.Trimesh, xs: np.ndarray, ys: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """(nx, ny, nz) bool: voxel centres inside the watertight ``mesh``, by ray parity along
    +z per (x, y) column (exact away from the surface, no ray library needed)."""
    tri = mesh.triangles
    A, B, C = tri[:, 0], tri[:, 1], tri[:, 2]
    # Projected (xy) edge functions; vertical triangles (zero projected area) never cross.
    det = (B[:, 0] - A[:, 0]) * (C[:, 1] - A[:, 1]) - (C[:, 0] - A[:, 0]) * (B[:, 1] - A[:, 1])
    keep = np.abs(det) > 1e-14
    A, B, C, det = A[keep], B[keep], C[keep], det[keep]
    # Jitter the columns by an irrational fraction of a micrometre so no ray grazes an edge.
    X, Y = np.meshgrid(xs + 1.37e-7, ys + 2.71e-7, indexing="ij")
    cols = np.stack([X.ravel(), Y.ravel()], axis=1)
    occ = np.zeros((len(xs) * len(ys), len(zs)), bool)
    for s in range(0, len(cols), 4096):
        c = cols[s:s + 4096]
        px, py = c[:, 0:1] - A[None, :, 0], c[:, 1:2] - A[None, :, 1]
        l1 = (px * (C[:, 1] - A[:, 1]) - py * (C[:, 0] - A[:, 0])) / det
        l2 = (py * (B[:, 0] - A[:, 0]) - px * (B[:, 1] - A[:, 1])) / det
        hit = (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
        zc = A[:, 2] + l1 * (B[:, 2] - A[:, 2]) + l2 * (C[:, 2] - A[:, 2])
        zc = np.where(hit, zc, -np.inf)
        # crossings above each voxel centre: odd = inside
        above = (zc[:, :, None] > zs[None, None, :]).sum(axis=1)
        occ[s:s + 4096] = (above % 2) == 1
    return occ.reshape(len(xs), len(ys), len(zs))


def build_voxel_map(mesh: trimesh.Trimesh, pitch: float = 1e-3, margin: float = 6e-3,
                    band: float = 4e-3, block: int = 8) -> VoxelMap:
    """Signed-distance voxel map of a watertight mesh (its frame, metres).

    Exact point-to-triangle distances within ``band`` of the surface (triangles culled
    per ``block``^3 voxel block by their bounds), the Euclidean distance transform of the
    occupancy beyond it, less one pitch and at least ``band`` (only ever compared with
    thresholds of a few mm). The grid covers
    the mesh bounds plus ``margin``.
    """
    if not mesh.is_watertight:
        raise ValueError("voxel map needs a watertight mesh (sign comes from ray parity)")
    lo, hi = mesh.bounds[0] - margin, mesh.bounds[1] + margin
    n = np.ceil((hi - lo) / pitch).astype(int) + 1
    xs, ys, zs = (lo[k] + pitch * np.arange(n[k]) for k in range(3))
    occ = _occupancy(mesh, xs, ys, zs)
    edt = np.where(occ, -ndimage.distance_transform_edt(occ, sampling=pitch),
                   ndimage.distance_transform_edt(~occ, sampling=pitch))
    # Beyond the band: the voxel-centre EDT less one pitch (it overestimates the distance to
    # the surface by up to 0.87 pitch), at least the band: no 2 mm jump at the band's seam,
    # so the map's Lipschitz constant (the bound the pruning uses) stays near 1.
    sdf = np.sign(edt) * np.maximum(np.abs(edt) - pitch, band)
    tri = mesh.triangles
    tlo, thi = tri.min(axis=1), tri.max(axis=1)
    for i in range(0, n[0], block):
        for j in range(0, n[1], block):
            for k in range(0, n[2], block):
                sl = (slice(i, i + block), slice(j, j + block), slice(k, k + block))
                if np.all(np.abs(edt[sl]) > band + 2 * pitch):
                    continue  # the whole block is far from the surface
                blo = np.array([xs[i], ys[j], zs[k]]) - band
                bhi = np.array([xs[min(i + block, n[0]) - 1], ys[min(j + block, n[1]) - 1],
                                zs[min(k + block, n[2]) - 1]]) + band
                cand = np.all((thi >= blo) & (tlo <= bhi), axis=1)
                if not cand.any():
                    continue
                X, Y, Z = np.meshgrid(xs[sl[0]], ys[sl[1]], zs[sl[2]], indexing="ij")
                P = np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=1)
                t = tri[cand]
                d = _point_triangle_distance(P, t[:, 0], t[:, 1], t[:, 2]).min(axis=1).reshape(X.shape)
                near = d < band
                blk = sdf[sl]
                blk[near] = np.where(occ[sl][near], -d[near], d[near])
    return VoxelMap(sdf.astype(np.float32), lo.astype(np.float64), float(pitch))


def build_point_shell(mesh: trimesh.Trimesh, spacing: float = 3e-3, max_height: float | None = None,
                      seed: int = 0) -> PointShell:
    """Point shell of a body mesh: about one point per ``spacing``-sized cell of its surface
    (dense surface samples, one kept per cell, the one nearest the cell centre), with the
    inward face normal; points above ``max_height`` (body z, m) dropped. Deterministic."""
    count = int(np.ceil(mesh.area / (spacing / 4) ** 2))
    pts, face = trimesh.sample.sample_surface(mesh, count, seed=seed)
    pts = np.asarray(pts)
    normals = -np.asarray(mesh.face_normals)[face]
    if max_height is not None:
        keep = pts[:, 2] <= max_height
        pts, normals = pts[keep], normals[keep]
    cell = np.floor(pts / spacing).astype(np.int64)
    off = np.linalg.norm(pts - (cell + 0.5) * spacing, axis=1)
    order = np.lexsort((off, cell[:, 2], cell[:, 1], cell[:, 0]))
    c = cell[order]
    first = np.ones(len(c), bool)
    first[1:] = np.any(c[1:] != c[:-1], axis=1)
    sel = order[first]
    return PointShell(pts[sel].copy(), normals[sel].copy())
