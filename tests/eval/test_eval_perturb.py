"""Perturbation effects edit a valid EnvConfig; runtime effects act on the episode."""
import numpy as np
import pytest

from percept.eval.catalog import Catalog
from percept.eval.perturb import EFFECTS, apply_effects
from percept.eval.runner import EpisodeJob, run_episode
from percept.sim.config import env_config_from_dict


@pytest.mark.parametrize("name", Catalog().names("perturb"))
def test_each_perturbation_gives_a_valid_env_config(name):
    p = Catalog().perturb(name)
    env, hooks = apply_effects(p.effects, {"scene": {"part": "round_peg_round_hole"}}, np.random.default_rng(0))
    env_config_from_dict(env)  # strict: raises on any key the world does not know


def test_effects_compose_and_convert_units():
    effects = [["calibration_noise", {"sigma_mm": 8, "sigma_deg": 8}], ["yaw_offset", {"deg": -45}],
               ["alignment_error", {"distance_mm": 150, "lift_mm": 50}], ["moving_receptacle", {}],
               ["lighting", {}], ["texture", {}], ["distractors", {"n": 3}]]
    env, _ = apply_effects(effects, {}, np.random.default_rng(1))
    cfg = env_config_from_dict(env)
    assert cfg.calib_sigma == pytest.approx((0.008, np.deg2rad(8)))
    assert cfg.prior_camera == "front"
    dx, dy, dz, yaw = cfg.start_offset
    assert np.hypot(dx, dy) == pytest.approx(0.15) and dz == pytest.approx(0.05)
    assert yaw == 0.0  # the yaw offset turns the receptacle, not the start pose
    assert cfg.receptacle_yaw == pytest.approx(np.deg2rad(-45))
    assert cfg.receptacle_motion.velocity == pytest.approx((0.002, 0, 0)) and cfg.receptacle_motion.distance == 0.1
    assert cfg.appearance.lighting and cfg.appearance.table_texture and cfg.scene.distractors == 3


def test_every_effect_is_documented():
    """A hand-written docstring naming every parameter (``@dataclass`` fills ``__doc__`` with
    the signature, ``Name(field: type = default, ...)``, which documents nothing)."""
    import dataclasses

    assert len(EFFECTS) >= 11
    for kind in EFFECTS:
        cls = EFFECTS.get(kind)
        doc = cls.__doc__ or ""
        assert not doc.startswith(f"{cls.__name__}("), f"{kind}: no docstring, only the dataclass signature"
        missing = [f.name for f in dataclasses.fields(cls) if f"``{f.name}``" not in doc]
        assert not missing, f"{kind}: the docstring does not name {missing}"


def test_knock_displaces_the_held_object():
    cat = Catalog()
    job = EpisodeJob(cat.task("default", {"env": {"scene": {"part": "round_peg_round_hole"}}, "max_sim_s": 0.6}),
                     cat.controller("faulty", {"controller": "faulty", "module": "percept.eval.testing",
                                               "params": {"raise_at": 0}}),
                     cat.perturb("knock"), 0, 5, "fp")
    rec = run_episode(job)
    (ev,) = [e["knock"] for e in rec["events"] if "knock" in e]
    assert abs(ev["dx_mm"]) <= 10 and abs(ev["dz_mm"]) <= 10 and abs(ev["rot_deg"]) <= 10
    assert abs(ev["dx_mm"]) + abs(ev["dz_mm"]) > 0.5


def _yaw_env(effects, seed=3):
    from percept.sim.env import InsertionEnv

    env_dict, _ = apply_effects(effects, {"scene": {"part": "square_peg_square_hole"}}, np.random.default_rng(seed))
    env = InsertionEnv(env_config_from_dict(env_dict))
    return env_dict, env, env.reset(seed)


def _yaw(R):
    return float(np.arctan2(R[1, 0], R[0, 0]))


@pytest.mark.parametrize("effect", [{"deg": 30.0}, {"deg": -45.0}, {"choices": [-45, -30, 30, 45]}])
def test_yaw_offset_turns_the_receptacle_where_neither_t_be_nor_the_prior_shows_it(effect):
    from percept.geometry.se3 import inv_pose

    d0, env0, obs0 = _yaw_env([])
    d1, env1, obs1 = _yaw_env([["yaw_offset", effect]])
    drawn = d1["receptacle_yaw"]
    if "choices" in effect:
        assert np.rad2deg(drawn) == pytest.approx(min(effect["choices"], key=lambda c: abs(np.deg2rad(c) - drawn)))
    else:
        assert drawn == pytest.approx(np.deg2rad(effect["deg"]))
    # What a controller sees is unchanged: the measured T_BE, the wrench and the prior.
    np.testing.assert_array_equal(obs1.T_BE, obs0.T_BE)
    np.testing.assert_array_equal(obs1.T_BH_prior, obs0.T_BH_prior)
    np.testing.assert_allclose(obs1.wrench, obs0.wrench, atol=1e-9)
    # The true receptacle stands turned by the drawn angle about its own z, relative to the prior.
    info0, info1 = env0.info(), env1.info()
    np.testing.assert_allclose(info0.T_BH, obs0.T_BH_prior, atol=1e-9)
    rel = inv_pose(obs1.T_BH_prior) @ info1.T_BH
    assert _yaw(rel[:3, :3]) == pytest.approx(drawn, abs=1e-6)
    np.testing.assert_allclose(rel[:3, 3], 0.0, atol=1e-9)
    np.testing.assert_allclose(rel[2, :3], [0, 0, 1], atol=1e-9)
    # ... so the object, held as before, is off in yaw by that angle (modulo the square's 90 deg).
    period = np.pi / 2
    off = (info1.yaw_error + drawn + period / 2) % period - period / 2  # +-45 deg are the same
    assert abs(off) < np.deg2rad(0.5) and abs(info0.yaw_error) < np.deg2rad(0.5)
    env0.close()
    env1.close()


def test_table_start_stands_the_part_on_the_table_at_the_drawn_pose():
    from percept.sim.env import InsertionEnv

    effects = [["table_start", {"yaw_deg": 30, "jitter_mm": 20}]]
    env_dict, _ = apply_effects(effects, {"scene": {"part": "amp15"}}, np.random.default_rng(4))
    cfg = env_config_from_dict(env_dict)
    assert cfg.scene.object_start == "table"
    x, y, yaw = cfg.table_pose
    assert abs(x - 0.12) <= 0.02 and abs(y + 0.07) <= 0.02 and yaw == pytest.approx(np.deg2rad(30))
    env = InsertionEnv(cfg)
    try:
        obs = env.reset(0)
        T = env.object_pose()
        assert T[:2, 3] == pytest.approx([x, y], abs=5e-4)
        assert _yaw(T[:3, :3]) == pytest.approx(np.deg2rad(30), abs=np.deg2rad(0.5))
        assert T[2, 2] > np.cos(np.deg2rad(0.5))  # upright, resting on its base
        assert abs(T[2, 3] + env.part.obj.bounds()[0, 2]) < 1e-3
        assert obs.gripper_width > env.part.grasp.width + 0.01  # the hand waits open: nothing held
    finally:
        env.close()


def test_knock_waits_until_the_part_has_been_picked_up():
    """From a table start the part is never lifted by a controller that holds still, so the
    knock (after the grasp) must not fire; from the in-hand start it fires."""
    cat = Catalog()
    still = cat.controller("faulty", {"controller": "faulty", "module": "percept.eval.testing",
                                      "params": {"raise_at": 0}})
    task = cat.task("default", {"env": {"scene": {"part": "round_peg_round_hole"}}, "max_sim_s": 0.6})
    on_table = cat.perturb("knock+table_start")
    rec = run_episode(EpisodeJob(task, still, on_table, 0, 5, "fp"))
    assert not [e for e in rec["events"] if "knock" in e]
    rec = run_episode(EpisodeJob(task, still, cat.perturb("knock"), 0, 5, "fp"))
    assert [e for e in rec["events"] if "knock" in e]


def test_knock_distribution_is_checked():
    from percept.eval.perturb import Knock
    from percept.strict import ConfigError

    with pytest.raises(ConfigError, match="distribution"):
        Knock(distribution="gaussian")
