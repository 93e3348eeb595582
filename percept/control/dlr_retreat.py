"""Retreat and retry for ``dlr_pf`` (our addition to the seed's Algorithm 3).

When the adaptive executor has not advanced along the tilt-and-align path for ``after_s``
seconds before the last segment (the peg stands on the top face beside a hole the estimate has
lost, or is jammed at the entrance), the hand first lifts ``lift_m`` straight up the hole axis
(out of the opening without dragging along its wall) and then goes back to the episode's start
pose (beside
and above the opening, where the fixed camera sees the hole), waits there until the blob has
been detected in ``blob_steps`` consecutive filter steps (the filter's sensor resetting and
visual term re-localise the hole), and starts the path again from its first frame. At most
``max_retries`` times per episode.

Plain numpy; the policy sees only what the controller sees (its executor index, its filter
steps' detections and the measured hand pose).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RetreatPolicy:
    """after_s: no path progress this long (s) past the first frame and before the last segment
    triggers a retreat.
    max_retries: retreats per episode. blob_steps: consecutive filter steps with a detection at
    the start pose before the path restarts. reach_m: the hand counts as at a waypoint within
    this distance (m). lift_m: the straight lift along the hole axis first (m)."""

    after_s: float = 3.0
    max_retries: int = 1
    blob_steps: int = 5
    reach_m: float = 5e-3
    lift_m: float = 0.03


class Retreat:
    """The retreat state of one episode: ``home`` (4, 4) is the hand pose to go back to."""

    def __init__(self, policy: RetreatPolicy, home: np.ndarray, up: np.ndarray):
        self.policy = policy
        self.home = np.asarray(home, float).copy()
        self.up = np.asarray(up, float) / np.linalg.norm(up)
        self.lift: np.ndarray | None = None  # the first waypoint, until reached
        self.active = False
        self.retries = 0
        self._index: int | None = None
        self._since = 0.0
        self._streak = 0

    def progress(self, t: float, index: int, final: bool, T_BE: np.ndarray) -> bool:
        """Record the executor's index at time t (s) of a filter step (T_BE: the measured hand);
        True when a retreat starts now (no progress for ``after_s`` before the last segment,
        retries left)."""
        if self._index != index:
            self._index, self._since = index, t
            return False
        # index 0 is the approach from the start pose (seconds long by design), never a stall
        if index >= 1 and not final and t - self._since > self.policy.after_s and self.retries < self.policy.max_retries:
            self.active, self._streak = True, 0
            self.retries += 1
            self.lift = np.asarray(T_BE, float).copy()
            self.lift[:3, 3] += self.policy.lift_m * self.up
            return True
        return False

    def goal(self, T_BE: np.ndarray) -> np.ndarray:
        """(4, 4) where the hand goes now: the lift waypoint until it is reached, then home."""
        if self.lift is not None and float(np.linalg.norm(np.asarray(T_BE, float)[:3, 3] - self.lift[:3, 3])) \
                < self.policy.reach_m:
            self.lift = None
        return self.home if self.lift is None else self.lift

    def observe(self, blob_seen: bool, T_BE: np.ndarray, t: float) -> bool:
        """While retreating, record one filter step's detection and the measured hand pose;
        True when the retreat is over (back home with the blob seen ``blob_steps`` times in a
        row): the caller restarts the path."""
        if not self.active:
            return False
        home = float(np.linalg.norm(np.asarray(T_BE, float)[:3, 3] - self.home[:3, 3])) < self.policy.reach_m
        self._streak = self._streak + 1 if (blob_seen and home) else 0
        if self._streak >= self.policy.blob_steps:
            self.active = False
            self._index, self._since = None, t
            return True
        return False
