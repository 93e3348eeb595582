"""The gripper's geometry in the end-effector frame E, without MuJoCo.

:mod:`percept.sim.robot` builds the hand from these numbers; perception uses them to know
which pixels the robot's own hand covers (:mod:`percept.perception.hand_mask`), the way a
real robot's self-filter uses its CAD model and joint readings. E: origin at the tool-centre
point between the pads, +z from the fingertips towards the wrist, fingers close along y.
Metres.
"""
from __future__ import annotations

import numpy as np

FINGER_PAD_HALF = (0.010, 0.004, 0.012)  # x, y (thickness), z half extents of a pad
FINGER_LINK_HALF_Z = 0.012  # the link above each pad: same x, y as the pad
FINGER_LINK_Z = 0.024  # link centre height above the TCP
FINGER_REACH = 0.055  # max opening of each finger from the centre
PALM_HALF = (0.02, FINGER_REACH + 0.012, 0.012)
PALM_Z = 0.048
FLANGE_RADIUS, FLANGE_HALF_Z, FLANGE_Z = 0.03, 0.01, 0.07


def hand_boxes(width: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(centre (3,), half extents (3,)) in E of every solid of the hand with the fingers
    ``width`` apart (m, the measured opening): two pads, two links, the palm and the flange
    (as its bounding box)."""
    hx, hy, hz = FINGER_PAD_HALF
    q = 0.5 * float(np.clip(width, 0.0, 2 * FINGER_REACH))
    out = []
    for sign in (1.0, -1.0):
        out.append((np.array([0.0, sign * (q + hy), 0.0]), np.array([hx, hy, hz])))
        out.append((np.array([0.0, sign * (q + hy), FINGER_LINK_Z]), np.array([hx, hy, FINGER_LINK_HALF_Z])))
    out.append((np.array([0.0, 0.0, PALM_Z]), np.array(PALM_HALF)))
    out.append((np.array([0.0, 0.0, FLANGE_Z]), np.array([FLANGE_RADIUS, FLANGE_RADIUS, FLANGE_HALF_Z])))
    return out
