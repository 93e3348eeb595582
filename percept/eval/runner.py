"""Closed-loop episodes and suites.

:func:`run_episode` runs one seeded episode of a controller on a task under a
perturbation and returns a plain record; every failure (setup error, diverged physics,
a controller that raises, time limits) becomes a record with a reason instead of an
exception. :func:`run_suite` runs a suite's episodes on a process pool
(:mod:`percept.util.pool`: 'spawn', since EGL contexts do not survive fork; the workers die
with the parent), appends records to ``results.jsonl`` as they finish and
skips episodes already recorded with the same cell fingerprint.

Seeds: episode ``i`` of task ``t`` gets ``episode_seed(seed, t, i)`` whatever the
controller and perturbation (common random numbers), so controllers face the same
draws and results do not depend on the number or order of workers.
"""
from __future__ import annotations

import copy
import functools
import os
import time
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from percept.eval.specs import Cell, ControllerSpec, PerturbSpec, Suite, TaskSpec
from percept.util.pool import imap_unordered
from percept.util.progress import progress as progress_bar
from percept.util.shard import parse_shard

WALL_FIELDS = ("wall_time_s", "video")  # fields that legitimately differ between identical runs


def episode_seed(base_seed: int, task: str, episode: int) -> int:
    """A 31-bit seed from (base seed, task name, episode index), stable across processes."""
    ss = np.random.SeedSequence([int(base_seed), zlib.crc32(task.encode()), int(episode)])
    return int(ss.generate_state(1)[0] & 0x7FFFFFFF)


@dataclass
class EpisodeJob:
    task: TaskSpec
    controller: ControllerSpec
    perturb: PerturbSpec
    episode: int
    seed: int
    fingerprint: str
    video_path: str | None = None


def deep_merge(a: dict, b: dict) -> dict:
    out = copy.deepcopy(a)
    for k, v in b.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


@functools.lru_cache(maxsize=32)
def cached_part(name: str, dims: tuple):
    """The built part, cached per process (read-only arrays: nothing may edit the master)."""
    from percept.control.base import frozen_copy
    from percept.sim.parts import make_part

    return frozen_copy(make_part(name, **dict(dims)))


def part_key(dims: dict | None) -> tuple:
    """Hashable form of a scene's ``part_dims`` for :func:`cached_part`."""
    return tuple(sorted((dims or {}).items()))


def _part(name: str, dims: tuple):
    """A fresh deep copy of the cached part for one episode's env, so that nothing done to
    one episode's part (by its env or anyone holding it) reaches a later episode."""
    return copy.deepcopy(cached_part(name, dims))


def _make_env(env_dict: dict):
    from percept.sim.config import env_config_from_dict
    from percept.sim.env import InsertionEnv
    from percept.sim.scene import build_scene

    cfg = env_config_from_dict(env_dict)
    part = _part(cfg.scene.part, part_key(cfg.scene.part_dims))
    return InsertionEnv(cfg, scene=build_scene(cfg.scene, part=part))


def final_errors(part, T_HO: np.ndarray) -> dict:
    """:func:`percept.sim.success.final_errors` (imported on first use: this module stays light)."""
    from percept.sim.success import final_errors as _final_errors

    return _final_errors(part, T_HO)


#: Failures that outrank a physics violation: the final state says nothing about the controller.
_HARD_FAILURES = ("diverged", "controller raised")


def judge(failure: str | None, seated: bool, physics_violation: bool) -> tuple[str | None, bool]:
    """(failure, success) of an episode from its loop failure (None, a timeout, ...), whether
    the object ends seated, and whether the physics was violated on the way (the object
    went deeper into the receptacle than the honesty limit allows). A violation is never a
    success; it replaces ``not_seated`` and the time limits as the reason, but not a
    divergence or a raising controller.

    >>> judge(None, True, False), judge(None, True, True), judge("timeout_sim", True, False)
    ((None, True), ('physics_violation', False), (None, True))
    """
    hard = (failure or "").startswith(_HARD_FAILURES)
    if hard:
        return failure, False
    if physics_violation:
        return "physics_violation", False
    if seated:
        return None, True
    return failure or "not_seated", False


def run_episode(job: EpisodeJob) -> dict:
    """Run one episode; never raises for episode-level faults (they become the record's failure)."""
    from percept.control import controller_class
    from percept.control.base import Action
    from percept.eval.episode_setup import start_episode
    from percept.sim.env import SimulationError

    t_wall = time.perf_counter()
    rec = {"task": job.task.name, "controller": job.controller.name, "perturbation": job.perturb.name,
           "episode": job.episode, "seed": job.seed, "fingerprint": job.fingerprint,
           "success": False, "failure": None, "end": None, "control_steps": 0, "sim_time_s": 0.0,
           "final_phase": None, "phases": [], "trace": {}, "events": [], "video": None,
           "peak_penetration_mm": None, "penetration_limit_mm": None, "physics_violation": False,
           "failure_detail": None}
    env = recorder = None
    failure = end = None
    try:
        started = start_episode(job.task, job.controller, job.perturb, job.seed)
        env, obs, hooks, rng = started.env, started.obs, started.hooks, started.rng
        cls = controller_class(job.controller.kind)
        ctrl = started.make_controller(oracle_info=env.info if cls.requires_oracle else None)
    except Exception as exc:  # noqa: BLE001
        failure = end = f"setup failed: {type(exc).__name__}: {exc}"
        ctrl = None
    if ctrl is not None:
        if job.video_path:
            try:
                from percept.eval.video import EpisodeRecorder

                recorder = EpisodeRecorder(env)
                recorder.capture(force=True)
            except Exception as exc:  # noqa: BLE001 - no GL: no video
                rec["events"].append({"video_error": f"{type(exc).__name__}: {exc}"})
                recorder = None
        failure, end = _loop(job, env, ctrl, obs, hooks, rng, rec, recorder, t_wall, Action, SimulationError)
    if env is not None and not str(end).startswith("setup"):
        try:
            from percept.sim.success import penetration_limit

            rec["penetration_limit_mm"] = 1e3 * float(penetration_limit(env.part))
            info = env.info()
            rec.update(final_errors(env.part, info.T_HO))
            rec["peak_contact_force_N"] = float(info.peak_contact_force)
            rec["peak_penetration_mm"] = 1e3 * float(info.peak_penetration)
            rec["physics_violation"] = bool(info.physics_violation)
            rec["sim_time_s"] = float(info.t)
            failure, rec["success"] = judge(failure, bool(info.seated), bool(info.physics_violation))
            if rec["physics_violation"]:
                rec["failure_detail"] = (f"peak object-receptacle penetration {rec['peak_penetration_mm']:.3f} mm "
                                         f"> limit {rec['penetration_limit_mm']:.3f} mm")
                rec["events"].append({"physics_violation": {"peak_penetration_mm": rec["peak_penetration_mm"],
                                                            "penetration_limit_mm": rec["penetration_limit_mm"]}})
        except Exception as exc:  # noqa: BLE001 - NaN state after divergence
            failure = failure or f"diverged: {type(exc).__name__}: {exc}"
    if recorder is not None:
        try:
            from percept.eval.video import write_video

            rec["video"] = write_video(job.video_path, recorder.frames, env.cfg.control_hz / recorder.every)
        except Exception as exc:  # noqa: BLE001
            rec["events"].append({"video_error": f"{type(exc).__name__}: {exc}"})
        recorder.close()
    if env is not None:
        env.close()
    rec["failure"], rec["end"] = failure, end
    rec["wall_time_s"] = time.perf_counter() - t_wall
    return rec


#: Ground-truth traces the harness keeps per control iteration (never shown to the controller):
#: record ``trace`` key -> index into :func:`percept.sim.success.seat_errors` (metres).
TRUE_TRACES = {"true_lateral_error_mm": 1, "true_depth_remaining_mm": 0}


def _true_errors(env) -> tuple[float, ...]:
    """(depth remaining, lateral error) of the object against the seated pose, mm, from the
    true poses (for the report's trace plots beside the controller's believed ones)."""
    from percept.geometry.se3 import inv_pose
    from percept.sim.success import seat_errors

    errs = seat_errors(env.part, inv_pose(env.receptacle_pose()) @ env.object_pose())
    return tuple(1e3 * float(errs[i]) for i in TRUE_TRACES.values())


def _loop(job, env, ctrl, obs, hooks, rng, rec, recorder, t_wall, Action, SimulationError):
    failure = end = None
    try:
        ctrl.reset(obs)
    except Exception as exc:  # noqa: BLE001
        return f"controller raised: {type(exc).__name__}: {exc}", "controller_raised"
    steps = 0
    truth: dict[str, list[float]] = {k: [] for k in TRUE_TRACES}
    while True:
        try:  # aligned with the controller's own trace: one entry per act() call
            for k, v in zip(TRUE_TRACES, _true_errors(env)):
                truth[k].append(v)
        except Exception:  # noqa: BLE001 - NaN state; the loop below reports the divergence
            pass
        if obs.t >= job.task.max_sim_s:
            failure, end = "timeout_sim", "timeout_sim"
            break
        if time.perf_counter() - t_wall >= job.task.max_wall_s:
            failure, end = "timeout_wall", "timeout_wall"
            break
        try:
            action = ctrl.act(obs)
            if not isinstance(action, Action):
                raise TypeError(f"act() must return an Action, got {type(action).__name__}")
        except Exception as exc:  # noqa: BLE001
            failure, end = f"controller raised: {type(exc).__name__}: {exc}", "controller_raised"
            break
        if not rec["phases"] or rec["phases"][-1][1] != action.phase:
            rec["phases"].append([steps, action.phase])
        rec["final_phase"] = action.phase
        if action.done:
            end = "done"
            break
        try:
            obs = env.step(action.command)
        except SimulationError as exc:
            failure, end = f"diverged: {exc}", "diverged"
            break
        except Exception as exc:  # noqa: BLE001 - a malformed command is the controller's fault
            failure, end = f"controller raised: invalid command: {type(exc).__name__}: {exc}", "controller_raised"
            break
        steps += 1
        for h in hooks:
            ev = h.after_step(env, obs, rng)
            if ev:
                rec["events"].append(ev)
        if recorder is not None:
            recorder.capture()
    rec["control_steps"] = steps
    tr = getattr(ctrl, "trace", None)
    if callable(tr):
        try:
            rec["trace"] = {str(k): [float(x) for x in v] for k, v in (tr() or {}).items()}
        except Exception as exc:  # noqa: BLE001
            rec["events"].append({"trace_error": f"{type(exc).__name__}: {exc}"})
    rec["trace"].update(truth)
    return failure, end


# --- suites -------------------------------------------------------------------------
def suite_jobs(suite: Suite, seed: int = 0, videos: int = 0, video_dir: str | Path | None = None) -> list[EpisodeJob]:
    """All episodes of ``suite`` in a fixed order; episode 0 of the first ``videos`` cells is filmed."""
    jobs = []
    for ci, cell in enumerate(suite.cells):
        if isinstance(cell.episodes, bool) or not isinstance(cell.episodes, int) or cell.episodes < 1:
            raise ValueError(f"cell {' x '.join(cell.key)}: episodes must be an integer >= 1, got {cell.episodes!r}")
        fp = cell.fingerprint
        for i in range(cell.episodes):
            vp = None
            if video_dir is not None and ci < videos and i == 0:
                vp = str(Path(video_dir) / f"{'_'.join(cell.key).replace('+', '-')}_ep{i}.mp4")
            jobs.append(EpisodeJob(cell.task, cell.controller, cell.perturb, i,
                                   episode_seed(seed, cell.task.name, i), fp, vp))
    return jobs


def run_suite(suite: Suite, out_dir: str | Path, jobs: int | None = None, seed: int = 0, videos: int = 0,
              progress: bool = True, shard: str | None = None, fresh: bool = False) -> list[dict]:
    """Run every pending episode of ``suite`` into ``out_dir/results.jsonl``; return the records of
    the suite's cells (new and reused). ``jobs``: worker processes (None: all cores; 1: in this
    process). ``shard``: ``"i/n"`` runs every n-th episode starting at i (for fan-out)."""
    from percept.eval.results import append_record, read_records, record_key

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.jsonl"
    if fresh and path.exists():
        path.unlink()
    existing = read_records(path, repair=True)
    done = {record_key(r): r for r in existing}
    si, sn = parse_shard(shard)
    all_jobs = [j for k, j in enumerate(suite_jobs(suite, seed, videos, out / "videos")) if k % sn == si]
    todo = [j for j in all_jobs if (j.fingerprint, j.episode) not in done]
    new: list[dict] = []
    n_jobs = min(jobs or os.cpu_count() or 1, max(1, len(todo)))
    bar = progress_bar(len(all_jobs), f"eval {suite.name}", unit="ep", enabled=progress,
                       initial=len(all_jobs) - len(todo))
    with open(path, "a") as fh:
        for rec in _execute(todo, n_jobs):
            append_record(fh, rec)
            new.append(rec)
            bar.update(1)
            ok = sum(r["success"] for r in new)
            bar.set_postfix_str(f"{ok}/{len(new)} ok, last {rec['controller']}@{rec['task']}", refresh=False)
    bar.close()
    keys = {(j.fingerprint, j.episode) for j in all_jobs}
    latest = {record_key(r): r for r in existing + new if record_key(r) in keys}
    return list(latest.values())


def _execute(todo: list[EpisodeJob], n_jobs: int):
    """Records of ``todo`` as they finish, on ``n_jobs`` spawned workers that die with this
    process (in this process when ``n_jobs`` is 1)."""
    yield from imap_unordered(run_episode, todo, n_jobs)
