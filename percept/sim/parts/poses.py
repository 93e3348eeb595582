"""Task poses derived from a part's CAD (frame H, metres), for datasets and controllers.

The bottleneck pose (EA-CTFVS's fine stage) is the seated end-effector pose lifted
``height`` along H's z and turned ``yaw_deg`` about E's z::

    T_HE* = Trans(0, 0, height) @ T_HO_seated @ T_OG @ RotZ(yaw_deg)

From there, moving ``height`` straight down along H's z completes the insertion (the
grasp T_OG is the nominal one from CAD).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_z

if TYPE_CHECKING:
    from percept.sim.parts.base import PartPair

__all__ = ["bottleneck_pose"]


def bottleneck_pose(part: PartPair, height: float, yaw_deg: float) -> np.ndarray:
    """T_HE* (4, 4): the end-effector at the bottleneck, in the receptacle frame H.

    height: lift above the seated pose along H's z (m). yaw_deg: rotation of the
    end-effector about its own z axis (degrees)."""
    lift = make_pose(t=[0.0, 0.0, float(height)])
    return lift @ part.T_HO_seated @ part.grasp.T_OG @ make_pose(rot_z(np.deg2rad(float(yaw_deg))))
