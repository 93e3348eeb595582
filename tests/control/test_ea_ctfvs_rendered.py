"""EA-CTFVS on a rendered scene with the shipped checkpoints (slow): the coarse move lands inside
the Siamese net's training range, the fine loop brings the hand to the bottleneck, and the OBB
mask takes a distractor out of the M_ei input (fast, no rendering).

Errors are the true end-effector pose against the true bottleneck pose (ground truth, for the
test only), in the bottleneck end-effector frame E* -- the frame of the pose_pairs perturbation
ranges (percept/data/pose_pairs.py: +-5 / 5 / 10 mm along x / y / z, +-10 / 5 / 5 deg) -- with
the translation taken at the Siamese net's pivot (the receptacle as the hand sees it)."""
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = [ROOT / "checkpoints/obb_keypoint.pt", ROOT / "checkpoints/obb_refine.pt", ROOT / "checkpoints/siamese_ei.pt",
           ROOT / "demos/ea_ctfvs.npz"]


#: the phase changes at which the episode fixture records the error: coarse move settled, Siamese
#: loop handed over to the final alignment, insertion started
STAGES = {"coarse": ("coarse", "fine"), "fine": ("fine", "align"), "insert": ("align", "insert")}


def _errors(T_BE: np.ndarray, T_star: np.ndarray, point_E=None) -> tuple[np.ndarray, np.ndarray]:
    """(mm (3,), deg (3,)) of T_BE against E* in E*'s axes (error_in_frame)."""
    from percept.geometry.se3 import error_in_frame

    d, w = error_in_frame(T_BE, T_star, point_E)
    return 1e3 * d, np.rad2deg(w)


@pytest.fixture(scope="module")
def episode():
    """One ea_ctfvs episode (dsub_a1, 15 cm start, distractors, episode 0, as eval.py runs it):
    the true E* error at the start and at each of STAGES, at the pivot (``<stage>``) and at E's
    origin (``<stage>_E``); whether the plug seated; the Siamese iterations."""
    from percept.eval.episode_setup import open_episode
    from percept.sim.parts.poses import bottleneck_pose

    missing = [str(p) for p in SHIPPED if not p.is_file()]
    assert not missing, f"shipped files missing: {missing}"
    out: dict = {}
    with open_episode("dsub_a1", "ea_ctfvs", "alignment_15cm+distractors", 0) as ep:
        env, obs = ep.env, ep.obs
        ctrl = ep.make_controller()
        ctrl.reset(obs)
        star = env.receptacle_pose() @ bottleneck_pose(env.part, ctrl.bn.height, 0.0)
        out["start"] = _errors(env.info().T_BE, star, ctrl.pivot_E)
        for _ in range(int(60 * env.cfg.control_hz)):
            before = ctrl.phase
            act = ctrl.act(obs)
            for key, (a, b) in STAGES.items():
                if key not in out and before == a and ctrl.phase == b:
                    out[key] = _errors(env.info().T_BE, star, ctrl.pivot_E)
                    out[key + "_E"] = _errors(env.info().T_BE, star)
            if act.done:
                break
            obs = env.step(act.command)
        out["seated"] = bool(env.info().seated)
        out["iterations"] = ctrl.iteration
    return out


@pytest.mark.slow
def test_the_coarse_move_lands_inside_the_siamese_training_range(episode):
    t0, _ = episode["start"]
    assert np.linalg.norm(t0) > 100.0  # the 15 cm start is far outside it
    t, r = episode["coarse_E"]  # the training range perturbs E* itself
    assert np.all(np.abs(t) <= [5.0, 5.0, 10.0]), t
    assert np.all(np.abs(r) <= [10.0, 5.0, 5.0]), r


@pytest.mark.slow
def test_the_fine_loop_brings_the_hand_to_the_bottleneck_and_the_plug_seats(episode):
    """The Siamese loop keeps the receptacle where the bottleneck image has it (its pivot, 13.6 cm
    below the tool-centre point, within a millimetre across the axis, two along it) and the hand
    inside the net's tilt range;
    the final alignment brings the pivot within 0.5 mm across the axis and every angle within
    0.5 deg (where Table 1's predefined move inserts); the plug then seats. Not asserted: that the
    Siamese loop alone reduces the tilt -- it does not (README, EA-CTFVS: it drifts 1 -> 3 deg)."""
    (tf, rf), (ti, ri) = episode["fine"], episode["insert"]
    assert episode["iterations"] >= 2
    assert np.linalg.norm(tf[:2]) < 1.0 and abs(tf[2]) < 2.0, tf  # z: 1 mm is a 0.45 % scale change to the net
    assert np.all(np.abs(rf) <= [10.0, 5.0, 5.0]), rf
    assert np.linalg.norm(ti[:2]) < 0.5 and np.all(np.abs(ri) < 0.5), (ti, ri)
    assert episode["seated"]


def test_the_obb_mask_takes_a_distractor_out_of_the_m_ei_input():
    """A distractor beside the box (inside the crop window, outside the box) changes the M_whole
    input and leaves the M_ei input unchanged; the same distractor over the box changes both."""
    from percept.perception.learned import PoseOffsetEstimator

    ei = PoseOffsetEstimator(ROOT / "checkpoints/siamese_ei.pt", camera_preset="d435_wrist")
    whole = PoseOffsetEstimator(ROOT / "checkpoints/siamese_whole.pt", camera_preset="d435_wrist")
    rng = np.random.default_rng(0)
    rgb = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    box = np.array([[290.0, 220.0], [350.0, 220.0], [350.0, 260.0], [290.0, 260.0]])
    beside, over = rgb.copy(), rgb.copy()
    beside[225:255, 360:380] = (200, 30, 30)  # 10 px right of the box, inside the 192 x 128 window
    over[230:250, 310:330] = (200, 30, 30)
    for est, masked in ((ei, True), (whole, False)):
        assert est.masked is masked and est.crop is not None
        window = est.reference(rgb, box).window
        a, b, c = (est._input(x, box, window, None) for x in (rgb, beside, over))
        assert not np.array_equal(a.numpy(), c.numpy())
        assert np.array_equal(a.numpy(), b.numpy()) is masked
