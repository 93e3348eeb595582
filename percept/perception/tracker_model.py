"""Sparse viewpoint model of a rigid part for the model-based tracker (ICG-style).

The part is seen from ``n_views`` directions spread evenly on a sphere around it. For each
direction we "render" the mesh orthographically with a numpy z-buffer over densely sampled
surface points and keep two small point sets, all in the object frame O (m):

* surface points visible from that direction with their outward normals (the depth
  term's point-to-plane correspondences), and
* contour points on the silhouette's rim with the silhouette's outward normal in the view
  plane (the region term's correspondence lines).

At run time the tracker picks the view whose direction is closest to the direction from
the object to the camera. Only the mesh geometry is needed (any object with ``vertices``
(V, 3) and ``faces`` (F, 3), e.g. a trimesh), so nothing here depends on the simulator.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class ViewModelConfig:
    """Parameters of :func:`build_view_model`.

    n_views: viewing directions (Fibonacci sphere; 1000 gives ~6 deg between neighbours; the
      silhouette of the nearest view stands in for the true one, so fewer views bias the
      region term).
    n_surface: surface points kept per view. n_contour: contour points kept per view.
    grid: z-buffer resolution (cells across the bounding sphere's diameter) per view.
    min_cos: a surface point is kept only if its normal faces the view by at least this
      cosine (grazing points give poor point-to-plane constraints).
    view_distance_m: the views are pinhole projections from this far (m) from the part's
      centre, about where the cameras are (a silhouette's rim depends on the distance);
      0: orthographic.
    seed: the surface sampling and the per-view subsampling are drawn from this seed.
    """

    n_views: int = 1000
    n_surface: int = 200
    n_contour: int = 200
    grid: int = 64
    min_cos: float = 0.2
    view_distance_m: float = 0.3
    seed: int = 0

    def __post_init__(self) -> None:
        for key in ("n_views", "n_surface", "n_contour", "grid"):
            if int(getattr(self, key)) < 4:
                raise ValueError(f"ViewModelConfig.{key} must be >= 4, got {getattr(self, key)}")


@dataclass
class ViewModel:
    """The precomputed model. V views; per view up to S surface and Q contour points
    (padded: ``surface_valid`` / ``contour_valid`` mark real ones). Frame O, metres.

    directions: (V, 3) unit vectors from the object centre towards the viewer.
    surface: (V, S, 3) points; surface_normals: (V, S, 3) unit outward normals.
    contour: (V, Q, 3) rim points; contour_normals: (V, Q, 3) unit outward silhouette
      normals, perpendicular to the view direction.
    center: (3,) bounding-box centre; radius: bounding-sphere radius (m).
    vertices: (N, 3) mesh vertices (used to place hypotheses on a plane).
    faces: (F, 3) the mesh's triangles (the depth fit re-renders the mesh; None: not kept).
    """

    directions: np.ndarray
    surface: np.ndarray
    surface_normals: np.ndarray
    surface_valid: np.ndarray
    contour: np.ndarray
    contour_normals: np.ndarray
    contour_valid: np.ndarray
    center: np.ndarray
    radius: float
    vertices: np.ndarray
    faces: np.ndarray | None = None

    def closest_view(self, direction_O: np.ndarray) -> int:
        """Index of the view whose direction is closest to ``direction_O`` (3,), frame O."""
        d = np.asarray(direction_O, float)
        return int(np.argmax(self.directions @ (d / max(np.linalg.norm(d), 1e-12))))


def concat_meshes(meshes) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (N, 3), faces (F, 3)) of several meshes (objects with ``vertices`` and
    ``faces``, or :class:`~percept.sim.parts.base.VisualMesh` with a ``mesh``) as one."""
    if hasattr(meshes, "vertices"):
        meshes = [meshes]
    verts, faces, n = [], [], 0
    for m in meshes:
        m = getattr(m, "mesh", m)
        v = np.asarray(m.vertices, float)
        verts.append(v)
        faces.append(np.asarray(m.faces, np.int64) + n)
        n += len(v)
    if not verts:
        raise ValueError("concat_meshes: no meshes given")
    return np.concatenate(verts), np.concatenate(faces)


def fibonacci_sphere(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly on the sphere (golden-angle spiral)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def sample_surface(vertices: np.ndarray, faces: np.ndarray, n: int,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``n`` points drawn uniformly by area on the mesh, with their face normals (unit).
    Faces are assumed wound counter-clockwise seen from outside (trimesh's convention)."""
    tri = vertices[faces]  # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(cross, axis=1)
    keep = area2 > 1e-14
    tri, cross, area2 = tri[keep], cross[keep], area2[keep]
    f = rng.choice(len(tri), size=n, p=area2 / area2.sum())
    a, b = rng.random(n), rng.random(n)
    flip = a + b > 1.0
    a[flip], b[flip] = 1.0 - a[flip], 1.0 - b[flip]
    t = tri[f]
    p = t[:, 0] + a[:, None] * (t[:, 1] - t[:, 0]) + b[:, None] * (t[:, 2] - t[:, 0])
    return p, cross[f] / area2[f, None]


def _view_basis(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors (a, b) completing the view direction d to a right-handed frame."""
    ref = np.array([0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    a = np.cross(ref, d)
    a /= np.linalg.norm(a)
    return a, np.cross(d, a)


def _pick(idx: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    return idx if len(idx) <= k else np.sort(rng.choice(idx, size=k, replace=False))


def build_view_model(vertices: np.ndarray, faces: np.ndarray,
                     cfg: ViewModelConfig | None = None) -> ViewModel:
    """Precompute the sparse viewpoint model of a mesh (vertices (N, 3) m in frame O,
    faces (F, 3) indices). Deterministic for a given ``cfg.seed``."""
    cfg = cfg or ViewModelConfig()
    V = np.asarray(vertices, float)
    F = np.asarray(faces, np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3 or len(F) == 0:
        raise ValueError(f"build_view_model needs vertices (N, 3) and faces (F, 3), got {V.shape}, {F.shape}")
    rng = np.random.default_rng(cfg.seed)
    center = 0.5 * (V.min(0) + V.max(0))
    radius = float(np.linalg.norm(V - center, axis=1).max())
    G = int(cfg.grid)
    D = float(cfg.view_distance_m)
    if 0 < D < 2.0 * radius:
        raise ValueError(f"view_distance_m {D} must be 0 (orthographic) or >= twice the part's radius {radius:.3f} m")
    half = radius * (D / (D - radius) if D > 0 else 1.0)  # half-width covering the projected part
    cell = 2.0 * half / G
    # Several samples per z-buffer cell, so the silhouette has no holes on any face.
    tri = V[F]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    n_samples = int(np.clip(6.0 * area / cell**2, 20_000, 120_000))
    P, N = sample_surface(V, F, n_samples, rng)
    Pc = P - center
    dirs = fibonacci_sphere(int(cfg.n_views))
    S, Q = int(cfg.n_surface), int(cfg.n_contour)
    nv = len(dirs)
    surf = np.zeros((nv, S, 3))
    surf_n = np.zeros((nv, S, 3))
    surf_ok = np.zeros((nv, S), bool)
    cont = np.zeros((nv, Q, 3))
    cont_n = np.zeros((nv, Q, 3))
    cont_ok = np.zeros((nv, Q), bool)
    for k, d in enumerate(dirs):
        a, b = _view_basis(d)
        z = -(Pc @ d)  # distance from the plane through the centre (smaller = nearer)
        # Pinhole at ``view_distance_m`` (image plane through the centre), or orthographic.
        s = D / (D + z) if D > 0 else 1.0
        xa, yb = (Pc @ a) * s, (Pc @ b) * s
        ix = np.clip(((xa + half) / cell).astype(np.int64), 0, G - 1)
        iy = np.clip(((yb + half) / cell).astype(np.int64), 0, G - 1)
        pix = iy * G + ix
        zbuf = np.full(G * G, np.inf)
        np.minimum.at(zbuf, pix, z)  # nearest sample of each cell
        visible = (z <= zbuf[pix] + 1.5 * cell) & (N @ d > cfg.min_cos)
        sel = _pick(np.flatnonzero(visible), S, rng)
        surf[k, :len(sel)], surf_n[k, :len(sel)], surf_ok[k, :len(sel)] = P[sel], N[sel], True
        # Silhouette: occupied cells, closed and filled; its rim, with the outward normal
        # from the gradient of the blurred mask.
        mask = np.zeros(G * G, bool)
        mask[pix] = True
        mask = ndimage.binary_fill_holes(ndimage.binary_closing(mask.reshape(G, G), iterations=1))
        rim = mask & ~ndimage.binary_erosion(mask)
        soft = ndimage.gaussian_filter(mask.astype(float), 1.0)
        gy, gx = np.gradient(soft)
        g2 = -np.stack([gx.ravel(), gy.ravel()], axis=1)
        gn = np.linalg.norm(g2, axis=1)
        g2 /= np.maximum(gn, 1e-12)[:, None]
        # Each rim cell's 3-D point: of the samples in that cell, the one farthest out along
        # the outward normal (the front-most one would sit up to a cell inside the edge).
        on_rim = np.flatnonzero(rim.ravel()[pix] & (gn[pix] > 1e-6))
        cells = pix[on_rim]
        out = xa[on_rim] * g2[cells, 0] + yb[on_rim] * g2[cells, 1]
        top = np.full(G * G, -np.inf)
        np.maximum.at(top, cells, out)
        best_all = on_rim[out >= top[cells]]
        # One sample per cell (ties are rare; keep the first).
        _, first = np.unique(pix[best_all], return_index=True)
        best = best_all[first]
        idx = _pick(np.arange(len(best)), Q, rng)
        pts, cn = P[best[idx]], g2[pix[best[idx]]]
        n3 = cn[:, :1] * a + cn[:, 1:] * b
        m = len(idx)
        cont[k, :m], cont_n[k, :m], cont_ok[k, :m] = pts, n3, True
    return ViewModel(dirs, surf, surf_n, surf_ok, cont, cont_n, cont_ok, center, radius, V, F)
