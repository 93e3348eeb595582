"""Insert-One's numerical simulation (seed 000, Sec. IV-A, Fig. 4): the alignment law under
calibration (T_BC) and in-hand (T_EO) pose noise, pure numpy, no rendering.

    python eval.py suite=insert_one_fig4                       # outputs/eval/insert_one_fig4/
    python -m percept.eval.insert_one_fig4 out=outputs/fig4 goals=100 iterations=40

The model (eq. 12): a camera C at the ``front`` camera's place (0.45, 0, 0.30) m looking at
(0, 0, 0.02) m, the object held 26 mm below the TCP (a small random T_EO per goal), and
``goals`` random pre-insertion poses (TCP within +-5 cm of (0, 0, 0.06) m, any yaw, tilt
~0.2 rad), each giving T_CO_p = T_BC^-1 T_BE_p T_EO with the true T_BC and T_EO. The robot
starts ~3 cm / 0.3 rad from the goal and moves exactly where it is told. Each iteration the
object is where the true chain puts it, T_CO[t] = T_BC^-1 T_BE[t] T_EO.

The controller holds T_BC' = T_BC N_C and T_EO' = T_EO N_O, with N a Gaussian pose offset
(:func:`~percept.geometry.se3.random_pose_perturbation`: ``sigma_mm`` per axis in
translation, ``sigma_deg`` per axis of the rotation vector, all 6 DoF, one draw per goal and
kept for the run, the same standard-normal draws at every level). The law is the
controller's own code (:mod:`percept.control.insert_one_align`): eq. 5 once
(:func:`direct_target`, fed T_CO' = T_BC'^-1 T_BE T_EO' so that the in-hand pose it uses is
the injected T_EO', as in the paper), then eqs. 6-8 (:func:`feedback_target`, K_t = 1,
K_R = 0.3) with the *measured* T_CO. e_c (eq. 4, :func:`pose_dist`, rad + m) is always the
true one, T_CO[t] against T_CO_p. Iteration n = 0 is the pose eq. 5 reached (Direct
Control; Fig. 4's "initial control error" grows with the noise, so it is after eq. 5);
n >= 1 after n feedback updates. ``start`` is the error before eq. 5.

What the law is fed as "measured T_CO" decides where it goes (``measured``):

* ``camera`` (default, the paper's eq. 12 and the real system): the tracker measures the
  object in the camera's own frame from the image, which does not depend on the believed
  T_BC or T_EO. The law's fixed point is T_CO = T_CO_p, the true goal: noise in T_BC only
  rotates the correction (R_BC' for R_BC), which slows it; translation noise in T_BC and all
  T_EO noise only set the error eq. 5 leaves. The rotation error shrinks by about
  |1 - K_R exp(i theta)| per step (theta: the angle of T_BC's rotation error), so with
  K_R = 0.3 it converges for theta below ~80 deg, and the translation part (K_t = 1) by
  |1 - exp(i theta)| = 2 sin(theta / 2), below 60 deg; K_R > 2 overshoots and diverges.
  Our controller reads T_CO = T_BC'^-1 T_BO from a tracker that places its camera at T_BC',
  which cancels exactly with one camera (``insert_one`` tracks with ``front`` alone); fused
  cameras with independent calibration errors would not cancel, and T_CO would then depend
  on the belief.
* ``chain``: T_CO' = T_BC'^-1 T_BE T_EO', what the believed kinematic chain predicts.
  The law is then consistent with its own belief and stays where eq. 5 put it: the true
  e_c does not fall below Direct Control's (the pose offset by the noise). Only a
  measurement closes the loop.

``track_sigma`` ([mm, deg], default 0) adds independent tracker noise to each measurement
(the error then levels off at about that noise). Our controller estimates T_EO by eq. 2 at
the start pose with the believed T_BC instead of an independent T_EO': that shares the
calibration error with eq. 5 and cancels part of it, so this study's eq. 5 errors under
T_BC noise are an upper bound for it.
"""
from __future__ import annotations

import json
import sys
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from percept.control.insert_one_align import direct_target, feedback_target, pose_dist
from percept.geometry.se3 import inv_pose, make_pose, random_pose_perturbation
from percept.geometry.so3 import rot_z, so3_exp
from percept.strict import ConfigError, from_dict

#: Iterations quoted in the summary (Fig. 4 read-outs).
REPORT_AT = (0, 5, 10, 20)
#: Lowest e_c drawn (rad + m): the noise-free curves (exact after eq. 5) lie on it.
FLOOR = 1e-9


@dataclass
class Fig4Config:
    """goals: random goal poses averaged over. iterations: feedback updates after eq. 5.
    K_t, K_R: gains (eqs. 7, 6). bc_levels / eo_levels: [mm, deg] noise sigmas of T_BC
    (left panel) and T_EO (right panel); the other pose is exact. eps: thresholds of e_c
    (rad + m) counted in the summary (0.002: our controller's; 1e-5: the paper's).
    measured: ``camera`` or ``chain`` (module text). track_sigma: [mm, deg] tracker noise
    per measurement. seed: the goals' and noises' generator."""

    goals: int = 100
    iterations: int = 40
    K_t: float = 1.0
    K_R: float = 0.3
    bc_levels: list = field(default_factory=lambda: [[0, 0], [2, 2], [4, 4], [8, 8], [16, 16]])
    eo_levels: list = field(default_factory=lambda: [[0, 0], [2, 2], [4, 4], [8, 8], [16, 16]])
    eps: list = field(default_factory=lambda: [0.002, 1e-5])
    measured: str = "camera"
    track_sigma: list = field(default_factory=lambda: [0.0, 0.0])
    seed: int = 0

    def __post_init__(self) -> None:
        if self.goals < 1 or self.iterations < 1:
            raise ConfigError(f"insert_one_fig4: goals and iterations must be >= 1, got {self.goals}, {self.iterations}")
        if self.measured not in ("camera", "chain"):
            raise ConfigError(f"insert_one_fig4: measured must be camera or chain, got {self.measured!r}")
        for name in ("bc_levels", "eo_levels"):
            for lv in getattr(self, name):
                if len(lv) != 2 or min(lv) < 0:
                    raise ConfigError(f"insert_one_fig4: {name} entries are [mm, deg] >= 0, got {lv!r}")
        if len(self.track_sigma) != 2 or min(self.track_sigma) < 0:
            raise ConfigError(f"insert_one_fig4: track_sigma is [mm, deg] >= 0, got {self.track_sigma!r}")


def fig4_config(params: dict | None) -> Fig4Config:
    """Strict construction (unknown keys are a ConfigError naming them)."""
    return from_dict(Fig4Config, params or {}, "insert_one_fig4 params")


def look_at(eye, target) -> np.ndarray:
    """(4, 4) T_BC of an OpenCV camera at ``eye`` looking at ``target`` (m), image x along
    the world's horizontal, y down."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return make_pose(np.column_stack([x, np.cross(z, x), z]), eye)


@dataclass
class Goal:
    """One simulated task: true T_BC, T_EO, the goal T_BE_p (hence T_CO_p) and the start
    T_BE0 (all (4, 4), metres); seed: the goal's noise draws (T_BC, T_EO, tracker)."""

    T_BC: np.ndarray
    T_EO: np.ndarray
    T_BE_p: np.ndarray
    T_BE0: np.ndarray
    seed: int

    @property
    def T_CO_p(self) -> np.ndarray:
        return inv_pose(self.T_BC) @ self.T_BE_p @ self.T_EO


def make_goals(n: int, seed: int = 0) -> list[Goal]:
    """``n`` random goals (module text) from one generator."""
    rng = np.random.default_rng(seed)
    T_BC = look_at((0.45, 0.0, 0.30), (0.0, 0.0, 0.02))
    out = []
    for i in range(n):
        T_EO = make_pose(t=[0.0, 0.0, -0.026]) @ random_pose_perturbation(rng, 0.003, 0.05)
        R = rot_z(rng.uniform(-np.pi, np.pi)) @ so3_exp(np.r_[rng.normal(0.0, 0.2, 2), 0.0])
        T_BE_p = make_pose(R, [rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.06 + rng.uniform(-0.02, 0.02)])
        T_BE0 = T_BE_p @ random_pose_perturbation(rng, 0.03, 0.3)
        out.append(Goal(T_BC, T_EO, T_BE_p, T_BE0, int(rng.integers(2**31))))
    return out


def _noise(rng: np.random.Generator, sigma_mm: float, sigma_deg: float) -> np.ndarray:
    return random_pose_perturbation(rng, 1e-3 * sigma_mm, float(np.deg2rad(sigma_deg)))


def simulate(goal: Goal, bc_sigma=(0.0, 0.0), eo_sigma=(0.0, 0.0), iterations: int = 40, K_t: float = 1.0,
             K_R: float = 0.3, measured: str = "camera", track_sigma=(0.0, 0.0),
             law: Callable[..., np.ndarray] = feedback_target) -> np.ndarray:
    """True e_c (rad + m) of one goal: (iterations + 2,), [start, n = 0 (after eq. 5), n = 1, ...].

    bc_sigma, eo_sigma, track_sigma: (mm, deg) noise sigmas (module text). ``law``: the
    feedback update, called as ``law(T_BC, T_CO_p, T_CO, T_BE, K_t, K_R)`` (the controller's
    :func:`feedback_target`; a test swaps in a broken one)."""
    rng = np.random.default_rng(goal.seed)  # same draws at every level: curves differ by the level only
    z_bc, z_eo = rng.standard_normal(6), rng.standard_normal(6)
    N_C = make_pose(so3_exp(np.deg2rad(bc_sigma[1]) * z_bc[3:]), 1e-3 * bc_sigma[0] * z_bc[:3])
    N_O = make_pose(so3_exp(np.deg2rad(eo_sigma[1]) * z_eo[3:]), 1e-3 * eo_sigma[0] * z_eo[:3])
    T_BC_b, T_EO_b = goal.T_BC @ N_C, goal.T_EO @ N_O  # what the controller believes
    T_CO_p, T_BC_inv = goal.T_CO_p, inv_pose(goal.T_BC)

    def true_T_CO(T_BE):
        return T_BC_inv @ T_BE @ goal.T_EO

    def measure(T_BE):
        if measured == "chain":
            return inv_pose(T_BC_b) @ T_BE @ T_EO_b
        T = true_T_CO(T_BE)
        return T @ _noise(rng, *track_sigma) if track_sigma[0] or track_sigma[1] else T

    T_BE = goal.T_BE0
    errs = [pose_dist(true_T_CO(T_BE), T_CO_p)]
    # eq. 5 with the injected in-hand pose: direct_target recovers T_EO' from this T_CO
    T_BE = direct_target(T_BC_b, T_CO_p, inv_pose(T_BC_b) @ T_BE @ T_EO_b, T_BE)
    errs.append(pose_dist(true_T_CO(T_BE), T_CO_p))
    for _ in range(iterations):
        T_BE = law(T_BC_b, T_CO_p, measure(T_BE), T_BE, K_t, K_R)
        errs.append(pose_dist(true_T_CO(T_BE), T_CO_p))
    return np.array(errs)


def _first_below(curve: np.ndarray, eps: float) -> int | None:
    """First n (index into the n >= 0 part) from which the curve stays below eps."""
    above = np.nonzero(curve >= eps)[0]
    if len(above) == 0:
        return 0
    return int(above[-1]) + 1 if above[-1] + 1 < len(curve) else None


def level_summary(E: np.ndarray, eps: list) -> dict:
    """Summary of one noise level; E: (goals, iterations + 2) true e_c as from :func:`simulate`."""
    curves = E[:, 1:]
    mean = curves.mean(axis=0)
    out = {"e_c_start": float(E[:, 0].mean()),
           "e_c_mean": {str(n): float(mean[n]) for n in REPORT_AT if n < len(mean)},
           "e_c_median": {str(n): float(np.median(curves[:, n])) for n in REPORT_AT if n < len(mean)},
           "e_c_final_mean": float(mean[-1]), "e_c_final_max": float(curves[:, -1].max()),
           "iterations_to_eps": {}}
    for e in eps:
        per_goal = [_first_below(c, e) for c in curves]
        reached = [k for k in per_goal if k is not None]
        out["iterations_to_eps"][f"{e:g}"] = {
            "mean_curve": _first_below(mean, e),
            "median_goal": float(np.median(reached)) if len(reached) == len(per_goal) else None,
            "max_goal": max(reached) if len(reached) == len(per_goal) else None,
            "reached": f"{len(reached)}/{len(per_goal)}"}
    return out


def run_fig4(cfg: Fig4Config, law: Callable[..., np.ndarray] = feedback_target) -> dict:
    """Both panels: ``{config, n, panels: {T_BC|T_EO: [{sigma_mm, sigma_deg, mean, median,
    summary}]}}`` (mean / median: true e_c against n = 0..iterations)."""
    goals = make_goals(cfg.goals, cfg.seed)
    panels = {}
    for panel, levels in (("T_BC", cfg.bc_levels), ("T_EO", cfg.eo_levels)):
        rows = []
        for mm, deg in levels:
            sig = (float(mm), float(deg))
            E = np.stack([simulate(g, sig if panel == "T_BC" else (0, 0), sig if panel == "T_EO" else (0, 0),
                                   cfg.iterations, cfg.K_t, cfg.K_R, cfg.measured, tuple(cfg.track_sigma), law)
                          for g in goals])
            rows.append({"sigma_mm": sig[0], "sigma_deg": sig[1], "mean": E[:, 1:].mean(axis=0).tolist(),
                         "median": np.median(E[:, 1:], axis=0).tolist(), "summary": level_summary(E, cfg.eps)})
        panels[panel] = rows
    return {"config": asdict(cfg), "n": list(range(cfg.iterations + 1)), "panels": panels}


def summary_of(result: dict) -> dict:
    """The printed JSON: per panel and level, the summary (no curves)."""
    return {"figure": "Insert-One Fig. 4 (seed 000, Sec. IV-A)", "config": result["config"],
            "panels": {p: {f"{r['sigma_mm']:g} mm / {r['sigma_deg']:g} deg": r["summary"] for r in rows}
                       for p, rows in result["panels"].items()}}


def plot_fig4(result: dict, path: str | Path, dpi: int = 80) -> Path:
    """Two panels like Fig. 4: mean (solid) and median (dashed) true e_c against n, one
    colour per noise level (log y)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    titles = {"T_BC": "camera pose noise (T_BC)", "T_EO": "in-hand pose noise (T_EO)"}
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    n = np.asarray(result["n"])
    for ax, (panel, rows) in zip(axes, result["panels"].items()):
        for r in rows:
            y = np.maximum(np.asarray(r["mean"]), FLOOR)  # no noise: exactly 0 from n = 0, drawn on the floor
            line, = ax.semilogy(n, y, marker=".", ms=3, label=f"{r['sigma_mm']:g} mm / {r['sigma_deg']:g}°")
            # the median beside the mean: one diverging goal (a rotation error > 60 deg) lifts the mean
            ax.semilogy(n, np.maximum(np.asarray(r["median"]), FLOOR), "--", lw=0.8, color=line.get_color())
        ax.set_ylim(FLOOR / 2, None)
        ax.set_title(titles.get(panel, panel), fontsize=10)
        ax.set_xlabel("iteration n")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, title="sigma (solid: mean, dashed: median)", title_fontsize=7)
    axes[0].set_ylabel("e_c over %d goals (rad + m)" % result["config"]["goals"])
    cfg = result["config"]
    fig.suptitle(f"Insert-One alignment law (K_t = {cfg['K_t']:g}, K_R = {cfg['K_R']:g}), measured T_CO: "
                 f"{cfg['measured']}", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


# --- entry points: eval.py's numerical suites and python -m ------------------------------
def check_params(params: dict) -> None:
    """Validate a suite's ``numerical.params`` (eval.py calls this when it resolves the suite)."""
    fig4_config(params)


def run_numerical(params: dict, out: str | Path, seed: int | None = None) -> tuple[str, dict]:
    """eval.py's hook: run, write ``fig4.png``, ``fig4.json`` (curves) into ``out``; return
    (printed text, summary). ``seed``: eval.py's seed (overrides params.seed when given)."""
    cfg = fig4_config({**params, **({"seed": seed} if seed is not None else {})})
    result = run_fig4(cfg)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    png = plot_fig4(result, out / "fig4.png")
    (out / "fig4.json").write_text(json.dumps(result) + "\n")
    summary = summary_of(result)
    return format_summary(summary) + f"\n-> {png}", summary


def format_summary(summary: dict) -> str:
    """The summary as JSON with one line per noise level (valid JSON, readable in a log)."""
    lines = ["{", f' "figure": {json.dumps(summary["figure"])},', f' "config": {json.dumps(summary["config"])},',
             ' "panels": {']
    panels = list(summary["panels"].items())
    for i, (panel, levels) in enumerate(panels):
        lines.append(f'  {json.dumps(panel)}: {{')
        items = list(levels.items())
        for j, (label, s) in enumerate(items):
            lines.append(f'   {json.dumps(label)}: {json.dumps(_rounded(s))}' + ("," if j + 1 < len(items) else ""))
        lines.append("  }" + ("," if i + 1 < len(panels) else ""))
    return "\n".join(lines + [" }", "}"])


def _rounded(x):
    """Floats to 4 significant digits (the printed summary; fig4.json keeps full precision)."""
    if isinstance(x, float):
        return float(f"{x:.4g}")
    if isinstance(x, dict):
        return {k: _rounded(v) for k, v in x.items()}
    return x


_KEYS = ("out",) + tuple(f.name for f in Fig4Config.__dataclass_fields__.values())


def main(argv: list[str] | None = None) -> dict:
    """``python -m percept.eval.insert_one_fig4 [out=DIR] [key=value ...]`` (values as JSON,
    e.g. ``'bc_levels=[[0,0],[8,8]]'``); prints the JSON summary."""
    args = dict(a.split("=", 1) for a in (sys.argv[1:] if argv is None else argv))
    unknown = sorted(set(args) - set(_KEYS))
    if unknown:
        raise SystemExit(f"usage: python -m percept.eval.insert_one_fig4 [out=DIR] [key=value ...]; "
                         f"unknown keys {unknown}; valid: {list(_KEYS)}")
    out = args.pop("out", "outputs/insert_one_fig4")
    params = {}
    for k, v in args.items():
        try:
            params[k] = json.loads(v)
        except json.JSONDecodeError:
            params[k] = v  # a bare word (measured=chain)
    text, summary = run_numerical(params, out)
    print(text)
    return summary


if __name__ == "__main__":
    main()
