"""EA-CTFVS pieces without the networks: keypoint frame from a box and depth, binning, the
bottleneck file."""
import numpy as np
import pytest

from percept.control.ea_ctfvs_bottleneck import Bottleneck, load_bottleneck, save_bottleneck
from percept.control.ea_ctfvs_coarse import CoarseFailure, bin2, image_keypoints, keypoint_frame, quad_pixels
from percept.data.labels import polygon_mask
from percept.geometry.camera import Intrinsics
from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x, rot_z

K = Intrinsics(337.2, 433.0, 320.0, 240.0, 640, 480)


def scene(T_CF, half=(0.02, 0.008), noise=0.0, seed=0):
    """A rectangular face (half sizes along its x, y) at pose T_CF in front of a table 30 mm
    behind it: depth image (480, 640) and the face's projected corners (c0..c3 as the labels:
    -x-y, +x-y, +x+y, -x+y)."""
    rng = np.random.default_rng(seed)
    hx, hy = half
    corners_F = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]])
    P = (T_CF[:3, :3] @ corners_F.T).T + T_CF[:3, 3]
    uv = np.stack([K.fx * P[:, 0] / P[:, 2] + K.cx, K.fy * P[:, 1] / P[:, 2] + K.cy], 1)
    v, u = np.mgrid[0:480, 0:640]
    rays = np.stack([(u + 0.5 - K.cx) / K.fx, (v + 0.5 - K.cy) / K.fy, np.ones_like(u, float)], -1)
    n, p0 = T_CF[:3, 2], T_CF[:3, 3]
    s_face = (n @ p0) / (rays @ n)
    table = T_CF[:3, 3] + 0.03 * n * np.sign(n[2])
    s_tab = (n @ table) / (rays @ n)
    inside = polygon_mask(uv, 480, 640).astype(bool)
    depth = np.where(inside, s_face, s_tab) * rays[..., 2]
    depth = depth + noise * rng.standard_normal(depth.shape)
    depth[rng.random(depth.shape) < 0.02] = 0.0
    return depth.astype(np.float32), uv


@pytest.mark.parametrize("tilt", [0.0, 8.0])
def test_keypoint_frame_recovers_the_face_pose(tilt):
    # the face looks at the camera (its z towards -C z), tilted and yawed
    T_CF = make_pose(rot_x(np.pi + np.deg2rad(tilt)) @ rot_z(0.4), [0.01, -0.02, 0.22])
    depth, uv = scene(T_CF, noise=0.001)
    kf = keypoint_frame(uv, depth, K)
    np.testing.assert_allclose(kf.T_CK[:3, 3], T_CF[:3, 3], atol=3e-4)  # the box centre, in 3-D
    # 1 mm depth noise over the 13 mm-wide (shrunk) face limits the tilt to ~1 deg: plenty for
    # a coarse stage whose job is to land inside the fine net's +-5 deg range
    np.testing.assert_allclose(kf.T_CK[:3, :3], T_CF[:3, :3], atol=np.deg2rad(1.5))
    exact = keypoint_frame(uv, scene(T_CF, noise=0.0)[0], K)
    np.testing.assert_allclose(exact.T_CK, T_CF, atol=1e-6)
    assert kf.inliers > 500
    # stride 2 (the final alignment's looks): a quarter of the pixels, the same frame
    half = keypoint_frame(uv, depth, K, stride=2)
    assert 0.2 * kf.inliers < half.inliers < 0.3 * kf.inliers
    np.testing.assert_allclose(half.T_CK[:3, 3], T_CF[:3, 3], atol=4e-4)
    np.testing.assert_allclose(keypoint_frame(uv, scene(T_CF, noise=0.0)[0], K, stride=2).T_CK, T_CF, atol=1e-6)


def test_keypoints_are_the_centre_and_two_edge_midpoints():
    c = np.array([[0, 0], [4, 0], [4, 2], [0, 2]], float)
    np.testing.assert_allclose(image_keypoints(c), [[2, 1], [4, 1], [2, 2]])


def test_no_depth_inside_the_box_is_a_coarse_failure():
    T_CF = make_pose(rot_x(np.pi), [0.0, 0.0, 0.22])
    depth, uv = scene(T_CF)
    with pytest.raises(CoarseFailure, match="depth returns"):
        keypoint_frame(uv, np.zeros_like(depth), K)
    with pytest.raises(CoarseFailure, match="not finite"):
        keypoint_frame(np.full((4, 2), np.nan), depth, K)


def test_quad_pixels_match_the_dataset_mask():
    rng = np.random.default_rng(1)
    for _ in range(20):
        c = np.array([30, 20]) + rng.uniform(-1, 1, 2) * 5 + np.array(
            [[-10, -6], [12, -5], [9, 7], [-11, 6]]) @ np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
        v, u = quad_pixels(c, 40, 60)
        m = np.zeros((40, 60), np.uint8)
        m[v, u] = 1
        assert np.all(polygon_mask(c, 40, 60)[v, u] == 1)  # inside the dataset's (more generous) mask
        x, y = c[:, 0], c[:, 1]
        area = 0.5 * abs(x @ np.roll(y, -1) - y @ np.roll(x, -1))
        perimeter = np.linalg.norm(np.roll(c, -1, 0) - c, axis=1).sum()
        assert abs(m.sum() - area) <= 0.5 * perimeter  # centre sampling: off by at most the edge band


def test_bin2_is_a_2x2_box_average():
    a = np.arange(4 * 6 * 3, dtype=np.uint8).reshape(4, 6, 3)
    b = bin2(a)
    assert b.shape == (2, 3, 3) and b.dtype == np.uint8
    assert b[0, 0, 0] == np.rint(np.mean(a[:2, :2, 0]))
    with pytest.raises(ValueError, match="even"):
        bin2(a[:3])


def test_bin2_uint8_rounds_exactly_as_the_float_mean():
    # every remainder of the 2 x 2 sum (0-3, halves to even) and the 255 end
    rng = np.random.default_rng(1)
    a = np.concatenate([rng.integers(0, 256, (64, 80, 3)), np.full((2, 80, 3), 255)]).astype(np.uint8)
    want = np.rint(a.reshape(33, 2, 40, 2, 3).astype(np.float64).mean((1, 3))).astype(np.uint8)
    np.testing.assert_array_equal(bin2(a), want)
    half = np.array([[1, 2], [0, 0]], np.uint8)  # sums 3 / 4 = 0.75 ... and 2 / 4 = 0.5 -> 0 (even)
    assert bin2(half)[0, 0] == 1 and bin2(np.array([[1, 1], [0, 0]], np.uint8))[0, 0] == 0
    assert bin2(np.array([[3, 3], [0, 0]], np.uint8))[0, 0] == 2  # 1.5 -> 2 (even)


def test_bottleneck_file_round_trip_and_errors(tmp_path):
    p = tmp_path / "bn.npz"
    with pytest.raises(FileNotFoundError, match="ea_ctfvs_capture"):
        load_bottleneck(p, "dsub_a1")
    rgb = np.random.default_rng(0).integers(0, 255, (8, 10, 3), dtype=np.uint8)
    for part in ("dsub_a1", "dsub_a2"):
        save_bottleneck(p, Bottleneck(part, rgb, np.ones((4, 2)), np.eye(4), 2 * np.eye(4), 0.12, {"camera_preset": "d435_wrist"}))
    save_bottleneck(p, Bottleneck("dsub_a1", rgb[::-1].copy(), np.zeros((4, 2)), np.eye(4), np.eye(4), 0.1, {}))
    a1, a2 = load_bottleneck(p, "dsub_a1"), load_bottleneck(p, "dsub_a2")
    assert np.array_equal(a1.rgb, rgb[::-1]) and a1.height == 0.1  # replaced
    assert np.array_equal(a2.rgb, rgb) and a2.height == 0.12 and a2.camera_preset == "d435_wrist"  # kept
    with pytest.raises(KeyError, match="no bottleneck of part 'dsub_a3'"):
        load_bottleneck(p, "dsub_a3")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable bottleneck file"):
        load_bottleneck(tmp_path / "bad.npz", "dsub_a1")


def test_icp_recovers_a_pose_from_a_near_start_and_kabsch_is_exact():
    from percept.control.icp import icp, kabsch
    from percept.geometry.se3 import pose_error

    rng = np.random.default_rng(0)
    tmpl = np.concatenate([rng.uniform([-0.02, -0.01, 0], [0.02, 0.01, 0], (400, 3)),
                           rng.uniform([-0.005, -0.004, -0.006], [0.005, 0.004, -0.006], (100, 3))])  # a face and a pocket floor
    tmpl[:200, 2] += 0.004 * (tmpl[:200, 0] > 0)  # a step, so yaw and x are observable
    T = make_pose(rot_z(0.2), [0.1, -0.05, 0.02])
    scene = tmpl @ T[:3, :3].T + T[:3, 3] + 2e-4 * rng.standard_normal(tmpl.shape)
    scene = np.concatenate([scene, rng.uniform(-0.3, 0.3, (300, 3))])  # clutter
    np.testing.assert_allclose(kabsch(tmpl, tmpl @ T[:3, :3].T + T[:3, 3]), T, atol=1e-9)
    res = icp(tmpl, scene, make_pose(rot_z(0.15), [0.103, -0.047, 0.02]))
    d, a = pose_error(res.T_BH, T)
    assert d < 1e-3 and a < np.deg2rad(1.0) and res.inliers > 0.9
    far = icp(tmpl, scene, make_pose(rot_z(0.2 + np.pi), [0.2, 0.1, 0.02]))  # a start far off fails
    assert pose_error(far.T_BH, T)[0] > 0.01


def test_polarity_check_tells_a_half_turned_box():
    from percept.control.ea_ctfvs_coarse import polarity_check

    rng = np.random.default_rng(3)
    img = np.full((200, 240, 3), 90, np.uint8)
    box = np.array([[100.0, 60.0], [140.0, 60.0], [140.0, 140.0], [100.0, 140.0]])
    patch = rng.integers(0, 255, (80, 40, 1), dtype=np.uint8).repeat(3, 2)
    patch[:20] = 250  # a bright end: the polarity
    img[60:140, 100:140] = patch
    turned = img.copy()
    turned[60:140, 100:140] = patch[::-1, ::-1]
    shifted = np.roll(img, (3, -2), (0, 1))
    assert polarity_check(turned, box, img, box)[0] is True
    assert polarity_check(img, box, img, box)[0] is False
    ok, ncc, ncc_t = polarity_check(shifted, box + [-2, 3], img, box)
    assert ok is False and ncc > 0.9 > ncc_t


def test_box_aligned_ncc_scores_the_same_polarity_above_the_half_turn():
    import cv2

    from percept.control.ea_ctfvs_polarity import box_aligned_ncc, box_axis

    rng = np.random.default_rng(4)
    ref = np.full((200, 240, 3), 90, np.uint8)
    box = np.array([[100.0, 60.0], [140.0, 60.0], [140.0, 140.0], [100.0, 140.0]])
    patch = cv2.GaussianBlur(rng.integers(0, 255, (80, 40), dtype=np.uint8), (5, 5), 1.5)[..., None].repeat(3, 2)
    patch[:15] = 240  # a bright end: the polarity
    ref[60:140, 100:140] = patch
    # the live view: the same scene rotated by 7 deg and scaled by 1.05 about (120, 100), moved
    M = cv2.getRotationMatrix2D((120.0, 100.0), 7.0, 1.05)
    M[:, 2] += [6.0, -4.0]
    live = cv2.warpAffine(ref, M, (240, 200), borderValue=(90, 90, 90))
    live_box = box @ M[:, :2].T + M[:, 2]
    half = cv2.getRotationMatrix2D(tuple(live_box.mean(0)), 180.0, 1.0)
    live_turned = cv2.warpAffine(live, half, (240, 200), borderValue=(90, 90, 90))
    turned_box = live_box @ half[:, :2].T + half[:, 2]  # the same box, its corner order turned
    right = box_aligned_ncc(live, live_box, ref, box)
    wrong = box_aligned_ncc(live_turned, turned_box, ref, box)
    assert right > 0.9 and wrong < 0.5
    # the box's own corner order (its polarity) does not enter the alignment
    assert box_aligned_ncc(live, np.roll(live_box, 2, 0), ref, box) == pytest.approx(right, abs=1e-6)
    assert box_axis(box)[1] == pytest.approx(80.0)


def test_select_box_takes_the_best_of_the_task_class_or_of_any():
    from percept.control.ea_ctfvs import select_box
    from percept.models.obb_keypoint import Detection

    dets = [Detection(1, 0.8, np.zeros((4, 2)), np.zeros((4, 2)), np.zeros(4, int)),
            Detection(2, 0.5, np.ones((4, 2)), np.zeros((4, 2)), np.zeros(4, int))]
    assert select_box(dets, 2, any_class=False) is dets[1]
    assert select_box(dets, 2, any_class=True) is dets[0]
    assert select_box(dets, 0, any_class=False) is None
    assert select_box([], 0, any_class=True) is None


def test_turn_axis_about_keeps_the_pivot_and_takes_the_tool_axis_onto_the_taught_one():
    from percept.control.ea_ctfvs import turn_axis_about
    from percept.geometry.so3 import euler_xyz_to_mat, rot_z

    T = make_pose(euler_xyz_to_mat(0.02, -0.03, 0.0) @ rot_z(0.7), [0.40, -0.10, 0.30])
    pivot = np.array([0.0, 0.0, -0.136])
    up = np.array([0.0, 0.0, 1.0])
    out = turn_axis_about(T, up, pivot)
    np.testing.assert_allclose(out[:3, 2], up, atol=1e-12)
    np.testing.assert_allclose(out[:3, :3] @ pivot + out[:3, 3], T[:3, :3] @ pivot + T[:3, 3], atol=1e-12)
    # the smallest turn: the tool keeps its yaw (x axis stays in the same vertical plane, nearly)
    assert abs(np.arctan2(out[1, 0], out[0, 0]) - 0.7) < 0.01
    # the TCP moved by the lever arm of the ~2 deg tilt about the pivot 13.6 cm away
    assert 3e-3 < np.linalg.norm(out[:3, 3] - T[:3, 3]) < 1e-2
    np.testing.assert_allclose(turn_axis_about(out, up, pivot), out, atol=1e-12)


def test_image_rotation_finds_the_turn_of_a_textured_box():
    import cv2

    from percept.control.ea_ctfvs_polarity import image_rotation

    rng = np.random.default_rng(6)
    ref = np.full((200, 240, 3), 90, np.uint8)
    patch = cv2.GaussianBlur(rng.integers(0, 255, (80, 40), dtype=np.uint8), (5, 5), 1.5)[..., None].repeat(3, 2)
    ref[60:140, 100:140] = patch
    box = np.array([[100.0, 60.0], [140.0, 60.0], [140.0, 140.0], [100.0, 140.0]])
    for a in (-1.5, 0.0, 2.0):
        live = cv2.warpAffine(ref, cv2.getRotationMatrix2D((120.0, 100.0), a, 1.0), (240, 200), borderValue=(90, 90, 90))
        found, ncc = image_rotation(live, ref, box)
        assert found == pytest.approx(-a, abs=0.11) and ncc > 0.95  # the turn that undoes it


def test_box_yaw_source_has_the_image_rotations_sign(monkeypatch):
    """yaw_source=box measures the same angle as the image-rotation search on one turned image:
    the live box's edge angle against the stored box's, so both turn the hand the same way."""
    from types import SimpleNamespace

    import cv2

    import percept.control.ea_ctfvs as E
    from percept.control.ea_ctfvs_bottleneck import Bottleneck
    from percept.control.ea_ctfvs_polarity import image_rotation

    rng = np.random.default_rng(6)
    ref = np.full((200, 240, 3), 90, np.uint8)
    ref[60:140, 100:140] = cv2.GaussianBlur(rng.integers(0, 255, (80, 40), dtype=np.uint8), (5, 5), 1.5)[..., None].repeat(3, 2)
    box = np.array([[100.0, 60.0], [140.0, 60.0], [140.0, 140.0], [100.0, 140.0]])
    M = cv2.getRotationMatrix2D((120.0, 100.0), 1.5, 1.0)
    live = cv2.warpAffine(ref, M, (240, 200), borderValue=(90, 90, 90))
    live_box = np.c_[box, np.ones(4)] @ M.T
    c = object.__new__(E.EaCtfvsController)
    c.cfg = E.EaCtfvsConfig(yaw_refine=1, yaw_source="box")
    c.bn = Bottleneck("dsub_a1", ref, box, np.eye(4), np.eye(4), 0.12, {})
    c.pivot_E = np.array([0.0, 0.0, -0.136])
    c._trace, c.setpoint, c.yaw_steps, c.phase = {}, np.eye(4), 0, "yaw"
    c._frame = lambda obs: SimpleNamespace(rgb=live)
    c._detect = lambda rgb: np.roll(live_box, -2, 0)  # the half-turned order measures the same angle
    c._yaw(SimpleNamespace(T_BE=np.eye(4), t=0.0))
    (measured,) = c._trace["yaw_image_deg"]
    assert measured == pytest.approx(image_rotation(live, ref, box)[0], abs=0.11)
    assert measured == pytest.approx(-1.5, abs=1e-6)
