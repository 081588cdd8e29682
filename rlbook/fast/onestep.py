"""Numba twin of ``rlbook/agents/onestep.py``: SARSA and Q-learning, line for line.

Each episode function is inlined into the shared run loop (``rlbook/fast/loop.py``); called as a
function it would cost about 0.5 us an episode (its arguments passed at every call), as much as
an average cliff-walk episode of 20 steps.
"""

from __future__ import annotations

from numba import njit

from .core import nonnegative, sample_outcome, sample_start, step_size, stop_requested
from .explore import observe, select
from .greedy import max_value


@njit(cache=True, nogil=True, inline="always")
def sarsa_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma = learner.gamma
    s = nonnegative(sample_start(world, rng))
    a = nonnegative(select(explore, Q, s, rng, ctx))
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = nonnegative(next_state[s, a, k]), reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        if terminal[s2]:
            delta = r - Q[s, a]
            Q[s, a] += alpha * delta
            observe(explore, s, a, r, s2, alpha * delta, ctx)
            return t + 1, total, updates + 1, False
        a2 = nonnegative(select(explore, Q, s2, rng, ctx))
        delta = r + gamma * Q[s2, a2] - Q[s, a]
        Q[s, a] += alpha * delta
        updates += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        s, a = s2, a2
    return world.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def qlearning_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma = learner.gamma
    s = nonnegative(sample_start(world, rng))
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = nonnegative(select(explore, Q, s, rng, ctx))
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = nonnegative(next_state[s, a, k]), reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        if terminal[s2]:
            delta = r - Q[s, a]
            Q[s, a] += alpha * delta
            observe(explore, s, a, r, s2, alpha * delta, ctx)
            return t + 1, total, updates + 1, False
        delta = r + gamma * max_value(Q[s2]) - Q[s, a]
        Q[s, a] += alpha * delta
        updates += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        s = s2
    return world.max_steps, total, updates, True
