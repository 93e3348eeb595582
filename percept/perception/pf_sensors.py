"""The filter's two sensors: the fixed pinhole camera (projection and rays) and the wrist
F/T reading turned into the contact wrench on the held peg (DLR seed Sec. 4.4-4.5), and the
friction-cone comparison of that wrench with a virtual one (ours, beyond the seed)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from percept.geometry.camera import Intrinsics, project_points_world
from percept.strict import ConfigError

#: The wrist F/T sensor's site in frame E, m (``ft_site`` in percept/sim/robot.py): the
#: measured torque is about this point.
FT_SITE_E = (0.0, 0.0, 0.06)

GRAVITY_B = np.array([0.0, 0.0, -9.81])


@dataclass(frozen=True)
class PinholeCamera:
    """A fixed monocular camera: intrinsics and optical-frame pose T_BC (4, 4)."""

    K: Intrinsics
    T_BC: np.ndarray

    @classmethod
    def from_calib(cls, calib) -> "PinholeCamera":
        """The camera an Observation's ``calib[name]`` (a CameraCalib) describes; it must be
        world-mounted (the seed's eye-to-hand camera, T_BV = const)."""
        if calib.mount != "world" or calib.T_BC is None:
            raise ConfigError(f"the particle filter needs a fixed (world) camera, got mount {calib.mount!r}")
        return cls(calib.K, np.asarray(calib.T_BC, float).copy())

    def project(self, P_B: np.ndarray) -> np.ndarray:
        """(N, 2) continuous pixel coordinates of world points (N, 3) (NaN behind)."""
        return project_points_world(np.atleast_2d(P_B), self.T_BC, self.K)

    def ray(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera centre (3,) and unit ray directions (N, 3) in B through pixels uv (N, 2)."""
        uv = np.atleast_2d(np.asarray(uv, float))
        d_C = np.stack([(uv[:, 0] - self.K.cx) / self.K.fx, (uv[:, 1] - self.K.cy) / self.K.fy,
                        np.ones(len(uv))], axis=1)
        d_B = d_C @ self.T_BC[:3, :3].T
        return self.T_BC[:3, 3].copy(), d_B / np.linalg.norm(d_B, axis=1, keepdims=True)


def contact_wrench_in_peg(wrench_E: np.ndarray, T_BE: np.ndarray, T_EO: np.ndarray, mass: float,
                          com_O: np.ndarray, site_E: np.ndarray = FT_SITE_E) -> np.ndarray:
    """The environment's wrench on the held peg, (6,) force N / torque Nm about O, frame O,
    from the wrist reading ``Observation.wrench`` (frame E, torque about the sensor site).

    The sensor reads the wrist's load on the hand: in quasi-static equilibrium it is minus
    the peg's weight (``mass`` kg at ``com_O``) minus the contact wrench, so both are
    undone here (free air gives zero)."""
    w = np.asarray(wrench_E, float)
    R_EB = np.asarray(T_BE, float)[:3, :3].T
    s = np.asarray(site_E, float)
    weight_E = mass * (R_EB @ GRAVITY_B)
    com_E = T_EO[:3, :3] @ np.asarray(com_O, float) + T_EO[:3, 3]
    F_E = -w[:3] - weight_E
    M_site = -w[3:] - np.cross(com_E - s, weight_E)
    M_O = M_site + np.cross(s - T_EO[:3, 3], F_E)  # about O's origin
    R_OE = T_EO[:3, :3].T
    return np.concatenate([R_OE @ F_E, R_OE @ M_O])


def friction_cone_residual(wrench_v: np.ndarray, centroid: np.ndarray,
                           wrench_m: np.ndarray, mu: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Measured minus predicted contact wrench when the contact may carry Coulomb friction and
    the penalty model's force magnitude is only a loose prediction (frame O; N, Nm about O).

    wrench_v: (N, 6) the samples' frictionless virtual wrenches; centroid: (N, 3) their contact
    centroids (m, O); wrench_m: (6,) the measured contact wrench; mu: friction coefficient.
    Per sample in contact (virtual force f_v, normal n = f_v / |f_v|), the measured force f_m is
    read as a normal force ``lam n`` (lam = max(f_m . n, 0)) plus a friction force t_e, its part
    across n up to ``mu lam`` (the cone); the predicted torque is the virtual one scaled to that
    normal force plus ``centroid x t_e``. Returns (r_force (N, 3): what neither explains;
    r_normal (N,): lam - |f_v|, the penalty model's magnitude error; r_torque (N, 3)). A sample
    out of contact (f_v = 0) explains nothing: r_force = f_m, r_normal = 0, r_torque = tau_m."""
    fv, tv = wrench_v[:, :3], wrench_v[:, 3:]
    fm, tm = np.asarray(wrench_m[:3], float), np.asarray(wrench_m[3:], float)
    mag = np.linalg.norm(fv, axis=1)
    touch = mag > 1e-9
    n = np.where(touch[:, None], fv / np.maximum(mag, 1e-12)[:, None], 0.0)
    a = n @ fm  # the measured force along each normal (0 out of contact, where n = 0)
    lam = np.maximum(a, 0.0)
    t = fm[None] - a[:, None] * n
    t_e = t * np.minimum(1.0, mu * lam / np.maximum(np.linalg.norm(t, axis=1), 1e-12))[:, None]
    r_force = fm[None] - lam[:, None] * n - t_e
    r_normal = lam - mag  # 0 out of contact
    tau_pred = tv * (lam / np.maximum(mag, 1e-12))[:, None] + np.cross(centroid, t_e)
    return r_force, r_normal, tm[None] - tau_pred
