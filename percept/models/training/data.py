"""Training data: splits by source image, photometric augmentation, resizing, Lightning data modules.

Splits. Every sample of ring_seg and obb_keypoints is its own rendered scene, so splitting
sample indices splits source images. pose_pairs pairs are formed at load time from images of
one group; :class:`PairSplit` pairs only images of one split, so no image of the test split is
ever seen (as A or B) in training. :func:`split_indices` is the one permutation all three use.

Augmentation (:func:`color_jitter`): brightness, contrast and saturation factors drawn per
image; it moves no pixel, so masks, boxes, keypoints and poses stay exact. For M_ei pairs the
OBB mask is applied again after jittering (contrast would otherwise lift the black outside).

Resizing (:func:`percept.models.preprocess.resize_sample`): to ``image_size`` (H, W) by
bilinear interpolation (masks nearest); pixel labels (corners, keypoints) are scaled with it.
Or, for pose_pairs with ``crop``: both images cropped at the window of A's box
(:func:`percept.models.preprocess.crop_pair`), no resize.
It is the preprocessing the inference API (:mod:`percept.perception.learned`) calls too.
"""
from __future__ import annotations

import hashlib
from pathlib import Path

import lightning.pytorch as pl
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset, RandomSampler, Subset

from percept.data.datasets import ObbKeypointDataset, PosePairDataset, RingSegDataset
from percept.data.format import load_meta
from percept.models.preprocess import crop_pair, resize_sample, round_size  # noqa: F401  (round_size: re-exported)
from percept.models.training.config import AugmentConfig, DataConfig
from percept.models.training.crops import BoxCrops

DATASETS = {"ring_seg": RingSegDataset, "obb_keypoints": ObbKeypointDataset, "pose_pairs": PosePairDataset}
SPLITS = ("train", "val", "test")


def dataset_checksum(root: str | Path) -> str:
    """sha256 of the dataset's meta.json (it records every shard's sha256, so it names the data)."""
    return hashlib.sha256((Path(root) / "meta.json").read_bytes()).hexdigest()


def dataset_info(root: str | Path) -> dict:
    """kind, camera_preset, image_size (H, W), checksum and the meta of a dataset folder."""
    meta = load_meta(Path(root))
    k = meta["intrinsics"]
    return {"kind": meta["kind"], "camera_preset": meta["camera"].get("preset") or meta["camera"].get("name", ""),
            "image_size": (int(k["height"]), int(k["width"])), "checksum": dataset_checksum(root), "meta": meta}


def split_indices(n: int, val_fraction: float, test_fraction: float, seed: int) -> dict[str, np.ndarray]:
    """A seeded permutation of range(n) cut into train / val / test (sorted index arrays).
    A non-zero fraction gets at least one item when n >= 3, so tiny datasets test every path."""
    perm = np.random.default_rng(seed).permutation(n)
    n_val, n_test = (int(round(f * n)) for f in (val_fraction, test_fraction))
    if n >= 3:
        n_val = max(n_val, 1 if val_fraction > 0 else 0)
        n_test = max(n_test, 1 if test_fraction > 0 else 0)
    n_train = n - n_val - n_test
    if n_train < 1:
        raise ValueError(f"{n} source images leave none for training (val {n_val}, test {n_test})")
    return {"train": np.sort(perm[:n_train]), "val": np.sort(perm[n_train:n_train + n_val]),
            "test": np.sort(perm[n_train + n_val:])}


class PairSplit(PosePairDataset):
    """A :class:`PosePairDataset` whose pairs use only the images ``images`` (sample indices)."""

    def __init__(self, root: str | Path, images: np.ndarray, **kw):
        super().__init__(root, **kw)
        keep = np.asarray(images, np.int64)
        groups = [(key, g[np.isin(g, keep)]) for key, g in zip(self.group_keys, self.groups)]
        groups = [(key, g) for key, g in groups if len(g)]
        self.group_keys = [key for key, _ in groups]
        self.groups = [g for _, g in groups]
        self._starts = np.concatenate([[0], np.cumsum([len(g) ** 2 for g in self.groups])]).astype(np.int64)


def eval_pairs(ds: PosePairDataset, n: int, seed) -> Dataset:
    """The pairs of ``ds`` with A != B (an image against itself is a trivial zero; kept only
    when there is nothing else), at most ``n`` of them (seeded; 0 = all), in index order."""
    # pair r of a group of N images is (r // N, r % N): the diagonal r = k (N + 1) is A == B
    idx = np.concatenate([np.array([], np.int64)] + [
        s + np.flatnonzero(np.arange(len(g) ** 2) % (len(g) + 1) != 0) for s, g in zip(ds._starts[:-1], ds.groups)])
    if not len(idx):
        idx = np.arange(len(ds))
    if n and len(idx) > n:
        idx = np.sort(np.random.default_rng(seed).choice(idx, n, replace=False))
    return Subset(ds, idx.tolist())


# -- augmentation and resizing ----------------------------------------------------------------

def _gray(img: torch.Tensor) -> torch.Tensor:
    return (0.299 * img[0] + 0.587 * img[1] + 0.114 * img[2])[None]


def color_jitter(img: torch.Tensor, cfg: AugmentConfig, g: torch.Generator | None = None) -> torch.Tensor:
    """(3, H, W) in [0, 1] -> jittered copy: brightness (scale), contrast (blend with the mean
    grey), saturation (blend with the grey image), each factor in [1 - x, 1 + x], random order
    not needed at these sizes; clipped to [0, 1]."""
    def factor(x: float) -> float:
        return 1.0 + (2 * float(torch.rand((), generator=g)) - 1) * x

    out = img * factor(cfg.brightness)
    m = _gray(out).mean()
    out = m + (out - m) * factor(cfg.contrast)
    gray = _gray(out)
    out = gray + (out - gray) * factor(cfg.saturation)
    return out.clamp_(0, 1)


def object_crop(s: dict, crop: tuple[int, int], g: torch.Generator | None = None) -> dict:
    """Cut one obb_keypoints sample to a random (h, w) = ``crop`` window that holds the centre
    of its receptacle's box (mean of the corners; where that centre lies outside the image, the
    window nearest it), in place. Images and masks are sliced (no resampling); corners and
    keypoints are shifted into the window; a keypoint that falls outside it becomes visibility 0
    ("out of the image"), as in the dataset's own edge views. Returns the sample."""
    H, W = s["image"].shape[-2:]
    h, w = int(crop[0]), int(crop[1])
    if h > H or w > W:
        raise ValueError(f"data.train_crop {h}x{w} px is larger than the {H}x{W} network input")
    cu, cv = (float(x) for x in s["corners"].reshape(-1, 2).mean(0))
    def start(c: float, n: int, size: int) -> int:
        lo = int(np.clip(np.floor(c) - n + 1, 0, size - n))  # the centre's pixel at the window's last pixel
        hi = int(np.clip(np.floor(c), 0, size - n))  # ... at its first
        return lo + int(torch.randint(hi - lo + 1, (), generator=g))
    r0, c0 = start(cv, h, H), start(cu, w, W)
    for k in ("image", "mask", "depth"):
        if k in s:
            s[k] = s[k][..., r0:r0 + h, c0:c0 + w]
    shift = torch.tensor([c0, r0], dtype=torch.float32)
    for k in ("corners", "keypoints"):
        s[k] = s[k] - shift
    kp = s["keypoints"]
    inside = (kp[:, 0] >= 0) & (kp[:, 0] < w) & (kp[:, 1] >= 0) & (kp[:, 1] < h)
    s["keypoints_vis"] = torch.where(inside, s["keypoints_vis"], torch.zeros_like(s["keypoints_vis"]))
    return s


class Prepared(Dataset):
    """A dataset (or subset) with resizing and, for training, augmentation applied per item.
    Only tensor entries the training needs are passed on (collation stays cheap).
    train_crop: (h, w) random object crop (:func:`object_crop`) after resizing, or None."""

    def __init__(self, base: Dataset, size: tuple[int, int], augment: AugmentConfig | None, masked: bool = True,
                 crop: bool = False, train_crop: tuple[int, int] | None = None):
        self.base, self.size, self.augment, self.masked, self.crop = base, size, augment, masked, crop
        self.train_crop = train_crop

    def __len__(self) -> int:
        return len(self.base)

    def __getitem__(self, i: int) -> dict:
        s = dict(self.base[i])
        s = crop_pair(s, self.size) if self.crop else resize_sample(s, self.size)
        if self.train_crop is not None:
            s = object_crop(s, self.train_crop)
        if self.augment is not None and self.augment.enabled:
            for k, mk in (("image", None), ("image_a", "mask_a"), ("image_b", "mask_b")):
                if k in s:
                    s[k] = color_jitter(s[k], self.augment)
                    if mk is not None and self.masked:
                        s[k] = s[k] * s[mk]
        s.pop("depth", None)  # RGB models; depth (RGB-D) is not wired into training yet
        return {k: v for k, v in s.items() if isinstance(v, torch.Tensor)}


class PerceptDataModule(pl.LightningDataModule):
    """Train / val / test loaders over one dataset folder, split by source image.

    kind: the dataset kind the model needs (a dataset of another kind is refused).
    size: the network input (H, W). For pose_pairs, training draws ``pairs_per_epoch``
    random pairs each epoch; val / test use ``eval_pairs`` fixed random pairs."""

    def __init__(self, cfg: DataConfig, kind: str, size: tuple[int, int], refine=None):
        super().__init__()
        self.cfg, self.kind, self.size = cfg, kind, tuple(size)
        #: an ObbRefineConfig: items are box-aligned crops (percept.models.training.crops) instead
        self.refine = refine
        self.info = dataset_info(cfg.root)
        if self.info["kind"] != kind:
            raise ValueError(f"{cfg.root}: a {self.info['kind']!r} dataset, this model trains on {kind!r}")
        self.sets: dict[str, Dataset] = {}

    def setup(self, stage: str | None = None) -> None:
        if self.sets:
            return
        cfg = self.cfg
        n_img = int(self.info["meta"]["counts"]["samples"])
        self.split = split_indices(n_img, cfg.val_fraction, cfg.test_fraction, cfg.split_seed)
        for name in SPLITS:
            aug = cfg.augment if name == "train" else None
            if self.kind == "pose_pairs":
                base = PairSplit(cfg.root, self.split[name], apply_mask=cfg.masked, by_group=cfg.by_group)
                if name != "train":
                    base = eval_pairs(base, cfg.eval_pairs, [cfg.split_seed, SPLITS.index(name)])
            else:
                base = Subset(DATASETS[self.kind](cfg.root), self.split[name].tolist())
            if self.refine is not None:
                self.sets[name] = BoxCrops(base, self.refine, aug, seeded=name != "train")
                continue
            self.sets[name] = Prepared(base, self.size, aug, cfg.masked, crop=cfg.crop is not None,
                                       train_crop=cfg.train_crop if name == "train" else None)

    def _loader(self, name: str, shuffle: bool) -> DataLoader:
        ds = self.sets[name]
        kw = {"batch_size": self.cfg.batch_size, "num_workers": self.cfg.num_workers,
              "persistent_workers": self.cfg.num_workers > 0}
        if shuffle and self.kind == "pose_pairs":
            n = min(self.cfg.pairs_per_epoch, len(ds))
            return DataLoader(ds, sampler=RandomSampler(ds, num_samples=n), **kw)
        return DataLoader(ds, shuffle=shuffle, **kw)

    def train_dataloader(self) -> DataLoader:
        return self._loader("train", True)

    def val_dataloader(self) -> DataLoader:
        return self._loader("val", False)

    def test_dataloader(self) -> DataLoader:
        return self._loader("test", False)


def pair_images(ds: Dataset) -> set[int]:
    """All sample indices used (as A or B) by the pairs of a PairSplit / Subset / Prepared."""
    while isinstance(ds, Prepared):
        ds = ds.base
    idx = range(len(ds))
    if isinstance(ds, Subset):
        ds, idx = ds.dataset, ds.indices
    out: set[int] = set()
    for p in idx:
        out.update(ds.pair(int(p)))
    return out
