"""Hole blob detector for the visual likelihood (DLR seed Sec. 4.5, eq. 7).

The measurement is the centre (u, v) of one blob in continuous pixel coordinates
(docs/conventions.md: the pixel at row v, column u covers [u, u+1) x [v, v+1)); ``None``
means no detection (a lost blob).

Two methods (``BlobParams.method``):

* ``"enclosed"`` (the default; tuned on the env's rendered frames, ``benchmarks/blob.py``):
  in our renders the hole's opening is *not* one dark blob: seen obliquely by the fixed
  camera, the lit floor of the hole is as bright as the top face, and only the far inner
  wall, facing away from the key light, is dark. The detector therefore looks for a dark
  region of the receptacle's colour (hue in [hue_lo, hue_hi], saturation >= min_saturation,
  value < dark_value) that is completely *enclosed* by bright receptacle pixels (value >=
  dark_value): the far wall framed by the rim above and the floor below. The front face of
  the block is as dark but touches the background, the table's dark checker squares and
  the grey peg / gripper have another hue or no saturation. Among the enclosed dark regions
  with area in [min_area, max_area] px^2 and convexity (area / convex-hull area) >=
  min_convexity the largest is taken; its centroid is the measurement. That centroid is
  not the projection of the hole origin H: it is the centroid of the far wall, a point
  behind and below H. :class:`~percept.perception.particle_filter.FilterParams.feature_H`
  holds that point in the hole frame (fitted on rendered frames, see benchmarks/blob.py).
  When the peg or the hand covers part of the rim the region is no longer enclosed and the
  blob is lost, which is what the seed's occlusion rule wants (no shifted centre from a
  partly hidden hole).
* ``"simple"``: OpenCV's ``cv2.SimpleBlobDetector`` on the grey image (dark blobs), the
  first version; it finds the table's checker squares instead of the hole in our renders.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

METHODS = ("enclosed", "simple")


@dataclass
class BlobParams:
    """Detector settings (pixels; hue / saturation / value on OpenCV's 0-180 / 0-255 scales).

    method: "enclosed" | "simple" (module docstring).
    hue_lo / hue_hi / min_saturation: the receptacle's colour (the DLR blocks are blue,
      hue 108, saturation 105 in the renders). dark_value: value below which a receptacle
      pixel is "dark" (top face ~190, far wall ~85, front face ~80).
    min_area / max_area: blob area bounds, px^2. min_convexity: area / convex hull area (0.6:
      the far wall of the square hole, framed by its side walls, is a U of convexity 0.7-0.8).
    Only for "simple": dark, min_circularity, min_inertia, threshold_step, min_threshold,
    max_threshold (cv2.SimpleBlobDetector_Params)."""

    method: str = "enclosed"
    hue_lo: float = 95.0
    hue_hi: float = 125.0
    min_saturation: float = 60.0
    dark_value: float = 140.0
    min_area: float = 50.0
    max_area: float = 1e6
    min_convexity: float = 0.6
    dark: bool = True
    min_circularity: float = 0.5
    min_inertia: float = 0.3
    threshold_step: float = 10.0
    min_threshold: float = 10.0
    max_threshold: float = 220.0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"BlobParams.method must be one of {METHODS}, got {self.method!r}")
        if not 0 < self.min_area < self.max_area:
            raise ValueError(f"BlobParams needs 0 < min_area < max_area, got {self.min_area}, {self.max_area}")
        if not 0 <= self.hue_lo < self.hue_hi <= 180:
            raise ValueError(f"BlobParams needs 0 <= hue_lo < hue_hi <= 180, got {self.hue_lo}, {self.hue_hi}")


class BlobDetector:
    """``detect(image)`` -> (u, v) px of the hole blob, or None; ``detect_all`` lists candidates."""

    def __init__(self, params: BlobParams | None = None):
        self.params = p = params or BlobParams()
        self._det = None
        if p.method == "simple":
            cv = cv2.SimpleBlobDetector_Params()
            cv.filterByColor = True
            cv.blobColor = 0 if p.dark else 255
            cv.filterByArea = True
            cv.minArea, cv.maxArea = float(p.min_area), float(p.max_area)
            cv.filterByCircularity = p.min_circularity > 0
            cv.minCircularity = float(p.min_circularity)
            cv.filterByConvexity = p.min_convexity > 0
            cv.minConvexity = float(p.min_convexity)
            cv.filterByInertia = p.min_inertia > 0
            cv.minInertiaRatio = float(p.min_inertia)
            cv.thresholdStep = float(p.threshold_step)
            cv.minThreshold, cv.maxThreshold = float(p.min_threshold), float(p.max_threshold)
            self._det = cv2.SimpleBlobDetector_create(cv)

    @staticmethod
    def _rgb(image: np.ndarray) -> np.ndarray:
        img = np.asarray(image)
        if img.dtype != np.uint8:
            raise ValueError(f"blob detector needs a uint8 image, got {img.dtype}")
        return np.ascontiguousarray(img)

    def detect_all(self, image: np.ndarray) -> list[tuple[float, float, float]]:
        """All accepted blobs as (u, v, size) px, largest first: size is the equivalent
        diameter (enclosed) or OpenCV's keypoint size (simple). image: (H, W, 3) uint8 RGB
        ((H, W) grey only for "simple")."""
        img = self._rgb(image)
        if self.params.method == "simple":
            if img.ndim == 3:
                img = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
            kps = self._det.detect(img)
            return sorted([(k.pt[0] + 0.5, k.pt[1] + 0.5, k.size) for k in kps], key=lambda b: -b[2])
        if img.ndim != 3 or img.shape[2] != 3:
            raise ValueError(f"the 'enclosed' blob detector needs an (H, W, 3) RGB image, got {img.shape}")
        return self._enclosed(img)

    def _enclosed(self, rgb: np.ndarray) -> list[tuple[float, float, float]]:
        p = self.params
        hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
        h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
        rec = (h >= p.hue_lo) & (h <= p.hue_hi) & (s >= p.min_saturation)
        bright = (rec & (v >= p.dark_value)).astype(np.uint8)
        dark = rec & (v < p.dark_value)
        # Holes of the bright mask (contours with a parent in a two-level hierarchy).
        contours, hier = cv2.findContours(bright, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
        out = []
        if hier is None:
            return out
        for c, hrow in zip(contours, hier[0]):
            if hrow[3] < 0:
                continue  # an outer boundary, not a hole
            x, y, w, hh = cv2.boundingRect(c)
            mask = np.zeros((hh, w), np.uint8)
            cv2.drawContours(mask, [c - np.array([x, y])], -1, 1, thickness=-1)
            inside = mask.astype(bool) & ~bright[y:y + hh, x:x + w].astype(bool)
            area = float(inside.sum())
            if not p.min_area <= area <= p.max_area:
                continue
            # The hole must be the dark receptacle colour (not a grey peg seen through it).
            if dark[y:y + hh, x:x + w][inside].mean() < 0.8:
                continue
            hull = cv2.convexHull(c)
            hull_area = cv2.contourArea(hull)
            if hull_area <= 0 or area / hull_area < p.min_convexity:
                continue
            vv, uu = np.nonzero(inside)
            out.append((float(uu.mean() + x + 0.5), float(vv.mean() + y + 0.5), float(2 * np.sqrt(area / np.pi))))
        return sorted(out, key=lambda b: -b[2])

    def detect(self, image: np.ndarray) -> np.ndarray | None:
        """(2,) centre (u, v) px of the largest blob, or None when there is none."""
        blobs = self.detect_all(image)
        return None if not blobs else np.array(blobs[0][:2])


def far_wall_point_H(mesh_H, voxmap, T_BH: np.ndarray, cam_B: np.ndarray, count: int = 20000,
                     seed: int = 0) -> np.ndarray:
    """(3,) the point in the hole frame H whose projection the ``enclosed`` detector reports:
    the image-area-weighted mean of the hole's *inner walls seen by the camera* (the dark
    region the detector measures; the lit floor and top face are bright), computed from the
    receptacle's CAD and the camera position, no image needed.

    mesh_H: the receptacle's watertight mesh in H (trimesh, m). voxmap: its signed-distance
    map (:class:`~percept.perception.contact_model.VoxelMap`, for the line of sight). T_BH:
    (4, 4) the hole pose it is computed for (the told pose). cam_B: (3,) camera centre in B.
    Inner walls: surface samples with a horizontal normal (|n_z| < 0.3), below the top, at
    least 5 mm inside the block's footprint (not its outer faces). Seen: facing the camera
    and the segment to it free of material (1 mm steps until 2 mm above the top). Weight of
    a sample: its projected solid angle, cos / distance^2. Raises ValueError when no wall is
    seen (a camera looking straight down into the hole sees none)."""
    import trimesh

    pts, face = trimesh.sample.sample_surface(mesh_H, count, seed=seed)
    pts = np.asarray(pts)
    n = np.asarray(mesh_H.face_normals)[face]
    lo, hi = mesh_H.bounds
    inner = (np.abs(n[:, 2]) < 0.3) & (pts[:, 2] < hi[2] - 0.5e-3) \
        & np.all((pts[:, :2] > lo[:2] + 5e-3) & (pts[:, :2] < hi[:2] - 5e-3), axis=1)
    pts, n = pts[inner], n[inner]
    T_HB = np.linalg.inv(np.asarray(T_BH, float))
    cam_H = T_HB[:3, :3] @ np.asarray(cam_B, float) + T_HB[:3, 3]
    v = cam_H[None] - pts
    dist = np.linalg.norm(v, axis=1)
    vhat = v / dist[:, None]
    cos = np.sum(n * vhat, axis=1)
    ok = (cos > 0.02) & (vhat[:, 2] > 1e-3)
    pts, vhat, cos, dist = pts[ok], vhat[ok], cos[ok], dist[ok]
    if not len(pts):
        raise ValueError("the camera sees no inner wall of the hole (none faces it)")
    reach = (hi[2] + 2e-3 - pts[:, 2]) / vhat[:, 2]  # length of the sight line below the top
    steps = np.arange(1.5e-3, float(reach.max()) + 1e-3, 1e-3)
    seen = np.ones(len(pts), bool)
    for s in steps:
        live = s <= reach
        if not live.any():
            break
        q = pts[live] + s * vhat[live]
        seen[np.nonzero(live)[0][voxmap.lookup(q) < -0.2e-3]] = False
    if not seen.any():
        raise ValueError("the camera sees no inner wall of the hole")
    w = cos[seen] / dist[seen] ** 2
    return (w[:, None] * pts[seen]).sum(axis=0) / w.sum()
