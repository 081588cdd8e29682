"""The parts every learner shares: parameters checked at the door and the episode loop.

An agent object only *describes* a learner (like a scikit-learn estimator): it stores its
parameters as given and checks them when built. ``rl.run`` gives it a world, a Q table and a
random generator per run and calls either the reference episode loop here or its numba twin.
"""

from __future__ import annotations

import time

import numpy as np

from .._validate import check_real
from ..explore import EpsilonGreedy, check_strategy


class EpisodeRecords:
    """What the thesis plots, one entry per episode of one run (DESIGN.md principle 5)."""

    def __init__(self, episodes: int):
        self.steps = np.zeros(episodes, dtype=np.int64)
        self.reward = np.zeros(episodes)
        self.cpu_time = np.zeros(episodes)  # seconds spent computing the episode (inside the loop)
        self.updates = np.zeros(episodes, dtype=np.int64)  # value-table updates, a deterministic cost
        self.truncated = np.zeros(episodes, dtype=np.bool_)  # stopped by max_steps, not a terminal

    def arrays(self):
        return self.steps, self.reward, self.cpu_time, self.updates, self.truncated


def run_episodes(episode, tables, explore, memory, params, Q, rng, records: EpisodeRecords):
    """Run ``len(records.steps)`` episodes of ``episode(tables, explore, memory, *params, Q, rng)``.

    The numba twins are the ``*_run`` kernels in ``rlbook/fast``; both time each episode with the
    monotonic clock inside the loop, so the timings mean the same on both backends.
    """
    for e in range(len(records.steps)):
        t0 = time.perf_counter_ns()
        steps, reward, updates, truncated = episode(tables, explore, memory, *params, Q, rng)
        records.cpu_time[e] = (time.perf_counter_ns() - t0) * 1e-9
        records.steps[e] = steps
        records.reward[e] = reward
        records.updates[e] = updates
        records.truncated[e] = truncated


class Agent:
    """A tabular control agent: learning rate ``alpha``, discount ``gamma``, an exploration strategy
    ``explore`` and the initial action value ``q0`` (optimism makes a greedy agent explore)."""

    def __init__(self, alpha: float = 0.5, gamma: float = 1.0, explore=None, q0: float = 0.0):
        self.alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
        self.gamma = check_real("gamma", gamma, 0.0, 1.0)
        self.explore = check_strategy(EpsilonGreedy(0.1) if explore is None else explore)
        self.q0 = check_real("q0", q0)

    # Subclasses name their mirrored pair: the reference episode function, and the numba kernel
    # that runs many episodes, as (module in rlbook.fast, function name).
    reference_episode = None
    fast_run = None

    def kernel_params(self) -> tuple:
        """The scalar parameters both episode functions take, in order."""
        return (self.alpha, self.gamma)

    def get_params(self) -> dict:
        return {"alpha": self.alpha, "gamma": self.gamma, "explore": self.explore, "q0": self.q0}

    def initial_q(self, n_states: int, n_actions: int, terminal) -> np.ndarray:
        Q = np.full((n_states, n_actions), self.q0)
        Q[terminal] = 0.0  # a terminal state's value is 0 by definition
        return Q

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    def __eq__(self, other):
        return type(self) is type(other) and self.get_params() == other.get_params()

    def __hash__(self):
        return hash(repr(self))
