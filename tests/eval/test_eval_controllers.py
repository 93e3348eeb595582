"""Controllers: registry, ground-truth isolation, and the oracle on every part pair."""
import dataclasses

import numpy as np
import pytest

from percept.sim.testing import CORE_PARTS

import percept.eval.testing  # noqa: F401  (registers faulty / spy)
from percept.control import TaskKnowledge, controller_class, controller_names, make_controller, register_controller
from percept.eval.catalog import Catalog
from percept.eval.runner import EpisodeJob, run_episode
from percept.eval.testing import SpyController
from percept.sim.env import Info, InsertionEnv, Observation
from percept.sim.parts import make_part, part_names


def test_registry_lists_valid_names():
    assert {"oracle", "direct"} <= set(controller_names())
    with pytest.raises(KeyError, match="valid controller names: .*direct.*oracle"):
        controller_class("oracel")


def test_only_oracle_named_controllers_may_read_ground_truth():
    @dataclasses.dataclass
    class C:
        pass

    class Cheat:
        requires_oracle = True
        Config = C

    with pytest.raises(ValueError, match="must start with 'oracle'"):
        register_controller("cheat")(Cheat)
    k = TaskKnowledge(make_part("round_peg_round_hole"), 20.0)
    with pytest.raises(ValueError, match="requires oracle_info"):
        make_controller("oracle", k, {})
    d = make_controller("direct", k, {}, oracle_info=lambda: None)  # silently not handed over
    assert not any(callable(v) and getattr(v, "__name__", "") == "<lambda>" for v in vars(d).values())


def _contains_ground_truth(obj, depth=0) -> bool:
    import mujoco

    if isinstance(obj, (Info, InsertionEnv, mujoco.MjData, mujoco.MjModel)):
        return True
    if depth > 4 or isinstance(obj, (np.ndarray, str, float, int, bool, type(None))):
        return False
    if dataclasses.is_dataclass(obj):
        return any(_contains_ground_truth(getattr(obj, f.name), depth + 1) for f in dataclasses.fields(obj))
    if isinstance(obj, dict):
        return any(_contains_ground_truth(v, depth + 1) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return any(_contains_ground_truth(v, depth + 1) for v in obj)
    return callable(obj)  # a function could hand out ground truth


def test_non_oracle_controllers_only_receive_observations(monkeypatch):
    """Wrap every non-oracle controller's act/reset and the spy's constructor, run episodes,
    and check what they were given."""
    got = []
    for name in controller_names():
        cls = controller_class(name)
        if cls.requires_oracle:
            continue
        for meth in ("reset", "act"):
            orig = getattr(cls, meth)

            def wrapped(self, *a, _orig=orig, _m=meth, **kw):
                got.append((type(self).name, _m, a, kw))
                return _orig(self, *a, **kw)

            monkeypatch.setattr(cls, meth, wrapped)
    cat = Catalog()
    SpyController.seen.clear()
    for ctrl in ("direct", "spy", "faulty"):
        params = {"raise_at": 0} if ctrl == "faulty" else {}
        spec = cat.controller(ctrl, {"controller": ctrl, "module": "percept.eval.testing", "params": params})
        rec = run_episode(EpisodeJob(cat.task("default"), spec, cat.perturb("calib_noise_small+distractors"), 0, 3, "fp"))
        assert rec["failure"] is None or not rec["failure"].startswith("controller raised"), rec["failure"]
    assert {g[0] for g in got} == {"direct", "spy", "faulty"}
    for name, meth, args, kwargs in got:
        assert not kwargs, (name, meth, kwargs)
        assert len(args) == 1 and type(args[0]) is Observation, (name, meth, args)
        assert not _contains_ground_truth(args[0]), (name, meth)
    init = [types for m, types in SpyController.seen if m == "__init__"]
    assert init and all(t[0] is TaskKnowledge and len(t) == 2 for t in init)
    assert all(t == (Observation,) for m, t in SpyController.seen if m != "__init__")


@pytest.mark.parametrize("part", [n if n in CORE_PARTS else pytest.param(n, marks=pytest.mark.slow) for n in part_names()])
def test_oracle_seats_every_part_pair(part):
    cat = Catalog()
    rec = run_episode(EpisodeJob(cat.task(part), cat.controller("oracle"), cat.perturb("none"), 0, 7, "fp"))
    assert rec["success"], (part, rec["failure"], rec.get("pos_err_mm"), rec.get("rot_err_deg"))
    assert rec["pos_err_mm"] < 1.0 and rec["rot_err_deg"] < 1.0
    assert rec["trace"]["alignment_error_mm"]


@pytest.mark.parametrize("ctrl", ["oracle", "direct"])
def test_scripted_controllers_finish_against_the_stop(ctrl):
    """Past the believed seated depth the script presses on (compliantly) until the stop is
    felt: the part ends on it (the old script stopped 0.3-0.5 mm short), under a press force
    far below what would crush it."""
    cat = Catalog()
    rec = run_episode(EpisodeJob(cat.task("default"), cat.controller(ctrl), cat.perturb("none"), 0, 7, "fp"))
    phases = [p for _, p in rec["phases"]]
    assert phases[-3:] == ["press", "hold", "done"], phases
    assert abs(rec["depth_remaining_mm"]) < 0.2, rec["depth_remaining_mm"]
    assert rec["peak_contact_force_N"] < 30.0
