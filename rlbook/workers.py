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

import threading

import numpy as np

# Slots of the control array every kernel shares with the calling thread.
STOP, NEXT_RUN, PROGRESS = 0, 1, 2  # stop flag; next run to take; episodes done, one slot per worker
POLL_SECONDS = 0.05


def new_control(workers: int = 1) -> np.ndarray:
    """The control array: ``[STOP, NEXT_RUN, PROGRESS of worker 0, 1, ...]`` (int64)."""
    return np.zeros(PROGRESS + workers, dtype=np.int64)


def progress(control) -> int:
    return int(control[PROGRESS:].sum())


def run_workers(jobs, control, on_poll=None):
    """Run each callable of ``jobs`` on its own thread until all return; stoppable by SIGINT.

    ``on_poll()`` is called every ``POLL_SECONDS`` while they run (the progress bar). The first
    exception a worker raises stops the others and is raised here."""
    errors = []

    def work(job):
        try:
            job()
        except BaseException as error:  # noqa: BLE001 - handed to the calling thread
            errors.append(error)
            control[STOP] = 1

    threads = [
        threading.Thread(target=work, args=(job,), daemon=True, name=f"rlbook-worker-{i}") for i, job in enumerate(jobs)
    ]
    for thread in threads:
        thread.start()
    try:
        for thread in threads:
            while thread.is_alive():
                thread.join(POLL_SECONDS)
                if on_poll is not None:
                    on_poll()
    except KeyboardInterrupt:
        control[STOP] = 1
        for thread in threads:
            thread.join()
        raise
    if errors:
        raise errors[0]
    if on_poll is not None:
        on_poll()


def call_stoppable(fn, *args, control):
    """``fn(*args)`` on a worker thread (see ``run_workers``); returns its result."""
    result = []
    run_workers([lambda: result.append(fn(*args))], control)
    return result[0]


__all__ = ["NEXT_RUN", "STOP", "PROGRESS", "new_control", "progress", "run_workers", "call_stoppable"]
