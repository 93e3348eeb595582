"""Ring features (Yan et al., seed 002): synthetic rings with known answers, the stored rendered
desired image against its ground truth, groove matching over every rotation, failures."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from percept.geometry.camera import Intrinsics, project
from percept.geometry.so3 import rot_x, rot_y, rot_z
from percept.perception.ring_features import NoRing, FeatureConfig, match_grooves, ring_features, synthetic_ring, wrap
from percept.perception.ring_rotation import refine_rotation

ROOT = Path(__file__).resolve().parents[2]
K = Intrinsics(321.3, 288.7, 96.0, 62.5, 192, 125)  # yan_gocator at scale 0.1 (non-square pixels)
GROOVES = np.array([10.26, 39.06, 138.60, 174.96, 270.54])
FACING = np.diag([1.0, -1.0, -1.0])  # R_CH: H's z towards the camera, H's x along x_C


def _image_angles(R_CH, t_C, deg, r=0.0181):
    """Directions (normalised image coordinates, from the projected centre) of ring points."""
    a = np.deg2rad(np.asarray(deg, float))
    P = (R_CH @ np.stack([r * np.cos(a), r * np.sin(a), np.zeros_like(a)])).T + t_C
    return np.arctan2(P[:, 1] / P[:, 2] - t_C[1] / t_C[2], P[:, 0] / P[:, 2] - t_C[0] / t_C[2])


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (8.0, -5.0), (-12.0, 10.0)])
def test_synthetic_tilted_ring_centre_normal_depth_and_grooves(tilt):
    R = rot_x(np.deg2rad(tilt[0])) @ rot_y(np.deg2rad(tilt[1])) @ FACING @ rot_z(np.deg2rad(25.0))
    t = np.array([0.004, -0.003, 0.19])
    prob, depth = synthetic_ring(K, 0.19, 0.017, 0.0215, GROOVES, groove_w_deg=10.0, R_CH=R, t_C=t, supersample=4)
    f = ring_features(prob, depth, K)
    uv = project(t[None], K)[0]
    # px: the centres of the projected circles are not the projected centre (perspective,
    # ~(r / z)^2 tan(tilt) f: 0.6 px at 9 deg, 1.1 px at 16 deg); the servo compares like with like
    assert np.hypot(*(f.centre_uv - uv)) < 0.15 + 0.08 * np.hypot(*tilt)
    n_true = -R[:, 2]  # away from the camera
    assert np.rad2deg(np.arccos(np.clip(f.normal_C @ n_true, -1, 1))) < 0.2
    assert abs(f.z - t[2]) < 2e-4
    assert len(f.groove_angles) == 5
    true = _image_angles(R, t, GROOVES)
    delta, n = match_grooves(f.groove_angles, true)
    assert n == 5 and abs(np.rad2deg(delta)) < 0.5


def test_theta_signs_follow_the_camera_rotation():
    """A camera turned by +a about x_C sees n_y = sin(a), theta_x = -a: eq. 8's +k2 (theta_c -
    theta_d) is then the rotation -k2 a that undoes it (likewise for y)."""
    a = np.deg2rad(6.0)
    for R_cam, key in ((rot_x(a), "theta_x"), (rot_y(a), "theta_y")):
        R = R_cam.T @ FACING  # the ring seen from the turned camera
        prob, depth = synthetic_ring(K, 0.19, 0.017, 0.0215, GROOVES, R_CH=R, t_C=R_cam.T @ [0, 0, 0.19], supersample=4)
        f = ring_features(prob, depth, K)
        assert getattr(f, key) == pytest.approx(-a, abs=np.deg2rad(0.3))


def test_rendered_desired_image_matches_its_ground_truth():
    """The stored desired image (rendered, U-Net) against the capture's true T_HC: centre,
    normal, depth, and every groove found matched to a true one with the rotation between the
    two sets under 1.5 deg, at most one of the five missed (the shipped U-Net's probability at the groove at 0 deg reads 0.52 here, against
    the 0.5 threshold; over the ring_seg test split both this and the previous U-Net find 95 % of
    the visible grooves, and hybrid VS on this desired image inserted 100/100 and 99/100)."""
    from percept.perception.learned import RingSegmenter

    meta = json.loads((ROOT / "demos/hybrid_vs/ring_connector.json").read_text())
    z = np.load(ROOT / "demos/hybrid_vs" / meta["image"])
    k = z["K"]
    Kd = Intrinsics(k[0], k[1], k[2], k[3], int(k[4]), int(k[5]))
    seg = RingSegmenter(ROOT / "checkpoints/unet_ring.pt", camera_preset="yan_gocator", threads=1)
    f = ring_features(seg(z["rgb"]).probability, z["depth"], Kd)
    T_CH = np.linalg.inv(np.array(meta["truth"]["T_HC"]))
    uv = project(T_CH[:3, 3][None], Kd)[0]
    assert np.hypot(*(f.centre_uv - uv)) < 1.0  # px; measured 0.5 (the mask's v edge bias)
    assert np.rad2deg(np.arccos(np.clip(f.normal_C @ -T_CH[:3, 2], -1, 1))) < 0.5
    assert abs(f.z - T_CH[2, 3]) < 5e-4
    true = _image_angles(T_CH[:3, :3], T_CH[:3, 3], GROOVES)
    delta, n = match_grooves(f.groove_angles, true)
    assert n == len(f.groove_angles) >= 4 and abs(np.rad2deg(delta)) < 1.5


@pytest.mark.parametrize("extra,drop", [(False, None), (True, None), (False, 0), (False, 1), (False, 2), (False, 3), (False, 4)])
def test_groove_matching_recovers_every_rotation_with_wrap_around(extra, drop):
    rng = np.random.default_rng(0)
    d = np.deg2rad(GROOVES)
    for rot in np.arange(-180.0, 180.0, 7.5):
        c = wrap(d + np.deg2rad(rot) + np.deg2rad(rng.normal(0.0, 0.3, 5)))
        if drop is not None:
            c = np.delete(c, drop)
        if extra:
            c = np.r_[c, wrap(d[1] + np.deg2rad(rot + 50.0))]  # a spurious dark spot on a land
        delta, n = match_grooves(c, d)
        assert abs(np.rad2deg(wrap(delta - np.deg2rad(rot)))) < 0.6, rot
        assert n == (4 if drop is not None else 5)


def test_the_seed_grooves_are_nearly_symmetric_under_230_degrees():
    """Found here: turned by ~230 deg, four of the seed's five grooves land within 6 deg of
    another groove, so the match relies on the fifth groove and on small residuals."""
    d = np.deg2rad(GROOVES)
    res = np.abs(wrap(d[None, :] - (d[:, None] + np.deg2rad(230.0)))).min(axis=1)
    assert (res < np.deg2rad(6.0)).sum() == 4
    for rot in np.arange(15.0, 346.0, 0.5):  # outside the tolerance around 0, never all five
        hits = np.abs(wrap(d[None, :] - (d[:, None] + np.deg2rad(rot)))).min(axis=1) < np.deg2rad(8.0)
        assert hits.sum() <= 4, rot


def test_no_ring_and_no_hole_raise_with_the_reason():
    empty = np.zeros((K.height, K.width), np.float32)
    with pytest.raises(NoRing, match="no ring pixels"):
        ring_features(empty, empty, K)
    disc = empty.copy()
    vv, uu = np.mgrid[:K.height, :K.width]
    disc[(uu - 96) ** 2 + (vv - 62) ** 2 < 30 ** 2] = 1.0
    with pytest.raises(NoRing, match="no inner contour"):
        ring_features(disc, np.full_like(disc, 0.2), K)
    prob, _ = synthetic_ring(K, 0.19, 0.017, 0.0215, GROOVES, supersample=2)
    with pytest.raises(NoRing, match="depth"):
        ring_features(prob, np.zeros_like(prob), K)
    with pytest.raises(NoRing, match="area"):
        ring_features(prob, None, K, FeatureConfig(min_area_px=10_000))


def test_refine_rotation_recovers_small_turns():
    """Area-sampled synthetic rings turned by 0-0.5 deg about the optical axis and shifted by a
    fraction of a pixel: the registration recovers the turn within 0.03 deg; a coarse start
    5 deg off is refused (None). (On these ideal probability maps the groove angles are as
    good; on rendered frames through the U-Net they are not: benchmarks/hybrid_vs.py.)"""
    R0, t0 = FACING @ rot_z(np.deg2rad(25.0)), np.array([0.002, -0.001, 0.19])
    kw = dict(groove_w_deg=10.0, supersample=4)
    prob_d, depth_d = synthetic_ring(K, 0.19, 0.017, 0.0215, GROOVES, R_CH=R0, t_C=t0, **kw)
    des = ring_features(prob_d, depth_d, K)
    worst = 0.0
    for i, turn in enumerate([0.07, 0.3, -0.5]):
        # a turn of the camera about its axis: the ring turns by -turn in C
        R = rot_z(np.deg2rad(-turn)) @ R0
        t = rot_z(np.deg2rad(-turn)) @ (t0 + [1e-4 * i, -6e-5 * i, 0.0])
        prob, depth = synthetic_ring(K, 0.19, 0.017, 0.0215, GROOVES, R_CH=R, t_C=t, **kw)
        f = ring_features(prob, depth, K)
        coarse, _ = match_grooves(f.groove_angles, des.groove_angles)
        fine = refine_rotation(255 * prob, 255 * prob_d, f, des, K, coarse)
        assert fine is not None
        # the image turns by -turn about the optical axis: current ~ desired - turn
        worst = max(worst, abs(np.rad2deg(fine) + turn))
        if i == 1:
            assert refine_rotation(255 * prob, 255 * prob_d, f, des, K, coarse + np.deg2rad(5.0)) is None
    assert worst < 0.03, worst
