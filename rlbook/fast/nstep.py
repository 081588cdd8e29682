"""Numba twin of ``rlbook/agents/nstep.py``: n-step SARSA, line for line."""

from __future__ import annotations

from numba import njit

from .core import sample_outcome, sample_start, step_size, stop_requested
from .explore import observe, select


@njit(cache=True, nogil=True)
def n_step_update(learner, Q, tau, h, bootstrap) -> float:
    m = learner.buf_r.shape[0]
    G, discount = 0.0, 1.0
    for i in range(tau + 1, h + 1):
        G += discount * learner.buf_r[i % m]
        discount *= learner.gamma
    if bootstrap:
        G += discount * Q[learner.buf_s[h % m], learner.buf_a[h % m]]
    s, a = learner.buf_s[tau % m], learner.buf_a[tau % m]
    change = step_size(learner, s, a) * (G - Q[s, a])
    Q[s, a] += change
    return change


@njit(cache=True, nogil=True, inline="always")
def n_step_sarsa_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    n, m = learner.n, learner.buf_r.shape[0]
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = select(explore, Q, s, rng, ctx)
    learner.buf_s[0], learner.buf_a[0] = s, a
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            return t, total, updates, True
        s, a = learner.buf_s[t % m], learner.buf_a[t % m]
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        learner.buf_s[(t + 1) % m], learner.buf_r[(t + 1) % m] = s2, r
        done = terminal[s2]
        if not done:
            learner.buf_a[(t + 1) % m] = select(explore, Q, s2, rng, ctx)
        tau = t - n + 1
        change = 0.0
        if tau >= 0:
            change = n_step_update(learner, Q, tau, t + 1, not done)
            updates += 1
        observe(explore, s, a, r, s2, change, ctx)
        if done:
            for rest in range(max(0, tau + 1), t + 1):
                n_step_update(learner, Q, rest, t + 1, False)
                updates += 1
            return t + 1, total, updates, False
    cut = world.max_steps
    for rest in range(max(0, cut - n + 1), cut):
        n_step_update(learner, Q, rest, cut, True)
        updates += 1
    return cut, total, updates, True
