"""ScriptedInsertion against a one-dimensional fake world: phase order, finishing against
the stop beyond the believed depth, a compliant press force, and the ways it ends."""
import numpy as np
import pytest

from percept.control.base import ScriptConfig, ScriptedInsertion
from percept.sim.env import Observation

DT = 0.05
K = 500.0  # N/m, the fake hand's (and the script's) stiffness along z
WEIGHT = 4.0  # N of held-part weight in the wrist reading: more than contact_force, so it must be tared


class FakeHand:
    """The TCP follows the set-point laterally at once and along z with a first-order lag,
    but cannot go below ``z_stop`` (the object is on the stop); pressed there, the wrist
    reads the spring force K (z - z_sp) plus the part's weight."""

    def __init__(self, z0: float, z_stop: float, k: float = K, lag: float = 0.5):
        self.T = np.eye(4)
        self.k = k
        self.T[2, 3] = z0
        self.z_stop, self.lag, self.t = z_stop, lag, 0.0
        self.max_spring = 0.0  # N, largest K (z - z_sp) while on the stop

    def obs(self, f_contact: float = 0.0) -> Observation:
        wrench = np.array([0.0, 0.0, f_contact - WEIGHT, 0.0, 0.0, 0.0])
        return Observation(t=self.t, T_BE=self.T.copy(), wrench=wrench, gripper_width=0.0, images={}, calib={},
                           T_BH_prior=np.eye(4))

    def step(self, T_sp: np.ndarray) -> Observation:
        self.t += DT
        z_sp = T_sp[2, 3]
        z = self.T[2, 3] + self.lag * (z_sp - self.T[2, 3])
        f = 0.0
        if z <= self.z_stop:
            z = self.z_stop
            f = self.k * (z - z_sp)
            self.max_spring = max(self.max_spring, f)
        self.T = T_sp.copy()
        self.T[2, 3] = z
        return self.obs(f)


def run(z_stop: float, cfg: ScriptConfig | None = None, stiffness=(K, K, K), max_steps: int = 2000):
    """Believed seated TCP pose: z = 0; the hand starts 2 cm above it, 1 cm aside."""
    cfg = cfg or ScriptConfig()
    depth = 0.01
    script = ScriptedInsertion(cfg, depth, DT, stiffness)
    hand = FakeHand(0.02 + depth, z_stop, k=float(stiffness[2]))
    hand.T[0, 3] = 0.01
    T_goal, up = np.eye(4), np.array([0.0, 0.0, 1.0])
    obs = hand.obs()
    script.reset(obs)
    log = []
    for _ in range(max_steps):
        T, phase, done = script.step(obs, T_goal, up, remaining=float(obs.T_BE[2, 3]))
        log.append({"t": obs.t, "phase": phase, "z": float(obs.T_BE[2, 3]), "z_sp": float(T[2, 3]), "done": done})
        if done:
            break
        obs = hand.step(T)
    return log, hand


def first_appearances(log):
    seen = []
    for e in log:
        if not seen or seen[-1] != e["phase"]:
            seen.append(e["phase"])
    return seen


def test_presses_past_the_believed_depth_onto_the_stop():
    # The stop lies 0.3 mm below where the controller believes the part is seated: stopping at
    # the believed depth (the old behaviour) would leave it short.
    log, hand = run(z_stop=-0.0003)
    assert first_appearances(log) == ["approach", "descend", "push", "press", "hold", "done"]
    assert log[-1]["done"] and log[-1]["z"] == pytest.approx(-0.0003)
    # The set-point went well below the believed seated pose: press_force / K = 20 mm.
    assert min(e["z_sp"] for e in log) == pytest.approx(-10.0 / K)
    # Compliant: the final press is K * travel ~ press_force, and never above max_press_force.
    final = log[-1]
    assert K * (final["z"] - final["z_sp"]) == pytest.approx(10.0 - K * 0.0003, abs=0.5)
    assert hand.max_spring <= 30.0


def test_done_only_after_contact_and_standstill_then_a_hold():
    cfg = ScriptConfig()
    log, _ = run(z_stop=-0.0003, cfg=cfg)
    press = [e for e in log if e["phase"] == "press"]
    hold = [e for e in log if e["phase"] == "hold"]
    assert press and hold
    # Hold lasts hold_s with the set-point fixed and the TCP at rest on the stop.
    assert log[-1]["t"] - hold[0]["t"] >= cfg.hold_s - 1e-9
    assert len({e["z_sp"] for e in hold}) == 1 and all(e["z"] == pytest.approx(-0.0003) for e in hold)
    # The press phase began at the believed depth (within depth_tol), before the stop.
    assert press[0]["z"] <= cfg.depth_tol and press[0]["z"] > -0.0003


def test_no_stop_within_reach_ends_by_press_timeout_not_done():
    # Nothing below: the tared part weight alone must not count as contact.
    cfg = ScriptConfig()
    log, _ = run(z_stop=-np.inf, cfg=cfg)
    assert log[-1]["phase"] == "press_timeout" and "hold" not in first_appearances(log)
    assert min(e["z_sp"] for e in log) >= -cfg.press_force / K - 1e-12  # the floor below the belief


def test_blocked_above_the_believed_depth_stalls_with_a_bounded_force():
    log, hand = run(z_stop=0.005)  # the object sits 5 mm above where it should seat
    assert log[-1]["phase"] == "stalled"
    assert "press" not in first_appearances(log)
    assert 0 < hand.max_spring <= 30.0


def test_press_travel_follows_the_stiffness():
    log, _ = run(z_stop=-0.0003, stiffness=(2000.0, 2000.0, 2000.0))
    assert log[-1]["phase"] == "done"
    assert min(e["z_sp"] for e in log) == pytest.approx(-10.0 / 2000.0)


def test_max_press_force_caps_the_set_point_below_the_tcp():
    # Blocked 14 mm above the believed seat with the force limit out of the way: the floor
    # press_force / K below the belief would stretch the spring by 34 mm (17 N); the cap keeps
    # the set-point within max_press_force / K (15 N) of the TCP.
    cfg = ScriptConfig(force_limit=1e3, press_force=10.0, max_press_force=15.0)
    log, hand = run(z_stop=0.014, cfg=cfg)
    assert log[-1]["phase"] == "stalled"
    assert 14.0 <= hand.max_spring <= 15.0 + 1e-6
    assert all(e["z"] - e["z_sp"] <= 15.0 / K + 1e-9 for e in log)


def test_config_rejects_a_press_above_its_cap():
    with pytest.raises(ValueError, match="press_force"):
        ScriptConfig(press_force=40.0, max_press_force=30.0)
