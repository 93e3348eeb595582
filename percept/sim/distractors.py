"""Distractor placement, one function for evaluation episodes and datasets.

A scene has ``SceneConfig.distractors`` distractor slots: mocap bodies ``distractor<i>`` with one
geom ``distractor<i>:distractor`` each (boxes at even, cylinders at odd indices). For each slot
:func:`place_distractors` draws a random size, yaw and up to ``CANDIDATES`` table positions from
a region (:func:`around` a point, or :func:`in_view` of a camera) and stands the distractor on
the table at the first position clear of the keep-out disc and of the distractors already
placed; a slot beyond ``count``, or one that finds no spot, is parked below the table in a geom
group that no camera draws. Every slot makes the same number of draws, placed or not.

Resizing a geom of a compiled model needs its bounding sphere and box updated too (MuJoCo's
collision broad phase uses them), which :func:`_resize` does.
"""
from __future__ import annotations

from typing import Callable

import mujoco
import numpy as np

from percept.geometry.camera import Intrinsics

HIDDEN_Z = -5.0  # m; parked bodies sit here, below the table
#: Geom group of parked geoms: cameras draw groups 0-2 only, so parked geoms cost no
#: rasterisation (below the table they would still be drawn and depth-tested away).
HIDDEN_GROUP = 5
CANDIDATES = 16
BOX_SIZE = ((0.006, 0.006, 0.004), (0.025, 0.03, 0.025))  # half extents (min, max), m
CYL_SIZE = ((0.005, 0.004), (0.02, 0.025))  # radius, half height (min, max), m

Region = Callable[[np.random.Generator], np.ndarray]  # rng -> (CANDIDATES, 2) table xy, m


def around(centre_xy, radius: float) -> Region:
    """Candidates uniform in the square of half side ``radius`` around ``centre_xy`` (m)."""
    c = np.asarray(centre_xy, float)[:2]
    return lambda rng: c + rng.uniform(-radius, radius, (CANDIDATES, 2))


def in_view(T_BC: np.ndarray, K: Intrinsics, margin: float = 0.1) -> Region:
    """Candidates where pixels drawn uniformly over the image, enlarged by ``margin`` of its
    size on each side, meet the table (z = 0); pixels that miss it give NaN."""
    lo = [-margin * K.width, -margin * K.height]
    hi = [(1 + margin) * K.width, (1 + margin) * K.height]

    def draw(rng: np.random.Generator) -> np.ndarray:
        uv = rng.uniform(lo, hi, (CANDIDATES, 2))
        rays = np.stack([(uv[:, 0] - K.cx) / K.fx, (uv[:, 1] - K.cy) / K.fy, np.ones(CANDIDATES)], 1) @ T_BC[:3, :3].T
        with np.errstate(divide="ignore", invalid="ignore"):
            s = -T_BC[2, 3] / rays[:, 2]
        out = T_BC[:2, 3] + s[:, None] * rays[:, :2]
        out[~((rays[:, 2] < -1e-6) & (s > 0))] = np.nan  # the ray misses the table plane
        return out

    return draw


def table_point_at_pixel(uv: np.ndarray, T_BC: np.ndarray, K: Intrinsics, z: float) -> np.ndarray | None:
    """World point on the horizontal plane at height ``z`` (m) seen at pixel ``uv``; None if the
    ray does not meet it in front of the camera."""
    ray_C = np.array([(uv[0] - K.cx) / K.fx, (uv[1] - K.cy) / K.fy, 1.0])
    ray_B = T_BC[:3, :3] @ ray_C
    if ray_B[2] > -1e-6:
        return None
    s = (z - T_BC[2, 3]) / ray_B[2]
    return T_BC[:3, 3] + s * ray_B if s > 0 else None


def distractor_slots(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(mocap ids, geom ids) of the scene's distractor slots, in index order."""
    mocap, geoms = [], []
    i = 0
    while mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"distractor{i}") >= 0:
        mocap.append(model.body_mocapid[model.body(f"distractor{i}").id])
        geoms.append(model.geom(f"distractor{i}:distractor").id)
        i += 1
    return np.array(mocap, int), np.array(geoms, int)


def _resize(model: mujoco.MjModel, g: int, size: np.ndarray) -> None:
    model.geom_size[g] = size
    if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
        half = size
    else:  # cylinder: radius, half height
        half = np.array([size[0], size[0], size[1]])
    model.geom_rbound[g] = float(np.linalg.norm(half))
    model.geom_aabb[g] = np.concatenate([np.zeros(3), half])


def place_distractors(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator, count: int,
                      region: Region, keep_out_xy, keep_out_r: float, table_half: tuple[float, float],
                      gap: float = 0.005, base_group: int = 1) -> np.ndarray:
    """Stand up to ``count`` distractors on the table (see the module docstring).

    keep_out_xy, keep_out_r: a disc (m) kept clear, e.g. around the receptacle; each
    distractor also stays ``gap`` clear of it, of the others and inside the table
    (``table_half``, m). Parked geoms go to :data:`HIDDEN_GROUP`, placed ones to
    ``base_group``. Returns (n_slots,) bool: which slots were placed.
    """
    mocap, geoms = distractor_slots(model)
    hx, hy = table_half
    keep = np.asarray(keep_out_xy, float)[:2]
    placed: list[tuple[float, float, float]] = []
    out = np.zeros(len(mocap), bool)
    for i, (mid, g) in enumerate(zip(mocap, geoms)):
        box = model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX
        if box:
            size = rng.uniform(*BOX_SIZE)
            radius, half_h = float(np.hypot(size[0], size[1])), float(size[2])
        else:
            lo, hi = CYL_SIZE
            size = np.array([rng.uniform(lo[0], hi[0]), rng.uniform(lo[1], hi[1]), 0.0])
            radius, half_h = float(size[0]), float(size[1])
        yaw = float(rng.uniform(-np.pi, np.pi))
        cands = region(rng)
        spot = None
        if i < count:
            for p in cands:
                if not np.all(np.isfinite(p)) or abs(p[0]) > hx - radius or abs(p[1]) > hy - radius:
                    continue
                if np.hypot(*(p - keep)) < keep_out_r + radius + gap:
                    continue
                if any(np.hypot(p[0] - x, p[1] - y) < r + radius + gap for x, y, r in placed):
                    continue
                spot = p
                break
        if spot is None:
            data.mocap_pos[mid] = (0.0, 0.0, HIDDEN_Z)
            model.geom_group[g] = HIDDEN_GROUP
            continue
        placed.append((float(spot[0]), float(spot[1]), radius))
        out[i] = True
        _resize(model, g, size)
        model.geom_group[g] = base_group
        data.mocap_pos[mid] = (spot[0], spot[1], half_h)
        data.mocap_quat[mid] = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
    return out
