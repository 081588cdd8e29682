"""The run loop every learner shares: many runs, each many episodes, each from its own stream.

``run_runs`` is written once for every learner (its numba twin is ``rlbook/fast/loop.py``): the
learner is a registered part whose episode function is looked up by its workspace. One call runs
runs until none are left: each worker takes the next run number from ``control[NEXT_RUN]``, so the
numbers of run ``r`` depend only on its stream, never on which worker ran it or when.

Per run, the loop

1. copies the pristine workspaces back (``learner0`` / ``explore0``: each run starts from the
   arrays the parts allocated), and takes the run's random stream (``streams[r]``, a PCG64 state);
2. runs the episodes, each with a ``Context``: the run's global episode index, the extra-records
   channel and the control array, and writes the per-episode records (steps, reward, CPU time,
   updates, truncation);
3. counts progress in ``control[PROGRESS + worker]``, and returns early if ``control[STOP]`` is set.
"""

from __future__ import annotations

import time
from typing import NamedTuple

import numpy as np

from ..parts import entry
from .core import NEXT_RUN, PROGRESS, STOP


class Records(NamedTuple):
    """Everything a run writes: per episode ``(runs, episodes)``, the learner's extra series per
    episode ``(runs, episodes, len(EPISODE_RECORDS))`` and per step ``(runs, cap, len(STEP_RECORDS))``
    with the count written and a flag for a series cut short by the cap."""

    steps: np.ndarray
    reward: np.ndarray
    cpu_time: np.ndarray
    updates: np.ndarray
    truncated: np.ndarray
    episode_extra: np.ndarray
    step_extra: np.ndarray
    step_count: np.ndarray
    step_cut: np.ndarray


class Context(NamedTuple):
    """What an episode function receives besides the world, the parts, Q and the stream."""

    episode: int  # the run's global episode index (schedules read it)
    episode_extra: np.ndarray  # this episode's extra records, one per EPISODE_RECORDS name
    step_extra: np.ndarray  # this run's per-step buffer (cap, len(STEP_RECORDS))
    step_count: np.ndarray  # entries written per series
    step_cut: np.ndarray  # True where a series hit the cap
    control: np.ndarray  # control[STOP] != 0: stop now


def restore(workspace, pristine) -> None:
    """Copy every array of ``pristine`` back into ``workspace`` (the start of a run)."""
    for arr, arr0 in zip(workspace, pristine):
        if isinstance(arr, np.ndarray):
            arr[...] = arr0


def generator(state) -> np.random.Generator:
    """A Generator continuing the PCG64 stream stored as ``uint64[4]`` (state low, high; inc low, high)."""
    bit_generator = np.random.PCG64()
    lo, hi, inc_lo, inc_hi = (int(x) for x in state)
    bit_generator.state = {
        "bit_generator": "PCG64",
        "state": {"state": lo | hi << 64, "inc": inc_lo | inc_hi << 64},
        "has_uint32": 0,
        "uinteger": 0,
    }
    return np.random.Generator(bit_generator)


def run_runs(world, learner, learner0, explore, explore0, Q, streams, records, control, worker, tick=None):
    """Run runs of one learner until none are left (the reference twin of the kernel).

    ``world``: the MDP tables as lists; ``Q``: (runs, S, A) array, every run's initial table;
    ``tick(n)``: called after every episode (the progress bar)."""
    episode = entry(type(learner).part).reference["episode"]
    n_runs, n_episodes = records.steps.shape
    while True:
        r = control[NEXT_RUN]
        control[NEXT_RUN] = r + 1
        if r >= n_runs or control[STOP] != 0:
            return
        restore(learner, learner0)
        restore(explore, explore0)
        rng = generator(streams[r])
        Q_r = Q[r].tolist()  # plain lists: Python indexes them several times faster than numpy
        t0 = time.perf_counter_ns()
        for e in range(n_episodes):
            ctx = Context(
                e,
                records.episode_extra[r, e],
                records.step_extra[r],
                records.step_count[r],
                records.step_cut[r],
                control,
            )
            steps, reward, updates, truncated = episode(world, learner, explore, Q_r, rng, ctx)
            t1 = time.perf_counter_ns()
            records.steps[r, e], records.reward[r, e] = steps, reward
            records.updates[r, e], records.truncated[r, e] = updates, truncated
            records.cpu_time[r, e] = (t1 - t0) * 1e-9
            t0 = t1
            control[PROGRESS + worker] += 1
            if tick is not None:
                tick(1)
            if control[STOP] != 0:
                return
        Q[r] = Q_r
