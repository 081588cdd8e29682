"""Numba twin of ``rlbook/agents/onestep.py``: SARSA and Q-learning, line for line."""

from __future__ import annotations

from numba import njit

from .core import clock_ns, sample_outcome, sample_start
from .explore import max_value, observe, select


# The episode functions are inlined into the run loops below: called as functions they cost about
# 0.5 us an episode (their 20-odd array arguments are passed and reference-counted at every call),
# as much as an average cliff-walk episode of 20 steps.
@njit(cache=True, nogil=True, inline="always")
def sarsa_episode(tables, explore, memory, alpha, gamma, Q, rng):
    next_state, cum_prob, reward, n_outcomes, terminal = (tables.next_state, tables.cum_prob, tables.reward,
                                                            tables.n_outcomes, tables.terminal)
    s = sample_start(tables, rng)
    a = select(explore, Q, s, rng, memory)
    total, updates = 0.0, 0
    for t in range(tables.max_steps):
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        if terminal[s2]:
            delta = r - Q[s, a]
            Q[s, a] += alpha * delta
            observe(explore, memory, s, a, r, s2, delta)
            return t + 1, total, updates + 1, False
        a2 = select(explore, Q, s2, rng, memory)
        delta = r + gamma * Q[s2, a2] - Q[s, a]
        Q[s, a] += alpha * delta
        updates += 1
        observe(explore, memory, s, a, r, s2, delta)
        s, a = s2, a2
    return tables.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def qlearning_episode(tables, explore, memory, alpha, gamma, Q, rng):
    next_state, cum_prob, reward, n_outcomes, terminal = (tables.next_state, tables.cum_prob, tables.reward,
                                                            tables.n_outcomes, tables.terminal)
    s = sample_start(tables, rng)
    total, updates = 0.0, 0
    for t in range(tables.max_steps):
        a = select(explore, Q, s, rng, memory)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        if terminal[s2]:
            delta = r - Q[s, a]
            Q[s, a] += alpha * delta
            observe(explore, memory, s, a, r, s2, delta)
            return t + 1, total, updates + 1, False
        delta = r + gamma * max_value(Q, s2) - Q[s, a]
        Q[s, a] += alpha * delta
        updates += 1
        observe(explore, memory, s, a, r, s2, delta)
        s = s2
    return tables.max_steps, total, updates, True


# One run = many episodes inside compiled code. numba cannot cache a kernel that receives another
# kernel as an argument, so each learner has its own loop.
# _nrt=False compiles the loop and everything inlined into it without reference counting. With it,
# each inlined helper that takes an array (Q, the Stream's state, a strategy's tables) costs an
# atomic increment and decrement of that array's count at every call, which numba's pruning does
# not remove once the helper has branches: two to four per step, as much as the step itself. The
# kernels allocate nothing, and the arrays they are given stay alive for the call, held by the
# Python caller, so there is nothing to count.
# One clock reading per episode: the end of one episode is the start of the next (the four record
# writes in between take a nanosecond; a second reading would cost 20 ns, one cliff-walk step).
@njit(cache=True, nogil=True, _nrt=False)
def sarsa_run(tables, explore, memory, params, Q, rng, records):
    steps, reward, cpu_time, updates, truncated = records
    t0 = clock_ns()
    for e in range(steps.shape[0]):
        steps[e], reward[e], updates[e], truncated[e] = sarsa_episode(tables, explore, memory, params[0],
                                                                      params[1], Q, rng)
        t1 = clock_ns()
        cpu_time[e] = (t1 - t0) * 1e-9
        t0 = t1


@njit(cache=True, nogil=True, _nrt=False)
def qlearning_run(tables, explore, memory, params, Q, rng, records):
    steps, reward, cpu_time, updates, truncated = records
    t0 = clock_ns()
    for e in range(steps.shape[0]):
        steps[e], reward[e], updates[e], truncated[e] = qlearning_episode(tables, explore, memory, params[0],
                                                                          params[1], Q, rng)
        t1 = clock_ns()
        cpu_time[e] = (t1 - t0) * 1e-9
        t0 = t1
