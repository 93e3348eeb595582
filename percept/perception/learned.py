"""The inference API of the learned perception models: the one way controllers use them.

Four predictors, each built from a percept checkpoint file (:mod:`percept.models.checkpoint`)
and the camera preset the caller will feed it::

    seg = RingSegmenter("checkpoints/unet_ring.pt", camera_preset="d435_wrist")
    det = BoxKeypointDetector("checkpoints/obb_keypoint.pt", camera_preset="d435_wrist")
    refine = BoxRefiner("checkpoints/obb_refine.pt", camera_preset="d435_wrist")
    pose = PoseOffsetEstimator("checkpoints/siamese_ei.pt", camera_preset="d435_wrist")
    rgb = observation_rgb(obs, "hand")                 # (H, W, 3) uint8 of an Observation
    ring = seg(rgb)                                    # Segmentation: mask (H, W) bool, probability
    boxes = det(rgb)                                   # [Detection], pixels of rgb itself
    boxes = refine(rgb_full, boxes, rgb.shape[:2])     # class, polarity, points again from the full frame
    ref = pose.reference(rgb_bottleneck, corners_bottleneck)   # once, at the taught pose
    off = pose(ref, rgb, boxes[0].corners)             # PoseOffset: T_delta (4, 4) in E

Loading refuses (:class:`~percept.models.checkpoint.CheckpointError`, naming the file) a
file of another model kind, a checkpoint trained on another camera preset, or an unusable
file. A call refuses (``ValueError``) an image of another size than the training images, a
non-RGB image, or (``camera_preset=`` given per call) another preset.

Preprocessing is :mod:`percept.models.preprocess`, the functions the training data pipeline
calls: uint8 / 255 (or a float image in [0, 1]), the OBB mask for a masked (M_ei) Siamese
model, the antialiased bilinear resize to the network input recorded in the checkpoint
(``meta.extra["network_input_size"]``). Outputs are mapped back to the image's own pixels.
Models run in eval mode under ``torch.no_grad`` on the CPU; ``threads`` sets the torch
intra-op threads before each call (process-wide and left so: see :func:`use_threads`; None
leaves torch's setting).

Applying a pose offset. :class:`PoseOffset` ``T_delta`` is the Siamese network's motion ``D``
(:mod:`percept.models.siamese`) for A = the bottleneck (reference) image and B = the live
image: ``D = inv(T_HE_live) T_HE_bottleneck``, the bottleneck end-effector pose expressed in
the live end-effector frame E. A controller reaches the bottleneck by commanding
``T_BE_target = obs.T_BE @ off.T_delta`` (any world frame B; no receptacle pose needed);
``off.T_delta[:3, 3]`` is the translation in metres along E's axes.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.nn import functional as F

from percept.models.checkpoint import CheckpointError, CheckpointMeta, check_input, load_model
from percept.models.obb_keypoint import Detection
from percept.models.obb_keypoint_sparse import sparse_outputs
from percept.models.preprocess import crop_image, crop_window, image_to_tensor, network_input, obb_mask, scale_back
from percept.models.siamese import mat_to_quat
from percept.sim.observation import Observation


@dataclass
class Segmentation:
    """mask: (H, W) bool, ring area (probability > 0.5); probability: (H, W) float32 in (0, 1),
    both at the input image's own size (logits resized bilinearly from the network output)."""

    mask: np.ndarray
    probability: np.ndarray


@dataclass
class PoseOffset:
    """T_delta: (4, 4) float64, the motion from the live end-effector pose to the bottleneck,
    in the live end-effector frame E (apply as ``T_BE @ T_delta``); t: (3,) m and q: (4,)
    unit quaternion (w, x, y, z) of that motion (T_delta = [R(q), t]; the network's raw output
    is about its pivot, :meth:`percept.models.siamese.SiameseNet.to_ee` maps it to E)."""

    T_delta: np.ndarray
    t: np.ndarray
    q: np.ndarray


def observation_rgb(obs: Observation, camera: str) -> np.ndarray:
    """The (H, W, 3) uint8 RGB image of ``camera`` in an Observation (what the predictors take);
    a missing camera or a camera rendered without colour raises ValueError naming it."""
    if camera not in obs.images:
        raise ValueError(f"no camera {camera!r} in the observation; cameras: {sorted(obs.images)}")
    rgb = obs.images[camera].rgb
    if rgb is None:
        raise ValueError(f"camera {camera!r} gives no RGB image (depth only)")
    return rgb


def use_threads(n: int | None) -> None:
    """Set torch's (process-wide) intra-op thread count to ``n`` unless it is already (None:
    leave it). Not restored after a call: switching the count away and back around every call
    cost ~17 ms per call of a 3 ms U-Net on this project's 2-core machine."""
    if n is not None and torch.get_num_threads() != int(n):
        torch.set_num_threads(int(n))


class _Predictor:
    """Common part: the model (eval mode), its meta, sizes, preset and input checks."""

    kind = ""

    def __init__(self, path: str | Path, camera_preset: str, threads: int | None = None):
        if not camera_preset:
            raise ValueError("camera_preset: name the preset of the camera whose images this model will see")
        self.path = Path(path)
        self.model = load_model(self.path, expect_kind=self.kind, camera_preset=camera_preset)
        self.meta: CheckpointMeta = self.model.meta
        if self.meta.in_channels != 3:
            raise CheckpointError(f"{self.path}: a {self.meta.in_channels}-channel model; the inference API "
                                  f"feeds RGB (3 channels) only")
        self.camera_preset = camera_preset
        self.threads = threads
        #: (H, W) of the camera images (the training images); (h, w) of the network input
        self.image_size = tuple(self.meta.input_size)
        self.network_size = tuple(self.meta.extra.get("network_input_size") or self.meta.input_size)

    def prepare(self, rgb: np.ndarray, corners: np.ndarray | None = None,
                camera_preset: str | None = None) -> torch.Tensor:
        """(H, W, 3) RGB (uint8, or float in [0, 1]) -> the (1, 3, h, w) network input, exactly
        as in training; ``corners`` (4, 2) px: multiply by their OBB mask first (M_ei)."""
        x = image_to_tensor(rgb)
        check_input(x, self.meta, camera_preset)
        mask = None if corners is None else obb_mask(corners, *self.image_size)
        return network_input(x, self.network_size, mask)[None]

    def _scale_points(self, pts: np.ndarray) -> np.ndarray:
        return scale_back(pts, self.network_size, self.image_size)


class RingSegmenter(_Predictor):
    """U-Net ring-area segmenter (a ``unet`` checkpoint)."""

    kind = "unet"

    def __call__(self, rgb: np.ndarray, camera_preset: str | None = None) -> Segmentation:
        """Segment one (H, W, 3) image; returns the mask and probabilities at (H, W)."""
        x = self.prepare(rgb, camera_preset=camera_preset)
        use_threads(self.threads)
        with torch.no_grad():
            logits = self.model(x)  # (1, 1, h, w)
            if tuple(logits.shape[-2:]) != self.image_size:
                logits = F.interpolate(logits, size=self.image_size, mode="bilinear", align_corners=False)
        p = torch.sigmoid(logits[0, 0]).numpy().astype(np.float32)
        return Segmentation(mask=(logits[0, 0] > 0).numpy(), probability=p)


class BoxKeypointDetector(_Predictor):
    """Oriented box + keypoint detector (an ``obb_keypoint`` checkpoint). Detection.corners /
    keypoints (4, 2) are pixels (u, v) of the input image itself (the resize undone);
    visibility (4,) in {0 out of image, 1 occluded, 2 visible}; class_id indexes the
    training dataset's classes (A1, A2, A3 for the D-sub parts); sorted by score."""

    kind = "obb_keypoint"

    def __call__(self, rgb: np.ndarray, score_threshold: float | None = None, max_detections: int | None = None,
                 camera_preset: str | None = None, window: tuple[int, int, int, int] | None = None) -> list[Detection]:
        """window (row, col, h, w) px: look only there (the network is convolutional; a model
        trained on object crops, ``data.train_crop``, has seen windows of that size), for a
        model that takes the image unresized; points still come back in the whole image's pixels."""
        x = self.prepare(rgb, camera_preset=camera_preset)
        to_image = self._scale_points
        if window is not None:
            r, c, h, w = (int(v) for v in window)
            stride = int(self.model.config.stride)
            if self.network_size != self.image_size:
                raise ValueError(f"{self.path}: a window needs a model that takes the image unresized")
            if h % stride or w % stride or r < 0 or c < 0 or r + h > x.shape[-2] or c + w > x.shape[-1]:
                raise ValueError(f"window {window} must lie inside the {x.shape[-2]}x{x.shape[-1]} image, "
                                 f"its size a multiple of the stride {stride}")
            x, offset = x[..., r:r + h, c:c + w], np.array([c, r], np.float64)
            to_image = lambda pts: pts + offset  # noqa: E731 - unresized: the window's origin only
        use_threads(self.threads)
        k = self.model.config.max_detections if max_detections is None else max_detections
        # the regression heads only at the cells decode reads (the same detections, 2 ms less)
        dets = self.model.decode(sparse_outputs(self.model, x, k), score_threshold, k)[0]
        return [Detection(d.class_id, d.score, to_image(d.corners), to_image(d.keypoints), d.visibility) for d in dets]


class BoxRefiner(_Predictor):
    """Second stage of the detector (an ``obb_refine`` checkpoint,
    :mod:`percept.models.obb_refine`): re-judges each detection's class and polarity and
    refines its corners and keypoints on a box-aligned crop of the frame the refiner was
    trained on (the hand camera's full 640 x 480, where a D-sub's trapezoid differs from its
    half-turned self by 2-3 px, against 1 px in the detector's 320 x 240)."""

    kind = "obb_refine"

    def __call__(self, rgb: np.ndarray, detections: list[Detection], detection_size: tuple[int, int] | None = None,
                 camera_preset: str | None = None) -> list[Detection]:
        """rgb: (H, W, 3) at the refiner's image size; detections: points in pixels of an
        image of the same optics and size ``detection_size`` (h, w) (None: rgb's own, e.g.
        (240, 320) for the detector's 2 x 2 bin of a 640 x 480 frame). Returns the refined
        detections in those same pixels (scores kept)."""
        from percept.models.obb_refine import apply_refinement

        x = image_to_tensor(rgb)
        check_input(x, self.meta, camera_preset)
        H, W = x.shape[-2:]
        h, w = detection_size or (H, W)
        s = np.array([W / w, H / h], np.float64)
        if abs(s[0] - s[1]) > 1e-9:
            raise ValueError(f"detection_size {h}x{w} is not a scaled {H}x{W} frame (different aspect)")
        use_threads(self.threads)
        return apply_refinement(self.model, x, detections, scale=float(s[0]))


@dataclass
class Reference:
    """The bottleneck (reference) image A prepared once: ``input`` (1, 3, h, w), the network
    input; ``window`` (row, col), the crop's top-left pixel for a crop model (the live image is
    cropped at the same window), None for a resizing model."""

    input: torch.Tensor
    window: tuple[int, int] | None = None
    features: torch.Tensor | None = None  # (1, F) branch features of ``input``, computed once


class PoseOffsetEstimator(_Predictor):
    """Siamese pose-offset network (a ``siamese`` checkpoint, M_ei or M_whole). ``masked``:
    the model was trained on OBB-masked images (M_ei) and needs each image's box corners.
    ``crop``: (h, w) for a model trained on full-resolution crops (``data.crop``): both images
    are cropped at the window of the reference image's box (its corners are then needed for
    M_whole too), as in training; None for a model trained on resized images."""

    kind = "siamese"

    def __init__(self, path: str | Path, camera_preset: str, threads: int | None = None):
        super().__init__(path, camera_preset, threads)
        masked = self.meta.extra.get("masked")
        self.masked = True if masked is None else bool(masked)  # the training default (DataConfig.masked)
        crop = self.meta.extra.get("crop")
        self.crop = (int(crop[0]), int(crop[1])) if crop else None

    def _input(self, rgb: np.ndarray, corners: np.ndarray | None, window: tuple[int, int] | None,
               camera_preset: str | None) -> torch.Tensor:
        if self.masked and corners is None:
            raise ValueError(f"{self.path}: an M_ei (OBB-masked) model needs the box corners of each image")
        if self.crop is not None:
            # crop first, then convert and mask the window only: the same values as masking and
            # cropping the whole frame (tests), 3 ms less per call at 640 x 480. The mask is drawn
            # on the whole frame (cv2's rasterisation of a clipped polygon is not shift-invariant)
            check_input(np.asarray(rgb), self.meta, camera_preset)
            (r, c), (h, w) = window, self.crop
            x = image_to_tensor(np.asarray(rgb)[r:r + h, c:c + w])
            if self.masked:
                x = x * crop_image(obb_mask(corners, *self.image_size), window, self.crop)
            return x[None].contiguous()
        x = image_to_tensor(rgb)
        check_input(x, self.meta, camera_preset)
        if self.masked:
            x = x * obb_mask(corners, *self.image_size)
        return network_input(x, self.network_size)[None]

    def reference(self, rgb: np.ndarray, corners: np.ndarray | None = None,
                  camera_preset: str | None = None) -> Reference:
        """The bottleneck image A prepared once; corners (4, 2) px of its box: required for
        M_ei and for crop models."""
        window = None
        if self.crop is not None:
            if corners is None:
                raise ValueError(f"{self.path}: a crop model needs the box corners of the reference image")
            window = crop_window(corners, self.crop, self.image_size)
        return Reference(self._input(rgb, corners, window, camera_preset), window)

    def __call__(self, reference: Reference | np.ndarray, rgb: np.ndarray, corners: np.ndarray | None = None,
                 camera_preset: str | None = None) -> PoseOffset:
        """The offset from the live image ``rgb`` (its box ``corners`` for M_ei) to the bottleneck
        image ``reference`` (:meth:`reference`'s output, or an RGB image -- then unmasked and
        uncropped, so only for a resizing M_whole model)."""
        ref = reference if isinstance(reference, Reference) else self.reference(reference, None, camera_preset)
        b = self._input(rgb, corners, ref.window, camera_preset)
        if tuple(ref.input.shape) != tuple(b.shape):
            raise ValueError(f"reference input of shape {tuple(ref.input.shape)}, expected {tuple(b.shape)}")
        use_threads(self.threads)
        with torch.no_grad():
            if ref.features is None:
                ref.features = self.model.features(ref.input)
            t, q = self.model.head(ref.features, self.model.features(b))
        T = self.model.to_ee(t, q)[0]  # from the network's pivot frame to E
        return PoseOffset(T_delta=T.numpy(), t=T[:3, 3].numpy(), q=mat_to_quat(T[:3, :3]).numpy())


__all__ = ["BoxKeypointDetector", "BoxRefiner", "PoseOffset", "PoseOffsetEstimator", "Reference", "RingSegmenter", "Segmentation",
           "observation_rgb", "use_threads"]
