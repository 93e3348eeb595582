"""EA-CTFVS's Table 1 (the tolerance map of the predefined move): the start at the true
bottleneck plus a known offset, the fixed move alone, and the suite's grid of tables."""
import numpy as np
import pytest

from percept.control.ea_ctfvs_fixed import fixed_move, turn_axis_about
from percept.eval.catalog import Catalog, merge_selectors
from percept.eval.perturb import apply_effects
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_x, so3_log
from percept.strict import ConfigError


def _start_offset(env, obs) -> np.ndarray:
    """The start pose in the true bottleneck's E frame (ground truth, for the test only)."""
    from percept.sim.parts.poses import bottleneck_pose

    T_bn = env.nominal_receptacle_pose() @ bottleneck_pose(env.part, 0.12, 0.0)
    return inv_pose(T_bn) @ obs.T_BE


@pytest.mark.parametrize("shift_mm, tilt_deg", [(0.0, 0.0), (0.5, 0.0), (0.3, 0.75)])
def test_the_start_is_the_true_bottleneck_moved_by_exactly_the_offset(shift_mm, tilt_deg):
    cat = Catalog(perturbations={"off": {"effects": {"bottleneck_start": {"shift_mm": shift_mm}, "start_tilt": {"deg": tilt_deg}}}})
    from percept.eval.runner import _make_env

    env_dict, _ = apply_effects(cat.perturb("off").effects, dict(cat.task("dsub_a1").env), np.random.default_rng(7))
    env = _make_env(env_dict)
    try:
        obs = env.reset(0)
        D = _start_offset(env, obs)
        # the hand holds its pose at reset within the impedance servo's settling (< 0.05 mm)
        assert np.linalg.norm(D[:2, 3]) == pytest.approx(shift_mm * 1e-3, abs=5e-5)
        assert abs(D[2, 3]) < 5e-5
        assert np.rad2deg(np.linalg.norm(so3_log(D[:3, :3]))) == pytest.approx(tilt_deg, abs=0.02)
    finally:
        env.close()


def test_tilt_axes_are_drawn_over_the_sphere_and_a_prior_rotation_is_refused():
    cat = Catalog(perturbations={"t": {"effects": {"start_tilt": {"deg": 1.0}}}})
    axes = []
    for seed in range(200):
        env, _ = apply_effects(cat.perturb("t").effects, {}, np.random.default_rng(seed))
        from percept.geometry.so3 import euler_xyz_to_mat

        w = so3_log(euler_xyz_to_mat(*env["start_offset_E"][3:]))
        assert np.rad2deg(np.linalg.norm(w)) == pytest.approx(1.0, abs=1e-9)
        axes.append(w / np.linalg.norm(w))
    axes = np.array(axes)
    assert np.all(np.abs(axes.mean(0)) < 0.15)  # no preferred direction
    assert np.all(np.abs(axes).max(0) > 0.9)  # roll, pitch and yaw all reached
    with pytest.raises(ConfigError, match="already has a rotation"):
        apply_effects(cat.perturb("t").effects, {"start_offset_E": [0, 0, 0, 0.1, 0, 0]}, np.random.default_rng(0))


def test_fixed_move_goes_down_the_chosen_axis_by_the_height():
    T = make_pose(rot_x(np.deg2rad(2.0)), [0.1, 0.2, 0.3])
    down_world, up = fixed_move(T, 0.12, "world")
    np.testing.assert_allclose(up, [0, 0, 1])
    np.testing.assert_allclose(down_world[:3, 3], [0.1, 0.2, 0.18])
    np.testing.assert_allclose(down_world[:3, :3], T[:3, :3])  # the tilt is kept: the move does not correct it
    down_tool, up = fixed_move(T, 0.12, "tool")
    np.testing.assert_allclose(down_tool[:3, 3], T[:3, 3] - 0.12 * T[:3, 2])
    taught = make_pose(t=[0.0, 0.0, 0.5])
    pivot = np.array([0.0, 0.0, -0.12])
    down_taught, up = fixed_move(T, 0.12, "taught", taught, pivot)
    turned = turn_axis_about(T, np.array([0.0, 0.0, 1.0]), pivot)
    np.testing.assert_allclose(down_taught[:3, 3], turned[:3, 3] - [0, 0, 0.12], atol=1e-12)
    with pytest.raises(ValueError, match="descend"):
        fixed_move(T, 0.12, "sideways")


def _episode(perturb_body: dict, task: str = "dsub_a1"):
    from percept.eval.runner import EpisodeJob, episode_seed, run_episode

    cat = Catalog(perturbations={"p": perturb_body})
    job = EpisodeJob(task=cat.task(task), controller=cat.controller("ea_ctfvs_fixed"), perturb=cat.perturb("p"),
                     episode=0, seed=episode_seed(0, task, 0), fingerprint="test")
    return run_episode(job)


@pytest.mark.parametrize("shift_mm, tilt_deg, seated", [
    (0.0, 0.0, True),    # the true bottleneck
    (0.5, 0.5, True),    # inside the 0.3 mm clearance + 0.8 mm chamfer, a small tilt
    (1.5, 0.0, False),   # past the chamfer: the plug stands on the receptacle's face
    (0.0, 2.0, False),   # tilted 2 deg: the flange lands on one edge, 0.2-0.4 mm short of the stop
])
def test_the_fixed_move_inserts_only_from_offsets_rigid_parts_allow(shift_mm, tilt_deg, seated):
    rec = _episode({"effects": {"bottleneck_start": {"shift_mm": shift_mm}, "start_tilt": {"deg": tilt_deg}}})
    assert rec["success"] is seated, rec
    assert not rec["physics_violation"]
    if not seated:
        assert rec["failure"] == "not_seated"


def test_table_rows_and_columns_compose_their_perturbations():
    assert merge_selectors({"perturb": "tilt_050"}, {"perturb": "shift_030", "task": "dsub_a1"}) == \
        {"perturb": "tilt_050+shift_030", "task": "dsub_a1"}
    assert merge_selectors({"perturb": "a"}, {"perturb": "a"}) == {"perturb": "a"}
    with pytest.raises(ConfigError, match="only single names compose"):
        merge_selectors({"perturb": ["a", "b"]}, {"perturb": "c"})
    with pytest.raises(ConfigError, match="task set to both"):
        merge_selectors({"task": "a"}, {"task": "b"})


def test_table1_suite_is_the_grid_of_every_part():
    s = Catalog().suite("ea_ctfvs_table1", episodes=1)
    perts = {c.perturb.name for c in s.cells}
    assert {c.task.name for c in s.cells} == {"dsub_a1", "dsub_a2", "dsub_a3"}
    assert {c.controller.name for c in s.cells} == {"ea_ctfvs_fixed"}
    assert "tilt_050+shift_030" in perts and len(perts) == 8 * 10
    assert len(s.cells) == 3 * 8 * 10
    for t in s.tables:
        assert len(t.published) == len(t.rows) and all(len(r) == len(t.columns) for r in t.published)


def test_table_map_is_drawn_for_count_tables_and_not_for_split_ones(tmp_path):
    from percept.eval.report import plot_table_map, render_seed_table
    from percept.eval.specs import TableSpec

    recs = [{"task": "dsub_a1", "controller": "c", "perturbation": f"{r}+{c}", "success": (i + j) % 2 == 0,
             "sim_time_s": 1.0} for i, r in enumerate("ab") for j, c in enumerate("xyz")]
    t = TableSpec("grid", rows=[{"label": r, "perturb": r} for r in "ab"],
                  columns=[{"label": c, "perturb": c, "task": "dsub_a1", "controller": "c"} for c in "xyz"])
    _, entries = render_seed_table(t, recs)
    assert [(e["k"], e["n"]) for e in entries] == [(1, 1), (0, 1), (1, 1), (0, 1), (1, 1), (0, 1)]
    assert plot_table_map("grid", entries, tmp_path / "m.png").is_file()
    split = TableSpec("s", rows=t.rows, columns=t.columns, split=[{}, {}])
    _, entries = render_seed_table(split, recs)
    assert plot_table_map("s", entries, tmp_path / "s.png") is None
