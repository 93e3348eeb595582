"""TaskKnowledge holds deep, read-only copies: nothing a controller does to them reaches the env."""
import dataclasses

import numpy as np
import pytest

from percept.control import TaskKnowledge
from percept.control.base import frozen_copy
from percept.sim.parts import make_part
from percept.sim.robot import ImpedanceParams


def arrays(obj, path="part", seen=None):
    """(path, array) of every numpy array reachable through dataclasses, containers and meshes."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        yield path, obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            yield from arrays(v, f"{path}[{k!r}]", seen)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            yield from arrays(v, f"{path}[{i}]", seen)
    elif dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from arrays(getattr(obj, f.name), f"{path}.{f.name}", seen)
    elif hasattr(obj, "vertices") and hasattr(obj, "faces"):  # trimesh
        yield f"{path}.vertices", obj.vertices
        yield f"{path}.faces", obj.faces


@pytest.mark.parametrize("name", ["round_peg_round_hole", "ring_connector", "dsub_a1"])
def test_part_is_a_deep_read_only_copy(name):
    part = make_part(name)
    k = TaskKnowledge(part, 20.0)
    assert k.part is not part and k.part.grasp is not part.grasp
    got = dict(arrays(k.part))
    # Seated pose, grasp, keypoints, collision / visual meshes at least; params where the part has arrays.
    for must in ("part.T_HO_seated", "part.grasp.T_OG", "part.keypoints_H['hole_centre']",
                 "part.keypoints_O['tip_centre']", "part.obj.visuals[0].mesh.vertices",
                 "part.obj.collision[0].mesh.vertices"):
        assert must in got, must
    if name == "ring_connector":
        assert "part.params['groove_angles']" in got
    writable = [p for p, a in got.items() if a.flags.writeable]
    assert not writable, writable
    # The original stays writeable and untouched; no array is shared with it.
    orig = dict(arrays(part))
    assert orig and all(a.flags.writeable for a in orig.values())
    assert not any(np.shares_memory(a, orig[p]) for p, a in got.items() if p in orig and a.size)
    before = part.T_HO_seated.copy()
    with pytest.raises(ValueError):
        k.part.T_HO_seated[2, 3] += 0.004
    with pytest.raises(ValueError):
        k.part.keypoints_H["hole_centre"][0] = 1.0
    with pytest.raises(ValueError):
        k.part.obj.visuals[0].mesh.vertices[0, 0] += 1.0
    np.testing.assert_array_equal(part.T_HO_seated, before)
    # Attribute assignment on the copy is allowed but stays on the copy.
    k.part.clearance = 1.0
    k.part.keypoints_H["hole_centre"] = np.ones(3)
    assert part.clearance != 1.0 and not np.array_equal(part.keypoints_H["hole_centre"], np.ones(3))
    # Read-only copies still work for what a controller does with CAD.
    assert k.part.object_height == pytest.approx(part.object_height)
    m = k.part.obj.visuals[0].mesh.copy()
    m.vertices[0, 0] += 1.0  # a copy of a frozen mesh is the controller's own


def test_mating_outlines_are_frozen_too():
    from percept.sim.parts.base import Mating

    sq = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float) * 0.01
    part = dataclasses.replace(make_part("square_peg_square_hole"), mating=Mating(peg=[0.99 * sq], hole=[sq]))
    k = TaskKnowledge(part, 20.0)
    assert not k.part.mating.peg[0].flags.writeable and not k.part.mating.hole[0].flags.writeable
    with pytest.raises(ValueError):
        k.part.mating.hole[0][0, 0] = 0.5
    assert part.mating.hole[0].flags.writeable


def test_impedance_is_a_separate_copy():
    imp = ImpedanceParams(overlay_force_amp=(3.0, 3.0, 0.0), overlay_force_freq=(1.5, 2.0, 0.0))
    k = TaskKnowledge(make_part("round_peg_round_hole"), 20.0, imp)
    assert k.impedance is not imp and k.impedance == imp
    k.impedance.overlay_force_amp = (0.0, 0.0, 0.0)
    k.impedance.K_t = (1.0, 1.0, 1.0)
    assert imp.overlay_force_amp == (3.0, 3.0, 0.0) and imp.K_t == (500.0, 500.0, 500.0)


def test_frozen_copy_of_a_frozen_copy_is_writeable_again():
    # Controllers may take their own working copy (deepcopy): that one is theirs to edit.
    import copy

    k = TaskKnowledge(make_part("round_peg_round_hole"), 20.0)
    mine = copy.deepcopy(k.part)
    mine.T_HO_seated[2, 3] += 0.001
    assert not frozen_copy(mine).T_HO_seated.flags.writeable
