"""Floating end-effector with a two-finger gripper and a wrist F/T sensor.

The end-effector frame E is the gripper's tool-centre point (midway between
the finger pads). E's +z points from the fingertips towards the wrist, so the
identity orientation is the usual top-down grasp; fingers close along E's y.

Task-space impedance (Insert-One eqs. 9-11) is realised inside MuJoCo so the
physics loop needs no Python per step: the body carries three world-aligned
slide joints and a ball joint about the TCP, the stiffness K is the joints'
spring (reference = commanded pose), the damping D is joint damping integrated
implicitly by ``implicitfast`` and gravity is compensated by ``gravcomp``.
For these Cartesian joints, joint space *is* task space, so
``F = K (x_d - x) - D xdot`` and ``tau = K_R log(R_d R^T) - D_R omega`` hold
exactly. MuJoCo ball springs are scalar, so an *anisotropic* rotational stiffness
(the DLR seed's 300/300/50 Nm/rad about the tool axes) is the ball spring at the smallest
of the three plus the extra torque term: three actuators on the TCP site with the
commanded pose as reference site (a mocap body ``ee_ref`` that follows the set-point),
whose length is the rotation of the TCP relative to the set-point about one axis of the
set-point's frame, and whose bias ``-(K_i - K_min) length - (D_i - D_min) velocity``
is the missing spring and damper about that axis (the damping part is integrated
implicitly by ``implicitfast`` like the joint damping). With isotropic gains their
coefficients are zero and the law is the ball joint's alone.
The configured gains (:class:`ImpedanceParams`) hold unless a
:class:`~percept.sim.observation.Command` sets others for its control period
(:meth:`FloatingEndEffector.set_gains`); a commanded wrench overlay is an external force
and torque on the end-effector at the TCP (``xfrc_applied``), so it adds to the law.

:class:`FloatingEndEffector` is the only object the env talks to; a robot arm
(e.g. Franka Panda with an operational-space controller) can replace it by
offering the same methods.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Protocol

import mujoco
import numpy as np

from percept.geometry.so3 import mat_to_quat, quat_to_mat
from percept.sim.observation import ImpedanceParams  # noqa: F401  (defined beside Command; re-exported)

from percept.sim.hand import (FINGER_LINK_HALF_Z, FINGER_LINK_Z, FINGER_PAD_HALF, FINGER_REACH, FLANGE_HALF_Z,
                              FLANGE_RADIUS, FLANGE_Z, PALM_HALF, PALM_Z)

HAND_MASS = 0.6  # kg, palm + fingers; compensated by gravcomp
# Pads: rubber-soft normal (solref 5 ms) but an impedance of 0.99-0.995, so that the
# friction that holds the part creeps < 0.04 mm/s under a 30 N press (0.9-0.95: 0.2 mm/s).
PAD_SOLIMP = (0.99, 0.995, 0.001, 0.5, 2.0)
GRIP_SOLREF = (0.002, 1.0)  # finger coupling: as stiff as the part contacts
GRIP_SOLIMP = (0.99, 0.999, 0.0005, 0.5, 2.0)


def add_end_effector(spec: mujoco.MjSpec, imp: ImpedanceParams) -> mujoco.MjsBody:
    """Add the floating end-effector body tree ``ee`` / ``hand`` / fingers to ``spec``."""
    D_t, D_r = imp.damping()
    ee = spec.worldbody.add_body(name="ee", gravcomp=1.0)
    ee.mass = 0.05
    ee.inertia = [2e-4, 2e-4, 2e-4]
    ee.explicitinertial = True
    for i, axis in enumerate(("x", "y", "z")):
        ax = np.zeros(3)
        ax[i] = 1
        ee.add_joint(name=f"ee_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=ax,
                     stiffness=[imp.K_t[i], 0, 0], damping=[D_t[i], 0, 0], armature=0.5)
    K_r = np.broadcast_to(np.asarray(imp.K_r, float), (3,))
    D_r3 = np.broadcast_to(np.asarray(D_r, float), (3,))
    ee.add_joint(name="ee_rot", type=mujoco.mjtJoint.mjJNT_BALL,
                 stiffness=[float(K_r.min()), 0, 0], damping=[float(D_r3.min()), 0, 0], armature=0.005)
    ee.add_site(name="tcp", pos=[0, 0, 0], size=[0.002, 0, 0], group=5)
    # The set-point as a frame: reference of the anisotropic rotational spring (see module doc).
    ref = spec.worldbody.add_body(name="ee_ref", mocap=True)
    ref.add_site(name="ee_ref_site", pos=[0, 0, 0], size=[0.002, 0, 0], group=5)
    for i, axis in enumerate(("x", "y", "z")):
        gear = [0.0] * 6
        gear[3 + i] = 1.0
        a = spec.add_actuator(name=f"ee_rot_{axis}", target="tcp", refsite="ee_ref_site",
                              trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm[0] = 0.0
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.biasprm[:3] = [0.0, -float(K_r[i] - K_r.min()), -float(D_r3[i] - D_r3.min())]
    # Optional compliance centre (FloatingEndEffector.set_compliance_centre): a site on the
    # end-effector at a point c of E and a world-aligned mocap at the set-point's copy of it; three
    # actuators between them carry the translational spring and damper when a centre is set. Their
    # coefficients are zero otherwise (no force, no damping term: the law is the joints' alone).
    ee.add_site(name="ee_cc", pos=[0, 0, 0], size=[0.002, 0, 0], group=5)
    cc_ref = spec.worldbody.add_body(name="ee_cc_ref", mocap=True)
    cc_ref.add_site(name="ee_cc_ref_site", pos=[0, 0, 0], size=[0.002, 0, 0], group=5)
    for i, axis in enumerate(("x", "y", "z")):
        gear = [0.0] * 6
        gear[i] = 1.0
        a = spec.add_actuator(name=f"ee_cc_{axis}", target="ee_cc", refsite="ee_cc_ref_site",
                              trntype=mujoco.mjtTrn.mjTRN_SITE, gear=gear)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm[0] = 0.0
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.biasprm[:3] = [0.0, 0.0, 0.0]

    hand = ee.add_body(name="hand", gravcomp=1.0)
    hand.add_site(name="ft_site", pos=[0, 0, 0.06], size=[0.005, 0, 0])
    palm_geom = dict(contype=1, conaffinity=1, group=2, rgba=[0.2, 0.2, 0.22, 1], margin=0)
    hand.add_geom(name="palm", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PALM_HALF),
                  pos=[0, 0, PALM_Z], mass=0.4, **palm_geom)
    hand.add_geom(name="flange", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[FLANGE_RADIUS, FLANGE_HALF_Z],
                  pos=[0, 0, FLANGE_Z], mass=0.1, **palm_geom)
    hx, hy, hz = FINGER_PAD_HALF
    for side, sign in (("left", 1.0), ("right", -1.0)):
        f = hand.add_body(name=f"finger_{side}", gravcomp=1.0)
        # The limits are as stiff as the coupling: at MuJoCo's default (solref 0.02) fingers
        # commanded shut on nothing hit 0 at speed and went through each other (-16 mm).
        j = f.add_joint(name=f"finger_{side}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, sign, 0],
                        range=[0, FINGER_REACH], damping=[5.0, 0, 0], armature=0.01)
        j.solref_limit = list(GRIP_SOLREF)
        j.solimp_limit = list(GRIP_SOLIMP)
        # Pad: the only finger geom that touches parts; condim 4 adds torsional friction.
        f.add_geom(name=f"pad_{side}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                   pos=[0, sign * hy, 0], mass=0.04, friction=[1.2, 0.02, 0.001], condim=4, solref=[0.005, 1.0], solimp=list(PAD_SOLIMP), priority=1,
                   contype=1, conaffinity=1, group=2, rgba=[0.15, 0.15, 0.15, 1], margin=0)
        f.add_geom(name=f"link_{side}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, FINGER_LINK_HALF_Z],
                   pos=[0, sign * hy, FINGER_LINK_Z], mass=0.01, contype=0, conaffinity=0, group=2,
                   rgba=[0.25, 0.25, 0.27, 1])
    # Fingers coupled as by a real gripper's mechanism (rack and pinion): one tendon is the
    # opening width q_l + q_r, driven by one force-limited servo; a joint equality keeps
    # q_l = q_r. Two independent saturated servos would leave the held part with no
    # stiffness along the finger axis (0.2 N slid an 80 mm peg 15 mm).
    grip = spec.add_tendon(name="grip")
    for side in ("left", "right"):
        grip.wrap_joint(f"finger_{side}", 1.0)
    eq = spec.add_equality(type=mujoco.mjtEq.mjEQ_JOINT, name1="finger_left", name2="finger_right",
                           objtype=mujoco.mjtObj.mjOBJ_JOINT)
    eq.data[:5] = [0.0, 1.0, 0.0, 0.0, 0.0]
    eq.solref = list(GRIP_SOLREF)
    eq.solimp = list(GRIP_SOLIMP)
    act = spec.add_actuator(name="grip", target="grip", trntype=mujoco.mjtTrn.mjTRN_TENDON)
    act.set_to_position(kp=3000.0)
    act.ctrlrange = [0, 2 * FINGER_REACH]
    act.forcerange = [-imp.grip_force, imp.grip_force]
    act.forcelimited = True
    spec.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_site")
    spec.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_site")
    return ee


class EndEffector(Protocol):
    """What the env needs from a robot; a Franka Panda with an operational-space
    impedance controller can implement the same methods and replace the floating body."""

    def target_path(self, T0: np.ndarray, T1: np.ndarray) -> Callable[[float], None]: ...
    def set_gains(self, K_t: np.ndarray, K_r, D_t: np.ndarray, D_r) -> None: ...
    def restore_gains(self) -> None: ...
    def gains(self) -> tuple: ...
    def configured_gains(self) -> tuple: ...
    def set_gripper(self, width: float) -> None: ...
    def set_overlay(self, t: float, gripper_closed: bool, force: np.ndarray | None = None,
                    torque: np.ndarray | None = None) -> None: ...
    def place(self, T_BE: np.ndarray, width: float) -> None: ...
    def pose(self) -> np.ndarray: ...
    def gripper_width(self) -> float: ...
    def wrench(self) -> np.ndarray: ...


@dataclass
class FloatingEndEffector:
    """Runtime handle to the end-effector in a compiled model (one per MjData)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    imp: ImpedanceParams
    payload_kg: float = 0.0

    def __post_init__(self) -> None:
        m = self.model
        self.qadr = np.array([m.jnt_qposadr[m.joint(f"ee_{a}").id] for a in "xyz"])
        self.qadr_rot = m.jnt_qposadr[m.joint("ee_rot").id]
        self.finger_qadr = np.array([m.jnt_qposadr[m.joint(f"finger_{s}").id] for s in ("left", "right")])
        self.grip_act = m.actuator("grip").id
        self.body_id = m.body("ee").id
        self.site_id = m.site("ft_site").id
        fs, ts = m.sensor("ft_force"), m.sensor("ft_torque")
        self.force_adr, self.torque_adr = fs.adr[0], ts.adr[0]
        hand = m.body("hand").id
        self.hand_mass = float(m.body_subtreemass[hand])
        jids = [m.joint(f"ee_{a}").id for a in "xyz"]
        self.jid_t, self.jid_r = np.array(jids), m.joint("ee_rot").id
        self.dof_t = np.array([m.jnt_dofadr[j] for j in jids])
        r = m.jnt_dofadr[self.jid_r]
        self.dof_r = np.arange(r, r + 3)
        self.rot_act = np.array([m.actuator(f"ee_rot_{a}").id for a in "xyz"])
        self.ref_mocap = m.body_mocapid[m.body("ee_ref").id]
        self.cc_site = m.site("ee_cc").id
        # Compiled at E's origin, the site would be flagged "same frame as its body", and the
        # kinematics would then ignore the position set_compliance_centre writes into site_pos.
        m.site_sameframe[self.cc_site] = 0
        self.cc_act = np.array([m.actuator(f"ee_cc_{a}").id for a in "xyz"])
        self.cc_mocap = m.body_mocapid[m.body("ee_cc_ref").id]
        self._centre: np.ndarray | None = None  # compliance centre in E (m); None: the TCP
        # The compiled (configured) gains, restored bit for bit when a Command sets none.
        self._configured = self._read_gains()
        self._configured_ball = (m.jnt_stiffness[self.jid_r].copy(), m.dof_damping[self.dof_r].copy())
        self._configured_bias = m.actuator_biasprm[self.rot_act].copy()
        self._gains_changed = False

    def _read_gains(self) -> tuple[np.ndarray, float | np.ndarray, np.ndarray, np.ndarray]:
        """(K_t (3,), K_r, D_t (3,), D_r (3,)): K_r a float when isotropic, else (3,) about the
        set-point's x, y, z; D_r per axis (the ball damping plus the extra damper)."""
        m = self.model
        bias = m.actuator_biasprm[self.rot_act]
        K_r = float(m.jnt_stiffness[self.jid_r]) - bias[:, 1]
        D_r = m.dof_damping[self.dof_r].copy() - bias[:, 2]
        K_r_out: float | np.ndarray = float(K_r[0]) if np.all(K_r == K_r[0]) else K_r
        # The translational spring sits on the joints or on the centre's actuators (the other is 0).
        cc = m.actuator_biasprm[self.cc_act]
        return m.jnt_stiffness[self.jid_t] - cc[:, 1], K_r_out, m.dof_damping[self.dof_t] - cc[:, 2], D_r

    def _apply_translational(self, K_t: np.ndarray, D_t: np.ndarray) -> None:
        """Put K_t (3,) N/m / D_t (3,) N s/m on the slide joints (no centre: the TCP) or on the
        compliance-centre actuators (joints' springs and dampers 0)."""
        m = self.model
        K_t, D_t = np.asarray(K_t, float), np.asarray(D_t, float)
        if self._centre is None:
            m.jnt_stiffness[self.jid_t] = K_t
            m.dof_damping[self.dof_t] = D_t
            m.actuator_biasprm[self.cc_act, 1:3] = 0.0
        else:
            m.jnt_stiffness[self.jid_t] = 0.0
            m.dof_damping[self.dof_t] = 0.0
            m.actuator_biasprm[self.cc_act, 1] = -K_t
            m.actuator_biasprm[self.cc_act, 2] = -D_t

    def set_compliance_centre(self, c_E: np.ndarray | None) -> None:
        """Centre of the translational stiffness at the point ``c_E`` (3,) of the hand frame E (m),
        e.g. the held peg's tip; ``None`` = the TCP (the default law, bit for bit).

        With a centre, the translational spring and damper act on that point and its copy in the
        set-point, ``F_c = K_t (p_d + R_d c - p - R c) - D_t v_c`` (world axes) at the point, and
        the rotational law is unchanged: a lateral force at the centre then shifts the hand without
        turning it, as a peg-centred (task-frame) compliance does; at the TCP the same force is a
        moment ``(R c) x F`` about the TCP and turns the peg by |c| F / K_r. The gains in force are
        kept; only where the spring acts moves."""
        c = None if c_E is None else np.asarray(c_E, float).reshape(3)
        if c is None and self._centre is None:
            return
        if c is not None and self._centre is not None and np.array_equal(c, self._centre):
            return
        K_t, _, D_t, _ = self._read_gains()
        self._centre = None if c is None else c.copy()
        self.model.site_pos[self.cc_site] = 0.0 if c is None else c
        self._apply_translational(K_t, D_t)
        if self._centre is not None:  # the reference follows the current set-point
            self._set_ref(self.model.qpos_spring[self.qadr].copy(),
                          self.model.qpos_spring[self.qadr_rot:self.qadr_rot + 4].copy())

    def compliance_centre(self) -> np.ndarray | None:
        """The compliance centre in E (3,) m, or None (the TCP)."""
        return None if self._centre is None else self._centre.copy()

    # --- commands ----------------------------------------------------------
    def _set_ref(self, p: np.ndarray, q: np.ndarray) -> None:
        self.model.qpos_spring[self.qadr] = p
        self.model.qpos_spring[self.qadr_rot:self.qadr_rot + 4] = q
        self.data.mocap_pos[self.ref_mocap] = p
        self.data.mocap_quat[self.ref_mocap] = q
        if self._centre is not None:
            self.data.mocap_pos[self.cc_mocap] = p + quat_to_mat(q) @ self._centre

    def set_pose_target(self, T_BE: np.ndarray) -> None:
        """Move the impedance set-point (spring reference) to ``T_BE`` (world frame)."""
        self._set_ref(T_BE[:3, 3], mat_to_quat(T_BE[:3, :3]))

    def target_path(self, T0: np.ndarray, T1: np.ndarray):
        """A function s in [0, 1] -> set the target on the straight line T0 -> T1
        (lerp translation, slerp rotation); precomputed so each call is cheap."""
        p0, p1 = T0[:3, 3].copy(), T1[:3, 3].copy()
        q0, q1 = mat_to_quat(T0[:3, :3]), mat_to_quat(T1[:3, :3])
        if np.dot(q0, q1) < 0:
            q1 = -q1
        cos = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
        theta = np.arccos(cos)

        def apply(s: float) -> None:
            p = p0 + (p1 - p0) * s
            if theta < 1e-9:
                q = q1
            else:
                q = (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)
            self._set_ref(p, q)

        return apply

    def set_gains(self, K_t: np.ndarray, K_r, D_t: np.ndarray, D_r) -> None:
        """Task-space stiffness K_t (3,) N/m along world x, y, z and K_r Nm/rad (a scalar, or
        (3,) about the tool axes x, y, z of the set-point frame), damping D_t (3,) N s/m and
        D_r Nm s/rad (scalar or (3,) likewise), from now on (a commanded impedance). For the
        Cartesian joints they are the joints' spring and damping, so the law
        ``F = K (x_d - x) - D xdot`` holds with the new gains at the next physics step; an
        anisotropic K_r / D_r puts its smallest value on the ball joint and the rest on the
        three rotational actuators (module docstring)."""
        m = self.model
        K3 = np.broadcast_to(np.asarray(K_r, float), (3,))
        D3 = np.broadcast_to(np.asarray(D_r, float), (3,))
        self._apply_translational(K_t, D_t)
        m.jnt_stiffness[self.jid_r] = float(K3.min())
        m.dof_damping[self.dof_r] = float(D3.min())
        m.actuator_biasprm[self.rot_act, 1] = -(K3 - K3.min())
        m.actuator_biasprm[self.rot_act, 2] = -(D3 - D3.min())
        self._gains_changed = True

    def restore_gains(self) -> None:
        """Back to the configured impedance (exactly the compiled values)."""
        if self._gains_changed:
            m = self.model
            K_t, _, D_t, _ = self._configured
            self._apply_translational(K_t, D_t)
            m.jnt_stiffness[self.jid_r] = self._configured_ball[0]
            m.dof_damping[self.dof_r] = self._configured_ball[1]
            m.actuator_biasprm[self.rot_act] = self._configured_bias
            self._gains_changed = False

    def gains(self) -> tuple[np.ndarray, float | np.ndarray, np.ndarray, np.ndarray]:
        """(K_t (3,), K_r, D_t (3,), D_r (3,)) now in force (N/m, Nm/rad, N s/m, Nm s/rad);
        K_r is a float when isotropic, else (3,) about the set-point's axes."""
        return self._read_gains()

    def configured_gains(self) -> tuple[np.ndarray, float | np.ndarray, np.ndarray, float | np.ndarray]:
        """(K_t (3,) N/m, K_r Nm/rad, D_t (3,) N s/m, D_r Nm s/rad) as configured (compiled);
        K_r / D_r scalars when isotropic."""
        K_t, K_r, D_t, D_r = self._configured
        D_out = float(D_r[0]) if np.all(D_r == D_r[0]) else D_r.copy()
        return K_t.copy(), (K_r if np.ndim(K_r) == 0 else K_r.copy()), D_t.copy(), D_out

    def set_gripper(self, width: float) -> None:
        """Command finger opening ``width`` (m, 0 = close with full force)."""
        w = float(np.clip(width, 0.0, 2 * FINGER_REACH))
        self.data.ctrl[self.grip_act] = w

    def set_overlay(self, t: float, gripper_closed: bool, force: np.ndarray | None = None,
                    torque: np.ndarray | None = None) -> None:
        """External wrench on the end-effector at time ``t`` (s), world frame, at the TCP:
        the configured sinusoidal overlay, the payload compensation while closed, plus a
        commanded ``force`` (3,) N and ``torque`` (3,) Nm (``None``: none)."""
        imp = self.imp
        f = np.asarray(imp.overlay_force_amp) * np.sin(2 * np.pi * np.asarray(imp.overlay_force_freq) * t)
        tau = np.asarray(imp.overlay_torque_amp) * np.sin(2 * np.pi * np.asarray(imp.overlay_torque_freq) * t)
        if gripper_closed and self.payload_kg > 0:
            f = f + np.array([0, 0, self.payload_kg * 9.81])
        if force is not None:
            f = f + np.asarray(force, float)
        if torque is not None:
            tau = tau + np.asarray(torque, float)
        self.data.xfrc_applied[self.body_id, :3] = f
        self.data.xfrc_applied[self.body_id, 3:] = tau

    def place(self, T_BE: np.ndarray, width: float) -> None:
        """Teleport the end-effector (reset only) and set matching targets."""
        self.data.qpos[self.qadr] = T_BE[:3, 3]
        self.data.qpos[self.qadr_rot:self.qadr_rot + 4] = mat_to_quat(T_BE[:3, :3])
        self.data.qpos[self.finger_qadr] = width / 2
        self.set_pose_target(T_BE)
        self.set_gripper(width)

    # --- measurements (what a real arm reports) ----------------------------
    def pose(self) -> np.ndarray:
        """Measured T_BE (4, 4) from joint positions."""
        T = np.eye(4)
        T[:3, 3] = self.data.qpos[self.qadr]
        T[:3, :3] = quat_to_mat(self.data.qpos[self.qadr_rot:self.qadr_rot + 4])
        return T

    def gripper_width(self) -> float:
        """Finger opening (m)."""
        return float(np.sum(self.data.qpos[self.finger_qadr]))

    def wrench(self) -> np.ndarray:
        """(6,) wrist force (N) and torque (Nm) in frame E, hand weight removed.

        MuJoCo's force/torque sensors report the interaction between the hand
        subtree and the wrist in the sensor-site frame (axes = E's). A real F/T
        sensor is tared against the tool's own weight; we remove the static
        weight of the hand (the held object's weight remains, as on a robot).
        """
        raw_f = self.data.sensordata[self.force_adr:self.force_adr + 3]
        raw_t = self.data.sensordata[self.torque_adr:self.torque_adr + 3]
        R = self.data.site_xmat[self.site_id].reshape(3, 3)
        g_local = R.T @ np.array([0, 0, -9.81 * self.hand_mass])
        # Weight of the hand subtree acts at its COM; torque about the site from it.
        com = self.data.subtree_com[self.model.body("hand").id]
        r_local = R.T @ (com - self.data.site_xpos[self.site_id])
        f = raw_f + g_local
        t = raw_t + np.cross(r_local, g_local)
        return np.concatenate([f, t])
