"""Adversarial checks that the world is honest at the clearance scale (0.1-0.3 mm): parts are
pressed as hard as a controller will (30-40 N, guarded) from poses that must fail, seated
poses never need rigid overlap, receptacles are solid beside their openings, the grasp holds
along every axis and the honesty guard fires when contacts give way."""
from __future__ import annotations

import numpy as np
import pytest
import shapely
import shapely.affinity
import shapely.geometry as sg
from shapely.ops import unary_union

from percept.geometry.se3 import make_pose
from percept.geometry.so3 import rot_x, rot_y, rot_z
from percept.sim.env import Command, EnvConfig, InsertionEnv
from percept.sim.parts import make_part, part_names
from percept.sim.parts.shapes import points_in_boxes
from percept.sim.scene import SceneConfig
from percept.sim.success import FIT_TOL, RATED_PENETRATION, is_seated, penetration_limit
from percept.sim.testing import CORE_PARTS, press_down

PARTS = part_names()
# One part of each family runs in the default suite; the whole library runs with -m slow
# (make test-all, and CI runs both).
EVERY_PART = [n if n in CORE_PARTS else pytest.param(n, marks=pytest.mark.slow) for n in PARTS]
FAR = 0.1  # m: set-point this far below the seated pose; the guard (max_force) sets the force


def _rated(part) -> float:
    return min(RATED_PENETRATION, 0.25 * part.clearance)


@pytest.fixture(scope="module")
def parts():
    return {name: make_part(name) for name in PARTS}


@pytest.mark.parametrize("name", EVERY_PART)
def test_contacts_rigid_at_40N(name, parts):
    r = press_down(name, overtravel=FAR, max_force=40.0, hold_steps=20)
    assert r.seated and r.warnings == 0, str(r)
    assert r.peak_force > 30.0, str(r)  # it really pressed
    assert r.max_penetration <= _rated(parts[name]), str(r)


@pytest.mark.parametrize("axis", ["+x", "+y", pytest.param("-x", marks=pytest.mark.slow),
                                  pytest.param("-y", marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", EVERY_PART)
def test_offset_past_chamfer_blocked_at_30N(name, axis, parts):
    part = parts[name]
    d = part.params.get("chamfer", 0.0) + part.clearance + 0.2e-3
    sign = 1.0 if axis[0] == "+" else -1.0
    off = (sign * d, 0.0, 0.0, 0.0) if axis[1] == "x" else (0.0, sign * d, 0.0, 0.0)
    r = press_down(name, start_offset=off, overtravel=FAR, max_force=30.0, hold_steps=20)
    assert not r.seated, str(r)
    assert r.depth_remaining > 0.5 * part.insertion_depth, str(r)  # stayed on the rim
    assert r.max_penetration <= penetration_limit(part), str(r)


@pytest.mark.parametrize("name", ["amp15", "nema_1_15", "dsub_a1", "dsub_a2", "dsub_a3", "ring_connector"])
def test_polarised_part_backwards_blocked_at_40N(name, parts):
    r = press_down(name, start_offset=(0.0, 0.0, 0.0, np.pi), overtravel=FAR, max_force=40.0, hold_steps=20)
    assert not r.seated and r.depth_remaining > 0.5 * parts[name].insertion_depth, str(r)
    assert r.max_penetration <= penetration_limit(parts[name]), str(r)


@pytest.mark.parametrize("name,yaw_deg", [("nema_1_15", 5.0), ("dsub_a1", 8.0), ("amp15", 6.0), ("ring_connector", 5.0)])
def test_yaw_beyond_capture_blocked(name, yaw_deg, parts):
    r = press_down(name, start_offset=(0.0, 0.0, 0.0, np.deg2rad(yaw_deg)), overtravel=FAR, max_force=40.0,
                   hold_steps=20)
    assert not r.seated, str(r)
    assert r.max_penetration <= penetration_limit(parts[name]), str(r)


def test_tilted_blades_do_not_go_deeper_than_rigid_geometry(parts):
    # 5 deg of tilt in the hand: rigid blades jam after about 8 mm of the 15.9 mm slot
    r = press_down("nema_1_15", in_hand=make_pose(rot_x(np.deg2rad(5.0))), overtravel=FAR, max_force=40.0,
                   hold_steps=20)
    assert not r.seated, str(r)
    assert r.max_penetration <= penetration_limit(parts["nema_1_15"]), str(r)


# --- the success test itself ---------------------------------------------------------

def _shape(polys, dx=0.0, dy=0.0, yaw=0.0):
    s = unary_union([sg.Polygon(p) for p in polys])
    return shapely.affinity.translate(shapely.affinity.rotate(s, yaw, origin=(0, 0), use_radians=True), dx, dy)


@pytest.mark.parametrize("name", PARTS)
def test_no_seated_pose_needs_rigid_overlap(name, parts):
    part = parts[name]
    m = part.mating
    rng = np.random.default_rng(0)
    seated = rejected_overlap = 0
    for _ in range(300):
        lat = rng.uniform(0, 2.0 * part.clearance)
        a = rng.uniform(0, 2 * np.pi)
        yaw = rng.uniform(-2.5, 2.5) * max(part.yaw_limit if part.symmetry else 0.02, 1e-3)
        tilt_axis = rng.uniform(0, 2 * np.pi)
        tilt = rng.uniform(0, 1.5 * part.tilt_limit)
        dz = rng.uniform(-0.1e-3, 0.4e-3)
        R = rot_z(yaw) @ (rot_z(tilt_axis) @ rot_x(tilt) @ rot_z(-tilt_axis))
        T_HO = part.T_HO_seated @ make_pose(R, [lat * np.cos(a), lat * np.sin(a), dz])
        ok = is_seated(part, T_HO)
        # independent check: area of the moving outline outside the fixed one, grown by FIT_TOL
        moving, fixed = (m.peg, m.hole) if m.moving == "peg" else (m.hole, m.peg)
        moved = _shape(moving, lat * np.cos(a), lat * np.sin(a), yaw)
        fixed_s = _shape(fixed)
        if m.moving == "peg":
            outside = moved.difference(fixed_s.buffer(FIT_TOL + 1e-6)).area
        else:
            outside = fixed_s.difference(moved.buffer(FIT_TOL + 1e-6)).area
        if ok:
            seated += 1
            assert outside < 1e-12, (name, lat, yaw, tilt, dz)
            assert tilt <= part.tilt_limit and -0.1e-3 <= dz <= 0.2e-3
        elif outside > 1e-10:
            rejected_overlap += 1
    assert seated >= 10 and rejected_overlap >= 10, (seated, rejected_overlap)  # both sides exercised


@pytest.mark.parametrize("name,deg", [("dsub_a1", 2.24), ("dsub_a2", 1.45), ("dsub_a3", 0.92), ("amp15", 0.96)])
def test_rigid_yaw_limits_below_the_old_3_degrees(name, deg, parts):
    part = parts[name]
    assert np.rad2deg(part.yaw_limit) == pytest.approx(deg, abs=0.25)
    assert not is_seated(part, part.T_HO_seated @ make_pose(rot_z(part.yaw_limit + np.deg2rad(0.2))))
    assert is_seated(part, part.T_HO_seated @ make_pose(rot_z(0.9 * part.yaw_limit)))


def test_depth_short_of_the_stop_is_not_seated(parts):
    part = parts["dsub_a1"]
    assert is_seated(part, part.T_HO_seated @ make_pose(t=[0, 0, 0.15e-3]))
    assert not is_seated(part, part.T_HO_seated @ make_pose(t=[0, 0, 0.3e-3]))  # 0.3 mm short of 6 mm
    assert not is_seated(part, part.T_HO_seated @ make_pose(t=[0, 0, -0.3e-3]))  # through the stop


# --- receptacles are solid -------------------------------------------------------------

@pytest.mark.parametrize("name", ["dsub_a1", "dsub_a3", "amp15", "nema_1_15", "round_peg_round_hole",
                                  "square_peg_square_hole", "round_peg_square_hole"])
def test_whole_top_face_collides(name, parts):
    part = parts[name]
    hx, hy = part.footprint
    rng = np.random.default_rng(0)
    pts = rng.uniform([-hx, -hy], [hx, hy], (40000, 2)) * 0.999
    opening = _shape(part.mating.hole).buffer(1e-6)
    # a round hole is 16 staves tangent to its circle: their corners stand 0.78 mm outside it,
    # out of reach of anything round (a convex peg touches the flats first)
    band = 0.8e-3 if name == "round_peg_round_hole" else 0.0
    outside = ~shapely.contains_xy(opening.buffer(band), pts[:, 0], pts[:, 1])
    for z in (-0.3e-3, -0.5 * part.insertion_depth):
        cover = points_in_boxes(np.c_[pts, np.full(len(pts), z)], part.receptacle.collision)
        assert cover[outside].all(), f"{name}: {np.count_nonzero(~cover[outside])} solid points without collision at z={z}"
        hole = shapely.contains_xy(opening.buffer(-3e-6), pts[:, 0], pts[:, 1])
        assert not cover[hole].any(), f"{name}: collision inside the opening at z={z}"


@pytest.mark.parametrize("name", ["nema_1_15", "dsub_a1", "ring_connector"]
                         + [pytest.param(n, marks=pytest.mark.slow) for n in ("amp15", "spur_gear_shaft", "user_mesh")])
@pytest.mark.parametrize("offset_mm", [5.0, pytest.param(15.0, marks=pytest.mark.slow)])
def test_pressed_beside_the_opening_stays_on_top(name, offset_mm, parts):
    part = parts[name]
    for off in ((offset_mm * 1e-3, 0.0, 0.0, 0.0), (0.0, offset_mm * 1e-3, 0.0, 0.0)):
        r = press_down(name, start_offset=off, overtravel=FAR, max_force=30.0, hold_steps=10)
        sunk = part.insertion_depth - r.depth_remaining
        assert sunk < 0.1e-3 and not r.seated, (off, str(r))
        assert r.max_penetration <= _rated(part), (off, str(r))


# --- the grasp ---------------------------------------------------------------------------

def in_hand_displacement(name: str, force: float, axis: int, hold_s: float = 0.5) -> float:
    """Displacement (m) of the held part in frame E under ``force`` N along E's ``axis``."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part=name), approach_height=0.05))
    try:
        obs = env.reset(0)
        T_EO0 = np.linalg.inv(env.ee.pose()) @ env.object_pose()
        f = env.ee.pose()[:3, axis] * force
        for _ in range(int(hold_s * env.cfg.control_hz)):
            env.data.xfrc_applied[env.obj_body, :3] = f
            env.step(Command(obs.T_BE, 0.0))
        T_EO1 = np.linalg.inv(env.ee.pose()) @ env.object_pose()
        return float(T_EO1[axis, 3] - T_EO0[axis, 3])
    finally:
        env.close()


@pytest.mark.parametrize("name", EVERY_PART)
def test_grasp_holds_along_every_axis(name):
    for axis in range(3):
        d = [abs(in_hand_displacement(name, f, axis)) for f in (2.0, 5.0)]
        assert d[1] < 0.2e-3, (name, "xyz"[axis], d)  # was 15 mm at 0.2 N along y for the square peg


def test_guard_flags_soft_contacts():
    """Make the receptacle soft on purpose: the press sinks past the limit and the env says so."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="dsub_a1")))
    try:
        env.model.geom_solref[env._is_rec_geom] = [0.05, 1.0]
        env.model.geom_solimp[env._is_rec_geom] = [0.5, 0.6, 0.01, 0.5, 2.0]
        obs = env.reset(0)
        T = obs.T_BE.copy()
        T[2, 3] -= env.cfg.approach_height + env.part.insertion_depth + 0.08
        for _ in range(60):
            env.step(Command(T, 0.0))
        info = env.info()
        assert info.peak_penetration > penetration_limit(env.part)
        assert info.physics_violation
    finally:
        env.close()


def test_gear_turned_over_in_the_hand_still_seats(parts):
    """The spur gear held upside down (turned about its mid-face: the same solid where the upright
    gear was, O now on the top face) pressed onto the shaft lands on its other face and is
    seated, as rigid parts would be; the success test judges it the way up it lies."""
    from percept.geometry.se3 import inv_pose

    part = parts["spur_gear_shaft"]
    T_EO = inv_pose(np.asarray(part.grasp.T_OG, float))
    F = np.asarray(part.flip, float)
    r = press_down("spur_gear_shaft", max_force=30.0, in_hand=T_EO @ F @ inv_pose(T_EO))
    assert r.seated and r.tilt_error < 1e-3 and r.depth_remaining < 0.2e-3, r
    assert r.max_penetration < _rated(part), r


def test_fingers_closing_on_nothing_do_not_cross():
    """Fingers commanded shut from wide open with nothing between them stop where the pads
    meet, and stay there when squeezed far harder than the servo can (400 N a finger, as a
    gear tooth jammed against a pad pushed): rigid pads cannot pass through each other
    (MuJoCo's default soft limits let them cross to -16 mm and lock)."""
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="spur_gear_shaft"), approach_height=0.05))
    try:
        obs = env.reset(0)
        m, d = env.model, env.data
        T = obs.T_BE.copy()
        T[2, 3] += 0.15
        for _ in range(50):
            env.step(Command(T, 0.11))
        j = m.body_jntadr[env.obj_body]  # the part's free joint: carry it out of the hand
        d.qpos[m.jnt_qposadr[j]:m.jnt_qposadr[j] + 3] += [1.0, 1.0, 0.5]
        d.qvel[m.jnt_dofadr[j]:m.jnt_dofadr[j] + 6] = 0
        widths = []
        for _ in range(100):
            env.step(Command(T, 0.0))
            widths.append(env.ee.gripper_width())
        fl, fr = m.body("finger_left").id, m.body("finger_right").id
        for _ in range(50):
            y = d.xmat[fl].reshape(3, 3)[:, 1]
            d.xfrc_applied[fl, :3], d.xfrc_applied[fr, :3] = -400 * y, 400 * y
            env.step(Command(T, 0.0))
            widths.append(env.ee.gripper_width())
        d.xfrc_applied[[fl, fr], :3] = 0
        for _ in range(50):
            env.step(Command(T, 0.04))
        assert min(widths) > -0.5e-3, min(widths)
        assert abs(env.ee.gripper_width() - 0.04) < 1e-3, env.ee.gripper_width()  # and they open again
    finally:
        env.close()


def _held_gear(approach_height: float):
    env = InsertionEnv(EnvConfig(scene=SceneConfig(part="spur_gear_shaft"), approach_height=approach_height))
    obs = env.reset(0)
    for _ in range(10):
        env.step(Command(obs.T_BE, 0.0))
    return env, obs


def test_a_knock_never_puts_the_part_into_anything():
    """A knock is a displacement of the held part (percept.eval.perturb.Knock): one that would
    sink it 6 mm into the shaft's top below (5 mm aside of it, 10 mm down) is refused and leaves the state exactly as it was; one clear
    of everything is applied (a gear teleported 3 mm into the table was thrown out of the hand
    at 2.9 m/s by the penalty contact)."""
    env, obs = _held_gear(0.004)
    try:
        d = env.data
        before = (d.qpos.copy(), d.qvel.copy())
        assert not env.displace_object_in_hand(make_pose(t=[0.005, 0.0, -0.010]), max_penetration=2e-4)
        assert np.array_equal(d.qpos, before[0]) and np.array_equal(d.qvel, before[1])
        assert env.displace_object_in_hand(make_pose(t=[0.003, 0.0, 0.003]), max_penetration=2e-4)
        assert not np.array_equal(d.qpos, before[0])
        env.displace_object_in_hand(make_pose(t=[0.002, 0.0, -0.013]))  # unchecked: what it refused
        on_obj = env._is_obj_geom[d.contact.geom[: d.ncon]].any(axis=1)
        assert d.contact.dist[: d.ncon][on_obj].min() < -3e-3
    finally:
        env.close()


def test_a_knock_that_widens_the_part_between_the_pads_pushes_them_open():
    """Tilted 20 deg about E's x, the 64 x 20 mm gear spans ~67 mm along the fingers: the pads
    open to it instead of overlapping it by 3 mm (the force-limited servo then closes again)."""
    env, obs = _held_gear(0.05)
    try:
        w0 = env.ee.gripper_width()
        assert env.displace_object_in_hand(make_pose(rot_x(np.deg2rad(20.0))), max_penetration=2e-4)
        assert env.ee.gripper_width() > w0 + 2e-3
        pads = env._object_contacts(env._is_pad_geom)
        assert not pads.any() or env.data.contact.dist[: env.data.ncon][pads].min() > -2.5e-4
        for _ in range(25):
            env.step(Command(obs.T_BE, 0.0))
        assert env.ee.gripper_width() > w0 + 1e-3 and env.info().finger_contact  # held, tilted
    finally:
        env.close()
