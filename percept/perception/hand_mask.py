"""Which pixels of a fixed camera the robot's own hand covers (a self-filter).

From the measured end-effector pose T_BE and finger opening, the hand's solids
(:func:`percept.sim.hand.hand_boxes`, its CAD) are projected through the camera's
intrinsics and believed T_BC; every pixel inside a projected solid, grown by
``margin_px``, is the hand's. The tracker treats those pixels as hidden: it neither
matches depth there nor reads colour there, so closing fingers and the palm cannot drag
the estimate of the part they hold (the seed tracks the hand with its CAD model too).
"""
from __future__ import annotations

import cv2
import numpy as np

from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import inv_pose
from percept.sim.hand import hand_boxes

_CORNERS = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)


def hand_mask(K: Intrinsics, T_BC: np.ndarray, T_BE: np.ndarray, width: float, margin_px: int = 2) -> np.ndarray:
    """(H, W) bool: pixels the hand covers in the camera ``K`` at ``T_BC`` (world, believed)
    with the end-effector at ``T_BE`` (world, measured) and the fingers ``width`` apart (m)."""
    mask = np.zeros((K.height, K.width), np.uint8)
    T_CE = inv_pose(np.asarray(T_BC, float)) @ np.asarray(T_BE, float)
    for c, h in hand_boxes(width):
        P = (c + _CORNERS * h) @ T_CE[:3, :3].T + T_CE[:3, 3]
        if np.any(P[:, 2] <= 1e-3):  # a solid at or behind the camera: leave it out
            continue
        uv = np.stack([K.fx * P[:, 0] / P[:, 2] + K.cx, K.fy * P[:, 1] / P[:, 2] + K.cy], axis=1)
        hull = cv2.convexHull(np.floor(uv).astype(np.int32))
        cv2.fillConvexPoly(mask, hull, 1)
    if margin_px > 0:
        mask = cv2.dilate(mask, np.ones((2 * margin_px + 1, 2 * margin_px + 1), np.uint8))
    return mask.astype(bool)
