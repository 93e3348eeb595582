"""EA-CTFVS's final alignment (our addition): the box shift in E, the ECC turn, and the look
that applies both about the Siamese pivot."""
from types import SimpleNamespace

import numpy as np
import pytest

from percept.control.ea_ctfvs_align import box_shift_E, ecc_turn_deg
from percept.control.ea_ctfvs_bottleneck import Bottleneck
from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x, rot_z
from percept.sim.observation import CameraCalib

K = Intrinsics(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480)
Z = 0.22  # the receptacle face, m in front of the camera (the bottleneck's distance)


def _project(P: np.ndarray) -> np.ndarray:
    return np.stack([K.fx * P[:, 0] / P[:, 2] + K.cx, K.fy * P[:, 1] / P[:, 2] + K.cy], 1)


def _face(shift_C=(0.0, 0.0)) -> np.ndarray:
    """(4, 2) px of a 40 x 12 mm face at depth Z, shifted in the plane (m)."""
    x, y = 0.020, 0.006
    P = np.array([[-x, -y, Z], [x, -y, Z], [x, y, Z], [-x, y, Z]]) + [shift_C[0], shift_C[1], 0.0]
    return _project(P)


@pytest.mark.parametrize("R_EC", [np.eye(3), rot_z(0.7) @ rot_x(0.2)])
def test_box_shift_is_the_receptacles_displacement_in_E_across_the_axis(R_EC):
    depth = np.full((480, 640), Z, np.float32)
    calib = CameraCalib(K=K, mount="hand", T_EC=make_pose(R_EC, [0.06, 0.0, 0.0]))
    d = box_shift_E(_face((0.0004, -0.0003)), _face(), depth, calib, axis_E=np.array([0.0, 0.0, 1.0]))
    want = R_EC @ np.array([0.0004, -0.0003, 0.0])
    want[2] = 0.0
    np.testing.assert_allclose(d, want, atol=2e-6)  # the camera must move by what the receptacle moved
    np.testing.assert_allclose(box_shift_E(_face(), _face(), depth, calib), 0.0, atol=1e-9)
    # along the axis: the live face 0.5 mm farther than the stored keypoint frame -> move 0.5 mm towards it
    T_EC = calib.T_EC
    stored_E = T_EC[:3, :3] @ np.array([0.0, 0.0, Z - 0.0005]) + T_EC[:3, 3]
    axis = R_EC @ np.array([0.0, 0.0, 1.0])  # the optical axis, so the shift is all along it
    d = box_shift_E(_face(), _face(), depth, calib, axis_E=axis, ref_origin_E=stored_E)
    np.testing.assert_allclose(d, 0.0005 * axis, atol=2e-6)


def _scene(deg: float) -> np.ndarray:
    """A D-sub-like face (flange, trapezoid pocket, two rows of pins) drawn at 4x with
    anti-aliasing and area-downsampled to 640 x 480, turned by ``deg`` about the face's centre
    (+ = atan2(dv, du) grows): the geometry is drawn turned, not the image resampled."""
    import cv2

    S, centre = 4, _face().mean(0)
    img = np.full((480 * S, 640 * S, 3), 90, np.uint8)
    a = np.deg2rad(deg)
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])

    def poly(pts, col):
        p = (np.asarray(pts, float)) @ R.T + centre
        cv2.fillPoly(img, [np.round(p * S).astype(np.int32)], col, lineType=cv2.LINE_AA)

    poly([[-75, -25], [75, -25], [75, 25], [-75, 25]], (200, 200, 210))
    poly([[-60, -12], [60, -12], [54, 12], [-54, 12]], (40, 40, 45))
    for k in range(-4, 5):
        for r in (-5, 5):
            q = np.array([k * 12 + (3 if r > 0 else 0), r])
            poly(q + np.array([[-2, -2], [2, -2], [2, 2], [-2, 2]]), (230, 190, 80))
    return cv2.resize(img, (640, 480), interpolation=cv2.INTER_AREA)


@pytest.mark.parametrize("deg", [-0.8, 0.15, 0.3, 1.0])
def test_ecc_turn_gives_the_receptacles_rotation_with_the_box_angle_sign(deg):
    from percept.control.ea_ctfvs import _edge_angle

    corners = _face()
    centre = corners.mean(0)
    a = np.deg2rad(deg)
    live_corners = (corners - centre) @ np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]).T + centre
    depth = np.full((480, 640), Z, np.float32)
    turn = ecc_turn_deg(_scene(deg), _scene(0.0), corners, depth)
    box = np.rad2deg(_edge_angle(live_corners) - _edge_angle(corners))
    assert box == pytest.approx(deg, abs=1e-9)
    assert turn == pytest.approx(deg, abs=0.08)  # measured: within 0.055 deg


def test_ecc_turn_ignores_the_held_plug_that_stands_still_in_both_images():
    ref, live = _scene(0.0), _scene(1.0)
    corners = _face()
    depth = np.full((480, 640), Z, np.float32)
    plug = (slice(205, 275), slice(340, 420))  # near the camera over one end: the same pixels in both images
    ref[plug] = live[plug] = 150
    ref[plug][::6] = live[plug][::6] = 20
    depth[plug] = 0.10
    masked = ecc_turn_deg(live, ref, corners, depth)
    assert masked == pytest.approx(1.0, abs=0.08)
    naive = ecc_turn_deg(live, ref, corners, depth, near_m=1.0)  # the plug kept in pulls towards zero
    assert naive is None or abs(naive - 1.0) > 2 * abs(masked - 1.0)
    depth[:] = 0.0  # no depth returns over the receptacle: no turn, not a guess
    assert ecc_turn_deg(live, ref, corners, depth) is None


def test_an_align_look_shifts_and_turns_about_the_pivot_then_inserts(monkeypatch):
    import percept.control.ea_ctfvs as E

    shifts = iter([np.array([0.0005, -0.0002, 0.0]), np.array([0.00002, 0.0, 0.0])])
    turns = iter([0.6, 0.02])
    monkeypatch.setattr(E, "box_shift_E", lambda *a, **k: next(shifts))
    monkeypatch.setattr(E, "ecc_turn_deg", lambda *a, **k: next(turns))
    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(align_refine=3, yaw_tol_deg=0.1, align_tol_mm=0.1)
    c.bn = Bottleneck("dsub_a1", np.zeros((4, 4, 3), np.uint8), np.zeros((4, 2)), np.eye(4), np.eye(4), 0.12, {})
    c.pivot_E = np.array([0.0, 0.0, -0.136])
    c._trace, c.setpoint, c.align_steps, c.phase = {}, np.eye(4), 0, "align"
    started = []
    c._start_insert = lambda obs: started.append(obs) or "insert"
    c._frame = lambda obs: SimpleNamespace(rgb=np.zeros((4, 4, 3), np.uint8), depth=np.ones((4, 4)))
    c._detect = lambda rgb, T_BE=None: np.zeros((4, 2))
    T = make_pose(rot_z(0.3), [0.4, 0.1, 0.3])
    obs = SimpleNamespace(T_BE=T, t=0.0, calib={"hand": None})
    c._align(obs)
    assert not started and c.align_steps == 1
    # the goal: shifted by d in E, then turned by -0.6 deg about the pivot's z axis
    T1 = T @ make_pose(t=[0.0005, -0.0002, 0.0])
    pivot_w = T1[:3, :3] @ c.pivot_E + T1[:3, 3]
    np.testing.assert_allclose(c.goal[:3, :3] @ c.pivot_E + c.goal[:3, 3], pivot_w, atol=1e-12)
    np.testing.assert_allclose(c.goal[:3, :3], T[:3, :3] @ rot_z(np.deg2rad(-0.6)), atol=1e-12)
    assert c._align(obs) == "insert"
    assert c._trace["align_turn_deg"] == [0.6, 0.02]
    assert c._trace["align_shift_mm"] == pytest.approx([np.hypot(0.5, 0.2), 0.02])


@pytest.mark.parametrize("moved_mm, found_in_window, windowed, full_frame", [
    (1.0, True, True, False),    # a small move: the detector looks in the window round the last box only
    (5.0, True, False, True),    # the hand moved more than track_max_mm: the whole frame
    (1.0, False, True, True),    # nothing in the window: the whole frame after all
])
def test_track_box_looks_in_a_window_round_the_last_box_after_a_small_move(moved_mm, found_in_window, windowed,
                                                                           full_frame):
    import percept.control.ea_ctfvs as E
    from percept.models.obb_keypoint import Detection

    box = np.array([[100.0, 100.0], [160.0, 100.0], [160.0, 125.0], [100.0, 125.0]])  # 320 x 240 px
    windows = []

    def detector(small, threshold, window=None):
        windows.append(window)
        if window is not None and not found_in_window:
            return []
        return [Detection(0, 0.9, box.copy(), box.copy(), np.full(4, 2))]

    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(track_box=True)  # off by default
    c.detector, c.refiner, c.class_id = detector, None, 0
    c._last_box, c.n_detector = None, 0
    rgb = np.zeros((480, 640, 3), np.uint8)
    T0 = make_pose(t=[0.3, 0.0, 0.2])
    c._detect(rgb, T0)  # no last box: the whole frame
    assert windows == [None] and c.n_detector == 1
    windows.clear()
    corners = c._detect(rgb, T0 @ make_pose(t=[1e-3 * moved_mm, 0.0, 0.0]))
    np.testing.assert_allclose(corners, 2.0 * box)
    assert (windows[0] is not None) is windowed and (None in windows) is full_frame
    if windowed:  # (row, col, h, w) centred on the box (centre u 130, v 112.5), inside 320 x 240
        assert windows[0] == (int(round(112.5 - 64)), 130 - 80, 128, 160)


def test_the_detector_in_a_window_finds_the_whole_frames_box():
    """On the stored bottleneck images (shipped detector): the window round the box finds it
    within 3 px of the whole frame's box (320 x 240 px; the refiner then refines either, trained
    on boxes jittered by 8 px); a window outside the image is refused."""
    from pathlib import Path

    from percept.control.ea_ctfvs_coarse import bin2
    from percept.perception.learned import BoxKeypointDetector

    root = Path(__file__).resolve().parents[2]
    d = BoxKeypointDetector(root / "checkpoints/obb_keypoint.pt", "d435_wrist", threads=1)
    demos = np.load(root / "demos/ea_ctfvs.npz")
    for part in ("dsub_a1", "dsub_a2", "dsub_a3"):
        small = bin2(demos[f"{part}/rgb"])
        u, v = (demos[f"{part}/corners"] / 2).mean(0)
        window = (int(round(v - 64)), int(round(u - 80)), 128, 160)
        whole, win = d(small)[0], d(small, window=window)[0]
        assert np.abs(win.corners - whole.corners).max() < 3.0, part
        assert all(window[1] <= x <= window[1] + 160 for x in win.corners[:, 0])
    with pytest.raises(ValueError, match="window"):
        d(small, window=(200, 0, 128, 160))


def test_a_tracked_look_bins_only_the_window_and_finds_the_same_box():
    """_detect with a window bins only the window's pixels of the 640 x 480 frame: the same
    detection as the detector on the whole binned frame in that window (shipped detector)."""
    from pathlib import Path

    import percept.control.ea_ctfvs as E
    from percept.control.ea_ctfvs_coarse import bin2
    from percept.perception.learned import BoxKeypointDetector

    root = Path(__file__).resolve().parents[2]
    det = BoxKeypointDetector(root / "checkpoints/obb_keypoint.pt", "d435_wrist", threads=1)
    demos = np.load(root / "demos/ea_ctfvs.npz")
    seen = []
    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(track_box=True, any_class=True)
    c.detector = lambda small, thr, window=None: seen.append(small) or det(small, thr, window=window)
    c.refiner, c.class_id, c.n_detector = None, 0, 0
    T = make_pose(t=[0.3, 0.0, 0.2])
    for part in ("dsub_a1", "dsub_a3"):
        rgb = demos[f"{part}/rgb"]
        c._last_box, c.n_detector, seen[:] = None, 0, []
        first = c._detect(rgb, T)  # no last box: the whole frame, binned whole
        np.testing.assert_array_equal(seen[0], bin2(rgb))
        r, col, h, w = c._track_window((240, 320), T)
        tracked = c._detect(rgb, T)
        assert c.n_detector == 1 and len(seen) == 2  # the second look stayed in the window
        np.testing.assert_array_equal(seen[1][r:r + h, col:col + w], bin2(rgb)[r:r + h, col:col + w])
        ref = det(bin2(rgb), c.cfg.score_threshold, window=(r, col, h, w))[0]
        np.testing.assert_array_equal(tracked, 2.0 * ref.corners)
        assert np.abs(tracked - first).max() < 6.0  # 640 x 480 px


def test_damp_tilt_scales_the_swing_keeps_the_yaw_and_the_pivot_motion():
    """damp_tilt: gain 1 is the move itself; gain 0 leaves a pure turn about E's z (the move's
    twist) with the pivot moved where the move puts it; gain 0.5 halves the tool axis' tilt."""
    from percept.control.ea_ctfvs_align import damp_tilt
    from percept.geometry.so3 import mat_to_quat, rot_y

    def twist_deg(M):  # the swing-twist decomposition's turn about z
        q = mat_to_quat(M[:3, :3])
        return np.degrees(2 * np.arctan2(q[3], q[0]))

    def tilt_deg(M):
        return np.degrees(np.arccos(np.clip(M[2, 2], -1.0, 1.0)))

    pivot = np.array([0.0, 0.06, -0.136])
    R = rot_z(np.deg2rad(2.0)) @ rot_x(np.deg2rad(3.0)) @ rot_y(np.deg2rad(-1.5))
    D = make_pose(R, [0.4e-3, -0.3e-3, 0.2e-3])
    target = D[:3, :3] @ pivot + D[:3, 3]
    assert np.allclose(damp_tilt(D, pivot, 1.0), D)
    assert tilt_deg(D) > 3.0
    for g in (0.0, 0.5):
        Dg = damp_tilt(D, pivot, g)
        assert np.allclose(Dg[:3, :3] @ pivot + Dg[:3, 3], target, atol=1e-12)  # the pivot goes where D sends it
        assert abs(tilt_deg(Dg) - g * tilt_deg(D)) < 1e-6
        assert abs(twist_deg(Dg) - twist_deg(D)) < 1e-9
    assert np.allclose(damp_tilt(D, pivot, 0.0)[:3, :3], rot_z(np.deg2rad(twist_deg(D))))
