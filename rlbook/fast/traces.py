"""Numba twin of ``rlbook/agents/traces.py``: the four trace learners and their active set, line
for line (read the reference for the why)."""

from __future__ import annotations

from numba import njit

from .core import sample_outcome, sample_start, step_size, stop_requested
from .explore import observe, select
from .greedy import max_value

ACCUMULATING, REPLACING, AGGRESSIVE = 0, 1, 2


@njit(cache=True, nogil=True, inline="always")
def clear_traces(learner) -> None:
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        learner.e[p] = 0.0
        learner.pos[p] = -1
    learner.n_active[0] = 0


@njit(cache=True, nogil=True, inline="always")
def _add(learner, p) -> None:
    if learner.pos[p] < 0:
        n = learner.n_active[0]
        learner.active[n] = p
        learner.pos[p] = n
        learner.n_active[0] = n + 1


@njit(cache=True, nogil=True, inline="always")
def _drop(learner, i) -> None:
    p = learner.active[i]
    n = learner.n_active[0] - 1
    last = learner.active[n]
    learner.active[i] = last
    learner.pos[last] = i
    learner.pos[p] = -1
    learner.e[p] = 0.0
    learner.n_active[0] = n


@njit(cache=True, nogil=True, inline="always")
def _reset_state(learner, s, a, A) -> None:
    for b in range(A):
        p = s * A + b
        if b != a and learner.pos[p] >= 0:
            _drop(learner, learner.pos[p])


@njit(cache=True, nogil=True, inline="always")
def mark(learner, s, a, A) -> None:
    p = s * A + a
    if learner.trace == AGGRESSIVE:
        _reset_state(learner, s, a, A)
    if learner.trace == ACCUMULATING:
        learner.e[p] += 1.0
    else:
        learner.e[p] = 1.0
    _add(learner, p)


@njit(cache=True, nogil=True, inline="always")
def decay(learner, factor) -> None:
    i = 0
    while i < learner.n_active[0]:
        p = learner.active[i]
        learner.e[p] *= factor
        if learner.e[p] < learner.cutoff:
            _drop(learner, i)
        else:
            i += 1


@njit(cache=True, nogil=True, inline="always")
def update(learner, Q, A, step) -> int:
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        Q[p // A, p % A] += step * learner.e[p]
    return learner.n_active[0]


@njit(cache=True, nogil=True, inline="always")
def mark_sigmoid(learner, s, a, A) -> None:
    p = s * A + a
    if learner.trace == AGGRESSIVE:
        _reset_state(learner, s, a, A)
    learner.e[p] = 1.0
    learner.g[p] = 1.0
    learner.timer[p] = 0
    _add(learner, p)


@njit(cache=True, nogil=True, inline="always")
def decay_sigmoid(learner, gamma) -> None:
    G_hat = learner.G_hat
    i = 0
    while i < learner.n_active[0]:
        p = learner.active[i]
        phi = learner.timer[p]
        if phi < G_hat.shape[0]:
            learner.e[p] -= G_hat[phi]
        learner.g[p] *= gamma
        learner.timer[p] = phi + 1
        if learner.g[p] * learner.e[p] < learner.cutoff:
            _drop(learner, i)
        else:
            i += 1


@njit(cache=True, nogil=True, inline="always")
def update_sigmoid(learner, Q, A, step) -> int:
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        Q[p // A, p % A] += step * learner.g[p] * learner.e[p]
    return learner.n_active[0]


# -- the episodes ------------------------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def sarsa_lambda_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = select(explore, Q, s, rng, ctx)
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s, a]
        else:
            a2 = select(explore, Q, s2, rng, ctx)
            delta = r + gamma * Q[s2, a2] - Q[s, a]
        mark(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta * learner.e[s * A + a], ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        decay(learner, gamma * learner.lam)
        s, a = s2, a2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def q_lambda_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        if t > 0:  # Watkins: decay if the action chosen in the updated row is greedy, else cut
            if Q[s, a] == max_value(Q[s]):
                decay(learner, gamma * learner.lam)
            else:
                clear_traces(learner)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s, a]
        else:
            delta = r + gamma * max_value(Q[s2]) - Q[s, a]
        mark(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta * learner.e[s * A + a], ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def sarsa_lambda_theta_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = select(explore, Q, s, rng, ctx)
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        if t > 0:
            decay_sigmoid(learner, gamma)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s, a]
        else:
            a2 = select(explore, Q, s2, rng, ctx)
            delta = r + gamma * Q[s2, a2] - Q[s, a]
        mark_sigmoid(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update_sigmoid(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s, a = s2, a2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def q_lambda_theta_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        if t > 0:
            if Q[s, a] == max_value(Q[s]):
                decay_sigmoid(learner, gamma)
            else:
                clear_traces(learner)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s, a]
        else:
            delta = r + gamma * max_value(Q[s2]) - Q[s, a]
        mark_sigmoid(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update_sigmoid(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True
