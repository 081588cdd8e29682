"""Greedy choice and its ties: the one place that says how each use breaks them.

Three uses, three rules, each for a reason:

* **Acting** (learners and exploration strategies): :func:`greedy_action`. Exact ties are broken
  uniformly at random: one ``u = rng.random()`` picks the ``floor(u * n)``-th of the ``n`` tied
  best actions in index order, and no draw is made when one action is best. Taking the first
  maximum (``argmax``) would bias the agent and can walk it into the same wall for ever while all
  values are still zero. ``rlbook/fast/greedy.py`` is its numba twin.
* **Dynamic programming** (values exact up to rounding): :func:`first_best` with ``tol=TIE_TOL``.
  Actions within ``TIE_TOL * max(1, |max Q|)`` of the best count as tied and the lowest index
  wins, so rounding can never flip a policy and results are reproducible. Policy iteration passes
  ``keep`` (the current policy) so that it keeps its action wherever that is still among the
  best and cannot ping-pong between equally good policies.
* **Reading a learned Q table** (greedy paths, ``RunResult.greedy_policy``): :func:`first_best`
  with ``tol=0``, the lowest index among exact ties: a deterministic summary of one run.
  Drawing arrows (``rlbook/plot.py``) shows *every* near-tied action instead:
  :func:`tied_best` with ``DISPLAY_RTOL``, since a greedy agent would pick either.
"""

from __future__ import annotations

import numpy as np

TIE_TOL = 1e-12  # DP: relative tolerance under which two Q values count as tied
DISPLAY_RTOL = 1e-9  # arrows: near-ties within rounding error of a learned table
DISPLAY_ATOL = 1e-12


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


def first_best_action(Q_s) -> int:
    """The lowest-index best action of one row: the rule for *reading* a table inside a learner's
    target (Double Q-learning's inner argmax), where a random tie-break would add a draw."""
    best, first = Q_s[0], 0
    for a in range(1, len(Q_s)):
        if Q_s[a] > best:
            best, first = Q_s[a], a
    return first


def max_value(Q_s) -> float:
    """max_b Q(s, b) of one row."""
    return max(Q_s)


def tied_best(Q, rtol: float = DISPLAY_RTOL, atol: float = DISPLAY_ATOL) -> np.ndarray:
    """Boolean mask (S, A) of the actions within tolerance of each state's best."""
    Q = np.asarray(Q, dtype=np.float64)
    return np.isclose(Q, Q.max(axis=1, keepdims=True), rtol=rtol, atol=atol)


def first_best(Q, tol: float = 0.0, keep=None) -> np.ndarray:
    """Per state, the lowest-index action within ``tol * max(1, |best|)`` of the best, or the
    action of ``keep`` (a deterministic policy) wherever that one is among them."""
    Q = np.asarray(Q, dtype=np.float64)
    best = Q.max(axis=1)
    tied = Q >= (best - tol * np.maximum(1.0, np.abs(best)))[:, None]
    policy = np.argmax(tied, axis=1)  # argmax of booleans = first True = lowest index
    if keep is not None:
        keep = np.asarray(keep, dtype=np.int64)
        policy = np.where(tied[np.arange(Q.shape[0]), keep], keep, policy)
    return policy.astype(np.int64)
