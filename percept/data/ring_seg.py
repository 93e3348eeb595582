"""ring_seg: eye-in-hand RGB-D views of ring connector B (Yan et al.) for U-Net ring segmentation.

The views reproduce the variations of Yan's Fig. 9: the ring seen from varied distances,
tilted about the camera's x and y axes, rotated about its own axis, under varied lighting.
The receptacle stands on a tilted holder above the table (Yan holds it in a second arm's
gripper); the camera pose is drawn *relative to the ring* and the end-effector is placed so
that its wrist camera is there.

Labels (all from geometry; see ``datasets/README.md``): ``mask`` = ring area (pixels of the
part's "receptacle_feature" face: outer to inner edge, grooves excluded) from segmentation
rendering; ring centre pixel; plane normal in the camera frame; projected outer/inner
ellipses; groove centres, their image angles and their angles in H.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.data.base import KindConfig, PartsGenerator
from percept.data.labels import circle_ellipse, depth_to_u16, project_H, ring_geometry, visibility
from percept.data.world import pose_xy_yaw
from percept.sim.scene import CameraSpec
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_x, rot_y, rot_z

R_FACING = np.diag([1.0, -1.0, -1.0])  # R_CH of a ring facing the camera: H's z towards it


@dataclass
class RingSegConfig(KindConfig):
    """camera: Yan's close-range structured-light sensor (preset ``yan_gocator``: 98 x 71 mm at
    its 164 mm clearance distance). distance: (min, max) ring-centre depth along the optical
    axis, m (inside the sensor's measurement range, 164-274 mm).
    tilt_deg: ring plane tilt about the camera's x and y axes, each uniform in +-.
    roll_deg: rotation about the ring's axis, uniform in +-. centre_jitter: ring centre
    offset from the image centre, as a fraction of the half image size (uniform in +-).
    holder_tilt_deg: world tilt of the receptacle on its holder (+- about x and y).
    holder_height: (min, max) lift of the receptacle above its resting height, m.
    holder_xy: +- range of its table position (x, y), m. visibility_tol: occlusion
    tolerance of groove visibility, m."""

    parts: list[str] = field(default_factory=lambda: ["ring_connector"])
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(preset="yan_gocator", scale=0.1))
    distance: tuple[float, float] = (0.17, 0.27)
    tilt_deg: float = 25.0
    roll_deg: float = 180.0
    centre_jitter: float = 0.3
    holder_tilt_deg: float = 20.0
    holder_height: tuple[float, float] = (0.03, 0.12)
    holder_xy: tuple[float, float] = (0.1, 0.1)
    distractors: tuple[int, int] = (0, 4)
    visibility_tol: float = 0.002

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 < self.distance[0] <= self.distance[1]:
            raise ValueError(f"distance must be 0 < min <= max, got {self.distance}")
        if not 0 <= self.centre_jitter < 1:
            raise ValueError("centre_jitter must be in [0, 1)")


class RingSegGenerator(PartsGenerator):
    kind = "ring_seg"

    def __init__(self, cfg: RingSegConfig, seed: int):
        super().__init__(cfg, seed)
        self.rings = [ring_geometry(w.part) for w in self.worlds]
        self.G = max(len(r["groove_angles"]) for r in self.rings)

    def arrays(self) -> dict:
        H, W, G = self.H, self.W, self.G
        return {**self.common_arrays(),
                "mask": ("uint8", (H, W)),
                "centre_uv": ("float32", (2,)),
                "normal_C": ("float32", (3,)),
                "ellipse_outer": ("float32", (5,)),
                "ellipse_inner": ("float32", (5,)),
                "groove_angles_H": ("float32", (G,)),
                "groove_uv": ("float32", (G, 2)),
                "groove_angle_img": ("float32", (G,)),
                "groove_vis": ("uint8", (G,)),
                "n_distractors": ("int16", ())}

    def meta(self) -> dict:
        out = super().meta()
        for c, r in zip(out["classes"], self.rings):
            c["ring"] = {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in r.items()}
        return out

    def sample(self, rng: np.random.Generator, index: int) -> dict:
        cfg, K = self.cfg, self.K
        cid, w = self.world_for(index)
        ring = self.rings[cid]
        d = rng.uniform(*cfg.distance)
        tx, ty = np.deg2rad(rng.uniform(-cfg.tilt_deg, cfg.tilt_deg, 2))
        roll = np.deg2rad(rng.uniform(-cfg.roll_deg, cfg.roll_deg))
        du, dv = rng.uniform(-cfg.centre_jitter, cfg.centre_jitter, 2) * (K.width / 2, K.height / 2)
        hx, hy = rng.uniform(-1, 1, 2) * cfg.holder_xy
        hz = rng.uniform(*cfg.holder_height)
        hrx, hry = np.deg2rad(rng.uniform(-cfg.holder_tilt_deg, cfg.holder_tilt_deg, 2))
        hyaw = rng.uniform(-np.pi, np.pi)
        T_BH = pose_xy_yaw(hx, hy, w.scene.rest_z + hz, hyaw)
        T_BH[:3, :3] = T_BH[:3, :3] @ rot_x(hrx) @ rot_y(hry)
        p_C = np.array([du * d / K.fx, dv * d / K.fy, d])  # ring centre lands at (cx + du, cy + dv)
        T_CH = make_pose(rot_x(tx) @ rot_y(ty) @ R_FACING @ rot_z(roll), p_C)
        T_BC = T_BH @ inv_pose(T_CH)
        w.set_receptacle(T_BH)
        T_BE = w.set_camera(T_BC)
        fp = float(np.hypot(*w.part.footprint))
        n_d = w.place_distractors(rng, self.n_distractors(rng), T_BC, T_BH[:3, 3], fp)
        w.randomize_appearance(rng)
        w.forward()
        T_BC = w.T_BC()  # as rendered (equal to the target up to rounding)
        T_CH = inv_pose(T_BC) @ T_BH
        f = w.render(depth=True, seg=True)

        out = {"rgb": f.rgb, "class_id": cid, "T_BC": T_BC, "T_BE": T_BE, "T_BH": T_BH, "T_CH": T_CH,
               "n_distractors": n_d}
        if cfg.depth:
            out["depth"] = depth_to_u16(self.sensed_depth(f.depth, rng))
        out["mask"] = (w.feature_geom[np.clip(f.geom, 0, None)] & (f.geom >= 0)).astype(np.uint8)
        centre = np.asarray(w.part.keypoints_H["hole_centre"], float)
        out["centre_uv"] = project_H(centre, T_CH, K)[0][0]
        out["normal_C"] = T_CH[:3, 2]
        out["ellipse_outer"] = circle_ellipse(ring["r_out"], ring["z"], T_CH, K)
        out["ellipse_inner"] = circle_ellipse(ring["r_in"], ring["z"], T_CH, K)
        G = self.G
        ang = np.full(G, np.nan)
        ang[:len(ring["groove_angles"])] = ring["groove_angles"]
        pts = np.stack([ring["r_groove"] * np.cos(ang), ring["r_groove"] * np.sin(ang), np.full(G, ring["z"])], 1)
        guv, gz = project_H(pts, T_CH, K) if G else (np.zeros((0, 2)), np.zeros(0))
        c_uv = out["centre_uv"]
        out["groove_angles_H"] = ang
        out["groove_uv"] = guv
        out["groove_angle_img"] = np.arctan2(guv[:, 1] - c_uv[1], guv[:, 0] - c_uv[0]) if G else np.zeros(0)
        out["groove_vis"] = visibility(np.nan_to_num(guv, nan=-1.0), np.nan_to_num(gz, nan=-1.0), f.depth, cfg.visibility_tol)
        return out
