"""The one success criterion: is the object seated in its receptacle, where rigid parts could be?

Seated means, all at once (SI units):

* fully mated along the hole axis: O's origin within :data:`SEAT_DEPTH_TOL` (0.2 mm) of
  its seated depth (the stop) and not deeper than the honesty limit below it;
* tilted no more than the part's rigid :attr:`~percept.sim.parts.PartPair.tilt_limit`;
* in-plane (dx, dy, yaw) where the rigid outlines of peg and hole overlap by at most
  :data:`FIT_TOL` (:func:`percept.sim.parts.mating.overlap_depth`), so no seated pose
  needs the soft contacts' interpenetration. Symmetry needs no special case: a square
  peg turned 90 degrees fits its outline. A part that is the same solid turned over (a
  plain spur gear, ``PartPair.flip``) is judged the way up it lies (:func:`upright`).
"""
from __future__ import annotations

import numpy as np

from percept.geometry.se3 import inv_pose
from percept.geometry.so3 import rot_z, rotation_angle
from percept.sim.parts import PartPair
from percept.sim.parts.base import SEAT_DEPTH_TOL
from percept.sim.parts.mating import overlap_depth

#: Contacts are rated rigid to this much penetration (m) under a 40 N press (tests/sim).
RATED_PENETRATION = 0.05e-3
#: Rigid outlines may overlap by this much (m) in a seated pose: about the contacts'
#: penetration at 40 N (<= 0.02 mm measured), far below every clearance (>= 0.1 mm).
FIT_TOL = 0.02e-3

__all__ = ["FIT_TOL", "RATED_PENETRATION", "SEAT_DEPTH_TOL", "final_errors", "in_plane_error", "is_seated",
           "penetration_limit", "rotation_error", "seat_errors", "upright"]


def penetration_limit(part: PartPair) -> float:
    """Honesty limit (m): an episode whose object-receptacle penetration ever exceeds this
    fails as a physics violation. Twice the rated rigidity (0.1 mm), and never more than half
    the clearance: past that a rigid part could not be where the soft contact let it go."""
    return min(2 * RATED_PENETRATION, 0.5 * part.clearance)


def upright(part: PartPair, T_HO: np.ndarray) -> np.ndarray:
    """``T_HO``, or for a part the same either way up (``part.flip``) the equivalent pose
    ``T_HO @ flip`` when that one stands closer to the seated orientation: every error below
    is taken against the way up the object actually lies."""
    T_HO = np.asarray(T_HO, float)
    if part.flip is None:
        return T_HO
    T_alt = T_HO @ np.asarray(part.flip, float)
    R_seat = np.asarray(part.T_HO_seated, float)[:3, :3]
    # (R_seat^T R)[2, 2]: cosine of the tilt against the seated axis
    return T_alt if (R_seat.T @ T_alt[:3, :3])[2, 2] > (R_seat.T @ T_HO[:3, :3])[2, 2] else T_HO


def _seat_offset(part: PartPair, T_HO: np.ndarray) -> np.ndarray:
    """(4, 4) the object's pose in the seated-object frame, the way up it lies (:func:`upright`)."""
    return inv_pose(part.T_HO_seated) @ upright(part, T_HO)


def in_plane_error(part: PartPair, T_HO: np.ndarray) -> tuple[float, float, float]:
    """(dx m, dy m, yaw rad, not reduced by symmetry) of the object against its seated pose."""
    T_err = _seat_offset(part, T_HO)
    R = T_err[:3, :3]
    return float(T_err[0, 3]), float(T_err[1, 3]), float(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1]))


def seat_errors(part: PartPair, T_HO: np.ndarray) -> tuple[float, float, float, float]:
    """(depth_remaining m, lateral m, tilt rad, yaw rad) of ``T_HO`` against the seated pose;
    yaw modulo the part's symmetry (0 for round pairs)."""
    T_err = _seat_offset(part, T_HO)
    depth_remaining = float(T_err[2, 3])
    lateral = float(np.hypot(T_err[0, 3], T_err[1, 3]))
    R = T_err[:3, :3]
    tilt = float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    yaw = float(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1]))
    if part.symmetry == 0:
        yaw = 0.0
    elif part.symmetry > 1:
        period = 2 * np.pi / part.symmetry
        yaw = float((yaw + period / 2) % period - period / 2)
    return depth_remaining, lateral, tilt, yaw


def rotation_error(part: PartPair, T_HO: np.ndarray) -> float:
    """Geodesic rotation error (rad, in [0, pi]) of ``T_HO`` against the seated pose, modulo
    the part's symmetry about H's z: the smallest angle over the ``symmetry`` equivalent
    seated orientations (n-fold: turns of 2 pi k / n about z). Round parts (symmetry 0)
    count only the tilt; polarised parts (symmetry 1) the full rotation."""
    T_err = _seat_offset(part, T_HO)
    R = T_err[:3, :3]
    n = int(part.symmetry)
    if n < 0:
        raise ValueError(f"part {part.name!r}: symmetry must be >= 0, got {part.symmetry}")
    if n == 0:
        return float(np.arccos(np.clip(R[2, 2], -1.0, 1.0)))
    return min(rotation_angle(R @ rot_z(2 * np.pi * k / n)) for k in range(n))


def final_errors(part: PartPair, T_HO: np.ndarray) -> dict[str, float]:
    """Errors of the object pose ``T_HO`` (frame H) against the seated pose, modulo the
    part's symmetry, in mm and degrees: pos_err_mm (object origin distance), rot_err_deg
    (:func:`rotation_error`), lateral_err_mm, depth_remaining_mm, tilt_err_deg, yaw_err_deg
    (:func:`seat_errors`) and insertion_depth_mm (how far the object is in)."""
    depth, lateral, tilt, yaw = seat_errors(part, T_HO)
    T_err = _seat_offset(part, T_HO)
    return {
        "pos_err_mm": 1e3 * float(np.linalg.norm(T_err[:3, 3])),
        "rot_err_deg": float(np.rad2deg(rotation_error(part, T_HO))),
        "lateral_err_mm": 1e3 * lateral, "depth_remaining_mm": 1e3 * depth,
        "tilt_err_deg": float(np.rad2deg(tilt)), "yaw_err_deg": float(np.rad2deg(yaw)),
        "insertion_depth_mm": 1e3 * (part.insertion_depth - depth),
    }


def is_seated(part: PartPair, T_HO: np.ndarray) -> bool:
    """The one success criterion (see the module docstring)."""
    depth, _, tilt, _ = seat_errors(part, T_HO)
    if not -2 * RATED_PENETRATION <= depth <= SEAT_DEPTH_TOL or tilt > part.tilt_limit:
        return False
    if part.mating is None:
        raise ValueError(f"part {part.name!r} has no mating outlines; success cannot be judged")
    return overlap_depth(part.mating, *in_plane_error(part, T_HO)) <= FIT_TOL
