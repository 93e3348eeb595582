"""EA-CTFVS in the harness: a missing detection is a recorded failure with its reason (fast, with
small untrained networks), and one full episode with the shipped checkpoints (slow)."""
from pathlib import Path

import numpy as np
import pytest
import torch

from percept.control.ea_ctfvs_bottleneck import Bottleneck, save_bottleneck
from percept.models import make_model, save_checkpoint

ROOT = Path(__file__).resolve().parents[2]


def _files(tmp_path):
    torch.manual_seed(0)
    det = make_model("obb_keypoint", width=4)
    det_p = save_checkpoint(tmp_path / "det.pt", det, {"camera_preset": "d435_wrist", "input_size": [240, 320],
                                                       "extra": {"network_input_size": [120, 160],
                                                                 "classes": ["dsub_a1", "dsub_a2", "dsub_a3"]}})
    si = make_model("siamese", channels=[4, 4, 4, 4, 4], fc_hidden=[8, 8, 8, 8], input_size=[192, 128])
    si_p = save_checkpoint(tmp_path / "si.pt", si, {"camera_preset": "d435_wrist", "input_size": [480, 640],
                                                    "extra": {"network_input_size": [192, 128], "crop": [192, 128], "masked": True}})
    box = np.array([[300.0, 200.0], [340.0, 200.0], [340.0, 280.0], [300.0, 280.0]])
    bn = Bottleneck("dsub_a1", np.zeros((480, 640, 3), np.uint8), box, np.eye(4), np.eye(4), 0.12, {"camera_preset": "d435_wrist"})
    return det_p, si_p, save_bottleneck(tmp_path / "bn.npz", bn)


def _job(controller_params, task="dsub_a1", perturb="none", controller="ea_ctfvs"):
    from percept.eval.catalog import Catalog
    from percept.eval.runner import EpisodeJob, episode_seed

    cat = Catalog()
    ctrl = cat.controller(controller, {**cat.raw("controller", controller), "params": controller_params})
    return EpisodeJob(task=cat.task(task), controller=ctrl, perturb=cat.perturb(perturb), episode=0,
                      seed=episode_seed(0, task, 0), fingerprint="test")


def test_no_detection_fails_the_episode_with_its_reason(tmp_path):
    from percept.eval.runner import run_episode

    det, si, bn = _files(tmp_path)
    rec = run_episode(_job({"detector": str(det), "siamese": str(si), "bottleneck": str(bn),
                            "score_threshold": 0.9999, "detect_attempts": 2}))
    assert rec["success"] is False
    assert rec["failure"].startswith("controller raised: ReceptacleNotDetected") and "dsub_a1" in rec["failure"]
    assert rec["control_steps"] <= 2


def test_icp_episode_runs_to_its_insertion_without_raising(tmp_path):
    """The ICP baseline registers, moves open loop and starts the insertion (its taught turn
    needs a pivot although it has no Siamese net); whether it seats is not the point here."""
    from percept.eval.runner import run_episode

    det, si, bn = _files(tmp_path)
    rec = run_episode(_job({"detector": str(det), "siamese": str(si), "bottleneck": str(bn), "icp_iterations": 5,
                            "template_n": 200}, controller="icp"))
    assert not (rec["failure"] or "").startswith("controller raised"), rec["failure"]
    phases = [p for _, p in rec["phases"]]
    assert "approach" in phases or "descend" in phases, phases


@pytest.mark.slow
def test_one_episode_with_the_shipped_checkpoints_runs_every_stage():
    from percept.eval.runner import run_episode

    need = [ROOT / "checkpoints/obb_keypoint.pt", ROOT / "checkpoints/siamese_ei.pt", ROOT / "demos/ea_ctfvs.npz"]
    missing = [str(p) for p in need if not p.is_file()]
    assert not missing, f"shipped files missing: {missing}"
    params = {"detector": str(need[0]), "siamese": str(need[1]), "bottleneck": str(need[2]), "max_iterations": 3}
    rec = run_episode(_job(params))
    assert rec["failure"] is None or not rec["failure"].startswith(("setup failed", "controller raised: Value")), rec["failure"]
    phases = [p for _, p in rec["phases"]]
    if not (rec["failure"] or "").startswith("controller raised: ReceptacleNotDetected"):
        assert "coarse" in phases and "fine" in phases and "descend" in phases, phases
        assert 1 <= len(rec["trace"]["pred_t_mm"]) <= 4


@pytest.mark.parametrize("with_refiner", [False, True])
def test_detect_takes_the_refiners_corners_and_class(with_refiner):
    """With a refiner the box the stages use is the refined one (its polarity and class), in
    full-frame pixels; the refiner sees the full frame and the detections' own image size."""
    import percept.control.ea_ctfvs as E
    from percept.models.obb_keypoint import Detection

    c = object.__new__(E.EaCtfvsController)
    c.cfg, c.class_id = E.EaCtfvsConfig(any_class=False), 2
    box = np.array([[10.0, 20.0], [50.0, 20.0], [50.0, 40.0], [10.0, 40.0]])
    seen = {}
    c.detector = lambda small, thr: (seen.update(small=small.shape), [Detection(0, 0.9, box, box, np.full(4, 2))])[1]

    def refiner(rgb, dets, size):
        seen.update(rgb=rgb.shape, size=size)
        return [Detection(2, d.score, np.roll(d.corners, -2, 0), d.keypoints, d.visibility) for d in dets]

    c.refiner = refiner if with_refiner else None
    got = c._detect(np.zeros((480, 640, 3), np.uint8))
    if with_refiner:
        assert seen == {"small": (240, 320, 3), "rgb": (480, 640, 3), "size": (240, 320)}
        np.testing.assert_allclose(got, 2 * np.roll(box, -2, 0))
    else:
        assert got is None  # the detector's class 0 is not the task's class 2


@pytest.mark.parametrize("second_better", [True, False])
def test_two_view_polarity_keeps_the_better_view(tmp_path, monkeypatch, second_better):
    """The two-view test looks again from the half-turned pose and keeps it only when it scores
    higher; otherwise the hand goes back to the first view. Scores are scripted here
    (tests/control/test_ea_ctfvs_parts.py tests the score itself)."""
    import percept.control.ea_ctfvs as E
    from percept.geometry.se3 import make_pose
    from percept.geometry.so3 import rot_z

    scores = iter([0.3, 0.6 if second_better else 0.1])
    monkeypatch.setattr(E, "box_aligned_ncc", lambda *a: next(scores))
    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(polarity_check="two_views")
    c.bn = Bottleneck("dsub_a1", np.zeros((4, 4, 3), np.uint8), np.zeros((4, 2)), make_pose(t=[0, 0, 0.1]),
                      np.eye(4), 0.12, {})
    c.T_BK = make_pose(rot_z(0.2), [0.4, 0.1, 0.0])
    c.setpoint = np.eye(4)
    c.polarity_done, c._pol_first = False, None
    c._trace = {"polarity_ncc": [], "polarity_ncc_turned": []}
    first = c.T_BK.copy()
    act = c._polarity(None, None)
    assert act is not None and c.phase == "coarse" and not c.polarity_done
    np.testing.assert_allclose(c.T_BK, first @ make_pose(rot_z(np.pi)), atol=1e-12)
    np.testing.assert_allclose(c.goal, c.T_BK @ c.bn.T_KE)
    act = c._polarity(None, None)
    assert c.polarity_done and c._trace == {"polarity_ncc": [0.3], "polarity_ncc_turned": [0.6 if second_better else 0.1]}
    if second_better:
        assert act is None  # servo on from the turned view
        np.testing.assert_allclose(c.T_BK, first @ make_pose(rot_z(np.pi)), atol=1e-12)
    else:
        assert act is not None and c.phase == "coarse"
        np.testing.assert_allclose(c.T_BK, first)
        np.testing.assert_allclose(c.goal, first @ c.bn.T_KE)


def test_yaw_refinement_turns_about_the_pivot_and_stops_under_a_tenth_of_a_degree(monkeypatch):
    """yaw_refine turns the hand about the Siamese pivot's z axis by minus the measured image
    rotation, and inserts once it is under 0.1 deg (image rotations scripted here)."""
    from types import SimpleNamespace

    import percept.control.ea_ctfvs as E
    from percept.geometry.se3 import make_pose
    from percept.geometry.so3 import rot_z

    angles = iter([1.0, 0.05])
    monkeypatch.setattr(E, "image_rotation", lambda *a: (next(angles), 0.9))
    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(yaw_refine=3)
    c.bn = Bottleneck("dsub_a1", np.zeros((4, 4, 3), np.uint8), np.zeros((4, 2)), np.eye(4), np.eye(4), 0.12, {})
    c.pivot_E = np.array([0.0, 0.0, -0.136])  # what __init__ takes from the Siamese checkpoint
    c._trace, c.setpoint, c.yaw_steps, c.phase = {}, np.eye(4), 0, "yaw"
    started = []
    c._start_insert = lambda obs: started.append(obs) or "insert"
    c._frame = lambda obs: SimpleNamespace(rgb=None)
    T = make_pose(rot_z(0.3), [0.4, 0.1, 0.3])
    obs = SimpleNamespace(T_BE=T, t=0.0)
    c._yaw(obs)
    pivot_w = T[:3, :3] @ np.array([0.0, 0.0, -0.136]) + T[:3, 3]
    goal_pivot = c.goal[:3, :3] @ np.array([0.0, 0.0, -0.136]) + c.goal[:3, 3]
    np.testing.assert_allclose(goal_pivot, pivot_w, atol=1e-12)  # the receptacle point stays
    np.testing.assert_allclose(c.goal[:3, :3], T[:3, :3] @ rot_z(np.deg2rad(-1.0)), atol=1e-12)
    assert not started and c.yaw_steps == 1
    assert c._yaw(obs) == "insert" and c._trace["yaw_image_deg"] == [1.0, 0.05]
