"""Numba twin of ``rlbook/agents/planning.py``: Dyna-Q and Prioritized Sweeping, their sample
model and priority queue, line for line (read the reference for the why)."""

from __future__ import annotations

import math

from numba import njit

from ..agents.planning import SUTTON_BARTO
from .core import record_step, sample_outcome, sample_start, step_size, stop_requested
from .explore import observe, select
from .greedy import max_value


@njit(cache=True, nogil=True, inline="always")
def learn_model(learner, s, a, r, s2) -> None:
    learner.model_next[s, a] = s2
    learner.model_reward[s, a] = r


@njit(cache=True, nogil=True, inline="always")
def note_taken(learner, s, a) -> None:
    if learner.model_next[s, a] < 0:
        A = learner.model_next.shape[1]
        if learner.n_taken[s] == 0:
            learner.seen[learner.n_seen[0]] = s
            learner.n_seen[0] += 1
        learner.taken[s * A + learner.n_taken[s]] = a
        learner.n_taken[s] += 1


# Not inlined at numba's IR level: inlined there, the second copy of step_size (the first is in
# the episode) skipped its visit count, so annealed step sizes went wrong (found by the
# conformance suite: DynaQ with beta > 0 disagreed with the reference). LLVM still inlines it.
@njit(cache=True, nogil=True)
def model_update(learner, Q, terminal, s, a) -> float:
    s2, r = learner.model_next[s, a], learner.model_reward[s, a]
    target = r if terminal[s2] else r + learner.gamma * max_value(Q[s2])
    change = step_size(learner, s, a) * (target - Q[s, a])
    Q[s, a] += change
    return change


# -- Dyna-Q ------------------------------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def dyna_q_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = target - Q[s, a]
        Q[s, a] += alpha * delta
        real += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        note_taken(learner, s, a)
        learn_model(learner, s, a, r, s2)
        for _ in range(learner.n_planning):
            ps = learner.seen[int(rng.random() * learner.n_seen[0])]
            pa = learner.taken[ps * A + int(rng.random() * learner.n_taken[ps])]
            model_update(learner, Q, terminal, ps, pa)
            planned += 1
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
            return t + 1, total, real + planned, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
    return world.max_steps, total, real + planned, True


# -- Dyna-Q+ -----------------------------------------------------------------------------------------


@njit(cache=True, nogil=True)
def bonus_update(learner, Q, terminal, s, a) -> float:
    s2, r = learner.model_next[s, a], learner.model_reward[s, a]
    if s2 < 0:
        s2, r = s, 0.0
    r += learner.kappa * math.sqrt(learner.clock[0] - learner.last_tried[s, a])
    target = r if terminal[s2] else r + learner.gamma * max_value(Q[s2])
    change = step_size(learner, s, a) * (target - Q[s, a])
    Q[s, a] += change
    return change


@njit(cache=True, nogil=True, inline="always")
def dyna_q_plus_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    gamma, A = learner.gamma, Q.shape[1]
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = target - Q[s, a]
        Q[s, a] += alpha * delta
        real += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        note_taken(learner, s, a)
        learn_model(learner, s, a, r, s2)
        learner.clock[0] += 1
        learner.last_tried[s, a] = learner.clock[0]
        for _ in range(learner.n_planning):
            ps = learner.seen[int(rng.random() * learner.n_seen[0])]
            pa = int(rng.random() * A)
            bonus_update(learner, Q, terminal, ps, pa)
            planned += 1
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
            return t + 1, total, real + planned, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
    return world.max_steps, total, real + planned, True


# -- the priority queue (a binary max-heap over pairs p = s * A + a) -------------------------------


@njit(cache=True, nogil=True, inline="always")
def _ranks_before(q, i, j) -> bool:
    return q.heap_prio[i] > q.heap_prio[j] or (q.heap_prio[i] == q.heap_prio[j] and q.heap_seq[i] < q.heap_seq[j])


@njit(cache=True, nogil=True, inline="always")
def _swap(q, i, j) -> None:
    q.heap_pair[i], q.heap_pair[j] = q.heap_pair[j], q.heap_pair[i]
    q.heap_prio[i], q.heap_prio[j] = q.heap_prio[j], q.heap_prio[i]
    q.heap_seq[i], q.heap_seq[j] = q.heap_seq[j], q.heap_seq[i]
    q.heap_pos[q.heap_pair[i]] = i
    q.heap_pos[q.heap_pair[j]] = j


@njit(cache=True, nogil=True, inline="always")
def _sift_up(q, i) -> None:
    while i > 0:
        parent = (i - 1) // 2
        if not _ranks_before(q, i, parent):
            return
        _swap(q, i, parent)
        i = parent


@njit(cache=True, nogil=True, inline="always")
def _sift_down(q, i) -> None:
    n = q.heap_n[0]
    while True:
        first, left, right = i, 2 * i + 1, 2 * i + 2
        if left < n and _ranks_before(q, left, first):
            first = left
        if right < n and _ranks_before(q, right, first):
            first = right
        if first == i:
            return
        _swap(q, i, first)
        i = first


@njit(cache=True, nogil=True, inline="always")
def _remove_at(q, i) -> None:
    q.heap_pos[q.heap_pair[i]] = -1
    n = q.heap_n[0] - 1
    q.heap_n[0] = n
    if i < n:
        q.heap_pair[i], q.heap_prio[i], q.heap_seq[i] = q.heap_pair[n], q.heap_prio[n], q.heap_seq[n]
        q.heap_pos[q.heap_pair[i]] = i
        _sift_down(q, i)
        _sift_up(q, i)


@njit(cache=True, nogil=True, inline="always")
def queue_push(q, pair, priority) -> None:
    i = q.heap_pos[pair]
    if i >= 0:
        if priority > q.heap_prio[i]:
            q.heap_prio[i] = priority
            _sift_up(q, i)
        return
    n = q.heap_n[0]
    if n == q.heap_pair.shape[0]:
        last = n // 2  # the last-ranked entry is a leaf
        for j in range(n // 2 + 1, n):
            if _ranks_before(q, last, j):
                last = j
        if not priority > q.heap_prio[last]:
            return  # the newcomer would rank last (it is queued after any equal one)
        _remove_at(q, last)
        n -= 1
    q.heap_pair[n], q.heap_prio[n], q.heap_seq[n] = pair, priority, q.heap_clock[0]
    q.heap_clock[0] += 1
    q.heap_pos[pair] = n
    q.heap_n[0] = n + 1
    _sift_up(q, n)


@njit(cache=True, nogil=True, inline="always")
def queue_pop(q) -> int:
    top = q.heap_pair[0]
    _remove_at(q, 0)
    return top


@njit(cache=True, nogil=True, inline="always")
def add_predecessor(learner, s, a, s2) -> None:
    A = learner.model_next.shape[1]
    p = s * A + a
    K = learner.targets.shape[1]
    for k in range(K):
        if learner.targets[p, k] == s2:
            return
        if learner.targets[p, k] < 0:
            learner.targets[p, k] = s2
            node = learner.n_pool[0]
            learner.pool_pair[node] = p
            learner.pool_next[node] = learner.pred_head[s2]
            learner.pred_head[s2] = node
            learner.n_pool[0] = node + 1
            return


# Not inlined at numba's IR level, unlike the heap operations inside it: inlined there, the sweep
# was typed again inside every (strategy, Prioritized Sweeping) episode, 30-40 s of cold compile
# per pair; as one call per real step it compiles once per workspace type and costs no time.
@njit(cache=True, nogil=True)
def sweep(learner, Q, terminal, s, a, r, s2):
    """Learn the real step (s, a, r, s2) into the model and queue (s, a), then make up to n_planning
    updates in priority order, queueing each updated state's predecessors by their errors; returns
    (updates made, the change of the real pair's update when it was the first one, else 0)."""
    gamma, A = learner.gamma, Q.shape[1]
    book = learner.rule == SUTTON_BARTO
    learn_model(learner, s, a, r, s2)
    add_predecessor(learner, s, a, s2)
    if book:  # queued by its error, like any other pair
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        if abs(target - Q[s, a]) > learner.eta:
            queue_push(learner, s * A + a, abs(target - Q[s, a]))
    else:
        queue_push(learner, s * A + a, math.inf)  # the real pair first, whatever its error
    done, first = 0, 0.0
    for n in range(learner.n_planning):
        if learner.heap_n[0] == 0:
            break
        p = queue_pop(learner)
        ps, pa = p // A, p % A
        change = model_update(learner, Q, terminal, ps, pa)
        if n == 0 and p == s * A + a:
            first = change
        done += 1
        value_next = gamma * max_value(Q[ps])  # the same for every predecessor of ps
        node = learner.pred_head[ps]
        while node >= 0:
            q = learner.pool_pair[node]
            qs, qa = q // A, q % A
            if not book or learner.model_next[qs, qa] == ps:  # the book's: the model's predecessors only
                priority = abs(learner.model_reward[qs, qa] + value_next - Q[qs, qa])
                if priority > learner.eta:
                    queue_push(learner, q, priority)
            node = learner.pool_next[node]
    return done, first


@njit(cache=True, nogil=True, inline="always")
def prioritized_sweeping_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        done, change = sweep(learner, Q, terminal, s, a, r, s2)
        if learner.rule == SUTTON_BARTO:  # every update comes from the queue: all are planning
            planned += done
            observe(explore, s, a, r, s2, change, ctx)
        elif done > 0:  # the first update was the real pair's
            real, planned = real + 1, planned + done - 1
            observe(explore, s, a, r, s2, change, ctx)
        record_step(ctx, 0, learner.heap_n[0])
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
            return t + 1, total, real + planned, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
    return world.max_steps, total, real + planned, True
