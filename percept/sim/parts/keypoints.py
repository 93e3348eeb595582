"""Keypoints and ring geometry of a part, in the receptacle frame H (metres).

Shared by the dataset labels (:mod:`percept.data.labels`), the evaluation and the
controllers: a controller that needs the receptacle's corners or the ring's groove angles
reads them from the part's CAD through these functions, never from the data stage.
Nothing here imports mujoco or trimesh (the part's meshes are read as arrays).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from percept.sim.parts.base import PartPair

#: Names of the receptacle's top-face corners and of the four keypoints, in ``keypoints_H``.
CORNER_NAMES = ("corner0", "corner1", "corner2", "corner3")
KEYPOINT_NAMES = ("kp0", "kp1", "kp2", "kp3")

__all__ = ["CORNER_NAMES", "KEYPOINT_NAMES", "part_keypoints", "ring_geometry"]


def part_keypoints(part: PartPair) -> tuple[np.ndarray, np.ndarray, bool]:
    """(corners (4, 3), keypoints kp0..kp3 (4, 3), derived) in frame H, metres.

    Parts declare kp0 (hole centre), kp1 (+x), kp2 (+y), kp3 (-x). For a part that does
    not, they are derived from its declared points: kp0 = hole_centre and kp1, kp2, kp3 =
    midpoints of the top-face edges on +x (corner1-corner2), +y (corner2-corner3) and -x
    (corner3-corner0); ``derived`` is then True.
    """
    kp = part.keypoints_H
    missing = [n for n in CORNER_NAMES if n not in kp]
    if missing:
        raise ValueError(f"part {part.name!r} declares no keypoint(s) {', '.join(missing)} in keypoints_H")
    corners = np.stack([np.asarray(kp[n], float) for n in CORNER_NAMES])
    if all(n in kp for n in KEYPOINT_NAMES):
        return corners, np.stack([np.asarray(kp[n], float) for n in KEYPOINT_NAMES]), False
    if "hole_centre" not in kp:
        raise ValueError(f"part {part.name!r} declares neither kp0..kp3 nor 'hole_centre' in keypoints_H")
    c = corners
    kps = np.stack([np.asarray(kp["hole_centre"], float), (c[1] + c[2]) / 2, (c[2] + c[3]) / 2, (c[3] + c[0]) / 2])
    return corners, kps, True


def ring_geometry(part: PartPair) -> dict:
    """Geometry of the ring face (frame H) from the part's params and its "receptacle_feature" meshes.

    Returns r_in / r_out (``params["ring_inner_radius"/"ring_outer_radius"]``, else the
    extreme radii of the feature meshes' vertices), z (face height: the feature meshes'
    top), r_groove (radius at which groove centres are sampled: ``params["groove_radius"]``
    if given, else r_in + groove_depth / 2, the middle of the slots, when the part gives
    ``groove_depth``; else mid-way between r_in and r_out) and the groove angles (rad about
    H's +z from +x, ``params["groove_angles"]``; empty if none).
    """
    feats = [v.mesh for v in part.receptacle.visuals if v.label == "receptacle_feature"]
    if not feats:
        raise ValueError(f"part {part.name!r} has no 'receptacle_feature' visual (ring face); "
                         "ring_seg needs a ring part such as 'ring_connector'")
    V = np.concatenate([np.asarray(m.vertices) for m in feats])
    r = np.hypot(V[:, 0], V[:, 1])
    p = part.params
    r_in = float(p.get("ring_inner_radius", r.min()))
    r_out = float(p.get("ring_outer_radius", r.max()))
    z = float(V[:, 2].max())
    if "groove_radius" in p:
        r_groove = float(p["groove_radius"])
    elif "groove_depth" in p:
        r_groove = r_in + 0.5 * float(p["groove_depth"])
    else:
        r_groove = 0.5 * (r_in + r_out)
    angles = np.asarray(p.get("groove_angles", []), float).reshape(-1)
    return {"r_in": r_in, "r_out": r_out, "z": z, "r_groove": r_groove, "groove_angles": angles}
