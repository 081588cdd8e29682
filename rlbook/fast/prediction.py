"""Numba twin of the prediction methods of ``rlbook/agents/prediction.py`` (``rl.predict``).

One kernel, ``predict_runs``, runs every run of one method: for each episode it generates the
episode with the policy into preallocated buffers (the draws of ``generate_episode``: start, then
per step the action and the outcome, each only if there is a choice), then learns from it with the
method's update, in the same order of floating-point operations as the reference, so both backends
give the same values to the last bit. Run ``r`` draws from its own PCG64 stream (``streams[r]``, see
``rlbook/fast/core.py``). The methods are told apart by ``kind`` (``PredictionMethod.KIND``): 0 TD
(n-step), 1 Monte Carlo, 2 TD(lambda), 3 the offline lambda-return, 4 true online TD(lambda).

Nothing is allocated per step: the episode buffers start at min(max_steps, 1024) steps and double
when an episode outgrows them (at most log2(max_steps) times in a call).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..agents.core import NEXT_RUN, STOP
from .core import atomic_add, atomic_load, sample_outcome, sample_start, stream_of, stream_save

# The methods' numbers (``PredictionMethod.KIND`` in rlbook/agents/prediction.py).
TD, MONTE_CARLO, TD_LAMBDA, LAMBDA_RETURN, TRUE_ONLINE = 0, 1, 2, 3, 4


@njit(cache=True, nogil=True)
def _grown(buffer, size):
    out = np.empty(size, dtype=buffer.dtype)
    out[: buffer.shape[0]] = buffer
    return out


@njit(cache=True, nogil=True, inline="always")
def _td(states, rewards, T, V, gamma, alpha, n):
    for tau in range(T):
        h = min(tau + n, T)
        g, w = 0.0, 1.0
        for i in range(tau, h):
            g += w * rewards[i]
            w *= gamma
        g += w * V[states[h]]
        s = states[tau]
        V[s] += alpha * (g - V[s])
    return T


@njit(cache=True, nogil=True, inline="always")
def _monte_carlo(states, rewards, T, V, gamma, alpha, first_visit, G, N, mark, stamp):
    g = 0.0
    for t in range(T - 1, -1, -1):
        g = rewards[t] + gamma * g
        G[t] = g
    updates = 0
    for t in range(T):
        s = states[t]
        if first_visit:
            if mark[s] == stamp:
                continue
            mark[s] = stamp
        N[s] += 1
        step = 1.0 / N[s] if alpha == 0.0 else alpha
        V[s] += step * (G[t] - V[s])
        updates += 1
    return updates


@njit(cache=True, nogil=True, inline="always")
def _td_lambda(states, rewards, T, V, gamma, alpha, lam, replacing, e):
    S = V.shape[0]
    decay = gamma * lam
    e[:] = 0.0
    for t in range(T):
        s, r, s2 = states[t], rewards[t], states[t + 1]
        delta = r + gamma * V[s2] - V[s]
        for x in range(S):
            e[x] *= decay
        e[s] = 1.0 if replacing else e[s] + 1.0
        step = alpha * delta
        for x in range(S):
            V[x] += step * e[x]
    return T


@njit(cache=True, nogil=True, inline="always")
def _lambda_return(states, rewards, T, V, gamma, alpha, lam, frozen, G, change):
    if T == 0:
        return 0
    G[T - 1] = rewards[T - 1] + gamma * V[states[T]]
    for t in range(T - 2, -1, -1):
        G[t] = rewards[t] + gamma * ((1 - lam) * V[states[t + 1]] + lam * G[t + 1])
    if not frozen:
        for t in range(T):
            s = states[t]
            V[s] += alpha * (G[t] - V[s])
    else:
        # Each state's sum is the reference's (0.0 plus the same increments in the same order); it is
        # added once, at the state's first visit, and then set back to 0 (adding 0 changes nothing).
        for t in range(T):
            change[states[t]] = 0.0
        for t in range(T):
            s = states[t]
            change[s] = change[s] + alpha * (G[t] - V[s])
        for t in range(T):
            s = states[t]
            V[s] += change[s]
            change[s] = 0.0
    return T


@njit(cache=True, nogil=True, inline="always")
def _true_online(states, rewards, T, V, gamma, alpha, lam, z):
    S = V.shape[0]
    decay = gamma * lam
    c = alpha * gamma * lam
    z[:] = 0.0
    v_old = 0.0
    for t in range(T):
        s, r, s2 = states[t], rewards[t], states[t + 1]
        v, v2 = V[s], V[s2]
        delta = r + gamma * v2 - v
        zs = z[s]
        for x in range(S):
            z[x] *= decay
        z[s] += 1.0 - c * zs
        step = alpha * (delta + v - v_old)
        for x in range(S):
            V[x] += step * z[x]
        V[s] -= alpha * (v - v_old)
        v_old = v2
    return T


@njit(cache=True, nogil=True)
def predict_runs(
    kind,
    alpha,
    n,
    lam,
    option,
    gamma,
    tables,
    only_action,
    pi_cum,
    streams,
    V0,
    V_out,
    steps,
    truncated,
    updates,
    control,
):
    """Runs of one method, taken one at a time from the shared counter ``control[NEXT_RUN]`` until
    none are left (each worker thread of ``rlbook/workers.py`` calls it), or until
    ``control[STOP]`` is set (looked at between episodes). ``option``: Monte Carlo's first_visit,
    TD(lambda)'s replacing trace, the lambda-return's frozen rule (1 = on). ``V_out`` (runs,
    episodes + 1, S), ``steps``, ``truncated``, ``updates`` (runs, episodes) are filled in."""
    runs, n_episodes = steps.shape
    S = V0.shape[0]
    cap = min(tables.max_steps, 1024)
    states = np.empty(cap + 1, dtype=np.int64)
    rewards = np.empty(cap)
    G = np.empty(cap)
    V = np.empty(S)
    work = np.zeros(S)  # traces, or the frozen rule's sums
    N = np.zeros(S, dtype=np.int64)
    mark = np.zeros(S, dtype=np.int64)
    stamp = 0
    while True:
        r = atomic_add(control, NEXT_RUN, 1)
        if r >= runs or atomic_load(control, STOP) != 0:
            return
        rng = stream_of(streams[r])
        V[:] = V0
        N[:] = 0
        V_out[r, 0, :] = V
        for e in range(n_episodes):
            if atomic_load(control, STOP) != 0:
                return
            s = sample_start(tables, rng)
            states[0] = s
            T = 0
            while T < tables.max_steps and not tables.terminal[s]:
                a = only_action[s]
                if a < 0:
                    u = rng.random()
                    a = 0
                    while u >= pi_cum[s, a]:
                        a += 1
                k = 0 if tables.n_outcomes[s, a] == 1 else sample_outcome(tables.cum_prob, s, a, rng.random())
                if T == rewards.shape[0]:  # a long episode: double the buffers (rare)
                    size = min(2 * T, tables.max_steps)
                    rewards = _grown(rewards, size)
                    G = _grown(G, size)
                    states = _grown(states, size + 1)
                rewards[T] = tables.reward[s, a, k]
                s = tables.next_state[s, a, k]
                T += 1
                states[T] = s
            if kind == TD:
                done = _td(states, rewards, T, V, gamma, alpha, n)
            elif kind == MONTE_CARLO:
                stamp += 1
                done = _monte_carlo(states, rewards, T, V, gamma, alpha, option == 1, G, N, mark, stamp)
            elif kind == TD_LAMBDA:
                done = _td_lambda(states, rewards, T, V, gamma, alpha, lam, option == 1, work)
            elif kind == LAMBDA_RETURN:
                done = _lambda_return(states, rewards, T, V, gamma, alpha, lam, option == 1, G, work)
            else:  # TRUE_ONLINE
                done = _true_online(states, rewards, T, V, gamma, alpha, lam, work)
            steps[r, e] = T
            truncated[r, e] = not tables.terminal[s]
            updates[r, e] = done
            V_out[r, e + 1, :] = V
        stream_save(rng, streams[r])
