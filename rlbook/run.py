"""``run`` and ``compare``: many independent seeded runs of an agent on a world.

Seeds (DESIGN.md principle 3): run ``r`` owns ``numpy.random.default_rng(SeedSequence(seed).spawn(runs)[r])``.
``spawn`` hands out children by index, so run ``r`` draws the same numbers whether 1 or 1000 runs
were asked for, in whatever order or on whatever thread they are computed. ``compare`` gives every
agent the same per-run seeds (common random numbers), which makes their differences less noisy.
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from importlib import import_module

import numpy as np

from ._validate import check_choice, check_int
from .agents.base import Agent, EpisodeRecords, run_episodes
from .results import Comparison, RunResult

BACKENDS = ("numba", "reference")
# Episodes are run in chunks: Ctrl-C and the progress bar act between chunks. The chunk doubles
# while a call takes less than CHUNK_SECONDS, so the Python overhead per call (a few
# microseconds) vanishes for short episodes. Chunking never changes a result: Q, the random
# stream and the strategy's memory carry over from one chunk to the next.
FIRST_CHUNK, CHUNK_SECONDS = 8, 0.05
_FIELDS = ("steps", "reward", "cpu_time", "updates", "truncated")  # EpisodeRecords.arrays() order


def _check_world(world):
    if not hasattr(world, "to_mdp"):
        raise TypeError(f"world must be a GridWorld or an MDP (anything with .to_mdp()), got {world!r}")
    return world.to_mdp()


def _check_agent(name, agent):
    if not isinstance(agent, Agent):
        raise TypeError(f"{name} must be an agent such as rl.QLearning(...), got {agent!r}")
    return agent


def _check_common(episodes, runs, seed, backend, n_jobs, max_steps):
    episodes = check_int("episodes", episodes, 1)
    runs = check_int("runs", runs, 1)
    seed = check_int("seed", seed, 0)
    check_choice("backend", backend, BACKENDS)
    n_jobs = check_int("n_jobs", n_jobs, -1)
    if n_jobs == 0:
        raise ValueError("n_jobs must be >= 1, or -1 for all cores, got 0")
    if max_steps is not None:
        max_steps = check_int("max_steps", max_steps, 1)
    return episodes, runs, seed, n_jobs, max_steps


class _FastKernel:
    """A numba kernel and what every run of one agent passes it, prepared once per ``run``.

    numba's dispatcher spends about 5 us typing the arguments on every call (the ``Tables``
    namedtuple and the ``Stream`` take its slow, Python-level path): as long as a chunk of eight
    cliff-walk episodes. So after a few calls this calls the compiled entry point directly.
    Finding it means typing the arguments once in Python (about 0.2 ms, hence not on the first
    calls: a slider's single short run should not pay it). Every run builds its arguments the same
    way, so their types do not change; if the signature is not among the compiled ones, every call
    goes through the dispatcher.
    """

    RESOLVE_AFTER = 16  # calls

    def __init__(self, mdp, agent, max_steps):
        module, name = agent.fast_run
        self.dispatcher = getattr(import_module(f"rlbook.fast.{module}"), name)
        self.call, self.calls = self.dispatcher, 0
        self.tables = mdp.tables()._replace(max_steps=max_steps)
        self.explore = (agent.explore.kind, agent.explore.params())
        self.params = np.array(agent.kernel_params(), dtype=np.float64)

    def __call__(self, memory, Q, stream, records):
        args = (self.tables, self.explore, memory, self.params, Q, stream, records)
        self.call(*args)
        self.calls += 1
        if self.calls == self.RESOLVE_AFTER:
            compiled = self.dispatcher.overloads.get(tuple(self.dispatcher.typeof_pyval(a) for a in args))
            if compiled is not None:
                self.call = compiled.entry_point


def _one_run(mdp, agent, episodes, seed_seq, backend, max_steps, tick, kernel=None, out=None):
    """One run from its own seed: returns (Q, records), filling ``out = (Q, records)`` if given
    (rows of the arrays of all runs). ``kernel``: the ``_FastKernel`` the runs share."""
    rng = np.random.default_rng(seed_seq)
    if out is None:
        out = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal), EpisodeRecords(episodes)
    Q, records = out
    memory = agent.explore.new_memory(mdp.n_states, mdp.n_actions)
    if backend == "reference":
        tables = mdp.tables(as_lists=True)._replace(max_steps=max_steps)
        params = agent.kernel_params()
        Q_lists = Q.tolist()

        def chunk_of(e0, e1):
            chunk = EpisodeRecords(0)
            for field in _FIELDS:
                setattr(chunk, field, getattr(records, field)[e0:e1])
            run_episodes(agent.reference_episode, tables, agent.explore, memory, params, Q_lists, rng, chunk)
    else:
        from .fast.core import Stream

        kernel = kernel or _FastKernel(mdp, agent, max_steps)
        # The kernels draw from a Stream (the Generator's state, advanced inline); the Generator
        # is dropped with the run, so the state is not written back (Stream.restore()).
        stream = Stream(rng)
        mem = (memory.table, memory.count, memory.clock)
        arrays = records.arrays()

        def chunk_of(e0, e1):
            kernel(mem, Q, stream, tuple(a[e0:e1] for a in arrays))
    e0, size = 0, FIRST_CHUNK
    while e0 < episodes:
        e1 = min(e0 + size, episodes)
        t0 = time.perf_counter()
        chunk_of(e0, e1)
        if time.perf_counter() - t0 < CHUNK_SECONDS:
            size *= 2
        tick(e1 - e0)
        e0 = e1
    if backend == "reference":
        Q[:] = Q_lists
    return Q, records


# With progress=None a bar appears only once a call has taken this long: quick runs (sliders,
# tests) print nothing, long experiments show how far they are.
PROGRESS_DELAY = 2.0


def _progress(total, progress, desc):
    if progress is not None and not isinstance(progress, bool):
        raise TypeError(f"progress must be True, False or None (a bar for long runs only), got {progress!r}")
    if progress is False:
        return None
    from tqdm import tqdm  # text bar on stderr: nbval ignores stderr, widgets would not be ignored

    return tqdm(total=total, desc=desc, unit="ep", file=sys.stderr, leave=False,
                delay=0.0 if progress else PROGRESS_DELAY)


def _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, bar):
    seeds = np.random.SeedSequence(seed).spawn(runs)
    steps = mdp.max_steps if max_steps is None else max_steps
    tick = bar.update if bar is not None else (lambda n: None)
    workers = (os.cpu_count() or 1) if n_jobs == -1 else n_jobs
    kernel = _FastKernel(mdp, agent, steps) if backend == "numba" else None
    # Every run writes into its rows of arrays shared by all runs (no stacking at the end), and
    # starts from a copy of one initial Q table (initial_q draws nothing).
    Q = np.empty((runs, mdp.n_states, mdp.n_actions))
    Q[:] = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
    empty = EpisodeRecords(0)
    fields = {f: np.zeros((runs, episodes), dtype=getattr(empty, f).dtype) for f in _FIELDS}

    def job(r):
        rows = EpisodeRecords(0)
        for f in _FIELDS:
            setattr(rows, f, fields[f][r])
        _one_run(mdp, agent, episodes, seeds[r], backend, steps, tick, kernel, out=(Q[r], rows))

    if workers == 1 or runs == 1:
        for r in range(runs):
            job(r)
    else:
        # The kernels release the GIL (nogil=True), so threads run them on all cores at once.
        with ThreadPoolExecutor(max_workers=min(workers, runs)) as pool:
            list(pool.map(job, range(runs)))
    return RunResult(**fields, Q=Q, agent=repr(agent), world=mdp.name, seed=seed, backend=backend)


def run(world, agent, *, episodes: int, runs: int = 1, seed: int = 0, backend: str = "numba",
        n_jobs: int = 1, max_steps: int | None = None, progress: bool | None = None) -> RunResult:
    """Run ``agent`` on ``world`` for ``episodes`` episodes, ``runs`` times from independent seeds.

    ``backend="numba"`` runs the compiled kernels, ``"reference"`` the readable Python; both give
    identical records and Q tables. ``n_jobs`` spreads runs over threads (-1: every core) with
    identical results. ``max_steps`` overrides the world's episode bound. ``progress``: True shows
    a progress bar (on stderr), False never, None (default) only once the call has run 2 s.
    """
    mdp = _check_world(world)
    agent = _check_agent("agent", agent)
    episodes, runs, seed, n_jobs, max_steps = _check_common(episodes, runs, seed, backend, n_jobs, max_steps)
    bar = _progress(episodes * runs, progress, type(agent).__name__)
    try:
        return _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, bar)
    finally:
        if bar is not None:
            bar.close()


def compare(world, agents: dict, *, episodes: int, runs: int = 1, seed: int = 0, backend: str = "numba",
            n_jobs: int = 1, max_steps: int | None = None, progress: bool | None = None) -> Comparison:
    """Run several named agents on the same world with the same per-run seeds."""
    mdp = _check_world(world)
    if not isinstance(agents, dict) or not agents:
        raise TypeError(f"agents must be a non-empty dict of name -> agent, got {agents!r}")
    for name, agent in agents.items():
        if not isinstance(name, str):
            raise TypeError(f"agent names must be strings, got {name!r}")
        _check_agent(f"agents[{name!r}]", agent)
    episodes, runs, seed, n_jobs, max_steps = _check_common(episodes, runs, seed, backend, n_jobs, max_steps)
    bar = _progress(episodes * runs * len(agents), progress, "compare")
    try:
        results = {name: _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, bar)
                   for name, agent in agents.items()}
    finally:
        if bar is not None:
            bar.close()
    return Comparison(results)
