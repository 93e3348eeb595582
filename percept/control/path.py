"""Object-centric tilt-and-align path and the adaptive path executor (DLR seed Sec. 5, Algorithm 3).

The nominal path (seed Table 1) gives poses of the peg frame D relative to the hole frame C
as rows ``[x, y, z, alpha, beta, gamma]`` (mm, deg; Z-Y-X Euler angles). Here D is the
object frame O (origin at the centre of the peg's leading face, z out of the tip towards
the wrist) and C the hole frame H (origin at the centre of the opening, +z out of it), so the
row ``[0, 0, -70, 0, 0, 0]`` puts the tip 10 mm below the floor of the 60 mm deep hole (the
seed's offset that keeps pushing the peg onto the floor). Rotation convention: ``R_CD =
Rz(alpha) Ry(-beta) Rx(gamma) R_HO_seated``. The minus on beta makes a positive tilt lower the
peg's -x edge, the side the push comes from: with that sign the leading edge crosses the
rim into the hole on the way from row 1 (10 mm behind, 10 mm above) to row 2 (10 mm past
the centre, 2 mm below the rim) and ends up, at row 3, against the -x wall, which is how
the seed describes the push against the contour. With the other sign, row 2 would ask for
the tilted peg's lowest edge 10 mm inside the far wall, a pose no executor with a 5 mm
tolerance can ever reach. The seed's parts are the same size as ours (78.9 mm peg in a
79.1 mm hole, 60 mm deep), so the path is used unscaled; ``scale_xyz`` scales its
translations for other parts.

:func:`interpolate_path` refines the rows into frames ``T_CT,l`` (0.5 points/mm in
translation, 1 point/deg in rotation: each segment gets the larger of the two counts, at
least one). :class:`AdaptivePathExecutor` is Algorithm 3: with the estimated hole frame
``C_hat`` and the measured peg frame D it computes ``d_T`` (Euclidean distance of the
positions) and ``d_R`` (geodesic angle) between ``C_hat^-1 D`` and the current path frame;
beyond ``d_T,max`` / ``d_R,max`` it keeps commanding ``C_hat T_CT,l``, else it advances to
``l + 1`` and commands that. The last frame carries the push offset and is never
"reached"; the caller decides when the episode is over.

Plain numpy; no simulator imports (``percept.control`` loads neither mujoco nor trimesh).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_x, rot_y, rot_z, rotation_angle

#: Seed Table 1, T_bar: [x, y, z (mm), alpha, beta, gamma (deg)] of D in C.
TILT_AND_ALIGN: tuple[tuple[float, ...], ...] = (
    (-10.0, 0.0, 10.0, 0.0, 10.0, 0.0),
    (10.0, 0.0, -2.0, 0.0, 10.0, 0.0),
    (0.0, 0.0, -2.0, -3.0, 10.0, 0.0),
    (0.0, 0.0, -10.0, 3.0, 0.0, 0.0),
    (0.0, 0.0, -70.0, 0.0, 0.0, 0.0),
)

#: Table 1's path without its yaw (alpha) of rows 3-4 (-3 / +3 deg about the hole axis): the
#: default of ``dlr_pf`` (our departure). With the yaw, a square peg entering the square hole
#: (0.1 mm clearance, about 0.14 deg of yaw play) is twisted against the walls by up to
#: 50 Nm/rad x 3 deg = 2.6 Nm, about what our two pads hold by friction about the peg's axis
#: (2 x 1.2 x 30 N x 40 mm = 2.9 Nm; the seed's grasp is rigid): on static square / square
#: episodes 0-15 it turned 1.5-6 deg in the fingers and jammed in 3 (13/16), without it 16/16.
TILT_AND_ALIGN_NO_YAW: tuple[tuple[float, ...], ...] = tuple(
    (x, y, z, 0.0, b, g) for x, y, z, _, b, g in TILT_AND_ALIGN)


def row_to_pose(row, R_HO_seated: np.ndarray | None = None, scale_xyz: float = 1.0) -> np.ndarray:
    """T_CD (4, 4) of one path row ``[x, y, z (mm), alpha, beta, gamma (deg)]`` (module
    docstring: R = Rz(alpha) Ry(-beta) Rx(gamma) R_HO_seated; translations in m times scale_xyz)."""
    x, y, z, a, b, g = (float(v) for v in row)
    R0 = np.eye(3) if R_HO_seated is None else np.asarray(R_HO_seated, float)[:3, :3]
    R = rot_z(np.deg2rad(a)) @ rot_y(-np.deg2rad(b)) @ rot_x(np.deg2rad(g)) @ R0
    return make_pose(R, 1e-3 * scale_xyz * np.array([x, y, z]))


def interpolate_path(rows, points_per_mm: float = 0.5, points_per_deg: float = 1.0,
                     R_HO_seated: np.ndarray | None = None, scale_xyz: float = 1.0) -> list[np.ndarray]:
    """The frames T_CT,l (list of (4, 4)): the first row, then each segment split into
    ``max(ceil(points_per_mm * |dt| mm), ceil(points_per_deg * max |d angle| deg), 1)``
    steps, the six numbers interpolated linearly (the seed's rows differ in at most two
    angles, so this is the rotation interpolation as well).

    >>> T = interpolate_path(TILT_AND_ALIGN)
    >>> len(T), [round(float(v), 4) for v in T[-1][:3, 3]]
    (58, [0.0, 0.0, -0.07])
    """
    rows = [np.asarray(r, float) for r in rows]
    if len(rows) < 1 or any(r.shape != (6,) for r in rows):
        raise ValueError("a path needs rows of six numbers [x, y, z, alpha, beta, gamma]")
    if points_per_mm <= 0 or points_per_deg <= 0:
        raise ValueError(f"interpolation densities must be > 0, got {points_per_mm}, {points_per_deg}")
    out = [row_to_pose(rows[0], R_HO_seated, scale_xyz)]
    for r0, r1 in zip(rows[:-1], rows[1:]):
        d_mm = float(np.linalg.norm(r1[:3] - r0[:3])) * scale_xyz
        d_deg = float(np.max(np.abs(r1[3:] - r0[3:])))
        n = max(int(np.ceil(points_per_mm * d_mm - 1e-9)), int(np.ceil(points_per_deg * d_deg - 1e-9)), 1)
        for k in range(1, n + 1):
            out.append(row_to_pose(r0 + (r1 - r0) * k / n, R_HO_seated, scale_xyz))
    return out


@dataclass
class ExecutorStep:
    """One decision of Algorithm 3: the commanded peg pose T_BD (4, 4), the path index it
    targets (0-based), the distances d_T (m) and d_R (rad) of the measured peg to the
    previous target, and whether that target counted as reached."""

    T_BD: np.ndarray
    index: int
    d_T: float
    d_R: float
    reached: bool


class AdaptivePathExecutor:
    """Algorithm 3 over frames ``path`` (T_CT,l, list of (4, 4)); ``d_t_max`` m, ``d_r_max`` rad."""

    def __init__(self, path: list[np.ndarray], d_t_max: float = 5e-3, d_r_max: float = np.deg2rad(5.0)):
        if not path:
            raise ValueError("the path is empty")
        if d_t_max <= 0 or d_r_max <= 0:
            raise ValueError(f"d_t_max and d_r_max must be > 0, got {d_t_max}, {d_r_max}")
        self.path = [np.asarray(T, float) for T in path]
        self.d_t_max, self.d_r_max = float(d_t_max), float(d_r_max)
        self.index = 0

    @property
    def at_end(self) -> bool:
        """The last path frame is the one being commanded."""
        return self.index >= len(self.path) - 1

    def reset(self) -> None:
        self.index = 0

    def distances(self, T_BC_hat: np.ndarray, T_BD: np.ndarray, index: int | None = None) -> tuple[float, float]:
        """(d_T m, d_R rad) between the estimated relative pose C_hat^-1 D and path frame ``index``."""
        T_CD = inv_pose(T_BC_hat) @ T_BD
        T_CT = self.path[self.index if index is None else index]
        return (float(np.linalg.norm(T_CD[:3, 3] - T_CT[:3, 3])),
                rotation_angle(T_CT[:3, :3].T @ T_CD[:3, :3]))

    def step(self, T_BC_hat: np.ndarray, T_BD: np.ndarray) -> ExecutorStep:
        """Lines 11-18 of Algorithm 3 for the estimated hole frame T_BC_hat (4, 4) and the
        measured peg frame T_BD (4, 4), both in B: the next commanded T_BD,d = C_hat T_CT."""
        d_T, d_R = self.distances(T_BC_hat, T_BD)
        reached = d_T < self.d_t_max and d_R < self.d_r_max
        if reached and not self.at_end:
            self.index += 1
        return ExecutorStep(T_BC_hat @ self.path[self.index], self.index, d_T, d_R, reached)
