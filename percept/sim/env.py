"""The interface controllers use: ``reset(seed) -> Observation``, ``step(Command) -> Observation``.

An :class:`Observation` holds only what a real robot measures: images from the
requested cameras, the measured end-effector pose T_BE, the wrist wrench, the
gripper width, time, and *estimated* calibration (possibly noisy). Ground
truth (object and receptacle poses, insertion depth, contacts) is returned by
:meth:`InsertionEnv.info` as an :class:`Info`, for metrics and for baselines
explicitly named "oracle". Success is defined once, in :func:`seat_errors` /
:func:`is_seated`.
"""
from __future__ import annotations

import mujoco
import numpy as np

from percept.geometry.se3 import inv_pose, make_pose, random_pose_perturbation
from percept.geometry.so3 import euler_xyz_to_mat, mat_to_quat, quat_to_mat, rot_y, rot_z
from percept.sim.parts.poses import bottleneck_pose
from percept.sim.observation import CameraCalib, CameraImage, Command, Info, Observation
from percept.sim.success import is_seated, penetration_limit, seat_errors
from percept.sim.randomize import randomize_appearance
from percept.sim.render import SceneRenderer
from percept.sim.robot import FloatingEndEffector
from percept.sim.impacts import ImpactStepper
from percept.sim.scene import Scene, build_scene
from percept.sim.distractors import around, place_distractors
from percept.sim.env_config import EnvConfig, ReceptacleMotion


__all__ = ["CameraCalib", "CameraImage", "Command", "EnvConfig", "Info", "InsertionEnv", "Observation",
           "ReceptacleMotion", "SimulationError", "is_seated", "seat_errors"]


#: Independent random streams drawn from each reset seed (order fixed: do not reorder).
RNG_STREAMS = ("runtime", "appearance", "distractors", "calibration", "prior", "in_hand")


class SimulationError(RuntimeError):
    """The physics diverged (NaN state or MuJoCo warnings)."""


class InsertionEnv:
    """Closed-loop insertion environment around one compiled scene."""

    def __init__(self, cfg: EnvConfig | None = None, scene: Scene | None = None):
        self.cfg = cfg or EnvConfig()
        self.scene = scene or build_scene(self.cfg.scene)
        self.part = self.scene.part
        self.model = self.scene.model
        self.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.data = mujoco.MjData(self.model)
        imp = self.cfg.scene.impedance
        payload = self.part.obj.mass if imp.payload_kg is None else imp.payload_kg
        self.ee = FloatingEndEffector(self.model, self.data, imp, payload)
        self.renderer = SceneRenderer(self.scene)
        m = self.model
        self.obj_body = m.body("object").id
        self.obj_qadr = m.jnt_qposadr[m.joint("object_free").id]
        self.rec_mocap = m.body_mocapid[m.body("receptacle").id]
        self.obj_geoms = np.flatnonzero(m.geom_bodyid == self.obj_body)
        self.pad_geoms = np.array([m.geom("pad_left").id, m.geom("pad_right").id])
        self._is_obj_geom = np.zeros(m.ngeom, bool)
        self._is_obj_geom[self.obj_geoms] = True
        self._is_pad_geom = np.zeros(m.ngeom, bool)
        self._is_pad_geom[self.pad_geoms] = True
        self._is_rec_geom = np.zeros(m.ngeom, bool)
        self._is_rec_geom[m.geom_bodyid == m.body("receptacle").id] = True
        self._elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self.stepper = ImpactStepper(m, self.cfg.scene.impact_sink, self.cfg.scene.max_substeps)
        self.n_steps = max(1, round(1.0 / (self.cfg.control_hz * m.opt.timestep)))
        self.rng = np.random.default_rng(0)
        self.rngs: dict[str, np.random.Generator] = {}
        self._target = np.eye(4)
        self._gripper = 0.0
        self._peak_force = self._peak_pen = 0.0
        self._T_BH0 = np.eye(4)
        self._base_rgba = self.model.geom_rgba.copy()

    # --- episode -------------------------------------------------------------
    def nominal_receptacle_pose(self) -> np.ndarray:
        """T_BH of the receptacle as configured (before motion), world frame."""
        sc = self.cfg.scene
        p = np.array([sc.receptacle_pos[0], sc.receptacle_pos[1], self.scene.rest_z + sc.receptacle_pos[2]])
        return make_pose(euler_xyz_to_mat(*sc.receptacle_rpy), p)

    def pre_insertion_pose(self, T_BH: np.ndarray) -> np.ndarray:
        """T_BE that holds the object (nominal grasp) ``approach_height`` above the opening."""
        T_BO = T_BH @ make_pose(t=[0, 0, self.cfg.approach_height])
        return T_BO @ self.part.grasp.T_OG

    def reset(self, seed: int = 0) -> Observation:
        """Start an episode; everything random derives from ``seed``."""
        # One independent stream per random factor, so switching one factor on (say,
        # distractors) leaves the draws of the others unchanged for the same seed.
        streams = np.random.SeedSequence(seed).spawn(len(RNG_STREAMS))
        self.rngs = {name: np.random.default_rng(ss) for name, ss in zip(RNG_STREAMS, streams)}
        self.rng = self.rngs["runtime"]
        cfg, m, d = self.cfg, self.model, self.data
        mujoco.mj_resetData(m, d)
        T_BH_nominal = self.nominal_receptacle_pose()
        self._T_BH0 = T_BH_nominal @ make_pose(rot_z(cfg.receptacle_yaw))
        self._set_receptacle(self._T_BH0)
        self._place_distractors()
        if cfg.appearance is not None and randomize_appearance(m, self.rngs["appearance"], cfg.appearance, self._base_rgba):
            self.renderer.upload_textures()
        self._calib = self._noisy_calibration()
        self._prior = T_BH_nominal @ random_pose_perturbation(self.rngs["prior"], *cfg.prior_sigma)
        if cfg.prior_camera is not None:
            cal = self._calib.get(cfg.prior_camera)
            if cal is None or cal.mount != "world":
                raise ValueError(f"prior_camera {cfg.prior_camera!r} must name a world camera of the scene")
            T_CH = inv_pose(self.renderer.extrinsics(self.data, cfg.prior_camera)) @ self._prior
            self._prior = cal.T_BC @ T_CH
        grasp = self.part.grasp
        if cfg.scene.object_start == "in_hand":
            dx, dy, dz, dyaw = cfg.start_offset
            if cfg.start_height is None:
                T_BE = self.pre_insertion_pose(T_BH_nominal)
            else:
                T_BE = T_BH_nominal @ bottleneck_pose(self.part, cfg.start_height, 0.0)
            # Yaw about the hole's vertical axis, then translate (world frame).
            axis = make_pose(t=T_BH_nominal[:3, 3])
            T_BE = make_pose(t=[dx, dy, dz]) @ axis @ make_pose(rot_z(dyaw)) @ inv_pose(axis) @ T_BE
            ex, ey, ez, erx, ery, erz = (float(v) for v in cfg.start_offset_E)
            T_BE = T_BE @ make_pose(euler_xyz_to_mat(erx, ery, erz), [ex, ey, ez])
            r = self.rngs["in_hand"]
            st, sr = cfg.in_hand_sigma
            noise_E = make_pose(rot_y(r.normal(0.0, sr)), [r.normal(0.0, st), 0.0, r.normal(0.0, st)])
            T_BO = T_BE @ noise_E @ inv_pose(grasp.T_OG)
            self.ee.place(T_BE, grasp.width + 0.004)
            self._set_object(T_BO)
            self._target, self._gripper = T_BE, 0.0
        else:
            T_BE = make_pose(t=[0.0, 0.0, 0.3])
            self.ee.place(T_BE, 2 * 0.05)
            x, y, yaw = (float(v) for v in cfg.table_pose)
            # 0.5 mm up: the part settles onto the table during settle_s
            self._set_object(make_pose(rot_z(yaw), [x, y, 0.0005 - float(self.part.obj.bounds()[0, 2])]))
            self._target, self._gripper = T_BE, 2 * 0.05
        mujoco.mj_forward(m, d)
        self._peak_force = self._peak_pen = 0.0
        n_settle = int(round(cfg.settle_s / m.opt.timestep))
        self._advance(self._target, self._target, self._gripper, n_settle)
        d.time = 0.0
        self._peak_force = self._peak_pen = 0.0
        return self.observe()

    def step(self, cmd: Command) -> Observation:
        """Track ``cmd`` with the impedance controller for one control period.

        The set-point moves on a straight line from the last one to ``cmd.T_BE`` over the
        period; the gains and the wrench overlay of ``cmd`` (each None = the configured
        impedance, no overlay) hold for the whole period."""
        if not isinstance(cmd, Command):
            raise TypeError(f"step needs a percept.sim.observation.Command, got {type(cmd).__name__}")
        T = np.asarray(cmd.T_BE, float)
        if T.shape != (4, 4) or not np.all(np.isfinite(T)):
            raise ValueError("Command.T_BE must be a finite (4, 4) pose")
        gains = cmd.gains(*self.ee.configured_gains()) if cmd.sets_gains else None
        self._advance(self._target, T, float(cmd.gripper), self.n_steps, cmd.force, cmd.torque, gains,
                      cmd.compliance_centre)
        self._target, self._gripper = T, float(cmd.gripper)
        return self.observe(images=bool(cmd.images))

    def _advance(self, T0: np.ndarray, T1: np.ndarray, gripper: float, n_steps: int,
                 force: np.ndarray | None = None, torque: np.ndarray | None = None,
                 gains: tuple | None = None, centre: np.ndarray | None = None) -> None:
        """``n_steps`` physics steps moving the set-point T0 -> T1, with the gripper at
        ``gripper``, the commanded wrench overlay ``force`` / ``torque`` (world, N / Nm) and
        impedance ``gains`` (K_t, K_r, D_t, D_r; None = the configured ones, also at reset) and
        the compliance ``centre`` (3,) in E (m; None = the TCP, also at reset)."""
        m, d = self.model, self.data
        self.ee.set_compliance_centre(centre)
        if gains is None:
            self.ee.restore_gains()
        else:
            self.ee.set_gains(*gains)
        chunk = self.cfg.chunk_steps
        self.ee.set_gripper(gripper)
        closed = gripper < self.part.grasp.width
        path = self.ee.target_path(T0, T1)
        overlay = self.cfg.scene.impedance.has_overlay
        self.ee.set_overlay(d.time, closed, force, torque)
        done = 0
        while done < n_steps:
            k = min(chunk, n_steps - done)
            done += k
            path(done / n_steps)
            if overlay:
                self.ee.set_overlay(d.time, closed, force, torque)
            if self.cfg.receptacle_motion is not None:
                T = self._T_BH0.copy()
                T[:3, 3] += self.cfg.receptacle_motion.offset(d.time)
                self._set_receptacle(T)
            self.stepper.step(d, k)
            if d.warning.number.any() or not np.isfinite(d.qacc).all():
                bad = [mujoco.mjtWarning(i).name for i in np.flatnonzero(d.warning.number)]
                raise SimulationError(f"simulation diverged at t={d.time:.3f}s (warnings: {bad or 'NaN state'})")
            self._peak_force = max(self._peak_force, self._object_contact_force())
            self._peak_pen = max(self._peak_pen, self._object_receptacle_penetration())

    # --- state helpers ---------------------------------------------------------
    def _set_receptacle(self, T_BH: np.ndarray) -> None:
        self.data.mocap_pos[self.rec_mocap] = T_BH[:3, 3]
        self.data.mocap_quat[self.rec_mocap] = mat_to_quat(T_BH[:3, :3])

    def _set_object(self, T_BO: np.ndarray) -> None:
        a = self.obj_qadr
        self.data.qpos[a:a + 3] = T_BO[:3, 3]
        self.data.qpos[a + 3:a + 7] = mat_to_quat(T_BO[:3, :3])
        self.data.qvel[self.model.jnt_dofadr[self.model.joint("object_free").id]:][:6] = 0

    def _place_distractors(self) -> None:
        """Clutter within 25 cm of the receptacle (where the cameras look), off its footprint."""
        sc = self.cfg.scene
        c = self._T_BH0[:3, 3]
        keep_out = float(np.hypot(*self.part.footprint)) + 0.02
        place_distractors(self.model, self.data, self.rngs["distractors"], sc.distractors, around(c, 0.25), c,
                          keep_out, sc.table_half)

    def _noisy_calibration(self) -> dict[str, CameraCalib]:
        mujoco.mj_forward(self.model, self.data)
        out = {}
        for cam in self.cfg.scene.cameras:
            K = self.renderer.intrinsics(cam.name)
            noise = random_pose_perturbation(self.rngs["calibration"], *self.cfg.calib_sigma)
            T_BC = self.renderer.extrinsics(self.data, cam.name)
            if cam.mount == "world":
                out[cam.name] = CameraCalib(K, "world", T_BC=T_BC @ noise)
                if cam.name == self.cfg.calib_rig:
                    rig_error = T_BC @ noise @ inv_pose(T_BC)  # believed <- true, world frame
            else:
                T_EC = inv_pose(self.ee.pose()) @ T_BC
                out[cam.name] = CameraCalib(K, "hand", T_EC=T_EC @ noise)
        if self.cfg.calib_rig is not None:
            if self.cfg.calib_rig not in out or out[self.cfg.calib_rig].mount != "world":
                raise ValueError(f"calib_rig {self.cfg.calib_rig!r} must name a world camera of the scene "
                                 f"(world cameras: {[n for n, c in out.items() if c.mount == 'world']})")
            for name, cal in out.items():
                if cal.mount == "world":
                    cal.T_BC = rig_error @ self.renderer.extrinsics(self.data, name)
        return out

    def _object_contacts(self, other: np.ndarray, exclude: bool = False) -> np.ndarray:
        """(ncon,) bool: contacts of the object with a geom flagged in ``other`` (ngeom,), or
        with ``exclude``: contacts of the object that involve no such geom."""
        geoms = self.data.contact.geom[: self.data.ncon]
        touches = other[geoms].any(axis=1)
        return self._is_obj_geom[geoms].any(axis=1) & (~touches if exclude else touches)

    def _object_receptacle_penetration(self) -> float:
        """Deepest current object-receptacle contact penetration (m, >= 0)."""
        pair = self._object_contacts(self._is_rec_geom)
        if not pair.any():
            return 0.0
        return float(max(0.0, -self.data.contact.dist[: self.data.ncon][pair].min()))

    def _object_contact_force(self) -> float:
        """Sum of contact normal forces on the object from everything but the pads (N)."""
        d, n = self.data, self.data.ncon
        # Object against anything but the finger pads: the insertion force, not the grip.
        on_obj = self._object_contacts(self._is_pad_geom, exclude=True)
        if not on_obj.any():
            return 0.0
        adr = d.contact.efc_address[:n][on_obj]
        if self._elliptic:
            return float(np.abs(d.efc_force[adr]).sum())
        # Pyramidal cone: the normal force is the sum of the 2(condim-1) edge forces.
        dims = d.contact.dim[:n][on_obj]
        rows = np.maximum(1, 2 * (dims - 1))
        return float(sum(d.efc_force[a:a + r].sum() for a, r in zip(adr, rows)))

    # --- outputs -----------------------------------------------------------------
    def object_pose(self) -> np.ndarray:
        a = self.obj_qadr
        return make_pose(quat_to_mat(self.data.qpos[a + 3:a + 7]), self.data.qpos[a:a + 3].copy())

    def receptacle_pose(self) -> np.ndarray:
        return make_pose(quat_to_mat(self.data.mocap_quat[self.rec_mocap]), self.data.mocap_pos[self.rec_mocap].copy())

    def observe(self, images: bool = True) -> Observation:
        """The robot's measurements now; ``images=False``: without rendering the cameras."""
        cams = self.cfg.obs_cameras if images else {}
        images = {}
        for cam, mode in cams.items():
            f = self.renderer.render(self.data, cam, rgb=mode in ("rgb", "rgbd"), depth=mode in ("depth", "rgbd"))
            noise = self.cfg.depth_noise if self.cfg.depth_noise is not None else self.renderer.cameras[cam].depth_noise()
            depth = None if f.depth is None else noise.apply(f.depth, self.rng)
            images[cam] = CameraImage(f.rgb, depth)
        calib = {k: CameraCalib(v.K, v.mount, None if v.T_BC is None else v.T_BC.copy(),
                                None if v.T_EC is None else v.T_EC.copy()) for k, v in self._calib.items()}
        return Observation(t=float(self.data.time), T_BE=self.ee.pose(), wrench=self.ee.wrench(),
                           gripper_width=self.ee.gripper_width(), images=images, calib=calib,
                           T_BH_prior=self._prior.copy())

    def info(self) -> Info:
        d = self.data
        T_BO, T_BH = self.object_pose(), self.receptacle_pose()
        T_HO = inv_pose(T_BH) @ T_BO
        depth, lateral, tilt, yaw = seat_errors(self.part, T_HO)
        pads = self._object_contacts(self._is_pad_geom)
        pad_ids = set(d.contact.geom[: d.ncon][pads].ravel().tolist()) & set(self.pad_geoms.tolist())
        return Info(
            t=float(d.time), T_BO=T_BO, T_BH=T_BH, T_BE=self.ee.pose(), T_HO=T_HO,
            depth_remaining=depth, lateral_error=lateral, tilt_error=tilt, yaw_error=yaw,
            seated=is_seated(self.part, T_HO), n_contacts=int(d.ncon),
            max_penetration=self._object_receptacle_penetration(), peak_penetration=self._peak_pen,
            physics_violation=self._peak_pen > penetration_limit(self.part),
            object_contact_force=self._object_contact_force(), peak_contact_force=self._peak_force,
            finger_contact=len(pad_ids) == 2,
        )

    def place_object(self, T_BO: np.ndarray) -> None:
        """Put the object at ``T_BO`` (world) and stop it: a part falling out of the hand,
        for perturbations only."""
        self._set_object(np.asarray(T_BO, float))
        mujoco.mj_forward(self.model, self.data)

    def displace_object_in_hand(self, T_E_delta: np.ndarray, max_penetration: float | None = None) -> bool:
        """Move the held object by ``T_E_delta`` (a pose expressed in frame E, applied on
        the left of T_EO) and stop it: an external knock, for perturbations only.
        ``max_penetration`` (m): a knock that moves a wider section of the part between the
        pads pushes them open (the servo is force-limited): both fingers open by the pads'
        deepest overlap. If the moved object would then still overlap anything deeper than
        this, leave the state as it was and return False. Why: a rigid part cannot be
        knocked into the table; teleported 3 mm into it, the penalty contact threw a gear
        out of the hand at 2.9 m/s within one control period (README, Insert-One)."""
        m, d = self.model, self.data
        spec = mujoco.mjtState.mjSTATE_INTEGRATION
        saved = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, saved, spec)
        T_BE = self.ee.pose()
        T_EO = inv_pose(T_BE) @ self.object_pose()
        self._set_object(T_BE @ T_E_delta @ T_EO)
        mujoco.mj_forward(m, d)
        if max_penetration is None:
            return True
        def deepest(contacts: np.ndarray) -> float:  # deepest overlap (m, >= 0) among these contacts
            return float(max(0.0, -d.contact.dist[: d.ncon][contacts].min())) if contacts.any() else 0.0

        pad_overlap = deepest(self._object_contacts(self._is_pad_geom))
        if pad_overlap > max_penetration:
            d.qpos[self.ee.finger_qadr] += pad_overlap
            mujoco.mj_forward(m, d)
        if deepest(self._is_obj_geom[d.contact.geom[: d.ncon]].any(axis=1)) > max_penetration:
            mujoco.mj_setState(m, d, saved, spec)
            mujoco.mj_forward(m, d)
            return False
        return True

    def true_camera_pose(self, camera: str) -> np.ndarray:
        """Ground-truth T_BC (oracle / metrics / dataset labels only)."""
        return self.renderer.extrinsics(self.data, camera)

    def close(self) -> None:
        self.renderer.close()
