"""Numba twin of ``rlbook/explore.py``: the strategies' ``select`` kernels, name for name, and the
generic ``select`` / ``observe`` the learners call.

The generic calls are resolved at compile time: a strategy's workspace is a named tuple of its own
class (``EpsilonGreedy.Workspace``), and the overloads below look that class up in the registry
(``rlbook/parts.py``) and inline the strategy's kernel. A learner kernel therefore compiles once per
strategy, with no run-time dispatch left in the step.
"""

from __future__ import annotations

import math

from numba import njit
from numba.extending import overload

from .greedy import greedy_action, max_value
from .registry import kernel_of


@njit(cache=True, nogil=True, inline="always")
def annealed(value, decay, floor, episode):
    if decay == 1.0:
        return value
    return max(floor, value * math.pow(decay, float(episode)))  # a float exponent, as math.pow in Python


@njit(cache=True, nogil=True, inline="always")
def greedy_select(explore, Q, s, rng, ctx):
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def uniform_select(explore, Q, s, rng, ctx):
    return int(rng.random() * Q.shape[1])


@njit(cache=True, nogil=True, inline="always")
def epsilon_greedy_select(explore, Q, s, rng, ctx):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return int(rng.random() * Q.shape[1])
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def boltzmann_action(Q_s, T, weights, rng):
    best = max_value(Q_s)
    total = 0.0
    for a in range(Q_s.shape[0]):
        weights[a] = math.exp((Q_s[a] - best) / T)
        total += weights[a]
    u = rng.random() * total
    acc = 0.0
    for a in range(Q_s.shape[0]):
        acc += weights[a]
        if u < acc:
            return a
    for a in range(Q_s.shape[0] - 1, -1, -1):
        if weights[a] > 0.0:
            return a
    return 0


@njit(cache=True, nogil=True, inline="always")
def boltzmann_select(explore, Q, s, rng, ctx):
    T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
    return boltzmann_action(Q[s], T, explore.weights, rng)


@njit(cache=True, nogil=True, inline="always")
def max_boltzmann_select(explore, Q, s, rng, ctx):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return boltzmann_action(Q[s], explore.T, explore.weights, rng)
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def directed_select(explore, Q, s, rng, ctx):
    if ctx.episode < explore.explore_episodes:
        return greedy_action(explore.Q_exp[s], rng)
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def _learn_exploration_value(explore, s, a, r_exp, s2):
    explore.Q_exp[s, a] = r_exp + explore.gamma_exp * max_value(explore.Q_exp[s2])


@njit(cache=True, nogil=True, inline="always")
def frequency_observe(explore, s, a, r, s2, change, ctx):
    explore.count[s, a] += 1.0
    _learn_exploration_value(explore, s, a, -explore.count[s, a] / explore.c, s2)


@njit(cache=True, nogil=True, inline="always")
def recency_observe(explore, s, a, r, s2, change, ctx):
    explore.clock[0] += 1
    _learn_exploration_value(explore, s, a, -explore.clock[0] / explore.c, s2)


@njit(cache=True, nogil=True, inline="always")
def error_observe(explore, s, a, r, s2, change, ctx):
    _learn_exploration_value(explore, s, a, change / explore.c, s2)


# -- the generic calls ------------------------------------------------------------------------------
def select(explore, Q, s, rng, ctx):
    """Compiled code only: the strategy's action (see rlbook.explore.select)."""
    raise NotImplementedError("rlbook.fast.explore.select is called from compiled kernels only")


def observe(explore, s, a, r, s2, change, ctx):
    """Compiled code only: let the strategy learn from one real step (see rlbook.explore.observe)."""
    raise NotImplementedError("rlbook.fast.explore.observe is called from compiled kernels only")


@overload(select, inline="never")
def _select(explore, Q, s, rng, ctx):
    fn = kernel_of(explore, "select")

    def impl(explore, Q, s, rng, ctx):
        return fn(explore, Q, s, rng, ctx)

    return impl


@overload(observe, inline="never")
def _observe(explore, s, a, r, s2, change, ctx):
    fn = kernel_of(explore, "observe", required=False)
    if fn is None:

        def nothing(explore, s, a, r, s2, change, ctx):  # undirected strategies learn nothing
            return None

        return nothing

    def impl(explore, s, a, r, s2, change, ctx):
        fn(explore, s, a, r, s2, change, ctx)

    return impl
