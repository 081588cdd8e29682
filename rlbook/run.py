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
# while a call takes less than CHUNK_SECONDS, so the Python overhead per call (tens of
# microseconds) vanishes for short episodes. Chunking never changes a result: Q, the Generator
# and the strategy's memory carry over from one chunk to the next.
FIRST_CHUNK, CHUNK_SECONDS = 8, 0.05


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


def _one_run(mdp, agent, episodes, seed_seq, backend, max_steps, tick):
    """One run from its own seed: returns (Q, records)."""
    rng = np.random.default_rng(seed_seq)
    Q = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
    memory = agent.explore.new_memory(mdp.n_states, mdp.n_actions)
    records = EpisodeRecords(episodes)
    params = agent.kernel_params()
    if backend == "reference":
        tables = mdp.tables(as_lists=True)._replace(max_steps=max_steps)
        Q_lists = Q.tolist()
    else:
        tables = mdp.tables()._replace(max_steps=max_steps)
        module, name = agent.fast_run
        kernel = getattr(import_module(f"rlbook.fast.{module}"), name)
        from .fast.core import Stream
        stream = Stream(rng)
        explore = (agent.explore.kind, agent.explore.params())
        mem = (memory.table, memory.count, memory.clock)
        params = np.array(params, dtype=np.float64)
    e0, size = 0, FIRST_CHUNK
    while e0 < episodes:
        chunk = EpisodeRecords(0)
        for field in ("steps", "reward", "cpu_time", "updates", "truncated"):
            setattr(chunk, field, getattr(records, field)[e0:e0 + size])
        t0 = time.perf_counter()
        if backend == "reference":
            run_episodes(agent.reference_episode, tables, agent.explore, memory, params, Q_lists, rng, chunk)
        else:
            kernel(tables, explore, mem, params, Q, stream, chunk.arrays())
        if time.perf_counter() - t0 < CHUNK_SECONDS:
            size *= 2
        e0 += len(chunk.steps)
        tick(len(chunk.steps))
    if backend == "reference":
        Q[:] = Q_lists
    return Q, records


def _progress(total, enabled, desc):
    if not enabled:
        return None
    from tqdm import tqdm  # text bar on stderr: nbval ignores stderr, widgets would not be ignored

    return tqdm(total=total, desc=desc, unit="ep", file=sys.stderr, leave=False)


def _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, bar):
    seeds = np.random.SeedSequence(seed).spawn(runs)
    steps = mdp.max_steps if max_steps is None else max_steps
    tick = bar.update if bar is not None else (lambda n: None)
    workers = (os.cpu_count() or 1) if n_jobs == -1 else n_jobs
    job = lambda r: _one_run(mdp, agent, episodes, seeds[r], backend, steps, tick)  # noqa: E731
    if workers == 1 or runs == 1:
        outcomes = [job(r) for r in range(runs)]
    else:
        # The kernels release the GIL (nogil=True), so threads run them on all cores at once.
        with ThreadPoolExecutor(max_workers=min(workers, runs)) as pool:
            outcomes = list(pool.map(job, range(runs)))
    Q = np.stack([q for q, _ in outcomes])
    fields = {f: np.stack([getattr(rec, f) for _, rec in outcomes])
              for f in ("steps", "reward", "cpu_time", "updates", "truncated")}
    return RunResult(**fields, Q=Q, agent=repr(agent), world=mdp.name, seed=seed, backend=backend)


def run(world, agent, *, episodes: int, runs: int = 1, seed: int = 0, backend: str = "numba",
        n_jobs: int = 1, max_steps: int | None = None, progress: bool = False) -> RunResult:
    """Run ``agent`` on ``world`` for ``episodes`` episodes, ``runs`` times from independent seeds.

    ``backend="numba"`` runs the compiled kernels, ``"reference"`` the readable Python; both give
    identical records and Q tables. ``n_jobs`` spreads runs over threads (-1: every core) with
    identical results. ``max_steps`` overrides the world's episode bound.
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
            n_jobs: int = 1, max_steps: int | None = None, progress: bool = False) -> Comparison:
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
