"""Lightning modules, one per model kind, around the plain ``nn.Module`` of percept.models.

Each wraps ``self.net`` (the registered model; it alone goes into the percept checkpoint),
computes the model's own loss, logs ``train/loss`` per step and ``val/loss`` plus the
kind's validation metrics (:mod:`percept.models.training.metrics`) per epoch, and collects
test metrics in ``self.test_metrics``. Optimiser: AdamW, optional cosine schedule.

Under DDP each process summarises the records of its own share of the val / test batches and
the logged values are averaged over processes (``sync_dist``): means are exact, medians are
the mean of per-process medians. ``python -m percept.models.evaluate`` gives exact figures.
"""
from __future__ import annotations

import time

import lightning.pytorch as pl
import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from percept.models.training import metrics as M
from percept.models.siamese import regression_frame
from percept.models.training.config import OptimConfig


class _Base(pl.LightningModule):
    #: the validation metric the best checkpoint is chosen by, and its mode
    monitor, mode = "val/loss", "min"

    def __init__(self, net: nn.Module, optim: OptimConfig, max_epochs: int):
        super().__init__()
        self.net, self.optim, self.max_epochs = net, optim, max_epochs
        self._records: dict[str, list[dict]] = {"val": [], "test": []}
        self.test_metrics: dict[str, float] = {}
        self._t0: float | None = None

    def on_train_start(self) -> None:
        self._t0 = time.monotonic()

    # subclasses: step(batch) -> (loss, records or None for train)
    def step(self, batch: dict, with_records: bool):
        raise NotImplementedError

    def summarise(self, records: dict) -> dict:
        raise NotImplementedError

    def training_step(self, batch: dict, batch_idx: int) -> torch.Tensor:
        loss, _ = self.step(batch, False)
        self.log("train/loss", loss, prog_bar=True, on_step=True, on_epoch=True, batch_size=self._n(batch))
        return loss

    def _eval_step(self, stage: str, batch: dict) -> None:
        loss, rec = self.step(batch, True)
        self.log(f"{stage}/loss", loss, prog_bar=stage == "val", on_epoch=True, batch_size=self._n(batch),
                 sync_dist=True)
        self._records[stage].append(rec)

    def validation_step(self, batch: dict, batch_idx: int) -> None:
        self._eval_step("val", batch)

    def test_step(self, batch: dict, batch_idx: int) -> None:
        self._eval_step("test", batch)

    def _eval_end(self, stage: str) -> dict:
        recs, self._records[stage] = self._records[stage], []
        if not recs:
            return {}
        m = self.summarise(M.concat_records(recs))
        logged = {f"{stage}/{k}": float(v) for k, v in m.items() if np.isfinite(v)}
        if stage == "val" and self._t0 is not None:
            # wall-clock seconds since this session's training started, for the model card's
            # validation-metric-against-time plot (a resumed run starts again from 0)
            logged["time/wall_s"] = time.monotonic() - self._t0
        self.log_dict(logged, sync_dist=True)
        return m

    def on_validation_epoch_end(self) -> None:
        self._eval_end("val")

    def on_test_epoch_end(self) -> None:
        self.test_metrics = self._eval_end("test")

    @staticmethod
    def _n(batch: dict) -> int:
        return int(next(iter(batch.values())).shape[0])

    def configure_optimizers(self):
        opt = torch.optim.AdamW(self.net.parameters(), lr=self.optim.lr, weight_decay=self.optim.weight_decay)
        if self.optim.scheduler == "none":
            return opt
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=max(1, self.max_epochs), eta_min=0.01 * self.optim.lr)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "epoch"}}


class SegModule(_Base):
    """U-Net on ring_seg: binary cross-entropy + soft Dice on the ring mask; best by val/iou."""

    monitor, mode = "val/iou", "max"

    def step(self, batch, with_records):
        logits = self.net(batch["image"])
        mask = batch["mask"]
        p = torch.sigmoid(logits)
        dice = 1 - (2 * (p * mask).sum((1, 2, 3)) + 1) / (p.sum((1, 2, 3)) + mask.sum((1, 2, 3)) + 1)
        loss = F.binary_cross_entropy_with_logits(logits, mask) + dice.mean()
        return loss, (M.seg_records(logits, mask) if with_records else None)

    def summarise(self, records):
        return M.summarise_seg(records)


class DetModule(_Base):
    """Oriented box + keypoint detector on obb_keypoints: the model's own loss (focal heat
    map, L1 corners, Wing keypoints, visibility CE); best by val/loss. ``scale``: (sx, sy)
    from the network input back to dataset pixels, so metrics are in dataset pixels."""

    def __init__(self, net, optim, max_epochs, scale: tuple[float, float] = (1.0, 1.0)):
        super().__init__(net, optim, max_epochs)
        self.scale = scale
        #: an obb_refine model applied to the detections before the metrics (evaluation only)
        self.refine = None

    def step(self, batch, with_records):
        out = self.net(batch["image"])
        # targets are built on the CPU (small loops over objects), then moved to the batch's device
        targets = self.net.encode_targets({k: batch[k].cpu() for k in ("class_id", "corners", "keypoints", "keypoints_vis")},
                                          tuple(batch["image"].shape[-2:]))
        targets = {k: v.to(batch["image"].device) for k, v in targets.items()}
        loss, _ = self.net.loss(out, targets)
        return loss, (M.det_records(self.net, out, batch, self.scale, self.refine) if with_records else None)

    def summarise(self, records):
        return M.summarise_det(records)


class RefineModule(_Base):
    """Second-stage box head on box-aligned crops of obb_keypoints (percept.models.obb_refine):
    polarity BCE + class CE + L1 corners + Wing keypoints; best by val/loss."""

    def step(self, batch, with_records):
        from percept.models.obb_refine import decode_refinement

        out = self.net(batch["image"])
        loss, _ = self.net.loss(out, batch)
        if not with_records:
            return loss, None
        dec = decode_refinement({k: v.cpu() for k, v in out.items()}, batch["A"].cpu().float(), self.net.config)
        return loss, M.refine_records(dec, batch, self.net.config.min_visible)

    def summarise(self, records):
        return M.summarise_refine(records)


class PoseModule(_Base):
    """Siamese pose-offset net on pose_pairs: the seed's loss on the motion in the network's
    regression frame (E*'s axes at the model's pivot; targets from the label T_delta and the
    class's bottleneck pose T*, percept.models.siamese).
    T_star (C, 4, 4): per class; distractor_group (N_images,): per sample of the dataset."""

    def __init__(self, net, optim, max_epochs, T_star: np.ndarray, distractor_group: np.ndarray):
        super().__init__(net, optim, max_epochs)
        self.T_star = regression_frame(torch.as_tensor(np.asarray(T_star, np.float64)), net.config.pivot)
        self.groups = torch.as_tensor(np.asarray(distractor_group).astype(bool))

    def step(self, batch, with_records):
        T_star = self.T_star[batch["class_id"].cpu()]
        t_true, q_true = M.targets_from_labels(batch["T_delta"].cpu(), T_star)
        t, q = self.net(batch["image_a"], batch["image_b"])
        loss = self.net.loss(t, q, t_true.to(t.device), q_true.to(t.device))
        if not with_records:
            return loss, None
        distr = self.groups[batch["index_b"].cpu()]
        return loss, M.pose_records(t, q, batch["T_delta"], T_star, distr, self.net.config.pivot)

    def summarise(self, records):
        return M.summarise_pose(records)


MODULES = {"unet": SegModule, "obb_keypoint": DetModule, "obb_refine": RefineModule, "siamese": PoseModule}
