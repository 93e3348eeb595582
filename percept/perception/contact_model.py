"""Virtual contact model (voxelmap-pointshell, DLR seed Sec. 4.2), vectorised over particles.

The receptacle is a signed-distance voxel map in its frame H (1 mm voxels, metres,
positive outside the material, negative inside); the peg is a point shell in its frame O
(points about 3 mm apart on its surface, each with the *inward* unit normal). For a peg
pose and N candidate hole positions the model gives, per candidate:

* the contact distance ``d`` (m): the deepest penetration of any shell point into the
  receptacle, ``max_j -sdf(p_j)``, positive for penetration (seed eq. 2);
* the class of eq. 2 with threshold ``d_t``: :data:`NO_CONTACT` (d < 0),
  :data:`CONTACT` (0 <= d < d_t), :data:`INVALID` (d >= d_t);
* the virtual contact wrench on the peg (6,), force N and torque Nm about O's origin,
  in frame O, frictionless and quasi-static as in the seed: each penetrating point
  pushes the peg back along its own inward surface normal (VPS), and the stiffness
  ``k`` is that of the contact as a whole, ``F = k mean_j(pen_j n_in_j)`` over the
  penetrating points (torque likewise with ``s_j x n_in_j``). Summing ``k pen_j n_j``
  over points instead (McNeely's plain sum) makes a flat face contact (hundreds of shell
  points) hundreds of times stiffer than an edge contact: 10 N would then mean a
  micrometre of penetration, a likelihood no 320 samples can hit. With the mean, 25000
  N/m turns the 5-20 N of an insertion into 0.2-0.8 mm of virtual penetration, which is
  what the seed's "stiffness selected such that the real contact wrenches are
  reproducible in magnitude" asks for.

All candidates share the peg pose and the hole orientation R_BH (the state is the hole
position only), so in H the shell of candidate i is the same point set shifted by
``-R_BH^T p_BH,i``: one (N, P) trilinear lookup serves them all.

Both representations are built from the parts' *visual* meshes (the watertight solids
the cameras see, ``PartBody.visuals``), not from the physics primitives. The shell keeps
only points up to ``max_height`` above the peg tip (default: hole depth + 10 mm); higher
points cannot reach the receptacle unless the tip is already far past an invalid depth.
A second, coarser shell (6 mm) serves the class-only evaluations of the bridge test
(``invalid``): they only ask whether a penetration reaches ``d_t`` = 2 mm, and they
are ten of the eleven contact evaluations of a filter step. The maps and shells are built
in :mod:`percept.perception.voxmap`.
"""
from __future__ import annotations

import functools
import hashlib
from dataclasses import dataclass

import numpy as np
import trimesh

# the two representations and their builders (re-exported: callers import them from here)
from percept.perception.voxmap import PointShell, VoxelMap, build_point_shell, build_voxel_map  # noqa: F401

NO_CONTACT, CONTACT, INVALID = 0, 1, 2

#: Contact distance (m) reported when no shell point lies in the voxel map (far apart).
FAR = 1.0

#: Lookups per chunk in :meth:`ContactModel.evaluate` (cache-sized temporaries).
CHUNK_POINTS = 65536


# --------------------------------------------------------------------------- the model
@dataclass
class ContactResult:
    """Per-candidate output of :meth:`ContactModel.evaluate` (N candidates).

    distance: (N,) contact distance d, m (> 0 = penetration). cls: (N,) int8 class of
    eq. 2. wrench: (N, 6) virtual force (N) and torque about O (Nm) on the peg, frame O;
    None when not asked for. centroid: (N, 3) the penetration-weighted mean of the penetrating
    shell points, frame O, m (where the contact acts: the lever of a friction force there);
    zeros out of contact; None when the wrench was not asked for.
    """

    distance: np.ndarray
    cls: np.ndarray
    wrench: np.ndarray | None
    centroid: np.ndarray | None = None


class ContactModel:
    """Voxelmap (receptacle, frame H) + point shell (peg, frame O) with a penalty stiffness.

    stiffness: N/m per penetrating shell point (seed Table 1: 25000). d_t: class threshold
    of eq. 2, m (2 mm).
    """

    def __init__(self, voxmap: VoxelMap, shell: PointShell, stiffness: float = 25000.0, d_t: float = 2e-3,
                 coarse_shell: PointShell | None = None):
        if stiffness <= 0 or d_t <= 0:
            raise ValueError(f"stiffness and d_t must be > 0, got {stiffness}, {d_t}")
        self.voxmap, self.shell = voxmap, shell
        self.coarse_shell = coarse_shell or shell
        self.stiffness, self.d_t = float(stiffness), float(d_t)
        # per point: inward normal n_j, its torque lever about O s_j x n_j and the point s_j
        # itself (P, 9), so that the force, the torque and the centroid's numerator are one
        # product with the penetrations
        self._nlp = np.ascontiguousarray(np.concatenate(
            [shell.normals_in, np.cross(shell.points, shell.normals_in), shell.points], axis=1).astype(np.float32))
        self._lip = voxmap.lipschitz()

    @classmethod
    def from_part(cls, part, stiffness: float = 25000.0, d_t: float = 2e-3, pitch: float = 1e-3,
                  spacing: float = 3e-3, max_height: float | None = None,
                  coarse_spacing: float = 6e-3) -> "ContactModel":
        """Model of a :class:`percept.sim.parts.base.PartPair` from its visual meshes (the
        voxel map and shell are cached per part name, parameters and mesh)."""
        if max_height is None:
            max_height = part.insertion_depth + 10e-3
        peg = _merged(part.obj)
        rec = _merged(part.receptacle)
        vm = _cached_voxmap(_MeshKey(rec), pitch)
        sh = _cached_shell(_MeshKey(peg), spacing, max_height)
        coarse = _cached_shell(_MeshKey(peg), coarse_spacing, max_height)
        return cls(vm, sh, stiffness, d_t, coarse)

    def classify(self, distance: np.ndarray) -> np.ndarray:
        """(N,) int8 class of eq. 2 for contact distances (m)."""
        d = np.asarray(distance)
        return np.where(d < 0, NO_CONTACT, np.where(d < self.d_t, CONTACT, INVALID)).astype(np.int8)

    def _shell_in_grid(self, shell: PointShell, T_BO: np.ndarray, p_BH: np.ndarray, R_BH: np.ndarray | None):
        """Shell points and candidate shifts in grid units: (qg (P_sel, 3) float32 of the
        points that fall in the grid for at least one candidate, their indices (P_sel,), cg
        (N, 3) float32): the lookup of point j for candidate i is at ``qg_j - cg_i``."""
        R_BH = np.eye(3) if R_BH is None else np.asarray(R_BH, float)
        T_BO = np.asarray(T_BO, float)
        q = (shell.points @ T_BO[:3, :3].T + T_BO[:3, 3]) @ R_BH
        c = p_BH @ R_BH
        vm = self.voxmap
        sel = np.all((q >= vm.lo + c.min(0)) & (q <= vm.hi + c.max(0)), axis=1)
        idx = np.nonzero(sel)[0]
        inv = np.float32(1.0 / vm.pitch)
        return ((q[idx] - vm.origin) * inv).astype(np.float32), idx, (c * inv).astype(np.float32)

    def _bounds(self, qg: np.ndarray, cg: np.ndarray):
        """For the pruning: (perm (P,), the points by their lookup s0 at the candidates' mean
        shift, ascending; s0 (P,) m in that order; r (N,) m, each candidate's distance from
        the mean; order (N,), the candidates by r). Candidate i's lookup of point j is at
        least ``s0_j - L r_i`` (L: :meth:`VoxelMap.lipschitz`), so the points that can matter
        for a chunk of candidates are a prefix of ``perm``."""
        cm = cg.mean(axis=0)
        s0 = self.voxmap.lookup_grid(*(np.ascontiguousarray(qg[:, k] - cm[k]) for k in range(3)))
        perm = np.argsort(s0, kind="stable")
        r = np.linalg.norm(cg - cm, axis=1) * self.voxmap.pitch
        return perm, s0[perm], r, np.argsort(r, kind="stable")

    def evaluate(self, T_BO: np.ndarray, p_BH: np.ndarray, R_BH: np.ndarray | None = None,
                 wrench: bool = True, coarse: bool = False, prune: bool = False) -> ContactResult:
        """Contact distance, class and (optionally) virtual wrench for one peg pose and N
        hole positions.

        T_BO: (4, 4) peg pose in B. p_BH: (N, 3) candidate hole origins in B, m.
        R_BH: (3, 3) hole orientation shared by all candidates (identity if None).
        coarse: use the coarse shell (class and distance only; no wrench).
        prune: skip, per chunk of candidates, the shell points that cannot penetrate any of
        them (their lookup at the candidates' mean shift exceeds the Lipschitz bound times the
        chunk's largest distance from the mean). The classes and wrenches are unchanged; for a
        candidate out of contact the distance is then only an upper bound (still < 0) of the
        true one. The filter's tactile likelihood uses it (where the samples are a few mm
        apart, the points more than a few mm from the receptacle drop out).
        """
        shell = self.coarse_shell if coarse else self.shell
        wrench = wrench and not coarse
        p_BH = np.atleast_2d(np.asarray(p_BH, float))
        N = p_BH.shape[0]
        distance = np.full(N, -FAR)
        W = np.zeros((N, 6)) if wrench else None
        C = np.zeros((N, 3)) if wrench else None
        qg, idx, cg = self._shell_in_grid(shell, T_BO, p_BH, R_BH)
        if not len(idx):
            return ContactResult(distance, self.classify(distance), W, C)
        vm = self.voxmap
        nlp = self._nlp[idx]
        if prune:
            perm, s0, r, order = self._bounds(qg, cg)
            qg, nlp = qg[perm], nlp[perm]
            # points 0..n_keep[i]-1 can penetrate candidate order[i] (s0 - L r < 0)
            n_keep = np.searchsorted(s0, self._lip * r[order] + 1e-6, side="left")
        else:
            order = np.arange(N)
            n_keep = np.full(N, len(idx))
        qs = [np.ascontiguousarray(qg[:, k]) for k in range(3)]
        # candidates in chunks of about CHUNK_POINTS lookups: the (n, P) temporaries
        # then stay in cache, several times faster than one pass over all N
        a = 0
        while a < N:
            m = int(n_keep[min(N - 1, a + max(1, CHUNK_POINTS // max(int(n_keep[a]), 1)) - 1)])
            b = min(N, a + max(1, CHUNK_POINTS // max(m, 1)))
            ids = order[a:b]
            m = int(n_keep[b - 1])  # the chunk's largest r: its prefix covers the others
            a = b
            if m == 0:
                distance[ids] = np.minimum(self._lip * r[ids] - float(s0[0]), -1e-9)
                continue
            g = [qs[k][None, :m] - cg[ids, k, None] for k in range(3)]
            pen = -vm.lookup_grid(*g)  # (n, m), > 0 = penetration
            distance[ids] = pen.max(axis=1)
            if wrench:
                np.maximum(pen, 0, out=pen)
                n_pen = np.count_nonzero(pen, axis=1)
                scale = np.float32(self.stiffness) / np.maximum(n_pen, 1).astype(np.float32)
                acc = pen @ nlp[:m]  # (n, 9): sum pen n, sum pen (s x n), sum pen s
                W[ids] = acc[:, :6] * scale[:, None]
                C[ids] = acc[:, 6:] / np.maximum(pen.sum(axis=1), np.float32(1e-12))[:, None]
        return ContactResult(distance, self.classify(distance), W, C)

    def touching(self, T_BO: np.ndarray, p_BH: np.ndarray, R_BH: np.ndarray | None = None,
                 span: float = 5e-3, cos_min: float = 0.95, tol: float = 1e-6) -> np.ndarray | None:
        """The hole position ``p_BH - s z_H`` (3,), moved along its own axis z_H, at which the
        peg's axial contacts just touch with no penetration: the shell points whose inward
        normal and whose nearest receptacle surface (the voxel map's gradient at ``p_BH``)
        both lie within 18 deg of z_H (``cos_min``; on a seated peg, its end face and the
        hole's floor) reach that surface. ``s`` in [-span, span] m by bisection; None when
        no point qualifies or their deepest penetration does not change sign over the span.
        Free of the penalty stiffness: whatever depth explains a floor force in the model, a
        rigid contact has none. Why only those points: along the axis the chamfer and the
        sides against a wall (a tight pair's 0.1 mm clearance, a peg believed tilted in the
        hand) stay where they are, and one of them 0.01 mm deep would keep the shift from
        ever touching."""
        R_BO = np.asarray(T_BO, float)[:3, :3]
        R_BH = np.eye(3) if R_BH is None else np.asarray(R_BH, float)
        p0 = np.asarray(p_BH, float).reshape(3)
        n_H = self.shell.normals_in @ (R_BH.T @ R_BO).T  # (P, 3) inward normals in H
        sel = n_H[:, 2] >= cos_min
        if not sel.any():
            return None
        pts_H = (self.shell.points[sel] @ R_BO.T + np.asarray(T_BO, float)[:3, 3] - p0) @ R_BH  # (n, 3)
        vm = self.voxmap
        h = 0.5 * vm.pitch
        grad = np.stack([vm.lookup(pts_H + h * e) - vm.lookup(pts_H - h * e) for e in np.eye(3)], axis=1)
        facing = grad[:, 2] >= cos_min * np.maximum(np.linalg.norm(grad, axis=1), 1e-12)
        if not facing.any():
            return None
        q = np.ascontiguousarray(pts_H[facing])

        def depth(s: float) -> float:  # deepest penetration of those points with the hole s lower, m
            return float(-vm.lookup(q + [0.0, 0.0, s]).min())

        lo, hi = -span, span  # depth decreases with s
        if not (depth(lo) > 0 >= depth(hi)):
            return None
        while hi - lo > tol:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if depth(mid) > 0 else (lo, mid)
        return p0 - hi * R_BH[:, 2]

    def invalid(self, T_BO: np.ndarray, p_BH: np.ndarray, R_BH: np.ndarray | None = None) -> np.ndarray:
        """(N,) bool: candidates in the invalid class of eq. 2 (a penetration of at least
        d_t), the only question the bridge test asks. Coarse shell and the nearest voxel
        (the seed's voxmap query: one read per point instead of eight; within 0.87 voxel of
        the trilinear lookup, against a 2 mm threshold), with the points that cannot reach
        d_t for a chunk of candidates pruned as in :meth:`evaluate`."""
        p_BH = np.atleast_2d(np.asarray(p_BH, float))
        N = p_BH.shape[0]
        out = np.zeros(N, bool)
        qg, idx, cg = self._shell_in_grid(self.coarse_shell, T_BO, p_BH, R_BH)
        if not len(idx):
            return out
        vm = self.voxmap
        perm, s0, r, order = self._bounds(qg, cg)
        qg = qg[perm]
        # nearest >= trilinear - L * half the voxel diagonal >= s0 - L (r + 0.87 pitch)
        slack = self._lip * 0.8661 * vm.pitch - self.d_t + 1e-6
        n_keep = np.searchsorted(s0, self._lip * r[order] + slack, side="left")
        qs = [np.ascontiguousarray(qg[:, k]) for k in range(3)]
        thr = np.float32(-self.d_t)
        a = 0
        while a < N:
            m = int(n_keep[min(N - 1, a + max(1, CHUNK_POINTS // max(int(n_keep[a]), 1)) - 1)])
            b = min(N, a + max(1, CHUNK_POINTS // max(m, 1)))
            ids = order[a:b]
            m = int(n_keep[b - 1])
            a = b
            if m == 0:
                continue
            g = [qs[k][None, :m] - cg[ids, k, None] for k in range(3)]
            out[ids] = vm.at_most_nearest_grid(*g, thr).any(axis=1)
        return out


def receptacle_mesh(part) -> trimesh.Trimesh:
    """The receptacle's visual mesh in its frame H (the one the voxel map is built from)."""
    return _merged(part.receptacle)


def _merged(body) -> trimesh.Trimesh:
    meshes = [v.mesh for v in body.visuals]
    return meshes[0] if len(meshes) == 1 else trimesh.util.concatenate(meshes)


class _MeshKey:
    """Hashable handle on a mesh (a digest of its vertex and face bytes) for the build caches."""

    def __init__(self, mesh: trimesh.Trimesh):
        self.mesh = mesh
        h = hashlib.sha256(np.ascontiguousarray(mesh.vertices, np.float64).tobytes())
        h.update(np.ascontiguousarray(mesh.faces, np.int64).tobytes())
        self._key = h.hexdigest()

    def __hash__(self) -> int:
        return hash(self._key)

    def __eq__(self, other) -> bool:
        return isinstance(other, _MeshKey) and other._key == self._key


@functools.lru_cache(maxsize=8)
def _cached_voxmap(key: _MeshKey, pitch: float) -> VoxelMap:
    return build_voxel_map(key.mesh, pitch=pitch)


@functools.lru_cache(maxsize=8)
def _cached_shell(key: _MeshKey, spacing: float, max_height: float) -> PointShell:
    return build_point_shell(key.mesh, spacing=spacing, max_height=max_height)
