"""Position-based visual servoing (Yan et al.'s comparison, eq. 9, ka = kb = 0.6).

The same pipeline as :mod:`percept.control.hybrid_vs` (U-Net mask, ring features, desired
image, insertion by D1, D2, d) with every error from Cartesian space: the 3-D centre point
read directly from the depth image, the depth, the plane tilts and the rotation about z from
the grooves' 3-D points (:func:`percept.control.hybrid_vs_law.pbvs_error`). The registered
name fixes ``law = "pbvs"``.
"""
from __future__ import annotations

import dataclasses

from percept.control.base import TaskKnowledge, register_controller
from percept.control.hybrid_vs import HybridVSBase, HybridVSConfig


@register_controller("pbvs")
class PBVSController(HybridVSBase):
    """Eq. 9 on the U-Net mask, then the D1 / D2 / d insertion."""

    def __init__(self, knowledge: TaskKnowledge, cfg: HybridVSConfig):
        super().__init__(knowledge, dataclasses.replace(cfg, law="pbvs"))
