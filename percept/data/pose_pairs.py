"""pose_pairs: EA-CTFVS fine stage -- images around each receptacle's bottleneck pose.

Frames. H is the receptacle frame, E the end-effector (tool-centre point), C the wrist
camera's optical frame. The bottleneck pose is the seated end-effector pose lifted
``bottleneck_height`` along H's z (EA-CTFVS: from there, moving 12 cm straight down
completes the insertion)::

    T_HE* = Trans(0, 0, bottleneck_height) @ T_HO_seated @ T_OG @ RotZ(bottleneck_yaw)

Each image is taken at ``T_HE = T_HE* @ P`` with the perturbation
``P = make_pose(euler_xyz_to_mat(roll, pitch, yaw), (dx, dy, dz))`` drawn uniformly in
``trans_range`` (m, along E*'s x, y, z) and ``rot_range_deg`` (roll about x, pitch about
y, yaw about z of E*; the seed: +-5 mm, +-5 mm, +-10 mm, roll +-10, pitch and yaw +-5 deg).
A ``distractor_fraction`` of the images per part (the seed: half) has distractors.

Stored per image: rgb, the OBB mask (filled quadrilateral of the projected top-face
corners), the corners and keypoints in pixels, ``T_HE``, ``T_HC`` and the world poses.
Pairs are formed by the reader (:class:`percept.data.datasets.PosePairDataset`):
N images of one group give N^2 pairs labelled ``T_delta = T_A @ inv(T_B)`` with
``T_A = T_HE`` of image A, so that ``T_A = T_delta @ T_B``.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from percept.data.base import POSE, KindConfig, PartsGenerator
from percept.data.labels import depth_to_u16, part_keypoints, polygon_mask, project_H, visibility
from percept.data.world import pose_xy_yaw
from percept.sim.scene import CameraSpec
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import euler_xyz_to_mat, rot_z


@dataclass
class PosePairsConfig(KindConfig):
    """camera: the D435-like wrist camera at its native 640 x 480 (0.33-0.45 mm per pixel on the
    receptacle at the bottleneck; at 256 x 192 it would be over 1 mm: the resolution the
    sub-millimetre fine stage needs, the Siamese net then works on a crop). bottleneck_height: lift of the bottleneck above the seated pose, m. bottleneck_yaw_deg:
    end-effector yaw about H's z at the bottleneck. trans_range: +- (x, y, z) perturbation,
    m. rot_range_deg: +- (roll x, pitch y, yaw z), degrees. distractor_fraction: fraction of
    each part's images with distractors (spread evenly over the sample index).
    near_fraction: fraction of the images (drawn per image) whose perturbation is drawn in
    ``near_range`` (+- x, y, z m, roll, pitch, yaw deg) instead, so that the training pairs
    also cover the last servo iterations, within a millimetre and a degree of the bottleneck.
    receptacle_xy: +- range of the receptacle's table position, m. seg_mask: also store
    the receptacle's rendered instance mask. visibility_tol: occlusion tolerance, m."""

    parts: list[str] = field(default_factory=lambda: ["dsub_a1", "dsub_a2", "dsub_a3"])
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(preset="d435_wrist", scale=1.0))
    depth: bool = False
    distractors: tuple[int, int] = (2, 8)
    bottleneck_height: float = 0.12
    bottleneck_yaw_deg: float = 0.0
    trans_range: tuple[float, float, float] = (0.005, 0.005, 0.010)
    rot_range_deg: tuple[float, float, float] = (10.0, 5.0, 5.0)
    distractor_fraction: float = 0.5
    near_fraction: float = 0.0
    near_range: tuple[float, float, float, float, float, float] = (0.001, 0.001, 0.001, 1.0, 1.0, 1.0)
    receptacle_xy: tuple[float, float] = (0.15, 0.1)
    seg_mask: bool = False
    visibility_tol: float = 0.003

    def __post_init__(self) -> None:
        super().__post_init__()
        if not 0 <= self.distractor_fraction <= 1:
            raise ValueError("distractor_fraction must be in [0, 1]")
        if not 0 <= self.near_fraction <= 1:
            raise ValueError("near_fraction must be in [0, 1]")
        if len(self.near_range) != 6 or min(self.near_range) < 0:
            raise ValueError("near_range must be 6 values >= 0: x, y, z (m), roll, pitch, yaw (deg)")


from percept.sim.parts.poses import bottleneck_pose  # noqa: E402  (moved to percept.sim.parts)


class PosePairsGenerator(PartsGenerator):
    kind = "pose_pairs"

    def __init__(self, cfg: PosePairsConfig, seed: int):
        super().__init__(cfg, seed)
        self.kp = [part_keypoints(w.part)[:2] for w in self.worlds]
        self.T_HE_star = [bottleneck_pose(w.part, cfg.bottleneck_height, cfg.bottleneck_yaw_deg) for w in self.worlds]

    def arrays(self) -> dict:
        H, W = self.H, self.W
        out = {**self.common_arrays(),
               "obb_mask": ("uint8", (H, W)),
               "corners_uv": ("float32", (4, 2)),
               "keypoints_uv": ("float32", (4, 2)),
               "T_HE": POSE, "T_HC": POSE,
               "perturb": ("float64", (6,)),
               "distractor_group": ("uint8", ()),
               "n_distractors": ("int16", ())}
        if self.cfg.depth:
            out["corners_vis"] = ("uint8", (4,))
        if self.cfg.seg_mask:
            out["mask"] = ("uint8", (H, W))
        return out

    def meta(self) -> dict:
        out = super().meta()
        for c, T in zip(out["classes"], self.T_HE_star):
            c["T_HE_bottleneck"] = T.tolist()
        return out

    def with_distractors(self, index: int) -> bool:
        k = index // len(self.worlds)  # the k-th image of this part
        f = self.cfg.distractor_fraction
        return int(np.floor((k + 1) * f + 1e-9)) > int(np.floor(k * f + 1e-9))

    def sample(self, rng: np.random.Generator, index: int) -> dict:
        cfg, K = self.cfg, self.K
        cid, w = self.world_for(index)
        x, y = rng.uniform(-1, 1, 2) * cfg.receptacle_xy
        T_BH = pose_xy_yaw(x, y, w.scene.rest_z, rng.uniform(-np.pi, np.pi))
        t_range, r_range = np.asarray(cfg.trans_range), np.asarray(cfg.rot_range_deg)
        if cfg.near_fraction > 0 and rng.uniform() < cfg.near_fraction:  # no draw when off: old datasets stay
            t_range, r_range = np.asarray(cfg.near_range[:3]), np.asarray(cfg.near_range[3:])
        dt = rng.uniform(-1, 1, 3) * t_range
        dr = np.deg2rad(rng.uniform(-1, 1, 3) * r_range)
        P = make_pose(euler_xyz_to_mat(*dr), dt)
        T_HE = self.T_HE_star[cid] @ P
        T_BE = T_BH @ T_HE
        w.set_receptacle(T_BH)
        w.set_ee(T_BE)
        T_BC = T_BE @ w.T_EC
        group = self.with_distractors(index)
        n_d = w.place_distractors(rng, self.n_distractors(rng) if group else 0, T_BC, T_BH[:3, 3],
                                  float(np.hypot(*w.part.footprint)))
        w.randomize_appearance(rng)
        w.forward()
        T_BC = w.T_BC()
        T_CH = inv_pose(T_BC) @ T_BH
        need_depth = cfg.depth
        f = w.render(depth=need_depth, seg=cfg.seg_mask)
        corners_H, kps_H = self.kp[cid]
        c_uv, c_z = project_H(corners_H, T_CH, K)
        k_uv, _ = project_H(kps_H, T_CH, K)
        out = {"rgb": f.rgb, "class_id": cid, "T_BC": T_BC, "T_BE": T_BE, "T_BH": T_BH, "T_CH": T_CH,
               "obb_mask": polygon_mask(c_uv, self.H, self.W),
               "corners_uv": c_uv, "keypoints_uv": k_uv,
               "T_HE": T_HE, "T_HC": inv_pose(T_BH) @ T_BC,
               "perturb": np.concatenate([dt, dr]),
               "distractor_group": int(group), "n_distractors": n_d}
        if need_depth:
            out["depth"] = depth_to_u16(self.sensed_depth(f.depth, rng))
            out["corners_vis"] = visibility(c_uv, c_z, f.depth, cfg.visibility_tol)
        if cfg.seg_mask:
            out["mask"] = (w.rec_geom[np.clip(f.geom, 0, None)] & (f.geom >= 0)).astype(np.uint8)
        return out
