"""Insert-One, our additions for Table I's two remaining failures: the tracker's full schedule
while picking (``pick_tracker``) and the re-pick of a part that fell out of the hand
(``repick``, :class:`~percept.control.insert_one_grasp.Retreat`)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from percept.control import TaskKnowledge, make_controller
from percept.control.insert_one import TrackLost
from percept.control.insert_one_grasp import RepickConfig, Retreat, part_dropped
from percept.geometry.se3 import make_pose
from percept.sim.observation import Observation

REPO = Path(__file__).resolve().parents[2]
DEMO = str(REPO / "demos" / "insert_one.json")
TABLE1 = {"calibration_noise": {"sigma_mm": 1.0, "sigma_deg": 0.1}}


def _obs(t: float, T_BE: np.ndarray, width: float) -> Observation:
    return Observation(t=t, T_BE=T_BE, wrench=np.zeros(6), gripper_width=width, images={}, calib={}, T_BH_prior=np.eye(4))


def test_repick_config_is_validated_and_off_by_default():
    assert RepickConfig().max_repicks == 0
    for bad in ({"max_repicks": -1}, {"width_margin_m": 0.0}, {"settle_s": -1.0}, {"v_move": 0.0}):
        with pytest.raises(ValueError):
            RepickConfig(**bad)


def test_a_part_counts_as_dropped_only_when_the_fingers_closed_past_it():
    cfg = RepickConfig()
    assert part_dropped(-0.014, 0.064, cfg) and part_dropped(0.046, 0.064, cfg)  # Table I gear, episodes 0 / 9
    assert not part_dropped(0.0639, 0.064, cfg) and not part_dropped(0.060, 0.064, cfg)  # still held


def test_retreat_opens_goes_home_and_waits_before_looking():
    cfg = RepickConfig(settle_s=0.5, v_move=0.1)
    home = make_pose(t=[0.0, 0.0, 0.3])
    start = make_pose(t=[0.12, -0.07, 0.05])
    r = Retreat(cfg, start, home, 0.094, 0.05)
    t, done, n = 0.0, False, 0
    while not done:
        cmd, done = r.step(_obs(t, r.setpoint, 0.094))
        assert cmd.gripper == pytest.approx(0.094)  # open all the way back
        t, n = t + 0.05, n + 1
        assert n < 200
    dist = float(np.linalg.norm(home[:3, 3] - start[:3, 3]))
    assert np.allclose(r.setpoint, home)
    assert n * 0.05 == pytest.approx(dist / 0.1 + 0.5, abs=0.11)  # at v_move, then settle_s


def _controller(params: dict):
    from percept.sim.parts import make_part

    k = TaskKnowledge(make_part("amp15"), 20.0)
    ctrl = make_controller("insert_one", k, {"demo": DEMO, **params})
    # The state reset() leaves in the pick of a table start (no images needed below).
    T = make_pose(t=[0.12, -0.07, 0.06])
    ctrl._trace, ctrl._T_BE_home, ctrl.setpoint, ctrl.put_down = {}, make_pose(t=[0.0, 0.0, 0.3]), T, None
    ctrl._repicks, ctrl.held, ctrl.phase, ctrl.via, ctrl.iteration = 0, True, "grasp", None, 0

    class _Pick:
        setpoint = T

    ctrl.pick = _Pick()

    def lost(obs):
        raise TrackLost("tracker lost the object (test)")

    ctrl._act = lost
    return ctrl, T


def test_a_track_lost_with_the_fingers_shut_on_nothing_starts_the_repick():
    ctrl, T = _controller({"repick": {"max_repicks": 1}})
    act = ctrl.act(_obs(5.95, T, -0.014))
    assert act.phase == "go_home" and ctrl.phase == "go_home" and not ctrl.held
    assert ctrl.trace()["repick"] == [1.0] and ctrl.trace()["repick_t_s"] == [5.95]
    assert act.command.gripper == pytest.approx(ctrl.part.grasp.width + 0.03)  # open as for a pick


@pytest.mark.parametrize("params,width", [({"repick": {"max_repicks": 1}}, 0.0639),  # still held: lost is lost
                                          ({"repick": {"max_repicks": 0}}, -0.014)])  # off (the code's default)
def test_otherwise_a_lost_track_still_fails(params, width):
    ctrl, T = _controller(params)
    with pytest.raises(TrackLost):
        ctrl.act(_obs(5.95, T, width))


def test_the_pick_runs_the_full_tracker_schedule_and_the_alignment_the_depth_final_one():
    """The controllers' config: ICG's schedule (the region term in every search, no depth fit)
    while the part is found and picked, the last 2 searches on depth and one depth-fit
    iteration from the alignment on."""
    from percept.eval.catalog import Catalog

    for name in ("insert_one", "insert_one_wo_ics", "insert_one_dc"):
        p = Catalog().controller(name).params
        assert p["pick_tracker"] == {"depth_only_final": 0, "fit_gates_m": []}
        assert p["tracker"]["depth_only_final"] == 2 and p["tracker"]["fit_gates_m"] == [0.003]
        assert p["repick"]["max_repicks"] == 1 and p["grasp"]["hold_below_m"] == pytest.approx(0.015)


def _table1(task: str, perturb: str, episode: int, params: dict | None = None, drop: dict | None = None) -> dict:
    """Episode ``episode`` of Insert-One Table I's cell (``insert_one``, this repository's suite).
    ``drop``: the cell's knock replaced by the ``drop`` perturbation with these parameters (the
    part falls out of the hand once lifted and lies on the table: the re-pick's case, made
    deterministic; where a part thrown out by physics lands is chaotic)."""
    import dataclasses

    from percept.eval.catalog import Catalog
    from percept.eval.runner import deep_merge, run_episode, suite_jobs

    suite = Catalog().suite("insert_one_table1")
    job = next(j for j in suite_jobs(suite) if j.controller.name == "insert_one" and j.task.name == task
               and j.perturb.name == perturb and j.episode == episode)
    job.controller = dataclasses.replace(job.controller, params=deep_merge(job.controller.params, params or {}))
    if drop is not None:
        effects = [[k, p] for k, p in job.perturb.effects if k != "knock"] + [["drop", drop]]
        job.perturb = dataclasses.replace(job.perturb, effects=effects)
    return run_episode(job)


@pytest.mark.slow
def test_a_plug_adapter_keeps_its_track_through_the_lift_with_the_full_schedule():
    """Table I, plug adapter at -45 deg, episode 10: the fingers leave ~70 depth points of the
    lifted part. With the depth-only final searches while picking the track once fell below the
    lost score in the lift (score 0.28; with the demo recorded before the tracker's depth fit);
    with ICG's schedule there (the controllers' ``pick_tracker``) it keeps the track, and the
    part seats (~10 s). Since the demo was re-recorded, 60 plug-adapter episodes picked on the
    depth-final schedule lost none (README), so only the kept track is asserted here."""
    rec = _table1("nema_1_15", "yaw_m45", 10)
    assert rec["success"], rec["failure"]


@pytest.mark.slow
def test_a_gear_that_falls_out_of_the_hand_is_found_on_the_table_and_picked_again():
    """Table I, gear, episode 9, with the part falling out of the hand once lifted (``drop``: it
    lies on the table at (168, -6) mm, where a gear thrown out by the old knock once landed).
    Without the re-pick the episode ends there (TrackLost); with it the hand goes home, the
    gear is found where it lies and picked again, and it seats (~50 s)."""
    rec = _table1("spur_gear_shaft", "gear_knock", 9, {"repick": {"max_repicks": 0}}, drop={})
    assert rec["failure"].startswith("controller raised: TrackLost: tracker lost the object"), rec["failure"]
    rec = _table1("spur_gear_shaft", "gear_knock", 9, None, drop={})
    assert [e for e in rec["events"] if "drop" in e], rec["events"]
    assert rec["trace"]["repick"] == [1.0]
    phases = [p for _, p in rec["phases"]]
    assert "go_home" in phases and phases.count("descend_grasp") == 2
    assert rec["success"], rec["failure"]


def test_the_pick_holds_below_the_part_instead_of_shut_when_asked():
    """``hold_below_m``: the close ends at, and the lift holds, the part's width less the
    margin (the servo saturates at its force limit either way while the part is held)."""
    from percept.control.insert_one_grasp import GraspConfig, TableGrasp

    for below, shut in ((0.0, 0.0), (0.015, 0.064 - 0.015), (0.1, 0.0)):
        g = TableGrasp(GraspConfig(hold_below_m=below), make_pose(t=[0.1, 0.0, 0.02]), 0.064, 0.05, np.eye(4))
        g.phase, g._closed_at = "close", 0.0
        widths = [g.step(_obs(t, np.eye(4), 0.064))[0].gripper for t in np.arange(0.0, 0.7, 0.05)]
        assert min(widths) == pytest.approx(shut) and widths[-1] == pytest.approx(shut)
        assert g.phase == "lift" and g.step(_obs(0.7, np.eye(4), 0.064))[0].gripper == pytest.approx(shut)
    with pytest.raises(ValueError):
        GraspConfig(hold_below_m=-0.001)


@pytest.mark.slow
def test_fingers_that_lose_the_gear_open_again_for_the_repick():
    """Table I, gear, episode 0, the gear falling out of the hand once lifted (``drop``), the
    pick commanded fully shut (``hold_below_m`` 0): the fingers close on nothing. They once
    crossed each other (-16 mm) and locked there, so the re-pick could not open them ("the
    fingers did not open again"); with the finger limits as stiff as their coupling
    (percept/sim/robot.py) they stop where the pads meet, open, and the gear is found on the
    table, picked again and seated, fully shut or held 15 mm below its width (~100 s)."""
    for params in ({"grasp": {"hold_below_m": 0.0}}, None):
        rec = _table1("spur_gear_shaft", "gear_knock", 0, params, drop={})
        assert rec["success"], (params, rec["failure"])
        assert rec["trace"]["repick"] == [1.0]
        assert [p for _, p in rec["phases"]].count("descend_grasp") == 2
        assert rec["trace"]["drop_mm"][0] > 1.5  # the search found the shaft


@pytest.mark.slow
def test_the_polarity_check_keeps_a_correct_plug_adapter_track():
    """Table I, plug adapter at -45 deg, episode 19: the track was right after the lift
    (0.5 deg); refining the two hypotheses with the depth-final schedule, the check preferred
    the half-turned one (390 against 178 mm of summed depth error) and the part arrived
    backwards (``timeout_sim``); with the pick's schedule it keeps it (41 against 211 mm) and
    the part seats (~20 s)."""
    rec = _table1("nema_1_15", "yaw_m45", 19)
    assert rec["trace"]["polarity_turned"] == [0.0]
    assert rec["success"], rec["failure"]
