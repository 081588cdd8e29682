"""Numba twin of ``rlbook/explore.py``: the strategies dispatched on their kind code.

A strategy reaches the kernels as ``(kind, params)`` plus its per-run memory arrays
``(table, count, clock)``; the draws are the ones documented in ``rlbook/explore.py``.

The per-step helpers are inlined into the learners (``inline="always"``) and the learners' run
kernels are compiled without reference counting (see ``rlbook/fast/onestep.py``): a helper that
takes arrays costs two atomic reference-count updates per array per call otherwise, even when
inlined, which made the cliff-walk kernel about twice as slow.
"""

from __future__ import annotations

from numba import njit

from ..explore import EPSILON_GREEDY, GREEDY, UNIFORM


@njit(cache=True, nogil=True, inline="always")
def greedy_action(Q_s, rng):
    best, n_best, first = Q_s[0], 1, 0
    for a in range(1, Q_s.shape[0]):
        if Q_s[a] > best:
            best, n_best, first = Q_s[a], 1, a
        elif Q_s[a] == best:
            n_best += 1
    if n_best == 1:
        return first  # the usual case: one best action, no draw, no second pass
    pick = int(rng.random() * n_best)
    for a in range(first, Q_s.shape[0]):  # the tied actions in index order, from the first of them
        if Q_s[a] == best:
            if pick == 0:
                return a
            pick -= 1
    return -1  # unreachable


@njit(cache=True, nogil=True, inline="always")
def select(explore, Q, s, rng, memory):
    kind, params = explore
    if kind == EPSILON_GREEDY:  # the common case first
        if rng.random() < params[0]:
            return int(rng.random() * Q.shape[1])
        return greedy_action(Q[s], rng)
    if kind == GREEDY:
        return greedy_action(Q[s], rng)
    if kind == UNIFORM:
        return int(rng.random() * Q.shape[1])
    return -1  # unknown kinds are refused before a kernel runs


@njit(cache=True, nogil=True, inline="always")
def max_value(Q, s):
    """max_b Q[s, b], without making a row view (which costs reference counting)."""
    best = Q[s, 0]
    for b in range(1, Q.shape[1]):
        if Q[s, b] > best:
            best = Q[s, b]
    return best


@njit(cache=True, nogil=True, inline="always")
def observe(explore, memory, s, a, r, s2, delta):
    """Directed strategies learn their exploration table here; the undirected ones do nothing."""
    return
