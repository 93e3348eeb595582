"""Adaptive sub-stepping of impacts: the object's fast steps split so contacts stay rigid.

SI units; the world frame B has the table top at z = 0. :class:`ImpactStepper` is what
:class:`percept.sim.env.InsertionEnv` steps the physics with; ``SceneConfig.impact_sink`` and
``max_substeps`` configure it (``impact_sink=0``: whole steps always, the old world).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

# Impacts. A contact with time constant tau stops a part arriving at speed v after sinking
# about v tau / e, and tau cannot go below 2 steps: at 1 ms steps a landing at 80 mm/s sank
# 0.05 mm, and parts that slip off a rim under a 40 N guarded press (the wrist spring wound
# up by 80 mm) hit the walls at 0.2-0.5 m/s and sank 0.1-0.6 mm. So a step in which a point
# of the object moves fast enough to sink more than IMPACT_SINK is split into k <=
# MAX_SUBSTEPS substeps, the part and table contacts' time constant divided by k with them:
# k = ceil(v 2 dt / (e IMPACT_SINK)), splitting above 13.6 mm/s; presses at 10 mm/s and
# seated, pressed parts run whole steps. Measured on 12 wedged square-peg presses (worst of
# 0.123 mm with whole steps): noslip 0.091, solimp (0.9999, 0.99995) 0.090, no multiccd 0.118,
# libccd 0.115, pyramidal cone 0.144, impratio 10 0.094, 0.5 ms steps 0.033 (and 2x the cost
# everywhere; snaps past the yaw limit still 0.11-0.25 mm); split steps 0.010. A margin does
# not help: MuJoCo holds contacts at the margin and ignores those inside a gap.
IMPACT_SINK = 0.01e-3  # m
MAX_SUBSTEPS = 16
NEAR = 5e-3  # m: bounding spheres of object and receptacle (or the table top) this close count


class ImpactStepper:
    """Physics steps that split where the insertion object moves fast (see IMPACT_SINK).

    Each step first bounds the speed v of any point of the object, |v_com| + r |omega| (r:
    the largest distance from its centre of mass to a corner of a collision geom's bounding
    box, m), and where a contact of time constant 2 dt would sink more than ``impact_sink``
    stopping it (v 2 dt / e) runs k = ceil(v 2 dt / (e impact_sink)) <= ``max_substeps``
    substeps instead, the time constant (solref[0]) of the part and table geoms divided by
    k for them (scene.SOLREF: two substeps). Time advances by one step either way. A part carried
    fast far from the receptacle's bounding sphere and the table top takes whole steps.

    >>> round(np.e * IMPACT_SINK / (2 * 0.001) * 1e3, 1)  # mm/s above which a 1 ms step splits
    13.6
    """

    def __init__(self, model: mujoco.MjModel, impact_sink: float = IMPACT_SINK, max_substeps: int = MAX_SUBSTEPS):
        self.model = model
        self.dt = float(model.opt.timestep)
        self.impact_sink, self.max_substeps = float(impact_sink), int(max_substeps)
        body = model.body("object").id
        self.dof = int(model.jnt_dofadr[model.joint("object_free").id])
        rec = model.body("receptacle").id
        self.body, self.rec = body, rec
        self.radius = self._radius(model, body)
        self.reach = self.radius + self._radius(model, rec, about_com=False) + NEAR
        # part (object, receptacle) and table collision geoms: the ones that carry SOLREF
        rigid = np.isin(model.geom_bodyid, [0, body, rec]) & (model.geom_contype > 0)
        self.rigid = np.flatnonzero(rigid)
        self.substeps = 0  # counts split steps (diagnostics)

    @staticmethod
    def _radius(model: mujoco.MjModel, body: int, about_com: bool = True) -> float:
        """Largest distance (m) from the body's centre of mass (or its origin) to a corner
        of one of its collision geoms' bounding boxes (a bound on the lever of omega)."""
        r = 0.0
        for g in np.flatnonzero((model.geom_bodyid == body) & (model.geom_contype > 0)):
            c = model.geom_aabb[g, :3]
            h = model.geom_aabb[g, 3:]
            # geom frame relative to the body; the AABB is in the geom frame
            R = np.empty(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h + c
            pts = corners @ R.reshape(3, 3).T + model.geom_pos[g] - (model.body_ipos[body] if about_com else 0.0)
            r = max(r, float(np.linalg.norm(pts, axis=1).max()))
        return r

    def step(self, data: mujoco.MjData, n: int) -> None:
        """Advance ``data`` by ``n`` steps of the model's timestep."""
        m = self.model
        if self.impact_sink <= 0 or self.max_substeps <= 1:
            mujoco.mj_step(m, data, nstep=n)
            return
        dt, r, step = self.dt, self.radius, mujoco.mj_step
        lim = np.e * self.impact_sink / (2 * dt)  # m/s: faster than this, split
        v = data.qvel[self.dof:self.dof + 6]  # views: they follow the state
        com, origin = data.xipos[self.body], data.xpos[self.rec]
        for _ in range(n):
            vx, vy, vz, wx, wy, wz = v.tolist()
            speed = math.sqrt(vx * vx + vy * vy + vz * vz) + r * math.sqrt(wx * wx + wy * wy + wz * wz)
            if not speed > lim:  # (a NaN state steps on; the env reports the divergence)
                step(m, data)
                continue
            # far from the receptacle and the table top (z = 0) nothing can be hit this step
            px, py, pz = com.tolist()
            qx, qy, qz = origin.tolist()
            gap = speed * dt
            if (pz - r > NEAR + gap and
                    (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2 > (self.reach + gap) ** 2):
                step(m, data)
                continue
            k = min(self.max_substeps, int(np.ceil(speed / lim)))
            self.substeps += 1
            tc = m.geom_solref[self.rigid, 0].copy()
            m.opt.timestep = dt / k
            m.geom_solref[self.rigid, 0] = tc / k
            try:
                mujoco.mj_step(m, data, nstep=k)
            finally:
                m.opt.timestep = dt
                m.geom_solref[self.rigid, 0] = tc
