"""Part library: parametric insertion object + receptacle pairs.

``make_part(name, **dims)`` builds a :class:`PartPair`; ``part_names()`` lists
the registered names. Unknown names raise ``KeyError`` listing the valid ones;
unknown or invalid dimensions raise :class:`PartError` naming the key.

Registered pairs (seed in brackets):

* ``round_peg_round_hole``, ``square_peg_square_hole``, ``round_peg_square_hole``
  (DLR particle filter): 79 mm pegs, 60 mm deep holes.
* ``dsub_a1``, ``dsub_a2``, ``dsub_a3`` (EA-CTFVS): DE-9 / DA-15 / DB-25 male plugs
  into female D pockets, 0.3 mm per side.
* ``ring_connector`` (Yan hybrid visual servoing): keyed component A into the
  43 mm grooved ring B; ``params["groove_angles"]``, B's face is "receptacle_feature".
* ``amp15``, ``nema_1_15``, ``spur_gear_shaft`` (Insert-One): AMP 15-pin plug into
  its header, NEMA 1-15P into 1-15R, module-2 30-tooth gear onto a 14.6 mm shaft.
* ``user_mesh``: a part from STL/OBJ files (:mod:`percept.sim.parts.user`).

How to add a part
-----------------
1. Write a builder ``def my_part(dim_a: float = ..., ...) -> PartPair`` in its own
   module (one seed or family per file, < 400 lines). Every dimension is a keyword
   with the seed's value as default (SI units); validate them with
   :func:`~percept.sim.parts.base.require_positive` and raise :class:`PartError`
   naming the dimension for impossible combinations.
2. Frames: H at the centre of the receptacle's opening on its top face, O at the
   centre of the object's leading face, +z up; mated poses differ by a pure
   translation, so ``T_HO_seated = translation(0, 0, -insertion_depth)``.
3. Collision: convex primitives only. A hole is a ring of box staves on its outline
   (:func:`~percept.sim.parts.shapes.polygon_wall_staves` for convex outlines,
   :func:`~percept.sim.parts.shapes.outline_wall_staves` for grooved/non-convex
   ones, ``round_hole_staves`` with 16+ staves for round ones); the peg carries a
   45-degree chamfer as one convex mesh at its tip
   (:func:`~percept.sim.parts.shapes.chamfered_prism_mesh` or ``frustum_mesh``).
   Prefer a flat stop (a flange or shoulder, box against box) to the tip on the
   floor: contact points share the load and penetration stays < 0.1 mm. Keep part
   friction at 0.3 and contact margins at 0.
4. Visuals: trimesh meshes that look like the part (never collide); label each with
   a :data:`CLASS_IDS` key ("object", "receptacle", "*_feature" for sub-regions).
   ``visuals[0]`` of the object sets its inertia, so make it a closed volume.
5. Grasp: :func:`~percept.sim.parts.common.top_grasp` checks the opening (< 0.11 m)
   and that the 24 mm tall pads stay above the receptacle when seated.
6. Keypoints: :func:`~percept.sim.parts.common.hole_keypoints` gives "hole_centre",
   "hole_axis", "corner0".."corner3" and "kp0".."kp3"; add "tip_centre" to
   ``keypoints_O``. Set ``clearance``, ``symmetry`` (n-fold, 0 = round) and the
   success tolerances.
7. Register it in :data:`PARTS` (``PARTS.add(name, builder)`` below, or
   :func:`register_part` from outside the package). The tests
   in ``tests/sim/test_parts.py`` then build, step and press every registered part:
   it must seat from the aligned pose with < 0.1 mm penetration and must not seat
   from a lateral offset beyond its chamfer.
"""
from __future__ import annotations

import inspect
from typing import Callable

from percept.sim.parts.base import CLASS_IDS, Grasp, Mating, PartBody, PartError, PartPair, Primitive, VisualMesh
from percept.sim.parts import connectors, dlr, dsub, gear, ring, user
from percept.util.registry import Registry

#: Part name -> builder (a function of keyword dimensions returning a PartPair). An unknown
#: name raises ``KeyError`` listing the valid ones (the one registry style of percept.util).
PARTS: Registry[Callable[..., PartPair]] = Registry("part")
for _name, _builder in {
    "round_peg_round_hole": dlr.round_peg_round_hole,
    "square_peg_square_hole": dlr.square_peg_square_hole,
    "round_peg_square_hole": dlr.round_peg_square_hole,
    "dsub_a1": dsub.dsub_a1,
    "dsub_a2": dsub.dsub_a2,
    "dsub_a3": dsub.dsub_a3,
    "ring_connector": ring.ring_connector,
    "amp15": connectors.amp15,
    "nema_1_15": connectors.nema_1_15,
    "spur_gear_shaft": gear.spur_gear_shaft,
    "user_mesh": user.user_mesh,
}.items():
    PARTS.add(_name, _builder)
del _name, _builder


def register_part(name: str, builder: Callable[..., PartPair]) -> None:
    """Add a part builder under ``name``. Registering the same builder again is allowed (a
    re-imported plug-in); a different builder under a taken name raises ``ValueError``."""
    PARTS.add(name, builder)


def part_names() -> list[str]:
    """Registered part names, sorted."""
    return PARTS.names()


def make_part(name: str, **dims) -> PartPair:
    """Build part pair ``name`` with optional dimension overrides (metres, kg)."""
    builder = PARTS.get(name)
    valid = inspect.signature(builder).parameters
    for key in dims:
        if key not in valid:
            raise PartError(f"part {name!r} has no dimension {key!r}; valid: {', '.join(valid)}")
    return builder(**dims)


__all__ = ["CLASS_IDS", "Grasp", "Mating", "PartBody", "PartError", "PartPair", "Primitive", "VisualMesh",
           "PARTS", "make_part", "part_names", "register_part"]
