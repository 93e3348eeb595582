"""torch Datasets over generated datasets (shapes in the docstrings; images are float in [0, 1]).

* :class:`RingSegDataset` -- ring_seg: image, depth, ring mask and the ring features.
* :class:`ObbKeypointDataset` -- obb_keypoints: image, depth, instance mask, class, box, keypoints.
* :class:`PosePairDataset` -- pose_pairs: N images of a group give N^2 pairs with label
  ``T_delta = T_A @ inv(T_B)``, ``T_A`` = end-effector (or camera) pose of image A in the
  receptacle frame H; so ``T_A = T_delta @ T_B`` and T_delta(A, B) @ T_delta(B, C) = T_delta(A, C).

Each takes ``transform``: an optional callable applied to the output dict (augmentation).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from torch.utils.data import Dataset

from percept.data.labels import u16_to_depth
from percept.data.readers import DatasetReader
from percept.geometry.se3 import inv_pose
from percept.geometry.so3 import mat_to_quat


def _image(rgb: np.ndarray) -> torch.Tensor:
    return torch.from_numpy(np.ascontiguousarray(rgb)).permute(2, 0, 1).float().div_(255.0)  # (3, H, W)


def _f32(a) -> torch.Tensor:
    return torch.as_tensor(np.asarray(a, np.float32))


class _Base(Dataset):
    kind = ""

    def __init__(self, root: str | Path, transform=None, **reader_kw):
        self.reader = DatasetReader(root, kind=self.kind, **reader_kw)
        self.meta = self.reader.meta
        self.transform = transform

    def __len__(self) -> int:
        return len(self.reader)

    def _finish(self, out: dict) -> dict:
        return self.transform(out) if self.transform is not None else out


class RingSegDataset(_Base):
    """ring_seg samples.

    Returns: image (3, H, W) float; depth (1, H, W) float metres (0 = no return; only if the
    dataset stores depth); mask (1, H, W) float {0, 1} ring area; centre_uv (2,);
    normal_C (3,); ellipse_outer, ellipse_inner (5,) (cx, cy, a, b, angle); groove_uv (G, 2);
    groove_angle_img (G,); groove_angles_H (G,); groove_vis (G,) int64; class_id () int64;
    T_CH (4, 4).
    """

    kind = "ring_seg"

    def __getitem__(self, i: int) -> dict:
        s = self.reader[i]
        out = {"image": _image(s["rgb"]), "mask": torch.from_numpy(s["mask"]).float()[None]}
        if "depth" in s:
            out["depth"] = torch.from_numpy(u16_to_depth(s["depth"]))[None]
        for k in ("centre_uv", "normal_C", "ellipse_outer", "ellipse_inner", "groove_uv", "groove_angle_img",
                  "groove_angles_H", "T_CH"):
            out[k] = _f32(s[k])
        out["groove_vis"] = torch.from_numpy(s["groove_vis"].astype(np.int64))
        out["class_id"] = torch.tensor(int(s["class_id"]))
        return self._finish(out)


class ObbKeypointDataset(_Base):
    """obb_keypoints samples.

    Returns: image (3, H, W); depth (1, H, W) metres (if stored); mask (1, H, W) instance
    mask; class_id () int64; corners (4, 2) pixels (corner0..3 of the top face); keypoints
    (4, 2) pixels (kp0..kp3); corners_vis, keypoints_vis (4,) int64 (0 out, 1 occluded,
    2 visible); T_CH (4, 4).
    """

    kind = "obb_keypoints"

    def __getitem__(self, i: int) -> dict:
        s = self.reader[i]
        out = {"image": _image(s["rgb"]), "mask": torch.from_numpy(s["mask"]).float()[None],
               "class_id": torch.tensor(int(s["class_id"])),
               "corners": _f32(s["corners_uv"]), "keypoints": _f32(s["keypoints_uv"]),
               "corners_vis": torch.from_numpy(s["corners_vis"].astype(np.int64)),
               "keypoints_vis": torch.from_numpy(s["keypoints_vis"].astype(np.int64)),
               "T_CH": _f32(s["T_CH"])}
        if "depth" in s:
            out["depth"] = torch.from_numpy(u16_to_depth(s["depth"]))[None]
        return self._finish(out)


class PosePairDataset(_Base):
    """Pairs of pose_pairs images formed at load time.

    frame: "ee" (T_A = T_HE of image A, the default: the offset the fine controller applies
    to the end-effector) or "camera" (T_A = T_HC). by_group: pair only images of the same
    part *and* distractor group (the seed's recipe); otherwise of the same part.
    apply_mask: multiply each image by its OBB mask (EA-CTFVS' environment-agnostic input).

    Pair p of group g (images idx_g, N_g of them) is (A, B) = (idx_g[r // N_g], idx_g[r % N_g])
    with r = p - first pair of g. Returns: image_a, image_b (3, H, W); mask_a, mask_b
    (1, H, W); T_delta (4, 4) float32 = T_A @ inv(T_B); delta_t (3,) its translation (m);
    delta_q (4,) its rotation as a unit quaternion (w, x, y, z), w >= 0; corners_a, corners_b
    (4, 2) float32 px, the box corners of each image; class_id () int64;
    index_a, index_b () int64 sample indices.
    """

    kind = "pose_pairs"

    def __init__(self, root: str | Path, frame: str = "ee", by_group: bool = True, apply_mask: bool = True,
                 transform=None, **reader_kw):
        super().__init__(root, transform, **reader_kw)
        if frame not in ("ee", "camera"):
            raise ValueError(f"frame must be 'ee' or 'camera', got {frame!r}")
        self.frame, self.apply_mask = frame, apply_mask
        self.poses = self.reader.column("T_HE" if frame == "ee" else "T_HC").astype(np.float64)  # (N, 4, 4)
        cls = self.reader.column("class_id").astype(int)
        grp = self.reader.column("distractor_group").astype(int) if by_group else np.zeros_like(cls)
        keys = sorted(set(zip(cls.tolist(), grp.tolist())))
        self.groups = [np.flatnonzero((cls == c) & (grp == g)) for c, g in keys]
        self.group_keys = keys
        sizes = np.array([len(g) ** 2 for g in self.groups], np.int64)
        self._starts = np.concatenate([[0], np.cumsum(sizes)])

    def __len__(self) -> int:
        return int(self._starts[-1])

    def pair(self, p: int) -> tuple[int, int]:
        """Pair index -> (sample index A, sample index B)."""
        if not 0 <= p < len(self):
            raise IndexError(f"pair {p} out of range for {len(self)} pairs")
        g = int(np.searchsorted(self._starts, p, side="right") - 1)
        r, idx = int(p - self._starts[g]), self.groups[g]
        return int(idx[r // len(idx)]), int(idx[r % len(idx)])

    def delta(self, a: int, b: int) -> np.ndarray:
        """T_delta(A, B) = T_A @ inv(T_B), float64 (4, 4)."""
        return self.poses[a] @ inv_pose(self.poses[b])

    def _img(self, s: dict) -> tuple[torch.Tensor, torch.Tensor]:
        img, mask = _image(s["rgb"]), torch.from_numpy(s["obb_mask"]).float()[None]
        return (img * mask if self.apply_mask else img), mask

    def __getitem__(self, p: int) -> dict:
        a, b = self.pair(p)
        sa, sb = self.reader[a], self.reader[b]
        T = self.delta(a, b)
        q = mat_to_quat(T[:3, :3])
        q = -q if q[0] < 0 else q
        img_a, mask_a = self._img(sa)
        img_b, mask_b = self._img(sb)
        out = {"image_a": img_a, "image_b": img_b, "mask_a": mask_a, "mask_b": mask_b,
               "T_delta": _f32(T), "delta_t": _f32(T[:3, 3]), "delta_q": _f32(q),
               "corners_a": _f32(sa["corners_uv"]), "corners_b": _f32(sb["corners_uv"]),
               "class_id": torch.tensor(int(sa["class_id"])), "index_a": torch.tensor(a), "index_b": torch.tensor(b)}
        return self._finish(out)
