"""obb_keypoints: EA-CTFVS coarse stage -- oriented boxes and keypoints of receptacles.

The end-effector is at working height over the table (EA-CTFVS starts ~35 cm up) with a
random yaw and a small tilt; the receptacle is placed where a pixel drawn uniformly inside
the image (less a margin) meets the table, with a random yaw, among distractors, on a
random background under random lighting.

Labels, all projected from the part's declared 3-D keypoints through the true camera pose:
class, the oriented box as the four projected top-face corners ``corner0..3``, the four
keypoints ``kp0..kp3``, their visibility (0 outside the image, 1 occluded, 2 visible; the
occlusion test compares the rendered depth at the point's pixel with its own depth), the
receptacle pose ``T_CH`` and its instance mask from segmentation rendering.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.data.base import KindConfig, PartsGenerator
from percept.data.labels import depth_to_u16, part_keypoints, project_H, visibility
from percept.data.world import pose_xy_yaw
from percept.sim.distractors import table_point_at_pixel
from percept.sim.scene import CameraSpec
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_x, rot_y, rot_z


@dataclass
class ObbKeypointsConfig(KindConfig):
    """camera: the D435-like wrist camera at 320 x 240 (its D-sub pockets are then 9-20 px wide
    from working height, wider when lower). ee_height: (min, max) height of the tool-centre point above the table, m.
    ee_xy: +- range of its (x, y), m. ee_tilt_deg: +- tilt about E's x and y.
    ee_yaw_deg: +- yaw. image_margin: the receptacle centre is drawn inside the image less
    this fraction of its size on each side, except in the harder views: edge_fraction of the
    samples put it within +-``edge_band`` (fraction of the image size) of an image edge, so
    that keypoints leave the frame; behind_held_fraction put it within +-10 % of the image
    around where the held part is seen, so that the part and fingers occlude keypoints.
    visibility_tol: occlusion tolerance, m."""

    parts: list[str] = field(default_factory=lambda: ["dsub_a1", "dsub_a2", "dsub_a3"])
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(preset="d435_wrist", scale=0.5))
    ee_height: tuple[float, float] = (0.12, 0.30)
    ee_xy: tuple[float, float] = (0.1, 0.08)
    ee_tilt_deg: float = 5.0
    ee_yaw_deg: float = 180.0
    image_margin: float = 0.12
    edge_fraction: float = 0.25
    edge_band: float = 0.06
    behind_held_fraction: float = 0.2
    visibility_tol: float = 0.003

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.image_margin < 0.5:
            raise ValueError("image_margin must be in [0, 0.5)")
        if not (0 <= self.edge_fraction and 0 <= self.behind_held_fraction
                and self.edge_fraction + self.behind_held_fraction <= 1):
            raise ValueError("edge_fraction and behind_held_fraction must be >= 0 with a sum <= 1")


class ObbKeypointsGenerator(PartsGenerator):
    kind = "obb_keypoints"

    def __init__(self, cfg: ObbKeypointsConfig, seed: int):
        super().__init__(cfg, seed)
        self.kp = [part_keypoints(w.part)[:2] for w in self.worlds]

    def arrays(self) -> dict:
        H, W = self.H, self.W
        return {**self.common_arrays(),
                "mask": ("uint8", (H, W)),
                "corners_uv": ("float32", (4, 2)),
                "keypoints_uv": ("float32", (4, 2)),
                "corners_vis": ("uint8", (4,)),
                "keypoints_vis": ("uint8", (4,)),
                "n_distractors": ("int16", ())}

    def _centre_pixels(self, rng: np.random.Generator, w, T_BE: np.ndarray) -> np.ndarray:
        """(8, 2) candidate pixels for the receptacle centre, in one of three views (a fixed
        number of draws whichever is picked): on an image edge (``edge_fraction``: some
        keypoints fall out of frame), around where the held part's origin projects
        (``behind_held_fraction``: the held part and fingers hide some keypoints), else
        inside the image less ``image_margin``."""
        cfg, K = self.cfg, self.K
        size = np.array([K.width, K.height], float)
        mode = rng.random()
        m = cfg.image_margin
        inner = rng.uniform(m, 1 - m, (8, 2)) * size
        side = rng.integers(4, size=8)
        along, across = rng.random(8), rng.uniform(-cfg.edge_band, cfg.edge_band, 8)
        near = rng.uniform(-0.1, 0.1, (8, 2)) * size
        if mode < cfg.edge_fraction:
            uv = np.where((side % 2 == 0)[:, None], np.stack([along, (side // 2) + across], 1),
                          np.stack([(side // 2) + across, along], 1))
            return uv * size
        if mode < cfg.edge_fraction + cfg.behind_held_fraction and w.held_object:
            T_BO = T_BE @ inv_pose(w.part.grasp.T_OG)
            T_BC = T_BE @ w.T_EC
            o_C = inv_pose(T_BC)[:3, :3] @ T_BO[:3, 3] + inv_pose(T_BC)[:3, 3]
            if o_C[2] > 0:
                return np.array([K.fx * o_C[0] / o_C[2] + K.cx, K.fy * o_C[1] / o_C[2] + K.cy]) + near
        return inner

    def sample(self, rng: np.random.Generator, index: int) -> dict:
        cfg, K = self.cfg, self.K
        cid, w = self.world_for(index)
        x, y = rng.uniform(-1, 1, 2) * cfg.ee_xy
        h = rng.uniform(*cfg.ee_height)
        tx, ty = np.deg2rad(rng.uniform(-cfg.ee_tilt_deg, cfg.ee_tilt_deg, 2))
        yaw = np.deg2rad(rng.uniform(-cfg.ee_yaw_deg, cfg.ee_yaw_deg))
        T_BE = make_pose(rot_z(yaw) @ rot_x(tx) @ rot_y(ty), [x, y, h])
        T_BC = T_BE @ w.T_EC
        cand = self._centre_pixels(rng, w, T_BE)
        ryaw = rng.uniform(-np.pi, np.pi)
        fx, fy = w.part.footprint
        hx, hy = w.scene.config.table_half
        p = None
        for uv in cand:
            q = table_point_at_pixel(uv, T_BC, K, w.scene.rest_z)
            if q is not None and abs(q[0]) < hx - fx and abs(q[1]) < hy - fy:
                p = q
                break
        if p is None:  # the view misses the table: put the part under the image centre
            p = table_point_at_pixel(np.array([K.cx, K.cy]), T_BC, K, w.scene.rest_z)
        T_BH = pose_xy_yaw(p[0], p[1], w.scene.rest_z, ryaw)
        w.set_receptacle(T_BH)
        w.set_ee(T_BE)
        n_d = w.place_distractors(rng, self.n_distractors(rng), T_BC, T_BH[:3, 3], float(np.hypot(fx, fy)))
        w.randomize_appearance(rng)
        w.forward()
        T_BC = w.T_BC()
        T_CH = inv_pose(T_BC) @ T_BH
        f = w.render(depth=True, seg=True)
        corners_H, kps_H = self.kp[cid]
        c_uv, c_z = project_H(corners_H, T_CH, K)
        k_uv, k_z = project_H(kps_H, T_CH, K)
        out = {"rgb": f.rgb, "class_id": cid, "T_BC": T_BC, "T_BE": T_BE, "T_BH": T_BH, "T_CH": T_CH,
               "mask": (w.rec_geom[np.clip(f.geom, 0, None)] & (f.geom >= 0)).astype(np.uint8),
               "corners_uv": c_uv, "keypoints_uv": k_uv,
               "corners_vis": visibility(c_uv, c_z, f.depth, cfg.visibility_tol),
               "keypoints_vis": visibility(k_uv, k_z, f.depth, cfg.visibility_tol),
               "n_distractors": n_d}
        if cfg.depth:
            out["depth"] = depth_to_u16(self.sensed_depth(f.depth, rng))
        return out
