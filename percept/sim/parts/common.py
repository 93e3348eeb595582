"""Pieces shared by the connector, ring, gear and user-mesh part builders.

* :func:`hole_keypoints`: the keypoint set every receptacle publishes in frame H
  ("hole_centre", "hole_axis", "corner0".."corner3" and the EA-CTFVS
  keypoints "kp0".."kp3": kp0 = hole centre, kp1 / kp2 / kp3 on H's +x / +y / -x
  axis at the part's edge, all in H's xy plane so that Algorithm 1 of the
  EA-CTFVS seed recovers H's axes from kp0->kp1 and kp0->kp2).
* :func:`pocket_receptacle`: a block with a pocket of any simple outline
  (collision: outline staves + a floor box; visual: the block with the pocket cut).
* :func:`top_grasp`: a top-down grasp at a given height in frame O.
"""
from __future__ import annotations

import numpy as np
import trimesh

from percept.sim.parts.base import Grasp, PartBody, PartError, Primitive, VisualMesh, top_corners, translation
from percept.sim.parts.shapes import block_fill, boolean_difference, bounding_rect, extrude, outline_wall_staves

#: Finger pads (see percept.sim.robot): 24 mm tall, centred on the TCP.
PAD_HALF_HEIGHT = 0.012
#: The gripper opens to at most this width (m).
MAX_GRASP_WIDTH = 0.11
#: Fingertips stay at least this far above the receptacle's top face when seated (m).
FINGER_CLEARANCE = 0.003


def hole_keypoints(
    corner_half: tuple[float, float],
    kp_half: tuple[float, float] | None = None,
    corner_z: float = 0.0,
    **extra: np.ndarray,
) -> dict[str, np.ndarray]:
    """Keypoints in frame H (m): hole centre/axis, top-face corners and kp0..kp3."""
    kx, ky = kp_half if kp_half is not None else corner_half
    kps = {
        "hole_centre": np.zeros(3),
        "hole_axis": np.array([0.0, 0.0, 0.01]),
        **top_corners(corner_half[0], corner_half[1], corner_z),
        "kp0": np.zeros(3),
        "kp1": np.array([kx, 0.0, 0.0]),
        "kp2": np.array([0.0, ky, 0.0]),
        "kp3": np.array([-kx, 0.0, 0.0]),
    }
    kps.update({k: np.asarray(v, float) for k, v in extra.items()})
    return kps


def top_grasp(part: str, z: float, width: float, seated_depth: float, surface_z: float = 0.0,
              xy: tuple[float, float] = (0.0, 0.0)) -> Grasp:
    """Grasp with the TCP at height ``z`` (at ``xy`` in O's xy plane, default on O's
    axis); checks the opening and that the fingertips stay ``FINGER_CLEARANCE`` above
    the receptacle surface under the fingers (at height ``surface_z`` in H) when seated."""
    if not 0 < width < MAX_GRASP_WIDTH - 0.004:
        raise PartError(f"part {part!r}: grasp width {width:.4f} m exceeds the gripper opening")
    tip = z - PAD_HALF_HEIGHT - seated_depth - surface_z
    if tip < FINGER_CLEARANCE - 1e-9:
        raise PartError(f"part {part!r}: fingertips would be {tip * 1e3:.1f} mm above the receptacle "
                        f"when seated (need {FINGER_CLEARANCE * 1e3:.0f} mm); hold the part higher")
    return Grasp(T_OG=translation(xy[0], xy[1], z), width=width)


def pocket_receptacle(
    outline: np.ndarray,
    depth: float,
    block_half: tuple[float, float],
    height: float,
    wall: float,
    rgba: tuple[float, float, float, float],
    visual_opening=None,
    extra_visuals: list[VisualMesh] | None = None,
    extra_collision: list[Primitive] | None = None,
) -> PartBody:
    """A block (top face at z=0, ``height`` tall) with a pocket ``depth`` deep.

    outline: (N, 2) CCW pocket outline in H (collision staves lie on its edges).
    visual_opening: shapely polygon cut for the visual (defaults to ``outline``),
      e.g. with rounded corners.
    """
    if height <= depth:
        raise PartError(f"receptacle height {height} must exceed the pocket depth {depth}")
    hx, hy = block_half
    if np.any(np.abs(outline[:, 0]) >= hx) or np.any(np.abs(outline[:, 1]) >= hy):
        raise PartError("pocket outline does not fit inside the receptacle block")
    floor = height - depth
    staves = outline_wall_staves(outline, depth, wall)
    # Solid top and outer walls beside the pocket's bounding rectangle; the staves (at least
    # as thick as the gap between outline and rectangle) close the rest.
    solid = block_fill(block_half, [bounding_rect(outline)], 0.0, -depth)
    floor_box = Primitive("box", size=(hx, hy, floor / 2), pos=(0, 0, -depth - floor / 2))
    opening = visual_opening if visual_opening is not None else np.asarray(outline, float)
    cutter = extrude(opening, depth + 0.002, z0=-depth)
    block = trimesh.creation.box(extents=(2 * hx, 2 * hy, height))
    block.apply_translation([0, 0, -height / 2])
    visual = boolean_difference(block, [cutter])
    visuals = [VisualMesh("block", visual, rgba, "receptacle"), *(extra_visuals or [])]
    return PartBody(visuals, [*staves, *solid, floor_box, *(extra_collision or [])])
