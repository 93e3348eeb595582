"""Labels agree with the rendered geometry."""
import cv2
import numpy as np
import pytest

from percept.data.labels import u16_to_depth
from percept.data.readers import DatasetReader
from percept.data.testing import tiny_dataset
from percept.geometry.camera import Intrinsics, project
from percept.geometry.se3 import inv_pose, make_pose, transform_points
from percept.geometry.so3 import euler_xyz_to_mat


def _K(meta) -> Intrinsics:
    k = meta["intrinsics"]
    return Intrinsics(k["fx"], k["fy"], k["cx"], k["cy"], k["width"], k["height"])


def _at(mask, uv):
    return mask[int(uv[1]), int(uv[0])]


def test_obb_keypoints_land_on_the_rendered_part(tiny_obb):
    r = DatasetReader(tiny_obb)
    K, classes = _K(r.meta), r.meta["classes"]
    n_checked = 0
    for i in range(len(r)):
        s = r[i]
        c = classes[int(s["class_id"])]
        assert c["part"] == ["dsub_a1", "dsub_a2", "dsub_a3"][i % 3]
        np.testing.assert_allclose(s["T_CH"], inv_pose(s["T_BC"]) @ s["T_BH"], atol=1e-12)
        uv = project(transform_points(s["T_CH"], np.array(c["corners_H"])), K)
        np.testing.assert_allclose(s["corners_uv"], uv, atol=1e-3)
        # The held part or a frame edge may hide much of the receptacle; what is seen is on the mask.
        assert s["mask"].sum() >= 8 or (s["corners_vis"] < 2).any(), f"sample {i}: mask of {s['mask'].sum()} px"
        near = cv2.dilate(s["mask"], np.ones((5, 5), np.uint8))  # corners lie on the mask's edge
        for uv_i, vis in zip(np.concatenate([s["corners_uv"], s["keypoints_uv"]]),
                             np.concatenate([s["corners_vis"], s["keypoints_vis"]])):
            if vis == 2:
                assert _at(near, uv_i), f"sample {i}: visible keypoint {uv_i} off the part's mask"
                n_checked += 1
            inside = 0 <= uv_i[0] < K.width and 0 <= uv_i[1] < K.height
            assert (vis > 0) == inside
        if s["keypoints_vis"][0] == 2:  # the hole centre projects inside the part
            assert _at(s["mask"], s["keypoints_uv"][0])
        depth = u16_to_depth(s["depth"])
        z_C = transform_points(s["T_CH"], np.zeros((1, 3)))[0, 2]
        seen = (s["mask"] > 0) & (depth > 0)  # the stored depth is noisy, with holes
        if seen.sum() >= 5:
            assert np.percentile(depth[seen], 10) < z_C + 0.004  # the top face is where the pose says
    assert n_checked >= 8 * 8 * 0.3  # a third of the views put keypoints off-frame or behind the held part


@pytest.fixture(scope="module")
def ring128(tmp_path_factory):  # grooves (2-5 mm) need more than the tiny 64 px to be resolved
    return tiny_dataset("ring_seg", tmp_path_factory.mktemp("ring128"), n=8, size=128)


def test_ring_labels_match_the_rendered_ring(ring128):
    r = DatasetReader(ring128)
    K, ring = _K(r.meta), r.meta["classes"][0]["ring"]
    assert len(ring["groove_angles"]) == 5
    for i in range(len(r)):
        s = r[i]
        m = s["mask"]
        assert m.sum() >= 60, f"sample {i}: ring mask of {m.sum()} px"
        T = s["T_CH"]
        np.testing.assert_allclose(s["normal_C"], T[:3, 2], atol=1e-6)
        assert s["normal_C"] @ -T[:3, 3] > 0  # the face looks at the camera
        # Outer-edge ellipse encloses the whole ring mask, inner ellipse holds none of it.
        ys, xs = np.nonzero(m)
        pts = np.stack([xs + 0.5, ys + 0.5], 1)

        def ell(e, p):
            cx, cy, a, b, ang = e
            d = p - [cx, cy]
            x = d[:, 0] * np.cos(ang) + d[:, 1] * np.sin(ang)
            y = -d[:, 0] * np.sin(ang) + d[:, 1] * np.cos(ang)
            return (x / a) ** 2 + (y / b) ** 2

        assert np.mean(ell(s["ellipse_outer"], pts) <= 1.15) > 0.98
        assert np.mean(ell(s["ellipse_inner"], pts) >= 0.85) > 0.98
        assert ell(s["ellipse_outer"], s["centre_uv"][None])[0] < 0.2  # centre pixel near the middle
        # Points mid-face between the grooves are on the mask; groove centres are not.
        mid = 0.5 * (ring["r_in"] + ring["r_out"])
        gaps = np.deg2rad([25, 90, 160, 220, 320])
        P = np.stack([mid * np.cos(gaps), mid * np.sin(gaps), np.full(5, ring["z"])], 1)
        on = [_at(m, uv) for uv in project(transform_points(T, P), K)]
        assert np.mean(on) >= 0.6
        assert all(not _at(m, uv) for uv, v in zip(s["groove_uv"], s["groove_vis"]) if v == 2)


def test_pose_pair_images_are_where_the_labels_say(tiny_pairs):
    r = DatasetReader(tiny_pairs)
    from percept.data.pose_pairs import PosePairsConfig

    cfg = PosePairsConfig()
    lim = np.concatenate([cfg.trans_range, np.deg2rad(cfg.rot_range_deg)])
    groups = []
    for i in range(len(r)):
        s = r[i]
        c = r.meta["classes"][int(s["class_id"])]
        p = s["perturb"]
        assert np.all(np.abs(p) <= lim + 1e-12)
        T_star = np.array(c["T_HE_bottleneck"])
        np.testing.assert_allclose(s["T_HE"], T_star @ make_pose(euler_xyz_to_mat(*p[3:]), p[:3]), atol=1e-12)
        np.testing.assert_allclose(s["T_HC"], s["T_HE"] @ np.array(c["T_EC"]), atol=1e-9)
        np.testing.assert_allclose(s["T_BE"], s["T_BH"] @ s["T_HE"], atol=1e-12)
        assert s["obb_mask"].sum() >= 40
        assert _at(s["obb_mask"], s["keypoints_uv"][0])
        groups.append((int(s["class_id"]), int(s["distractor_group"])))
    for cid in range(3):  # every other image of each part has distractors
        g = [d for c, d in groups if c == cid]
        assert sum(g) == len(g) // 2 and g[:2] == [0, 1][:len(g)]


def test_pose_pairs_seg_mask_covers_the_obb(tmp_path):
    root = tiny_dataset("pose_pairs", tmp_path, n=4, shard_size=4, seg_mask=True)
    r = DatasetReader(root)
    for i in range(len(r)):
        s = r[i]
        inter = (s["mask"] & s["obb_mask"]).sum()
        assert inter >= 0.5 * s["obb_mask"].sum()  # the top face is part (where the held part does not hide it)


def test_bottleneck_view_centres_the_receptacle(tiny_pairs):
    """At the bottleneck pose the receptacle is in the middle of the wrist camera's image."""
    meta = DatasetReader(tiny_pairs).meta
    K = _K(meta)
    for c in meta["classes"]:
        T_HC = np.array(c["T_HE_bottleneck"]) @ np.array(c["T_EC"])
        uv = project(transform_points(inv_pose(T_HC), np.zeros((1, 3))), K)[0]
        assert np.hypot(uv[0] - K.cx, uv[1] - K.cy) < 0.05 * K.width
        assert 0.15 <= T_HC[2, 3] <= 0.30  # above the depth camera's 12 cm minimum range
