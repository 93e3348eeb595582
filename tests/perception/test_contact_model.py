"""Voxelmap-pointshell contact model (percept/perception/contact_model.py) on the DLR parts."""
import numpy as np
import pytest

from percept.perception.contact_model import CONTACT, INVALID, NO_CONTACT, ContactModel
from percept.sim.parts import dlr


@pytest.fixture(scope="module")
def round_model():
    return ContactModel.from_part(dlr.round_peg_round_hole())


@pytest.fixture(scope="module")
def square_model():
    return ContactModel.from_part(dlr.square_peg_square_hole())


def _peg_at(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def _one(model, T_BO, p_BH=(0.0, 0.0, 0.0)):
    r = model.evaluate(T_BO, np.array([p_BH]))
    return r.distance[0], r.cls[0], r.wrench[0]


def test_voxel_map_matches_the_square_block_near_its_surfaces(square_model):
    vm = square_model.voxmap
    # (point in H, exact signed distance): above the top face, inside the wall, in the hole
    cases = [((0.047, 0.003, 0.0015), 0.0015), ((0.047, 0.003, -0.001), -0.001),
             ((0.0395, 0.0, -0.03), 0.0005), ((0.0405, 0.0, -0.03), -0.0005),
             ((0.0, 0.0, -0.0585), 0.0015)]
    for p, d in cases:
        assert vm.lookup(np.array(p)) == pytest.approx(d, abs=2e-5), p


def test_apart_gives_no_contact_and_zero_wrench(round_model):
    d, cls, w = _one(round_model, _peg_at(0.0, 0.0, 0.01))
    assert cls == NO_CONTACT and d < 0
    assert np.all(w == 0)
    # centred in the hole, 20 mm in: 0.1 mm radial clearance, still no contact
    d, cls, w = _one(round_model, _peg_at(0.0, 0.0, -0.02))
    assert cls == NO_CONTACT and -0.3e-3 < d < 0
    assert np.all(w == 0)


@pytest.mark.parametrize("model_name", ["round_model", "square_model"])
def test_peg_pressed_on_the_top_is_pushed_along_plus_z(model_name, request):
    model = request.getfixturevalue(model_name)
    # 30 mm off the axis the peg's face overhangs the top face of the block
    d, cls, w = _one(model, _peg_at(0.03, 0.0, -0.3e-3))
    assert cls == CONTACT and d == pytest.approx(0.3e-3, abs=0.05e-3)
    F = w[:3]
    assert F[2] / np.linalg.norm(F) > 0.99
    # the contact stiffness: 25000 N/m at about the penetration
    assert F[2] == pytest.approx(25000 * 0.3e-3, rel=0.2)
    # the same pose with the hole rotated into B: the force follows H's +z, expressed in O
    R = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])  # H's z is B's y
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = R @ np.array([0.03, 0.0, -0.3e-3])
    w_rot = model.evaluate(T, np.zeros((1, 3)), R_BH=R).wrench[0]
    assert np.allclose(w_rot, w, atol=1e-3)


@pytest.mark.parametrize("model_name,offset,wall_normal", [
    ("round_model", (0.3e-3, 0.0), (-1.0, 0.0)),
    ("round_model", (0.0, -0.3e-3), (0.0, 1.0)),
    ("square_model", (0.0, 0.3e-3), (0.0, -1.0)),
])
def test_peg_touching_a_hole_wall_is_pushed_away_from_it(model_name, offset, wall_normal, request):
    model = request.getfixturevalue(model_name)
    d, cls, w = _one(model, _peg_at(offset[0], offset[1], -0.02))
    assert cls == CONTACT and d > 0
    F = w[:3]
    away = np.array([*wall_normal, 0.0])
    assert F @ away / np.linalg.norm(F) > 0.95


def test_deep_interpenetration_is_invalid(round_model):
    assert _one(round_model, _peg_at(0.03, 0.0, -5e-3))[1] == INVALID  # 5 mm into the top face
    assert _one(round_model, _peg_at(4e-3, 0.0, -0.02))[1] == INVALID  # 4 mm into the wall
    assert _one(round_model, _peg_at(0.0, 0.0, -0.063))[1] == INVALID  # 3 mm into the floor


def test_classes_follow_eq_2(round_model):
    cls = round_model.classify(np.array([-1e-3, 0.0, 1e-3, 1.999e-3, 2e-3, 5e-3]))
    assert cls.tolist() == [NO_CONTACT, CONTACT, CONTACT, CONTACT, INVALID, INVALID]


def test_all_candidates_at_once_equal_one_at_a_time(round_model):
    rng = np.random.default_rng(0)
    T = _peg_at(0.0, 0.0, -0.01)
    P = rng.normal(0, 1.5e-3, (40, 3))
    batch = round_model.evaluate(T, P)
    for i in range(0, 40, 7):
        one = round_model.evaluate(T, P[i:i + 1])
        assert one.distance[0] == pytest.approx(batch.distance[i], abs=1e-7)
        assert np.allclose(one.wrench[0], batch.wrench[i], atol=1e-4)
    assert set(batch.cls.tolist()) >= {CONTACT, INVALID}  # the draw spans several classes


def test_shells_cover_the_peg_at_their_spacing(round_model):
    sh = round_model.shell
    assert np.allclose(np.linalg.norm(sh.normals_in, axis=1), 1.0)
    side = sh.points[:, 2] > 0.01
    # inward normals of the side points point to the axis
    radial = sh.points[side, :2] / np.linalg.norm(sh.points[side, :2], axis=1, keepdims=True)
    assert np.all(np.sum(radial * sh.normals_in[side, :2], axis=1) < -0.99)
    # about one point per 3 mm x 3 mm of the kept surface (bottom + side up to 70 mm)
    area = np.pi * 0.03945 ** 2 + 2 * np.pi * 0.03945 * 0.07
    assert 0.6 < len(sh.points) * 9e-6 / area < 1.6
    assert len(round_model.coarse_shell.points) < len(sh.points) / 3


def test_pruned_evaluation_gives_the_same_classes_and_wrenches(round_model):
    """prune=True skips shell points by a Lipschitz bound: it must not change what it returns
    in contact (a wrong bound would drop penetrating points and change the wrench)."""
    rng = np.random.default_rng(3)
    for z, spread in ((0.004, 3e-3), (-0.02, 0.5e-3), (-0.0595, 1e-3), (-0.061, 2e-3)):
        T = _peg_at(0.2e-3, 0.0, z)
        T[:3, :3] = np.array([[np.cos(0.03), 0, np.sin(0.03)], [0, 1, 0], [-np.sin(0.03), 0, np.cos(0.03)]])
        P = rng.normal(0, spread, (120, 3))
        full, pruned = round_model.evaluate(T, P), round_model.evaluate(T, P, prune=True)
        assert np.array_equal(full.cls, pruned.cls)
        assert np.allclose(full.wrench, pruned.wrench, atol=1e-3)
        touching = full.distance >= 0
        assert np.allclose(full.distance[touching], pruned.distance[touching], atol=1e-7)
        assert np.all(pruned.distance[~touching] < 0)


def test_invalid_query_agrees_with_the_classes_away_from_the_threshold(round_model):
    """invalid() (coarse shell, nearest voxel) answers the bridge test's question: clearly
    invalid poses are invalid, clearly valid ones are not."""
    assert round_model.invalid(_peg_at(4e-3, 0.0, -0.02), np.zeros((1, 3)))[0]  # 4 mm into the wall
    assert round_model.invalid(_peg_at(0.0, 0.0, -0.064), np.zeros((1, 3)))[0]  # 4 mm into the floor
    assert not round_model.invalid(_peg_at(0.0, 0.0, -0.03), np.zeros((1, 3)))[0]  # in the hole
    assert not round_model.invalid(_peg_at(0.03, 0.0, -0.5e-3), np.zeros((1, 3)))[0]  # on the top face
    rng = np.random.default_rng(4)
    T = _peg_at(0.0, 0.0, -0.02)
    P = rng.normal(0, 3e-3, (200, 3))
    d = round_model.evaluate(T, P).distance
    inv = round_model.invalid(T, P)
    far = np.abs(d - round_model.d_t) > 1.5e-3  # the nearest voxel is within 0.87 mm x L
    assert np.array_equal(inv[far], d[far] >= round_model.d_t)
    assert inv.any() and not inv.all()


def test_contact_centroid_lies_where_the_peg_touches(round_model):
    """The centroid (the lever of a friction force in the filter) sits at the touching side:
    pressed against the -x wall it is at the peg's -x rim, on the top face overhanging +x it is
    on the +x part of the face; out of contact it is zero."""
    r = round_model.evaluate(_peg_at(-0.3e-3, 0.0, -0.02), np.zeros((1, 3)))
    c = r.centroid[0]
    assert c[0] < -0.03 and abs(c[1]) < 0.01  # the -x side of the 39.45 mm radius peg
    r = round_model.evaluate(_peg_at(0.03, 0.0, -0.3e-3), np.zeros((1, 3)))
    c = r.centroid[0]
    assert c[0] > 0.0095 and abs(c[2]) < 1e-3  # on the face (z = 0 in O) beyond the rim (x > 9.55 mm)
    r = round_model.evaluate(_peg_at(0.0, 0.0, 0.01), np.zeros((1, 3)))
    assert np.all(r.centroid == 0)


@pytest.mark.parametrize("model_name", ["round_model", "square_model"])
def test_touching_undoes_the_virtual_penetration_whatever_the_wall_points_do(model_name, request):
    """ContactModel.touching: a seated peg pressed on the floor with the hole believed 1 mm too
    high is moved back down the hole axis to the true floor within 0.01 mm, also when the
    belief is 0.2 mm off sideways so that wall points penetrate too (there the penalty force per
    mm of floor depth more than halves, and ``estimate - f / k`` stays 0.5 mm high), and when
    the peg is believed 1 deg tilted and 0.3 mm aside (its lowest end-face point, 35 mm from the
    axis, then touches: 0.6 mm lower); a peg far above the hole has nothing to touch."""
    from percept.geometry.so3 import rot_x

    model = request.getfixturevalue(model_name)
    part = dlr.round_peg_round_hole() if model_name == "round_model" else dlr.square_peg_square_hole()
    T_BO = np.asarray(part.T_HO_seated, float)  # hole at the origin, peg seated
    for off in ((0.0, 0.0, 1e-3), (2e-4, 0.0, 1e-3), (0.0, 0.0, 0.3e-3)):
        est = np.array(off)
        f = model.evaluate(T_BO, est[None]).wrench[0, :3]
        assert f[2] > 5.0
        touch = model.touching(T_BO, est)
        assert np.allclose(touch[:2], est[:2]) and abs(touch[2]) < 1e-5  # down the axis to the floor
        if off[0]:
            assert (est - f / model.stiffness)[2] > 0.4e-3
    T_tilt = T_BO.copy()
    T_tilt[:3, :3] = rot_x(np.deg2rad(1.0))
    touch = model.touching(T_tilt, np.array([0.3e-3, 0.0, 1.8e-3]))
    assert touch is not None and -0.75e-3 < touch[2] < -0.55e-3
    assert model.touching(_peg_at(0.0, 0.0, 0.01), np.zeros(3)) is None


def test_the_fast_nearest_voxel_test_equals_the_float_lookup(round_model):
    """VoxelMap.at_most_nearest_grid (the bridge test's query: float32 index, one-byte mask)
    gives exactly lookup_nearest_grid <= level, on and off the grid, at two levels."""
    vm = round_model.voxmap
    rng = np.random.default_rng(1)
    n = np.array(vm.sdf.shape, np.float32)
    g = [rng.uniform(-3.0, n[k] + 3.0, (64, 500)).astype(np.float32) for k in range(3)]
    for level in (-2e-3, 0.0):
        ref = vm.lookup_nearest_grid(*g) <= np.float32(level)
        assert ref.any() and not ref.all()
        assert np.array_equal(vm.at_most_nearest_grid(*g, np.float32(level)), ref)
