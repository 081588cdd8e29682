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
3. counts progress in ``control[PROGRESS + LINE * worker]``, and returns early if ``control[STOP]`` is set;
4. checks that the numbers stayed finite (``diverged``): the episode's return and extra records after
   every episode, the whole Q table once as many steps and updates as it has entries have passed
   since the last look, and at the run's end (so the check costs at most one comparison a step). A
   run that left the floats stops there, marked in its last ``steps`` record (``-1 - episode``);
   the other runs go on, and ``raise_if_diverged`` turns the first mark into a ``DivergenceError``.
"""

from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np

from ..parts import entry
from .core import LINE, NEXT_RUN, PROGRESS, STOP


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
    learner_final: object = ()  # where each run's FINAL_STATE arrays are kept (final_storage)
    explore_final: object = ()


def final_storage(workspace, names, runs):
    """Where ``runs`` runs keep the workspace arrays named in ``names`` (a part's ``FINAL_STATE``) as
    they stand at each run's end: a workspace of the same class whose named arrays gain a leading
    runs axis and whose other arrays have none of it (size 0), so one copy rule serves every part."""
    names = set(names)
    unknown = names - {n for n, a in zip(workspace._fields, workspace) if isinstance(a, np.ndarray)}
    if unknown:
        raise ValueError(f"FINAL_STATE names arrays the workspace does not have: {', '.join(sorted(unknown))}")
    return type(workspace)(
        *(
            np.zeros(((runs if n in names else 0), *a.shape), dtype=a.dtype) if isinstance(a, np.ndarray) else a
            for n, a in zip(workspace._fields, workspace)
        )
    )


def keep_final(workspace, final, r) -> None:
    """Copy run ``r``'s final arrays into ``final`` (from ``final_storage``; ``()``: keep nothing)."""
    for arr, kept in zip(workspace, final):
        if isinstance(kept, np.ndarray) and kept.shape[0] > 0:
            kept[r] = arr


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


class DivergenceError(ValueError):
    """A run whose action values or returns left the floating-point range (inf or NaN): the learner's
    parameters make it diverge (accumulating traces with lambda near 1 and a large alpha), or the
    world's rewards are too large. ``run``, ``episode``: where it was found (0-based, as in the records)."""

    def __init__(self, message, run=None, episode=None):
        super().__init__(message)
        self.run, self.episode = run, episode


def finite_table(Q_r) -> bool:
    """Whether every entry of a run's Q table (lists of rows) is finite."""
    return all(all(map(math.isfinite, row)) for row in Q_r)


def diverged(reward, extra, Q_r, look) -> bool:
    """Whether an episode left the floats: its return or extra records, or (``look``) the Q table."""
    return not (math.isfinite(reward) and all(map(math.isfinite, extra)) and (not look or finite_table(Q_r)))


def raise_if_diverged(records, Q, agent) -> None:
    """Raise a ``DivergenceError`` naming the agent's parameters for the first run marked diverged."""
    if records.steps.shape[1] == 0:
        return
    marked = np.flatnonzero(records.steps[:, -1] < 0)
    if marked.size == 0:
        return
    r = int(marked[0])
    e = int(-1 - records.steps[r, -1])
    reward, extra = float(records.reward[r, e]), records.episode_extra[r, e]
    if not math.isfinite(reward):
        what = f"the episode's return reached {reward}; the world's rewards are too large to add up (scale them down)"
        raise DivergenceError(f"{agent!r} diverged in run {r}, episode {e}: {what}", run=r, episode=e)
    if not np.all(np.isfinite(extra)):
        names = [n for n, v in zip(agent.EPISODE_RECORDS, extra) if not math.isfinite(v)]
        what = f"its record {names[0]!r} reached {float(extra[agent.EPISODE_RECORDS.index(names[0])])}"
    else:
        what = "Q reached nan" if np.isnan(Q[r]).any() else "Q reached inf"
    params = agent.get_params()
    advice = "lower alpha"
    if params.get("lam", -1.0) >= 0.0:  # the sigmoidal learners' lam is a steepness, not a decay
        advice += " or lam"
    if params.get("trace") == "accumulating":
        advice += ", or use trace='replacing'"
    advice += "; or scale down the rewards and q0"
    raise DivergenceError(f"{agent!r} diverged in run {r}, episode {e}: {what}; {advice}", run=r, episode=e)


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
    # Overflow is reported once, by the divergence check, as on the numba backend: no NumPy warnings.
    with np.errstate(over="ignore", invalid="ignore"):
        _run_runs(world, learner, learner0, explore, explore0, Q, streams, records, control, worker, tick)


def _run_runs(world, learner, learner0, explore, explore0, Q, streams, records, control, worker, tick):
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
        table_size, unchecked = len(Q_r) * len(Q_r[0]), 0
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
            unchecked += steps + updates
            look = unchecked >= table_size or e == n_episodes - 1
            if look:
                unchecked = 0
            if diverged(reward, ctx.episode_extra, Q_r, look):
                records.steps[r, n_episodes - 1] = -1 - e  # the mark raise_if_diverged reads
                break
            control[PROGRESS + LINE * worker] += 1
            if tick is not None:
                tick(1)
            if control[STOP] != 0:
                return
        Q[r] = Q_r
        keep_final(learner, records.learner_final, r)
        keep_final(explore, records.explore_final, r)
