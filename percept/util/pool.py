"""Process pools whose workers die with their parent.

Workers are started with the ``spawn`` method (a fresh interpreter: no forked GL or
MuJoCo state) and single-threaded BLAS. Each worker asks the Linux kernel to send it
SIGTERM when its parent dies (``prctl(PR_SET_PDEATHSIG)``), and also exits if it finds
itself orphaned at start-up, so killing ``generate.py`` or ``eval.py`` (even with
SIGKILL) never leaves workers writing files. On exit or error the parent terminates
the workers instead of waiting for queued work.
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing as mp
import os
import signal
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any, Callable, Iterator

PR_SET_PDEATHSIG = 1
_THREAD_VARS = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")


def die_with_parent(parent_pid: int) -> None:
    """Arrange for SIGTERM when the parent process exits (Linux; a no-op elsewhere), and
    exit at once if the parent ``parent_pid`` is already gone."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - exotic libc
            pass
    if os.getppid() != parent_pid:
        os._exit(1)


def _init(parent_pid: int, initializer: Callable[..., None] | None, initargs: tuple) -> None:
    die_with_parent(parent_pid)
    if initializer is not None:
        initializer(*initargs)


@contextlib.contextmanager
def _single_threaded_env() -> Iterator[None]:
    # Spawned children inherit the environment at start: one BLAS thread each, or N workers
    # on N cores would each start N threads.
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    os.environ.update({k: "1" for k in _THREAD_VARS})
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


@contextlib.contextmanager
def process_pool(workers: int, initializer: Callable[..., None] | None = None,
                 initargs: tuple = ()) -> Iterator[ProcessPoolExecutor]:
    """A ``ProcessPoolExecutor`` of ``workers`` spawned processes that die with this one.
    Leaving the block normally waits for submitted work; leaving it by an exception
    (including KeyboardInterrupt) cancels queued work and terminates the workers."""
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    with _single_threaded_env():
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn"),
                                   initializer=_init, initargs=(os.getpid(), initializer, initargs))
    try:
        yield pool
    except BaseException:
        terminate(pool)
        raise
    else:
        pool.shutdown(wait=True)


def terminate(pool: ProcessPoolExecutor) -> None:
    """Stop ``pool`` now: cancel queued work, SIGTERM the workers, reap them."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)


def imap_unordered(fn: Callable[[Any], Any], items: list, workers: int,
                   initializer: Callable[..., None] | None = None, initargs: tuple = ()) -> Iterator[Any]:
    """``fn(item)`` for each item, results as they finish (in this process when
    ``workers <= 1``). Stopping early (an exception, or closing the generator) terminates
    the workers."""
    if workers <= 1 or len(items) <= 1:
        if initializer is not None:
            initializer(*initargs)
        for it in items:
            yield fn(it)
        return
    from concurrent.futures import FIRST_COMPLETED, wait

    with process_pool(min(workers, len(items)), initializer, initargs) as pool:
        pending = {pool.submit(fn, it) for it in items}
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    yield fut.result()
        except GeneratorExit:
            terminate(pool)
            raise
