"""Numba twin of ``rlbook/greedy.py``'s rules for the learners: the greedy action with random
tie-breaking (acting), the first best action (reading a table in a target), the best value."""

from __future__ import annotations

from numba import njit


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
def first_best_action(Q_s):
    best, first = Q_s[0], 0
    for a in range(1, Q_s.shape[0]):
        if Q_s[a] > best:
            best, first = Q_s[a], a
    return first


@njit(cache=True, nogil=True, inline="always")
def max_value(Q_s):
    best = Q_s[0]
    for b in range(1, Q_s.shape[0]):
        if Q_s[b] > best:
            best = Q_s[b]
    return best
