"""Part geometry in percept.sim.parts: keypoints, ring geometry, bottleneck poses."""
from types import SimpleNamespace

import numpy as np
import pytest

from percept.geometry.se3 import inv_pose
from percept.sim.parts import make_part, part_names
from percept.sim.parts.keypoints import part_keypoints, ring_geometry
from percept.sim.parts.poses import bottleneck_pose


@pytest.mark.parametrize("name", [n for n in part_names() if n != "user_mesh"])
def test_declared_keypoints_lie_on_the_receptacle_top_face(name):
    part = make_part(name)
    corners, kps, derived = part_keypoints(part)
    assert corners.shape == (4, 3) and kps.shape == (4, 3) and not derived
    assert np.allclose(kps[0], part.keypoints_H["hole_centre"])
    # kp1 on +x, kp2 on +y, kp3 on -x of the hole centre.
    d = kps[1:] - kps[0]
    assert d[0, 0] > 0 and d[1, 1] > 0 and d[2, 0] < 0


def test_keypoints_are_derived_from_corners_when_not_declared():
    c = {f"corner{i}": p for i, p in enumerate([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)])}
    part = SimpleNamespace(name="fake", keypoints_H={**c, "hole_centre": (0.1, 0.0, 0.0)})
    corners, kps, derived = part_keypoints(part)
    assert derived
    assert np.allclose(kps, [(0.1, 0, 0), (1, 0, 0), (0, 1, 0), (-1, 0, 0)])
    with pytest.raises(ValueError, match="corner3"):
        part_keypoints(SimpleNamespace(name="fake", keypoints_H={k: v for k, v in c.items() if k != "corner3"}))


def test_ring_geometry_of_the_ring_connector():
    part = make_part("ring_connector")
    g = ring_geometry(part)
    p = part.params
    assert g["r_in"] == pytest.approx(p["ring_inner_radius"]) and g["r_out"] == pytest.approx(p["ring_outer_radius"])
    assert g["r_groove"] == pytest.approx(p["ring_inner_radius"] + p["groove_depth"] / 2)
    assert np.allclose(np.rad2deg(g["groove_angles"]), p["groove_angles_deg"])
    # The declared groove keypoints sit at the groove angles.
    for i, a in enumerate(g["groove_angles"]):
        v = np.asarray(part.keypoints_H[f"groove{i}"])
        assert np.arctan2(v[1], v[0]) % (2 * np.pi) == pytest.approx(a % (2 * np.pi), abs=1e-9)


def test_ring_geometry_falls_back_to_the_feature_mesh_radii():
    t = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    V = np.concatenate([np.stack([r * np.cos(t), r * np.sin(t), np.full(16, 0.002)], 1) for r in (0.01, 0.02)])
    vis = [SimpleNamespace(label="receptacle_feature", mesh=SimpleNamespace(vertices=V))]
    part = SimpleNamespace(name="fake", params={}, receptacle=SimpleNamespace(visuals=vis))
    g = ring_geometry(part)
    assert (g["r_in"], g["r_out"], g["r_groove"], g["z"]) == pytest.approx((0.01, 0.02, 0.015, 0.002))
    assert g["groove_angles"].shape == (0,)
    with pytest.raises(ValueError, match="receptacle_feature"):
        ring_geometry(make_part("dsub_a1"))


@pytest.mark.parametrize("name", ["dsub_a1", "square_peg_square_hole"])
def test_bottleneck_pose_is_the_seated_pose_lifted_and_turned(name):
    part = make_part(name)
    T_seated = part.T_HO_seated @ part.grasp.T_OG
    T = bottleneck_pose(part, 0.12, 30.0)
    assert T[:3, 3] - T_seated[:3, 3] == pytest.approx([0, 0, 0.12])
    T_rel = inv_pose(T_seated) @ T
    assert np.arctan2(T_rel[1, 0], T_rel[0, 0]) == pytest.approx(np.deg2rad(30.0))
    assert T_rel[2, 2] == pytest.approx(1.0)
    assert np.allclose(bottleneck_pose(part, 0.0, 0.0), T_seated)
