"""Run compiled work on threads so that Jupyter's interrupt always gets through (principle 9).

A numba loop cannot be interrupted: SIGINT only sets a flag that the interpreter looks at between
bytecodes. So the compiled work runs on worker threads (the kernels release the GIL), while the
calling thread waits in short, interruptible joins. On ``KeyboardInterrupt`` it sets the stop flag
``control[STOP]``, which every kernel polls (between episodes, every 1024 steps within one, and
every DP sweep), waits for the workers to return, and re-raises: within milliseconds, and the
kernel is usable at once. Compilation itself cannot be interrupted: a stop that arrives while a
kernel compiles takes effect when it starts.
"""

from __future__ import annotations

import os
import threading
from concurrent.futures import FIRST_EXCEPTION, ThreadPoolExecutor, wait

import numpy as np

# Slots of the control array every kernel shares with the calling thread, one 64-byte cache line
# (LINE int64s) apart: each worker adds to its progress slot after every episode, and when two
# workers' slots shared a line, the line moved between the cores at every episode (n_jobs=-1 on two
# cores was 1.76x one core, not ~1.9x).
LINE = 8
# The stop flag; the next run to take; worker w's episodes done, at PROGRESS + LINE * w.
STOP, NEXT_RUN, PROGRESS = 0, LINE, 2 * LINE
POLL_SECONDS = 0.05
# A stop asked for from another thread (the Simulator's Stop button): every call waiting in
# run_workers stops as on an interrupt and raises KeyboardInterrupt. Whoever sets it clears it.
STOP_REQUESTED = threading.Event()


def new_control(workers: int = 1) -> np.ndarray:
    """The control array (int64): the stop flag, the next run, and each worker's progress, a line apart."""
    return np.zeros(PROGRESS + LINE * workers, dtype=np.int64)


def progress(control) -> int:
    return int(control[PROGRESS::LINE].sum())


_POOL = None
_POOL_LOCK = threading.Lock()


def _pool() -> ThreadPoolExecutor:
    """One pool of worker threads for the process, made on first use: starting a thread per call
    cost milliseconds on a loaded machine, as much as a small DP solve."""
    global _POOL
    with _POOL_LOCK:
        if _POOL is None:
            _POOL = ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 1), thread_name_prefix="rlbook-worker")
        return _POOL


def _forget_pool_in_child():
    """A forked child has none of its parent's threads, so its copy of the pool would queue jobs
    that no thread ever takes (``rl.sweep`` on a fork-started process pool hung there). It starts
    afresh: a new lock (the parent's may have been held at the fork) and a pool made on first use."""
    global _POOL, _POOL_LOCK
    _POOL = None
    _POOL_LOCK = threading.Lock()


if hasattr(os, "register_at_fork"):  # POSIX; Windows has no fork
    os.register_at_fork(after_in_child=_forget_pool_in_child)


def run_workers(jobs, control, on_poll=None):
    """Run each callable of ``jobs`` on a worker thread until all return; stoppable by SIGINT.

    ``on_poll()`` is called every ``POLL_SECONDS`` while they run (the progress bar). The first
    exception a worker raises stops the others and is raised here."""
    pool = _pool()
    if len(jobs) > pool._max_workers:  # more jobs than threads: never wait on a queued job
        raise ValueError(f"at most {pool._max_workers} jobs at once, got {len(jobs)}")
    futures = [pool.submit(job) for job in jobs]
    try:
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_EXCEPTION)
            if on_poll is not None:
                on_poll()
            if STOP_REQUESTED.is_set():
                raise KeyboardInterrupt("stop requested")
            if any(f.exception() is not None for f in done):
                control[STOP] = 1
    except BaseException:  # an interrupt, or an error in on_poll (a progress function): stop the workers first
        control[STOP] = 1
        wait(futures)
        raise
    for future in futures:
        if future.exception() is not None:
            raise future.exception()


def call_stoppable(fn, *args, control):
    """``fn(*args)`` on a worker thread (see ``run_workers``); returns its result."""
    result = []
    run_workers([lambda: result.append(fn(*args))], control)
    return result[0]


__all__ = ["LINE", "NEXT_RUN", "STOP", "PROGRESS", "new_control", "progress", "run_workers", "call_stoppable"]
