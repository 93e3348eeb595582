"""Strict construction of the world's dataclasses from plain dicts (e.g. Hydra configs).

Unknown keys are errors that name the key and the valid ones, never silently
dropped; nested dataclasses (scene, impedance, cameras, depth noise, receptacle
motion, appearance) are built recursively by :func:`percept.strict.from_dict`.

>>> cfg = env_config_from_dict({"scene": {"part": "square_peg_square_hole"}, "control_hz": 10})
>>> cfg.scene.part, cfg.control_hz
('square_peg_square_hole', 10)

Cameras are named presets (``percept.sim.cameras``), rendered at a chosen scale:

>>> cam = scene_config_from_dict({"cameras": [{"preset": "d435_wrist", "scale": 0.2}]}).cameras[0]
>>> cam.name, cam.width, cam.height, round(cam.intrinsics().fx, 2), round(cam.intrinsics().fy, 2)
('hand', 128, 96, 67.44, 86.59)
"""
from __future__ import annotations

from typing import Any, Mapping

from percept.sim.env import EnvConfig
from percept.sim.scene import SceneConfig
from percept.strict import ConfigError, from_dict, to_plain

__all__ = ["ConfigError", "env_config_from_dict", "from_dict", "scene_config_from_dict", "to_plain"]


def scene_config_from_dict(values: Mapping[str, Any] | None) -> SceneConfig:
    return from_dict(SceneConfig, values, "scene")


def env_config_from_dict(values: Mapping[str, Any] | None) -> EnvConfig:
    return from_dict(EnvConfig, values, "env")
