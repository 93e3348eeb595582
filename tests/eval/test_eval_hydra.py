"""eval.yaml composes with Hydra into one EvalConfig; suite cells are overridable from the
command line; the ad-hoc cell is explicit (suite=adhoc cell.*)."""
import pytest
from hydra import compose, initialize_config_dir
from hydra.errors import MissingConfigException

from percept.eval.catalog import CONFIG_ROOT, Catalog
from percept.eval.cli import evaluate, resolve_suite
from percept.eval.config import EvalConfig, eval_config_from_dict
from percept.strict import ConfigError


def _compose(*overrides):
    with initialize_config_dir(config_dir=str(CONFIG_ROOT), version_base="1.3"):
        return compose(config_name="eval", overrides=list(overrides))


def test_default_composes_to_the_default_suite_with_the_dataclass_defaults():
    cfg = eval_config_from_dict(_compose())
    assert cfg.suite["name"] == "default" and cfg.cell == {}
    # null in eval.yaml = the one default, in EvalConfig
    assert (cfg.jobs, cfg.seed, cfg.videos, cfg.fresh, cfg.progress) == (None, 0, 2, False, True)
    assert cfg.videos == EvalConfig().videos
    suite = resolve_suite(cfg, Catalog())
    assert suite.name == "default" and {c.controller.name for c in suite.cells} == {"oracle", "direct", "insert_one", "hybrid_vs",
                                                                                 "dlr_pf", "ea_ctfvs"}


def test_suite_cells_are_overridable_from_the_command_line():
    suite = resolve_suite(_compose("suite=default", "episodes=3", "suite.cells.0.perturb=[none]"), Catalog())
    first = [c for c in suite.cells if c.controller.name in ("oracle", "direct")]  # cells.1.. are one per method
    assert {c.perturb.name for c in first} == {"none"} and len(first) == 6
    assert all(c.episodes == 3 for c in first)
    suite = resolve_suite(_compose("suite=smoke", "suite.cells.0.controller=direct", "suite.episodes=2"), Catalog())
    assert [(c.controller.name, c.episodes) for c in suite.cells] == [("direct", 2)]


def test_ad_hoc_cell_is_explicit():
    cfg = _compose("suite=adhoc", "cell.task=square_peg_square_hole", "cell.controller=direct",
                   "cell.perturb=[calib_noise,knock]", "episodes=3")
    (cell,) = resolve_suite(cfg, Catalog()).cells
    assert cell.key == ("square_peg_square_hole", "direct", "calib_noise+knock") and cell.episodes == 3
    (cell,) = resolve_suite(_compose("suite=adhoc"), Catalog()).cells
    assert cell.key == ("default", "oracle", "none") and cell.episodes == 1
    # cell.* with another suite does not silently replace it
    with pytest.raises(ConfigError, match="cell.task.*suite=adhoc.*suite.cells"):
        resolve_suite(_compose("suite=default", "cell.task=dsub_a1"), Catalog())


def test_inline_task_bodies_merge_over_the_catalog():
    cfg = _compose("suite=adhoc", "cell.task=user_mesh", "+suite.tasks.user_mesh.max_sim_s=7",
                   "+suite.tasks.user_mesh.env.scene.part_dims.mesh_scale=0.002")
    (cell,) = resolve_suite(cfg, Catalog()).cells
    assert cell.task.max_sim_s == 7.0 and cell.task.env["scene"]["part_dims"]["mesh_scale"] == 0.002
    assert cell.task.env["scene"]["part"] == "user_mesh"


def test_unknown_suite_lists_valid_names():
    with pytest.raises(MissingConfigException) as e:
        _compose("suite=nope")
    assert "default" in str(e.value)


@pytest.mark.parametrize("key, listed", [("cell.controller=nope", "oracle"), ("cell.perturb=nope", "calib_noise"),
                                         ("cell.task=nope", "square_peg_square_hole")])
def test_unknown_names_in_the_cell_list_valid_ones(key, listed):
    with pytest.raises(KeyError) as e:
        resolve_suite(_compose("suite=adhoc", key), Catalog())
    assert listed in str(e.value)


def test_unknown_top_level_key_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="episdoes"):
        evaluate({"suite": "smoke", "episdoes": 1, "out": str(tmp_path)})
    with pytest.raises(ConfigError, match="shard_index"):
        evaluate({"suite": "smoke", "shard_index": 1, "out": str(tmp_path)})


@pytest.mark.parametrize("key, value", [("episodes", "abc"), ("jobs", "two"), ("seed", 1.5), ("shard", "1of2"),
                                        ("shard", "2/2"), ("episodes", 0), ("episodes", -3)])
def test_bad_values_name_the_key(key, value):
    with pytest.raises(ConfigError, match=key):
        eval_config_from_dict({key: value})
