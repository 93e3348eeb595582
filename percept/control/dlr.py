"""``dlr_pf``: the DLR visual-tactile particle filter with the adaptive tilt-and-align path
(seed 001, Sec. 4-6, Algorithm 3, Table 1).

What it sees (all from the Observation and TaskKnowledge): the RGB image of one fixed
world camera (``camera``, the believed calibration in ``obs.calib``), the measured T_BE,
the wrist wrench, the nominal grasp and the part's CAD; the hole's orientation and its
height band come from the told receptacle pose ``obs.T_BH_prior`` (the seed assumes a
known orientation and draws the initial z from a 10 mm band), its position only from the
camera and from contact.

Each filter step (``filter_hz``, the seed's 5 Hz command rate; every ``control_hz /
filter_hz``-th control period):

1. blob detection (:mod:`percept.perception.blob`); a detection whose size differs from the
   first one by more than ``blob_size_tol`` (a shadow merged into the hole, a partly hidden
   hole) is dropped, as the seed's occlusion rule intends;
2. until the first detection: wait (``init_timeout_s``, then the episode ends with phase
   ``blob_lost``); then :meth:`ParticleFilter.initialise_from_detection` with z centred on
   the told opening height;
3. :meth:`ParticleFilter.step` with the peg pose (measured T_BE, nominal grasp), the contact
   wrench on the peg (wrist reading minus the held peg's weight) and the blob, per
   ``likelihood`` (``visual_tactile``, ``tactile`` or ``visual``);
4. from filter step ``start_step`` (25, as in the seed) on: Algorithm 3
   (:class:`~percept.control.path.AdaptivePathExecutor`) on the interpolated tilt-and-align
   path relative to the estimated hole frame (estimated position, told orientation).

Every control period the set-point moves towards the executor's target at most ``v_max``
(20 mm/s, Table 1's Cartesian velocity) and ``w_max_deg``, with Table 1's impedance sent in
each Command: stiffness 5000/5000/3000 N/m (world axes; the task frame D is the peg frame,
within the 10 degree tilt of the world's) and 300/300/50 Nm/rad about the tool axes, and the
oscillation overlay 3/3/0 N at 1.5/2 Hz and 0.5/0.5/0 Nm at 1.5/1.4 Hz (tool axes) sampled
at the middle of each control period. Done once the TCP has moved slower than ``stop_speed`` along the hole axis for ``settle_s`` while a frame
of the last path segment is commanded (its frames below the floor are never reached: the
seed's push offset) and the tip is within ``depth_tol_mm`` of the estimated floor; at rest
higher up for ``stall_s`` it ends as ``stalled``; or on ``timeout_s``.

Trace (one entry per act call; filter values repeat between filter steps): the estimate
``est_x/y/z_mm`` (world), the weighted sample spread ``spread_x/y/z_mm``, ``path_index``,
``d_T_mm`` / ``d_R_deg``, ``blob_u/v_px`` (NaN when none), ``filter_ms``, ``n_eff`` and the
measured contact force on the peg ``fx/fy/fz_N`` (world; the filter's tactile input) and the
rigid-contact estimate ``est_rigid_x/y/z_mm`` (StepReport.estimate_rigid; reported, not followed)
and ``beta``, the likelihood's tempering exponent (1 without ``min_ess_fraction``).
"""
from __future__ import annotations

import numpy as np

from percept.control.base import Action, TaskKnowledge, register_controller
from percept.control.dlr_config import DlrConfig
from percept.control.dlr_retreat import Retreat, RetreatPolicy
from percept.control.motion import step_toward
from percept.control.path import AdaptivePathExecutor, interpolate_path
from percept.geometry.se3 import inv_pose, make_pose
from percept.geometry.so3 import rot_z
from percept.sim.observation import Command, Observation
from percept.strict import ConfigError

TRACE_KEYS = ("est_x_mm", "est_y_mm", "est_z_mm", "spread_x_mm", "spread_y_mm", "spread_z_mm", "path_index",
              "d_T_mm", "d_R_deg", "blob_u_px", "blob_v_px", "filter_ms", "n_eff", "vel_x_mm_s", "vel_y_mm_s",
              "reinit", "fx_N", "fy_N", "fz_N", "est_rigid_x_mm", "est_rigid_y_mm", "est_rigid_z_mm", "retreat",
              "beta")


def _wave(amp, freq, t: float) -> np.ndarray:
    return np.asarray(amp, float) * np.sin(2 * np.pi * np.asarray(freq, float) * t)


@register_controller("dlr_pf")
class DlrParticleFilterController:
    requires_oracle = False
    Config = DlrConfig

    def __init__(self, knowledge: TaskKnowledge, cfg: DlrConfig):
        # Heavy imports here: percept.control itself loads neither mujoco nor trimesh.
        from percept.perception.blob import BlobDetector, BlobParams
        from percept.strict import from_dict

        self.k, self.cfg, self.part = knowledge, cfg, knowledge.part
        self.dt = knowledge.dt
        self.every = max(1, int(round(knowledge.control_hz / cfg.filter_hz)))
        self.detector = BlobDetector(from_dict(BlobParams, cfg.blob, "controller.dlr_pf.blob"))
        self.T_OE = np.asarray(self.part.grasp.T_OG, float)  # E in O: T_BE = T_BO @ T_OG
        self.T_EO = inv_pose(self.T_OE)
        # The peg tip (O's origin) in E: the compliance centre sent in each Command (or None: TCP).
        self.centre_E = self.T_EO[:3, 3].copy() if cfg.compliance_centre == "tip" else None
        self.mass = float(self.part.obj.mass)
        self.com_O = np.asarray(self.part.obj.visuals[0].mesh.center_mass, float)
        R_HO = rot_z(np.deg2rad(cfg.peg_yaw_deg)) @ np.asarray(self.part.T_HO_seated, float)[:3, :3]
        self.frames = interpolate_path(cfg.path, cfg.points_per_mm, cfg.points_per_deg, R_HO, cfg.scale_xyz)
        self.executor = AdaptivePathExecutor(self.frames, 1e-3 * cfg.d_t_max_mm, np.deg2rad(cfg.d_r_max_deg))
        # The last segment (row L-1 -> row L) pushes past the floor: its frames beyond the stop
        # are never reached, so the episode may end anywhere on it once the peg is at rest.
        self.final_start = len(interpolate_path(cfg.path[:-1], cfg.points_per_mm, cfg.points_per_deg,
                                                R_HO, cfg.scale_xyz)) - 1 if len(cfg.path) > 1 else 0
        self.pf = None
        self._trace: dict[str, list[float]] = {k: [] for k in TRACE_KEYS}

    # ------------------------------------------------------------------ episode
    def _camera(self, obs: Observation):
        from percept.perception.particle_filter import PinholeCamera

        calib = obs.calib.get(self.cfg.camera)
        if calib is None:
            raise ConfigError(f"dlr_pf needs the world camera {self.cfg.camera!r} in the observation "
                              f"(configs/controller/dlr_pf.yaml); got {sorted(obs.calib)}")
        return PinholeCamera.from_calib(calib)

    def _filter(self, obs: Observation):
        """The filter, built at the first detection (the contact model's voxel map takes
        seconds to build the first time in a process; an episode without a blob skips it)."""
        from percept.perception.blob import far_wall_point_H
        from percept.perception.contact_model import ContactModel, receptacle_mesh
        from percept.perception.particle_filter import FilterParams, ParticleFilter

        c = self.cfg
        sv = 1e-3 * c.sigma_velocity_mm_s
        feature = (0.0, 0.0, 0.0)
        if c.blob_feature == "far_wall":
            vm = ContactModel.from_part(self.part).voxmap  # cached: the filter's own model below
            feature = tuple(float(v) for v in far_wall_point_H(receptacle_mesh(self.part), vm, obs.T_BH_prior,
                                                                 self.cam.T_BC[:3, 3]))
        params = FilterParams(n_samples=c.n_samples, sigma_v_px=c.sigma_v_px, occlusion_px=c.occlusion_px,
                              likelihood=c.likelihood, miss_likelihood=c.miss_likelihood, clip_z_band=c.clip_z_band,
                              sigma_x=(0.0, sv, 0.0, sv, 0.0, 0.0), feature_H=feature, clear_blob=c.clear_blob,
                              max_speed=None if c.max_speed_mm_s is None else 1e-3 * c.max_speed_mm_s,
                              reinit_px=c.reinit_px, friction_mu=c.friction_mu,
                              sigma_force=c.sigma_force, sigma_normal=c.sigma_normal, min_ess=c.min_ess_fraction)
        # The filter's own random stream: fixed per config seed and start pose (reproducible).
        seed = (c.seed, *np.round(1e6 * obs.T_BE[:3, 3]).astype(np.int64).tolist())
        return ParticleFilter.for_part(self.part, self.cam, params, R_BH=self.R_BH, seed=abs(hash(seed)) % (2 ** 32))

    def reset(self, obs: Observation) -> None:
        self.cam = self._camera(obs)
        self.pf = None
        self.seed_obs = obs
        self.R_BH = np.asarray(obs.T_BH_prior[:3, :3], float).copy()
        self.z_band = float(obs.T_BH_prior[2, 3])
        self.up = self.R_BH[:, 2].copy()
        self.t0 = obs.t
        self.n_act = 0
        self.n_filter = 0
        self.target = obs.T_BE.copy()
        self.goal = obs.T_BE.copy()
        self.executor.reset()
        self.retreat = None if self.cfg.retreat_after_s is None else Retreat(
            RetreatPolicy(after_s=self.cfg.retreat_after_s, max_retries=self.cfg.retreat_max), obs.T_BE,
            self.R_BH[:, 2])
        self.blob_size: float | None = None
        self.last = {k: float("nan") for k in TRACE_KEYS}
        self._z_prev: float | None = None
        self._still_since: float | None = None
        for v in self._trace.values():
            v.clear()

    def _detect(self, obs: Observation) -> np.ndarray | None:
        img = obs.images.get(self.cfg.camera)
        if img is None or img.rgb is None:
            return None
        blobs = self.detector.detect_all(img.rgb)
        if not blobs:
            return None
        u, v, size = blobs[0]
        if self.blob_size is None:
            self.blob_size = size
        elif abs(size - self.blob_size) > self.cfg.blob_size_tol * self.blob_size:
            return None
        return np.array([u, v])

    def _filter_step(self, obs: Observation) -> str | None:
        """One filter / executor step; returns a terminal phase name or None."""
        from percept.perception.particle_filter import contact_wrench_in_peg

        c = self.cfg
        uv = self._detect(obs) if (self.pf is None or self.pf.params.uses_visual) else None
        self.last["blob_u_px"], self.last["blob_v_px"] = (float(uv[0]), float(uv[1])) if uv is not None \
            else (float("nan"), float("nan"))
        if self.pf is None:
            if uv is None:
                return "blob_lost" if obs.t - self.t0 > c.init_timeout_s else None
            self.pf = self._filter(self.seed_obs)
            self.pf.initialise_from_detection(uv, self.z_band, obs.t)
            return None
        T_BO = obs.T_BE @ self.T_EO
        wrench = contact_wrench_in_peg(obs.wrench, obs.T_BE, self.T_EO, self.mass, self.com_O) \
            if self.pf.params.uses_tactile else None
        rep = self.pf.step(obs.t, T_BO, wrench, uv)
        if wrench is not None:  # the measured contact force on the peg, world (N)
            self.last.update(zip(("fx_N", "fy_N", "fz_N"), (float(v) for v in T_BO[:3, :3] @ wrench[:3])))
        self.last.update(zip(("est_rigid_x_mm", "est_rigid_y_mm", "est_rigid_z_mm"),
                             (1e3 * float(v) for v in rep.estimate_rigid)))
        self.n_filter += 1
        est, spr = rep.estimate, rep.spread
        self.last.update(est_x_mm=1e3 * est[0], est_y_mm=1e3 * est[1], est_z_mm=1e3 * est[2],
                         spread_x_mm=1e3 * spr[0], spread_y_mm=1e3 * spr[1], spread_z_mm=1e3 * spr[2],
                         filter_ms=rep.ms, n_eff=rep.n_eff, vel_x_mm_s=1e3 * rep.velocity[0],
                         vel_y_mm_s=1e3 * rep.velocity[1], reinit=float(rep.reinitialised), beta=rep.beta)
        if self.n_filter >= c.start_step:
            if self.retreat is not None and self.retreat.active:
                seen = uv is not None or not self.pf.params.uses_visual
                if not self.retreat.observe(seen, obs.T_BE, obs.t):
                    self.goal = self.retreat.goal(obs.T_BE)
                    return None
                self.executor.reset()  # back home with the hole in view: the path again
            T_BC_hat = make_pose(self.R_BH, est)
            st = self.executor.step(T_BC_hat, T_BO)
            self.goal = st.T_BD @ self.T_OE
            self.last.update(path_index=float(st.index), d_T_mm=1e3 * st.d_T, d_R_deg=float(np.rad2deg(st.d_R)))
            if self.retreat is not None and self.retreat.progress(obs.t, st.index, st.index >= self.final_start,
                                                                  obs.T_BE):
                self.goal = self.retreat.goal(obs.T_BE)
        self.last["retreat"] = float(self.retreat is not None and self.retreat.active)
        return None

    def act(self, obs: Observation) -> Action:
        c = self.cfg
        phase = "observe"
        done = False
        if obs.t - self.t0 > c.timeout_s:
            phase, done = "timeout", True
        elif self.n_act % self.every == 0:
            end = self._filter_step(obs)
            if end is not None:
                phase, done = end, True
        self.n_act += 1
        settling = False
        if not done and self.n_filter >= c.start_step:
            retreating = self.retreat is not None and self.retreat.active
            final = self.executor.index >= self.final_start and not retreating
            phase = "retreat" if retreating else ("path_final" if final else "path")
            self.target = step_toward(self.target, self.goal, self.dt, c.v_max, np.deg2rad(c.w_max_deg))
            if c.lateral_force_max is not None:
                self._clamp_lateral(obs, c.lateral_force_max)
            if final and c.release_in_hole_mm is not None and self._tip_H(obs)[2] <= -1e-3 * c.release_in_hole_mm:
                self._release_lateral(obs)
            # End: the last frame commanded and the TCP at rest along the hole axis.
            z = float(self.up @ obs.T_BE[:3, 3])
            speed = np.inf if self._z_prev is None else abs(z - self._z_prev) / self.dt
            self._z_prev = z
            if final and speed < c.stop_speed:
                self._still_since = obs.t if self._still_since is None else self._still_since
                still = obs.t - self._still_since
                # tip height above the estimated floor (the estimate's told orientation)
                at_floor = self._tip_H(obs)[2] <= -self.part.insertion_depth + 1e-3 * c.depth_tol_mm
                if at_floor and c.release_lateral:
                    self._release_lateral(obs)
                settling = at_floor
                if at_floor and still >= c.settle_s:
                    phase, done = "done", True
                elif still >= c.stall_s:
                    phase, done = "stalled", True
            else:
                self._still_since = None
        for k in TRACE_KEYS:
            self._trace[k].append(self.last[k])
        t_mid = obs.t + 0.5 * self.dt
        R = obs.T_BE[:3, :3]
        wiggle = 0.0 if settling and not c.settle_overlay else 1.0
        k_r = c.stiffness_r
        if settling and c.settle_tilt_stiffness is not None:
            k_r = (c.settle_tilt_stiffness, c.settle_tilt_stiffness, c.stiffness_r[2])
        cmd = Command(self.target.copy(), 0.0, stiffness_t=c.stiffness_t, stiffness_r=k_r,
                      force=wiggle * _wave(c.force_amp, c.force_freq, t_mid),
                      torque=wiggle * (R @ _wave(c.torque_amp, c.torque_freq, t_mid)), compliance_centre=self.centre_E)
        return Action(cmd, phase, done)

    def _tip_H(self, obs: Observation) -> np.ndarray:
        """(3,) the measured peg tip relative to the estimated hole origin, hole axes (m)."""
        return self.R_BH.T @ ((obs.T_BE @ self.T_EO)[:3, 3] - self.estimate())

    def _release_lateral(self, obs: Observation) -> None:
        """Zero the lateral spring force: the set-point's position across the hole axis = the
        measured TCP (its orientation and its position along the axis stay commanded)."""
        d = obs.T_BE[:3, 3] - self.target[:3, 3]
        self.target = self.target.copy()
        self.target[:3, 3] += d - (self.up @ d) * self.up

    def _clamp_lateral(self, obs: Observation, force_max: float) -> None:
        """Shorten the set-point's offset across the hole axis from the measured compliance
        centre (the tip under the nominal grasp, or the TCP) so that the lateral spring force,
        stiffness_t (world axes) times that offset, is at most force_max (N); the axial part of
        the offset and the orientation stay commanded."""
        c_E = np.zeros(3) if self.centre_E is None else self.centre_E
        d = self.target[:3, :3] @ c_E + self.target[:3, 3] - (obs.T_BE[:3, :3] @ c_E + obs.T_BE[:3, 3])
        lat = d - (self.up @ d) * self.up
        f = float(np.linalg.norm(np.asarray(self.cfg.stiffness_t, float) * lat))
        if f > force_max:
            self.target = self.target.copy()
            self.target[:3, 3] -= (1.0 - force_max / f) * lat

    def trace(self) -> dict[str, list[float]]:
        return {k: list(v) for k, v in self._trace.items()}

    def estimate(self) -> np.ndarray | None:
        """(3,) the last estimated hole position in B (m), or None before initialisation."""
        if self.pf is None or self.pf.x is None:
            return None
        return 1e-3 * np.array([self.last["est_x_mm"], self.last["est_y_mm"], self.last["est_z_mm"]])
