"""What every dataset kind shares: the config fields, the per-part worlds, common arrays/meta.

A kind (``ring_seg``, ``obb_keypoints``, ``pose_pairs``) is a config dataclass deriving from
:class:`KindConfig` plus a generator deriving from :class:`PartsGenerator` that implements
``arrays()`` (the per-sample schema) and ``sample(rng, index)`` (one labelled sample).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from percept.data.labels import DEPTH_SCALE, part_keypoints
from percept.data.world import PartWorld
from percept.sim.cameras import DepthNoise
from percept.sim.parts import CLASS_IDS
from percept.sim.randomize import Appearance
from percept.sim.scene import CameraSpec
from percept.strict import to_plain

POSE = ("float64", (4, 4))


@dataclass
class KindConfig:
    """Fields every dataset kind has.

    name: a label (the default output folder is ``datasets/<name>``); not part of the
      content, so renaming does not change the data. parts: part-library names; sample i
      shows ``parts[i % len(parts)]`` (its class id is that index).
    camera: the eye-in-hand camera, normally a preset: ``{"preset": "d435_wrist", "scale": 0.25}``
      (:mod:`percept.sim.cameras`; the same cameras evaluation scenes use).
    appearance: per-sample randomisation (:class:`percept.sim.randomize.Appearance`).
    backgrounds: table materials in the scene's bank (drawn once from the dataset seed).
    depth_noise: the depth-sensor model applied to the stored depth (labels use the exact
      rendered depth); None: the camera preset's model (D435-like: no return below 12 cm,
      2 % dropout, 1 mm sigma).
    shadowsize: shadow-map size of the key light (0 = no shadows).
    held_object: the insertion object sits in the gripper (it may enter the view);
      otherwise it is parked out of sight. depth: store the depth image.
    distractors: (min, max) number of distractor objects on the table, inclusive.
    table_half: half extents of the table (m); larger than the insertion scenes' so that
      views from working height rarely see past its edge.
    """

    name: str = ""
    parts: list[str] = field(default_factory=lambda: ["square_peg_square_hole"])
    camera: CameraSpec = field(default_factory=lambda: CameraSpec(preset="d435_wrist", scale=0.2))
    appearance: Appearance = field(default_factory=lambda: Appearance(color_jitter=0.1))
    backgrounds: int = 24
    depth_noise: DepthNoise | None = None
    shadowsize: int = 256
    held_object: bool = True
    depth: bool = True
    distractors: tuple[int, int] = (0, 8)
    table_half: tuple[float, float] = (0.8, 0.6)

    def __post_init__(self) -> None:
        if not self.parts:
            raise ValueError("parts must name at least one part")
        from percept.sim.parts import part_names

        unknown = [p for p in self.parts if p not in part_names()]
        if unknown:
            raise ValueError(f"unknown part(s) {unknown}; valid parts: {', '.join(part_names())}")
        if self.camera.mount != "hand":
            raise ValueError(f"the dataset camera must be mounted on the hand (an eye-in-hand preset such as "
                             f"'d435_wrist' or 'yan_gocator'), got mount {self.camera.mount!r}")
        if self.backgrounds < 0 or self.shadowsize < 0:
            raise ValueError(f"backgrounds and shadowsize must be >= 0, got {self.backgrounds}, {self.shadowsize}")
        lo, hi = self.distractors
        if not 0 <= lo <= hi <= 8:
            raise ValueError(f"distractors must be (min, max) with 0 <= min <= max <= 8, got {self.distractors}")


class PartsGenerator:
    """Builds one :class:`PartWorld` per part; subclasses add ``arrays`` and ``sample``."""

    kind = ""
    needs_seg = True

    def __init__(self, cfg: KindConfig, seed: int):
        self.cfg = cfg
        self.worlds = [PartWorld(p, cfg.camera, cfg.appearance, bank_seed=seed, held_object=cfg.held_object,
                                 table_half=tuple(cfg.table_half), backgrounds=cfg.backgrounds,
                                 shadowsize=cfg.shadowsize) for p in cfg.parts]
        self.K = self.worlds[0].K
        self.H, self.W = cfg.camera.height, cfg.camera.width
        self.depth_noise = cfg.depth_noise if cfg.depth_noise is not None else cfg.camera.depth_noise()

    def sensed_depth(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """What the depth sensor returns for the exact rendered ``depth`` (m): the noise model
        applied (a fixed number of draws from ``rng``)."""
        return self.depth_noise.apply(depth, rng)

    # --- per-sample helpers ----------------------------------------------------
    def world_for(self, index: int) -> tuple[int, PartWorld]:
        cid = index % len(self.worlds)
        return cid, self.worlds[cid]

    def n_distractors(self, rng: np.random.Generator) -> int:
        lo, hi = self.cfg.distractors
        return int(rng.integers(lo, hi + 1))

    def common_arrays(self) -> dict[str, tuple[str, tuple[int, ...]]]:
        out = {"rgb": ("uint8", (self.H, self.W, 3)), "class_id": ("int16", ()),
               "T_BC": POSE, "T_BE": POSE, "T_BH": POSE, "T_CH": POSE}
        if self.cfg.depth:
            out["depth"] = ("uint16", (self.H, self.W))
        return out

    # --- meta ------------------------------------------------------------------------
    def meta(self) -> dict:
        K = self.K
        classes = []
        for cid, w in enumerate(self.worlds):
            corners, kps, derived = part_keypoints(w.part)
            classes.append({
                "id": cid, "part": w.part.name,
                "keypoints_H": {k: np.asarray(v, float).tolist() for k, v in w.part.keypoints_H.items()},
                "corners_H": corners.tolist(), "kp_H": kps.tolist(), "kp_derived": derived,
                "footprint": list(w.part.footprint), "rest_z": w.scene.rest_z,
                "params": to_plain(w.part.params),
                "T_EC": w.T_EC.tolist(),
                "scene_xml": w.scene.to_xml(),
            })
        cam = self.cfg.camera
        return {
            "intrinsics": {"fx": K.fx, "fy": K.fy, "cx": K.cx, "cy": K.cy, "width": K.width, "height": K.height},
            "camera": {"name": cam.name, "preset": cam.preset, "scale": cam.scale, "mount": cam.mount,
                       "pos": list(cam.pos), "lookat": list(cam.lookat), "up": list(cam.up),
                       "fovx": cam.fovx, "fovy": cam.fovy, "T_EC": self.worlds[0].T_EC.tolist()},
            "depth_noise": to_plain(self.depth_noise),
            "depth_scale_m": DEPTH_SCALE,
            "seg_class_ids": dict(CLASS_IDS),
            "classes": classes,
            "mujoco_version": mujoco.__version__,
        }

    def close(self) -> None:
        for w in self.worlds:
            w.close()

