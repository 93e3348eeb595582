"""Named camera presets: one definition of each camera, used by evaluation scenes and datasets.

A preset fixes a camera's mount (``"hand"``: rigid on the end-effector, frame E; ``"world"``:
fixed), its pose in the mount frame (``pos``, ``lookat``, ``up``, metres), its native sensor
(horizontal and vertical field of view at ``native_width`` x ``native_height`` pixels) and its
depth range and noise. It is rendered at a chosen ``scale`` of the native resolution (or at an
explicit width x height, which scales each axis separately); the field of view never changes.

Pixels need not be square: 87 x 58 deg at 640 x 480 gives fx != fy. MuJoCo renders such a
camera when it is given a sensor size, a resolution and focal lengths in pixels
(``MjsCamera.sensor_size`` / ``resolution`` / ``focal_pixel``; ``fovy`` is then ignored), see
:func:`percept.sim.scene.build_scene`. :meth:`CameraPreset.intrinsics` (:func:`fov_intrinsics`) gives the matching
:class:`~percept.geometry.camera.Intrinsics` (principal point at the image centre).

>>> p = PRESETS["d435_wrist"]
>>> p.size(0.2)
(128, 96)
>>> K = p.intrinsics(*p.size(0.2))
>>> round(K.fx, 3), round(K.fy, 3), K.cx, K.cy
(67.442, 86.594, 64.0, 48.0)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics


@dataclass(frozen=True)
class CameraPreset:
    """One physical camera.

    name: preset name. camera: default camera name in a scene. mount: "hand" or "world".
    pos, lookat, up: pose in the mount frame (m): position, a point on the optical axis, the
      approximate image-up direction. hfov_deg, vfov_deg: horizontal / vertical field of
      view. native_width, native_height: native resolution (pixels). min_range_m,
      max_range_m: depth range (no return outside it; 0 = unlimited). depth_sigma_m,
      depth_dropout: depth noise (Gaussian sigma, m; fraction of pixels with no return).
    """

    name: str
    camera: str
    mount: str
    pos: tuple[float, float, float]
    lookat: tuple[float, float, float]
    up: tuple[float, float, float]
    hfov_deg: float
    vfov_deg: float
    native_width: int
    native_height: int
    min_range_m: float = 0.0
    max_range_m: float = 0.0
    depth_sigma_m: float = 0.0
    depth_dropout: float = 0.0
    doc: str = ""

    def size(self, scale: float) -> tuple[int, int]:
        """(width, height) in pixels rendered at ``scale`` of the native resolution."""
        if not scale > 0:
            raise ValueError(f"camera preset {self.name!r}: scale must be > 0, got {scale}")
        w, h = max(1, round(self.native_width * scale)), max(1, round(self.native_height * scale))
        return int(w), int(h)

    def intrinsics(self, width: int, height: int) -> Intrinsics:
        return fov_intrinsics(self.hfov_deg, self.vfov_deg, width, height)


def fov_intrinsics(hfov_deg: float, vfov_deg: float, width: int, height: int) -> Intrinsics:
    """Centred pinhole intrinsics with the given horizontal / vertical fields of view:
    ``fx = (W / 2) / tan(hfov / 2)``, ``fy = (H / 2) / tan(vfov / 2)``, ``(cx, cy) = (W / 2, H / 2)``."""
    for v in (hfov_deg, vfov_deg):
        if not 0.0 < v < 180.0:
            raise ValueError(f"field of view must be in (0, 180) deg, got {v}")
    fx = 0.5 * width / math.tan(math.radians(hfov_deg) / 2.0)
    fy = 0.5 * height / math.tan(math.radians(vfov_deg) / 2.0)
    return Intrinsics(fx, fy, width / 2.0, height / 2.0, int(width), int(height))


@dataclass
class DepthNoise:
    """Depth-sensor model applied to a rendered depth image (m, 0 = no return): Gaussian
    noise sigma_m (m), no return closer than min_range_m (the EA-CTFVS D435 returns 0
    closer than 0.12 m) and a random ``dropout`` fraction of pixels with no return.
    Pixels without a return stay 0 (noise is not added to them)."""

    sigma_m: float = 0.0
    min_range_m: float = 0.0
    dropout: float = 0.0

    def apply(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        out = depth.astype(np.float32, copy=True)
        if self.sigma_m > 0:
            out += np.float32(self.sigma_m) * rng.standard_normal(out.shape, dtype=np.float32)
        if self.dropout > 0:
            out[rng.random(out.shape, dtype=np.float32) < self.dropout] = 0.0
        if self.min_range_m > 0:
            out[depth < self.min_range_m] = 0.0
        out[~(depth > 0)] = 0.0
        return out


PRESETS: dict[str, CameraPreset] = {p.name: p for p in (
    # RealSense-D435-like depth camera on the side of the hand: 6 cm beside the tool axis
    # along E's x (clear of the fingers, which close along E's y) and 9 cm above the
    # tool-centre point, its axis through the point 16 cm below the TCP. The fingertips and
    # the held part appear in the lower part of the image (the TCP is ~20 deg below the
    # axis; the vertical half-FOV is 29 deg). Depth: no return closer than 12 cm
    # (EA-CTFVS), 2 % dropout, 1 mm sigma.
    CameraPreset("d435_wrist", "hand", "hand", pos=(0.06, 0.0, 0.09), lookat=(0.0, 0.0, -0.16),
                 up=(1.0, 0.0, 0.0), hfov_deg=87.0, vfov_deg=58.0, native_width=640, native_height=480,
                 min_range_m=0.12, max_range_m=3.0, depth_sigma_m=0.001, depth_dropout=0.02,
                 doc="RealSense-D435-like wrist RGB-D camera, 87 x 58 deg at 640 x 480"),
    # Yan et al.'s close-range structured-light sensor (LMI Gocator 3210): 1925 x 1251 pixels,
    # field of view 98 x 71 mm at its 164 mm clearance distance (measurement range 110 mm,
    # to 274 mm), mounted beside component A with its axes parallel to the end-effector's.
    CameraPreset("yan_gocator", "hand", "hand", pos=(0.06, 0.0, 0.0), lookat=(0.06, 0.0, -0.164),
                 up=(1.0, 0.0, 0.0), hfov_deg=math.degrees(2 * math.atan(0.049 / 0.164)),
                 vfov_deg=math.degrees(2 * math.atan(0.0355 / 0.164)), native_width=1925, native_height=1251,
                 min_range_m=0.164, max_range_m=0.274, depth_sigma_m=0.0002, depth_dropout=0.01,
                 doc="Yan et al.'s Gocator 3210 structured-light sensor, 98 x 71 mm at 164 mm"),
    # The fixed scene camera in front of the table (square pixels, 40 deg).
    CameraPreset("front", "front", "world", pos=(0.45, 0.0, 0.30), lookat=(0.0, 0.0, 0.02),
                 up=(0.0, 0.0, 1.0), hfov_deg=40.0, vfov_deg=40.0, native_width=640, native_height=640,
                 doc="fixed world camera in front of the table, 40 x 40 deg"),
    # Insert-One's second fixed camera (its dual-camera tracking setup): 90 deg round from
    # "front", on the table's -y side, seeing the table start area and the receptacle.
    CameraPreset("side", "side", "world", pos=(0.10, -0.50, 0.30), lookat=(0.05, -0.05, 0.02),
                 up=(0.0, 0.0, 1.0), hfov_deg=40.0, vfov_deg=40.0, native_width=640, native_height=640,
                 doc="second fixed world camera on the table's side, 40 x 40 deg"),
)}


def get_preset(name: str) -> CameraPreset:
    """The preset called ``name``; an unknown name raises ``KeyError`` listing the valid ones."""
    if name not in PRESETS:
        raise KeyError(f"unknown camera preset {name!r}; valid presets: {', '.join(sorted(PRESETS))}")
    return PRESETS[name]
