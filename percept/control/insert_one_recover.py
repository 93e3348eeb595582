"""Insert-One's recoveries from a bad grasp (our additions), a mixin of
:class:`~percept.control.insert_one.InsertOneBase` (which holds the state they use):

* the **regrasp**: a part held deeper between the fingers than demonstrated is put down and
  picked again (:mod:`percept.control.insert_one_regrasp`, ``InsertOneConfig.regrasp``);
* the **re-pick**: a part whose track is lost while the fingers, commanded shut on it, have
  closed on nothing fell out of the hand; the hand opens, goes back to its start pose (phase
  ``go_home``) and
  the part is found on the table and picked again (:class:`~percept.control.insert_one_grasp.Retreat`,
  ``InsertOneConfig.repick``). In Table I the gear's knock threw it out of the grasp in 2 of
  20 episodes (README, Insert-One).

Frames as in :mod:`percept.control.insert_one_align`; metres, seconds. No ground truth.
"""
from __future__ import annotations

import numpy as np

from percept.control.base import Action
from percept.control.insert_one_grasp import Retreat, TableGrasp, grasp_pose, open_width
from percept.control.insert_one_regrasp import PutDown, in_hand_depth
from percept.geometry.se3 import inv_pose
from percept.sim.observation import Observation


class TrackLost(RuntimeError):
    """The tracker lost the object: the episode cannot go on."""


class Recoveries:
    """The regrasp and the re-pick (see the module docstring)."""

    def _needs_regrasp(self, obs: Observation, T_CO: np.ndarray) -> bool:
        """At each alignment iteration until it has fired once: if the part sits more than
        ``regrasp.depth_m`` deeper between the fingers than demonstrated, start putting it
        down; the alignment then starts again from eq. 5 after the pick (trace
        ``in_hand_depth_mm`` per check and ``regrasp`` 1 once it fired). Checked at every
        iteration, not only before eq. 5: along its axis the held part is seen mostly by its
        end faces, and three updates from the demonstrated grasp found 1.3 mm of a true 8.1 mm
        (Table II, T_EO episode 11); it had converged by the next iteration. The in-hand pose
        is eq. 2 with the hand placed in the camera by the robot's own motion since the demo,
        so a wrong believed T_BC does not fake a depth."""
        c = self.cfg.regrasp
        if c.depth_m <= 0 or self._regrasped:
            return False
        T_EO = inv_pose(self.demo.predicted_T_CE(obs.T_BE)) @ T_CO
        depth = in_hand_depth(T_EO, self.demo.T_EO_p)
        self._trace.setdefault("in_hand_depth_mm", []).append(1e3 * depth)
        if depth <= c.depth_m:
            return False
        self._regrasped, self.iteration = True, 0
        self._trace["regrasp"] = [1.0]
        R_up = self.demo.T_BE_p[:3, :3] @ self.demo.T_EO_p[:3, :3]
        self.put_down = PutDown(c, self.setpoint, T_EO, R_up, self.part.grasp.width, self.k.dt)
        self.phase = "put_down"
        return True

    def _step_put_down(self, obs: Observation) -> Action:
        """One period of the put-down; once the hand is clear, the eq. 3 pick of the tracked part."""
        self.held = self.put_down.held
        self._track(obs)
        cmd, done = self.put_down.step(obs)
        self.setpoint = self.put_down.setpoint.copy()
        if done:
            T_BO = self.tracker.T_BO
            if self.cfg.grasp_through_demo:
                T_BO = self.demo.T_BC_demo() @ inv_pose(self.T_BC) @ T_BO
            T_g = grasp_pose(T_BO, self.demo.T_EO_p, self.demo.T_BE_p[:3, :3], self.part.symmetry)
            self.pick = TableGrasp(self.cfg.grasp, T_g, self.part.grasp.width, self.k.dt, self.setpoint)
            self.held, self._picked, self.phase = False, True, "grasp"
        return Action(cmd, self.put_down.phase, False)

    def _start_repick(self, obs: Observation) -> Action:
        """The part fell out of the hand (its track lost, the fingers shut on nothing): open,
        go back to the start pose, then find it on the table and pick it again (trace
        ``repick``: the count, and ``repick_t_s``: when)."""
        T_from = {"grasp": getattr(self, "pick", None), "put_down": self.put_down}.get(self.phase)
        T_from = T_from.setpoint if T_from is not None else self.setpoint
        self._repicks += 1
        self._trace["repick"] = [float(self._repicks)]
        self._trace.setdefault("repick_t_s", []).append(float(obs.t))
        open_m = open_width(self.cfg.grasp, self.part.grasp.width)
        self.retreat = Retreat(self.cfg.repick, T_from, self._T_BE_home, open_m, self.k.dt)
        self.held, self.via, self.iteration, self.phase = False, None, 0, "go_home"
        return self._step_retreat(obs)

    def _step_retreat(self, obs: Observation) -> Action:
        """One period of the retreat after a drop; once it is over, the table start again."""
        cmd, done = self.retreat.step(obs)
        self.setpoint = self.retreat.setpoint.copy()
        if not done:
            return Action(cmd, "go_home", False)
        if obs.gripper_width < self.part.grasp.width:
            raise TrackLost(f"the part fell out of the hand and the fingers did not open again "
                            f"(measured opening {1e3 * obs.gripper_width:.1f} mm)")
        self._reset_table(obs)
        self._picked = True
        return Action(cmd, "go_home", False)
