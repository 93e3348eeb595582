"""Config groups: names resolve, unknown names list the valid ones, unknown keys fail."""
import pytest

from percept.eval.catalog import CONFIG_ROOT, GROUPS, Catalog
from percept.strict import ConfigError
from percept.sim.parts import part_names


@pytest.fixture(scope="module")
def cat():
    return Catalog()


def test_group_files_load_and_suites_are_named_after_their_file(cat):
    for group in ("task", "controller", "perturb"):
        for name in cat.files(group):
            cat.raw(group, name)  # unknown keys would raise
    for name in cat.files("suite"):
        assert cat.raw("suite", name).get("name") == name


def test_task_files_only_where_they_add_something(cat, tmp_path):
    """A task file named after a part pair must change the env or the limits the catalog builds
    for that pair anyway (an alias such as ``default`` adds its name)."""
    from percept.sim.config import env_config_from_dict
    from percept.strict import to_plain

    bare = Catalog(tmp_path)  # no files: every task is built from its part
    for name, path in cat.files("task").items():
        if name not in part_names():
            continue
        a, b = cat.task(name), bare.task(name)
        assert (to_plain(env_config_from_dict(a.env)), a.max_sim_s, a.max_wall_s) != \
            (to_plain(env_config_from_dict(b.env)), b.max_sim_s, b.max_wall_s), path


def test_every_part_pair_is_a_task(cat):
    for part in part_names():
        assert cat.task(part).env["scene"]["part"] == part


@pytest.mark.parametrize("name", sorted(Catalog().files("suite")))
def test_every_suite_resolves(cat, name):
    suite = cat.suite(name)
    assert suite.cells or suite.skipped or suite.numerical
    keys = [c.key for c in suite.cells]
    assert len(keys) == len(set(keys))


@pytest.mark.parametrize("group, call", [
    ("suite", lambda c: c.suite("no_such_suite")),
    ("controller", lambda c: c.controller("no_such_controller")),
    ("perturbation", lambda c: c.perturb("calib_noise+no_such_perturbation")),
    ("task", lambda c: c.task("no_such_task")),
])
def test_unknown_names_list_valid_ones(cat, group, call):
    with pytest.raises(KeyError) as e:
        call(cat)
    msg = str(e.value)
    assert "no_such" in msg
    valid = {"suite": "default", "controller": "oracle", "perturbation": "calib_noise", "task": "default"}[group]
    assert valid in msg


def test_unknown_names_inside_a_suite(cat):
    with pytest.raises(KeyError, match="valid controller names.*direct"):
        cat.suite({"name": "x", "cells": [{"task": "default", "controller": "oracel"}]})
    # a pending name is skipped, not an error
    s = cat.suite({"name": "x", "pending": ["oracel"], "cells": [{"task": "default", "controller": ["oracel", "oracle"]}]})
    assert [c.controller.name for c in s.cells] == ["oracle"] and len(s.skipped) == 1


def test_unknown_keys_are_errors(cat):
    with pytest.raises(ConfigError, match="episdoes"):
        cat.suite({"name": "x", "episdoes": 3, "cells": []})
    with pytest.raises(ConfigError, match="v_insrt"):
        cat.controller("direct", {"controller": "direct", "params": {"v_insrt": 0.1}})
    with pytest.raises(ConfigError, match="sigma_m"):
        cat.perturb("p", {"effects": {"calibration_noise": {"sigma_m": 1.0}}})
    with pytest.raises(KeyError, match="valid effects"):
        cat.perturb("p", {"effects": {"calibration_nosie": {}}})
    with pytest.raises(ConfigError, match="control_hzz"):
        cat.task("t", {"env": {"control_hzz": 10}})


def test_composition_labels_and_conflicts(cat):
    p = cat.perturb("calib_noise+knock")
    assert p.name == "calib_noise+knock" and [k for k, _ in p.effects] == ["calibration_noise", "knock"]
    assert cat.perturb("none").name == "none" and cat.perturb("none").effects == []
    with pytest.raises(ConfigError, match="twice"):
        cat.perturb("calib_noise+calib_noise_small")


def test_config_root_is_the_repository():
    assert (CONFIG_ROOT / "eval.yaml").exists()
    assert all((CONFIG_ROOT / g).is_dir() for g in GROUPS)
