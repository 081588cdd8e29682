"""Exploration strategies: how an agent turns its action values into a choice (thesis ch. 4).

Every strategy is a small object that stores its parameters (checked when it is built) and has a
``select(Q, s, rng, memory)`` method written to be read. Its numba twin lives in
``rlbook/fast/explore.py`` and makes the same random draws in the same order, so both backends
choose the same actions for the same seed.

The order of random draws (the contract both backends keep):

* ``greedy_action``: no draw when one action is best; with ``n`` tied best actions, one
  ``u = rng.random()`` and the ``floor(u * n)``-th of the tied actions (in index order).
  Ties are broken at random because taking the first maximum (``argmax``) biases the agent and can
  make it walk into the same wall forever while all values are still zero.
* ``Greedy``: ``greedy_action`` only.
* ``Uniform``: one draw, action ``floor(u * n_actions)``.
* ``EpsilonGreedy``: one draw ``u``; if ``u < epsilon`` one more draw for a uniform action,
  otherwise ``greedy_action``.

Directed strategies (frequency, recency and error based, to come) keep an exploration table per
run; ``memory`` carries it, and ``observe`` is called after every real step so that they can learn
it. The three strategies here need no memory and learn nothing.
"""

from __future__ import annotations

import numpy as np

from ._validate import check_real

# Kind codes shared with the numba dispatcher in rlbook/fast/explore.py.
GREEDY, UNIFORM, EPSILON_GREEDY = 0, 1, 2


class ExploreMemory:
    """Per-run scratch tables of an exploration strategy: ``table`` and ``count`` of shape (S, A)
    and a global step ``clock``. Strategies that need no memory leave them at zero."""

    def __init__(self, n_states: int, n_actions: int):
        self.table = np.zeros((n_states, n_actions))
        self.count = np.zeros((n_states, n_actions))
        self.clock = np.zeros(1, dtype=np.int64)


def greedy_action(Q_s, rng) -> int:
    """The best action of one row of Q, ties broken uniformly at random (one draw, only on ties)."""
    best, n_best, first = Q_s[0], 1, 0
    for a in range(1, len(Q_s)):
        if Q_s[a] > best:
            best, n_best, first = Q_s[a], 1, a
        elif Q_s[a] == best:
            n_best += 1
    if n_best == 1:
        return first  # the usual case: one best action, no draw, no second pass
    pick = int(rng.random() * n_best)
    for a in range(first, len(Q_s)):  # the tied actions in index order, from the first of them
        if Q_s[a] == best:
            if pick == 0:
                return a
            pick -= 1
    raise AssertionError("unreachable: a maximum always exists")


class Strategy:
    """Base class: parameters as attributes, a kind code and a parameter vector for the kernels."""

    kind: int = -1

    def params(self) -> np.ndarray:
        """The strategy's parameters as the float vector the numba dispatcher reads."""
        return np.zeros(1)

    def new_memory(self, n_states: int, n_actions: int) -> ExploreMemory:
        return ExploreMemory(n_states, n_actions)

    def select(self, Q, s, rng, memory) -> int:  # pragma: no cover - abstract
        raise NotImplementedError

    def observe(self, memory, s, a, r, s2, delta) -> None:
        """Learn from one real step (directed strategies override this)."""

    def _fields(self):
        return {}

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self._fields().items())
        return f"{type(self).__name__}({args})"

    def __eq__(self, other):
        return type(self) is type(other) and self._fields() == other._fields()

    def __hash__(self):
        return hash((type(self).__name__, tuple(self._fields().items())))


class Greedy(Strategy):
    """Always the best action by the current Q (random among ties): pure exploitation."""

    kind = GREEDY

    def select(self, Q, s, rng, memory) -> int:
        return greedy_action(Q[s], rng)


class Uniform(Strategy):
    """Every action equally likely, whatever Q says: pure exploration."""

    kind = UNIFORM

    def select(self, Q, s, rng, memory) -> int:
        return int(rng.random() * len(Q[s]))


class EpsilonGreedy(Strategy):
    """With probability ``epsilon`` a uniformly random action, otherwise the greedy one."""

    kind = EPSILON_GREEDY

    def __init__(self, epsilon: float = 0.1):
        self.epsilon = check_real("epsilon", epsilon, 0.0, 1.0)

    def params(self) -> np.ndarray:
        return np.array([self.epsilon])

    def select(self, Q, s, rng, memory) -> int:
        if rng.random() < self.epsilon:
            return int(rng.random() * len(Q[s]))
        return greedy_action(Q[s], rng)

    def _fields(self):
        return {"epsilon": self.epsilon}


def check_strategy(explore) -> Strategy:
    """Refuse anything that is not a Strategy instance, naming what was given."""
    if isinstance(explore, type) and issubclass(explore, Strategy):
        raise TypeError(f"explore must be a strategy instance such as {explore.__name__}(), got the class itself")
    if not isinstance(explore, Strategy):
        raise TypeError(f"explore must be an exploration strategy (e.g. rl.EpsilonGreedy(0.1)), got {explore!r}")
    return explore
