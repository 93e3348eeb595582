"""Metrics of the three models, shared by validation (each epoch) and checkpoint evaluation.

Each kind has ``<kind>_records(model, batch, ...)`` -> a dict of per-sample numpy arrays, and
``summarise_<kind>(records)`` -> {metric name: float}. Records of several batches are joined
with :func:`concat_records` before summarising, so medians are over the whole set.

* segmentation: per-image IoU and Dice of ``sigmoid > 0.5`` against the ring mask (an image
  whose prediction and label are both empty counts 1).
* detection (one receptacle per obb_keypoints image): the highest-scoring detection whose
  centre falls inside the true box is the match; detection rate = fraction of images with a
  match of the right class. OBB IoU (polygon IoU of the four corners); box_angle_err_deg: the
  box's angle error modulo 180 deg (the box as a box), polarity_right: fraction of matched
  boxes whose corner order is right (angle error < 90 deg); angle error (deg,
  edge corner0 -> corner1, wrapped to [0, 180]), keypoint error (px at the dataset's own
  resolution; keypoints inside the image, visibility >= 1) over matched images.
* pose (Siamese): errors of the motion D in the bottleneck end-effector frame E* (the
  regression frame, :mod:`percept.models.siamese`): |dx|, |dy|, |dz| in mm and the
  roll / pitch / yaw (xyz Euler angles of R_true^T R_pred) in degrees, medians over all pairs
  and over the near-bottleneck pairs (true |t| <= 1 mm per axis and |angles| <= 1 deg),
  with and without distractors; ``zero_*``: the same for predicting D = I.
"""
from __future__ import annotations

import numpy as np
import torch

from percept.geometry.so3 import mat_to_euler_xyz
from percept.models.obb_keypoint import box_angle
from percept.models.training.crops import visible_fraction
from percept.models.siamese import targets_from_labels, tq_to_pose

AXES = ("x", "y", "z")
ANGLES = ("roll", "pitch", "yaw")
NEAR_MM, NEAR_DEG = 1.0, 1.0


def concat_records(records: list[dict]) -> dict:
    if not records:
        return {}
    return {k: np.concatenate([r[k] for r in records]) for k in records[0]}


# -- segmentation -------------------------------------------------------------------------------

def seg_records(logits: torch.Tensor, mask: torch.Tensor) -> dict:
    """logits, mask (N, 1, H, W) -> per-image iou, dice (N,)."""
    p = (logits.detach() > 0).flatten(1).float()
    t = (mask.detach() > 0.5).flatten(1).float()
    inter, ps, ts = (p * t).sum(1), p.sum(1), t.sum(1)
    union = ps + ts - inter
    empty = union == 0
    iou = torch.where(empty, torch.ones_like(inter), inter / union.clamp(min=1))
    dice = torch.where(empty, torch.ones_like(inter), 2 * inter / (ps + ts).clamp(min=1))
    return {"iou": iou.cpu().numpy(), "dice": dice.cpu().numpy()}


def summarise_seg(r: dict) -> dict:
    return {"iou": float(np.mean(r["iou"])), "dice": float(np.mean(r["dice"])),
            "iou_median": float(np.median(r["iou"])), "n_images": float(len(r["iou"]))}


# -- detection ----------------------------------------------------------------------------------

def _inside(pt: np.ndarray, poly: np.ndarray) -> bool:
    """Point in a convex-or-not polygon (even-odd rule)."""
    x, y = pt
    inside = False
    for i in range(len(poly)):
        (x1, y1), (x2, y2) = poly[i], poly[(i + 1) % len(poly)]
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def polygon_iou(a: np.ndarray, b: np.ndarray) -> float:
    """IoU of two quadrilaterals (4, 2) px (shapely; a self-intersecting one is repaired)."""
    from shapely.geometry import Polygon

    pa, pb = Polygon(a).buffer(0), Polygon(b).buffer(0)
    union = pa.union(pb).area
    return float(pa.intersection(pb).area / union) if union > 0 else 0.0


def det_records(model, outputs: dict, batch: dict, scale: tuple[float, float] = (1.0, 1.0), refine=None,
                full_images: torch.Tensor | None = None) -> dict:
    """Detector outputs and the collated batch -> per-image records. scale: (sx, sy) from the
    network input back to dataset pixels (dataset size / input size). refine: an obb_refine
    model whose second stage re-judges each detection on a crop of ``full_images`` (N, 3, H, W),
    frames of the same optics as the network input at k times its size (None: the input itself)."""
    dets = model.decode(outputs)
    if refine is not None:
        dets = refined(refine, dets, batch["image"] if full_images is None else full_images, batch["image"].shape[-2:])
    s = np.array(scale, np.float64)
    found, right, iou, ang, ang180 = [], [], [], [], []
    kp_err = []
    # how much of the receptacle is in view (the held plug hides it in 14 % of obb_keypoints views)
    visible = [visible_fraction(batch["mask"][b].cpu(), batch["corners"][b].cpu()) if "mask" in batch else 1.0
               for b in range(len(dets))]
    for b, det in enumerate(dets):
        corners = batch["corners"][b].cpu().numpy().astype(np.float64) * s
        kps = batch["keypoints"][b].cpu().numpy().astype(np.float64) * s
        vis = batch["keypoints_vis"][b].cpu().numpy()
        cls = int(batch["class_id"][b])
        match = next((d for d in det if _inside(d.corners.mean(0) * s, corners)), None)
        found.append(match is not None)
        right.append(match is not None and match.class_id == cls)
        if match is None:
            iou.append(0.0)
            ang.append(np.nan)
            ang180.append(np.nan)
            continue
        pc, pk = match.corners * s, match.keypoints * s
        iou.append(polygon_iou(pc, corners))
        a_full, a_box = _angle_diff_deg(pc, corners)  # a_box: the box as a box (polarity aside)
        ang.append(a_full)
        ang180.append(a_box)
        for j in np.flatnonzero(vis >= 1):
            kp_err.append(float(np.linalg.norm(pk[j] - kps[j])))
    return {"found": np.array(found), "right_class": np.array(right), "obb_iou": np.array(iou),
            "angle_err_deg": np.array(ang), "box_angle_err_deg": np.array(ang180),
            "kp_err_px": np.array(kp_err, np.float64), "visible": np.array(visible, np.float64)}


def refined(refine, dets: list, frames: torch.Tensor, size: tuple[int, int]) -> list:
    """Per image, the detections (pixels of a (h, w) = ``size`` image) refined on its frame
    (3, H, W) of ``frames``, back in the (h, w) pixels (as BoxRefiner does)."""
    from percept.models.obb_refine import apply_refinement

    k = frames.shape[-1] / size[-1]
    return [apply_refinement(refine, frames[b].cpu(), det, scale=k) for b, det in enumerate(dets)]


def summarise_det(r: dict) -> dict:
    ang = r["angle_err_deg"][np.isfinite(r["angle_err_deg"])]
    box = r.get("box_angle_err_deg", r["angle_err_deg"])
    box = box[np.isfinite(box)]
    kp = r["kp_err_px"]

    def q(a, p):
        return float(np.percentile(a, p)) if len(a) else float("nan")

    return {"detection_rate": float(np.mean(r["right_class"])), "found_rate": float(np.mean(r["found"])),
            "obb_iou": float(np.mean(r["obb_iou"])), "angle_err_deg_median": q(ang, 50),
            "angle_err_deg_p95": q(ang, 95), "box_angle_err_deg_median": q(box, 50),
            "polarity_right": float(np.mean(ang < 90.0)) if len(ang) else float("nan"),
            "kp_err_px_median": q(kp, 50), "kp_err_px_p95": q(kp, 95),
            "n_images": float(len(r["found"])), **_visible_rates(r)}


def _visible_rates(r: dict, at: float = 0.5) -> dict:
    """Detection rates over the views that show at least ``at`` of the receptacle's box."""
    if "visible" not in r:
        return {}
    v = r["visible"] >= at
    if not v.any():
        return {"visible50_fraction": 0.0}
    return {"visible50_fraction": float(v.mean()), "detection_rate_visible50": float(np.mean(r["right_class"][v])),
            "found_rate_visible50": float(np.mean(r["found"][v]))}


# -- second-stage box head -----------------------------------------------------------------------

def _angle_diff_deg(pred: np.ndarray, true: np.ndarray) -> tuple[float, float]:
    """Box-angle error of two corner sets: (full, polarity aside), degrees."""
    d = np.rad2deg(box_angle(pred) - box_angle(true))
    return abs((d + 180.0) % 360.0 - 180.0), abs((d + 90.0) % 180.0 - 90.0)


def refine_records(decoded: dict, batch: dict, min_visible: float = 0.0) -> dict:
    """Second-stage box head: decode_refinement's output and the BoxCrops batch -> per-crop
    records: polarity / class right, box angle errors (deg), corner and keypoint errors (image
    px, true order), over the crops whose receptacle shows at least ``min_visible`` of its box."""
    true_c = batch["corners_img"].cpu().numpy().astype(np.float64)
    true_k = batch["keypoints_img"].cpu().numpy().astype(np.float64)
    vis = batch["keypoints_vis_img"].cpu().numpy()
    pc, pk = decoded["corners"].numpy().astype(np.float64), decoded["keypoints"].numpy().astype(np.float64)
    ang = np.array([_angle_diff_deg(pc[i], true_c[i]) for i in range(len(pc))]).reshape(-1, 2)
    turned = batch["polarity"].cpu().numpy() > 0.5
    keep = batch["visible"].cpu().numpy() >= min_visible if "visible" in batch else np.ones(len(pc), bool)
    kp_err = [float(np.linalg.norm(pk[i, j] - true_k[i, j])) for i in np.flatnonzero(keep) for j in np.flatnonzero(vis[i] >= 1)]
    pc, true_c, ang = pc[keep], true_c[keep], ang[keep]
    return {"polarity_right": (decoded["turned"].numpy() == turned)[keep],
            "class_right": (decoded["class_id"].numpy() == batch["class_id"].cpu().numpy())[keep],
            "angle_err_deg": ang[:, 0], "box_angle_err_deg": ang[:, 1],
            "corner_err_px": np.linalg.norm(pc - true_c, axis=-1).mean(-1),
            "kp_err_px": np.array(kp_err, np.float64)}


def summarise_refine(r: dict) -> dict:
    def q(a, p):
        a = a[np.isfinite(a)]
        return float(np.percentile(a, p)) if len(a) else float("nan")

    return {"polarity_right": float(np.mean(r["polarity_right"])), "class_right": float(np.mean(r["class_right"])),
            "angle_err_deg_median": q(r["angle_err_deg"], 50), "box_angle_err_deg_median": q(r["box_angle_err_deg"], 50),
            "corner_err_px_median": q(r["corner_err_px"], 50), "kp_err_px_median": q(r["kp_err_px"], 50),
            "kp_err_px_p95": q(r["kp_err_px"], 95), "n_crops": float(len(r["class_right"]))}


# -- pose (Siamese) -----------------------------------------------------------------------------

def _euler_deg(R: np.ndarray) -> np.ndarray:
    return np.rad2deg(np.array([mat_to_euler_xyz(r) for r in R]))


def pose_records(t: torch.Tensor, q: torch.Tensor, T_delta: torch.Tensor, T_star: torch.Tensor,
                 distractors: torch.Tensor, pivot=None) -> dict:
    """Predicted (t (N, 3) m, q (N, 4)) in the regression frame, label T_delta (N, 4, 4) in H,
    that frame T_star (N, 4, 4) of each pair's class (:func:`percept.models.siamese.regression_frame`),
    distractor flag (N,), the frame's pivot in E* (m) -> per-pair true and error values (mm,
    deg), in the regression frame; ``true_ee_mm``: the true translation in E* (pivot moved
    back), by which "near the bottleneck" is judged."""
    t_true, q_true = targets_from_labels(T_delta.cpu(), T_star.cpu())
    D_true = tq_to_pose(t_true.double(), q_true.double()).numpy()
    D_pred = tq_to_pose(t.detach().cpu().double(), q.detach().cpu().double()).numpy()
    R_err = np.transpose(D_true[:, :3, :3], (0, 2, 1)) @ D_pred[:, :3, :3]
    p = np.zeros(3) if pivot is None else np.asarray(pivot, np.float64)
    t_ee = D_true[:, :3, 3] + p - D_true[:, :3, :3] @ p  # Tp D inv(Tp)
    return {"true_mm": 1000 * D_true[:, :3, 3], "true_deg": _euler_deg(D_true[:, :3, :3]), "true_ee_mm": 1000 * t_ee,
            "err_mm": 1000 * np.abs(D_pred[:, :3, 3] - D_true[:, :3, 3]), "err_deg": np.abs(_euler_deg(R_err)),
            "distractors": distractors.cpu().numpy().astype(bool)}


def _medians(prefix: str, err_mm: np.ndarray, err_deg: np.ndarray) -> dict:
    out = {}
    for i, a in enumerate(AXES):
        out[f"{prefix}t{a}_mm"] = float(np.median(err_mm[:, i])) if len(err_mm) else float("nan")
    for i, a in enumerate(ANGLES):
        out[f"{prefix}{a}_deg"] = float(np.median(err_deg[:, i])) if len(err_deg) else float("nan")
    return out


def summarise_pose(r: dict) -> dict:
    """Medians per axis for range in (all, near) x distractors in (all, with, without), for
    the model and for predicting zero; keys ``<range>_<set>_[zero_]<axis>``, plus counts."""
    near = (np.abs(r.get("true_ee_mm", r["true_mm"])) <= NEAR_MM).all(1) & (np.abs(r["true_deg"]) <= NEAR_DEG).all(1)
    out = {}
    for rng_name, rsel in (("all", np.ones_like(near)), ("near", near)):
        for set_name, ssel in (("all", np.ones_like(near)), ("distr", r["distractors"]), ("clean", ~r["distractors"])):
            sel = rsel & ssel
            out[f"{rng_name}_{set_name}_n"] = float(sel.sum())
            out.update(_medians(f"{rng_name}_{set_name}_", r["err_mm"][sel], r["err_deg"][sel]))
            out.update(_medians(f"{rng_name}_{set_name}_zero_", np.abs(r["true_mm"][sel]), np.abs(r["true_deg"][sel])))
    out["t_err_mm_median"] = float(np.mean([out[f"all_all_t{a}_mm"] for a in AXES]))
    out["rot_err_deg_median"] = float(np.mean([out[f"all_all_{a}_deg"] for a in ANGLES]))
    return out


def pose_table(m: dict, title: str = "") -> str:
    """The seed's Table 3 layout: rows (range x distractors), model beside the zero baseline."""
    cols = [f"t{a}_mm" for a in AXES] + [f"{a}_deg" for a in ANGLES]
    head = f"{'range / set':<22}{'n':>7}  " + "  ".join(f"{c:>10}" for c in cols)
    lines = [title, head] if title else [head]
    for rng_name in ("all", "near"):
        for set_name, label in (("clean", "no distractors"), ("distr", "distractors"), ("all", "all")):
            p = f"{rng_name}_{set_name}_"
            lines.append(f"{rng_name + ' / ' + label:<22}{int(m[p + 'n']):>7}  " +
                         "  ".join(f"{m[p + c]:>10.3f}" for c in cols))
            lines.append(f"{'  predict zero':<22}{'':>7}  " + "  ".join(f"{m[p + 'zero_' + c]:>10.3f}" for c in cols))
    return "\n".join(lines)
