"""Numba twin of the sweeps in ``rlbook/dp.py``: same names, same arguments, same arithmetic.

The reference functions in ``rlbook/dp.py`` (``evaluation_sweep``, ``evaluate``,
``optimal_sweep``, ``iterate_values``) are the ones to read; these compile the same loops line
for line, so that a 20x20 maze with thousands of sweeps takes milliseconds. Both visit states,
actions and outcomes in the same order and add in the same order, so they return bit-identical
values (``tests/test_dp.py`` checks it). The kernels trust their input: ``rlbook/dp.py``
validates it first.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .core import atomic_load


@njit(cache=True, nogil=True)
def evaluation_sweep(next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, V_read, threshold):
    max_change = 0.0
    n_changed = 0
    n_states, n_actions = pi.shape
    for s in range(n_states):
        if terminal[s]:
            continue
        v = 0.0
        for a in range(n_actions):
            w = pi[s, a]
            if w == 0.0:
                continue
            q = 0.0
            for k in range(n_outcomes[s, a]):
                q += prob[s, a, k] * (reward[s, a, k] + gamma * V_read[next_state[s, a, k]])
            v += w * q
        change = abs(v - V[s])
        V[s] = v
        if change > max_change:
            max_change = change
        if change > threshold:
            n_changed += 1
    return max_change, n_changed


@njit(cache=True, nogil=True)
def evaluate(
    next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, residual, max_sweeps, in_place, threshold, control
):
    V_old = V.copy()
    sweeps = 0
    max_change = np.inf
    value_changes = 0
    while sweeps < max_sweeps:
        if in_place:
            V_read = V
        else:
            V_old[:] = V
            V_read = V_old
        max_change, n_changed = evaluation_sweep(
            next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, V_read, threshold
        )
        sweeps += 1
        value_changes += n_changed
        if max_change < residual or atomic_load(control, 0) != 0:
            break
    return sweeps, max_change, value_changes


@njit(cache=True, nogil=True)
def optimal_sweep(next_state, prob, reward, n_outcomes, terminal, gamma, V, V_read, greedy, threshold, tie_tol, q):
    max_change = 0.0
    n_changed = 0
    policy_changes = 0
    n_states, n_actions = n_outcomes.shape
    for s in range(n_states):
        if terminal[s]:
            continue
        best = -np.inf
        for a in range(n_actions):
            qa = 0.0
            for k in range(n_outcomes[s, a]):
                qa += prob[s, a, k] * (reward[s, a, k] + gamma * V_read[next_state[s, a, k]])
            q[a] = qa
            if qa > best:
                best = qa
        tol = tie_tol * max(1.0, abs(best))
        a_best = 0
        while q[a_best] < best - tol:
            a_best += 1
        if a_best != greedy[s]:
            greedy[s] = a_best
            policy_changes += 1
        change = abs(best - V[s])
        V[s] = best
        if change > max_change:
            max_change = change
        if change > threshold:
            n_changed += 1
    return max_change, n_changed, policy_changes


@njit(cache=True, nogil=True)
def iterate_values(
    next_state,
    prob,
    reward,
    n_outcomes,
    terminal,
    gamma,
    V,
    greedy,
    residual,
    in_place,
    threshold,
    tie_tol,
    max_change_log,
    value_changes_log,
    policy_changes_log,
    control,
):
    q = np.zeros(n_outcomes.shape[1])
    V_old = V.copy()
    sweeps = 0
    while sweeps < max_change_log.shape[0]:
        if in_place:
            V_read = V
        else:
            V_old[:] = V
            V_read = V_old
        max_change, n_changed, n_policy = optimal_sweep(
            next_state, prob, reward, n_outcomes, terminal, gamma, V, V_read, greedy, threshold, tie_tol, q
        )
        max_change_log[sweeps] = max_change
        value_changes_log[sweeps] = n_changed
        policy_changes_log[sweeps] = n_policy
        sweeps += 1
        if max_change < residual or atomic_load(control, 0) != 0:
            break
    return sweeps
