r"""Planning: Dyna-Q and Prioritized Sweeping (thesis ch. 7; Sutton & Barto ch. 8).

Both learn a *sample model* from real experience: ``model_next[s, a]`` and ``model_reward[s, a]``
hold the last outcome seen of each pair (-1: never tried). In a stochastic world that is the last
outcome, not a distribution: a model that forgets the other outcomes, as Sutton & Barto's tabular
Dyna-Q does. With it they replay experience between real steps, updating Q as Q-learning would:

    Q(s, a) <- Q(s, a) + alpha * (r + gamma * max_b Q(s', b) - Q(s, a))      (r, s') = model(s, a)

**Dyna-Q** (``n_planning`` = N). After each real step (its Q-learning update, then the model),
N planning updates, each on a pair picked by two draws: a previously observed state uniformly,
then an action previously taken there uniformly (state first, then action: not uniform over
pairs). N = 0 is Q-learning, to the last bit. N planning steps make N + 1 updates a step.

**Dyna-Q+** (Sutton & Barto sec. 8.3, ``kappa``): Dyna-Q for worlds that change. A planning update
adds kappa sqrt(tau) to the model's reward, tau the real steps since the pair was last tried, and
picks its action uniformly among all actions of the observed state: an action never tried there
is modelled as leading back to the state with reward 0 (the book's footnote). Two draws a
planning update, as Dyna-Q.

**Prioritized Sweeping** (the thesis's variant, ``n_planning`` = N >= 1, threshold ``eta``).
A max-priority queue of pairs, keyed by |TD error|:

1. after each real step the current pair goes to the top of the queue (priority +inf) and the
   model learns the step;
2. then up to N times, while the queue is not empty: take the top pair, update it from the model
   (the first of these is the real pair: PS never learns slower than Q-learning); for every pair
   observed to lead to its state (its predecessors) compute p = |r + gamma max Q(s) - Q(pred)| and,
   if p > eta, queue it, or raise its priority if it is queued with a lower one.

**Sutton & Barto's Prioritized Sweeping** (``rule="sutton-barto"``, their sec. 8.4 box). The real
step only teaches the model; the real pair enters the queue like any other, by its |delta|, and
only if that exceeds eta; every update comes from the queue (so all count as planning updates);
and a predecessor is a pair the model *predicts* leads to the state: one whose last outcome is
still that state. In a deterministic world the two predecessor rules agree.

The priority is |delta|; the update uses the signed delta. N reflections make N updates a step
(fewer when the queue runs empty). Ties in the queue go to the pair queued first (each entry
carries a sequence number). With a ``capacity``, a full queue lets the lowest entry (the one queued
last among equals) make way for a higher one, and drops a new one that is not higher. A pair's
predecessor list keeps every pair ever seen to lead to its state (none is removed when a sample
model's next state changes, which the thesis leaves open).

Records: ``updates`` counts all value updates; the per-episode extras ``real_updates`` and
``planning_updates`` split them; PS records the queue length after every real step as the per-step
series ``queue_length`` (``rl.run(..., step_records=True)``). Both draw in the order of
``rlbook/agents/core.py``: the strategy, the outcome, then Dyna-Q's two draws per planning update;
PS draws nothing to plan. The numba twins are in ``rlbook/fast/planning.py``.
"""

from __future__ import annotations

import math

import numpy as np

from ..explore import observe, select
from ..greedy import max_value
from ..parts import Choice, Int, Real, register
from .base import Learner
from .core import record_step, sample_outcome, sample_start, step_size, stop_requested

PS_RULES = ("thesis", "sutton-barto")
THESIS, SUTTON_BARTO = 0, 1  # Prioritized Sweeping's rule, as the workspace holds it


# -- the sample model ----------------------------------------------------------------------------------
def learn_model(learner, s, a, r, s2) -> None:
    """Remember the step: the last outcome seen of (s, a)."""
    learner.model_next[s, a] = s2
    learner.model_reward[s, a] = r


def note_taken(learner, s, a) -> None:
    """Dyna-Q's bookkeeping, before the model learns the step: s is an observed state, a an action
    taken in it (each listed once, in the order first seen)."""
    if learner.model_next[s, a] < 0:
        A = learner.model_next.shape[1]
        if learner.n_taken[s] == 0:
            learner.seen[learner.n_seen[0]] = s
            learner.n_seen[0] += 1
        learner.taken[s * A + learner.n_taken[s]] = a
        learner.n_taken[s] += 1


def model_update(learner, Q, terminal, s, a) -> float:
    """One Q-learning update of (s, a) from the model; returns the change of Q(s, a)."""
    s2, r = learner.model_next[s, a], learner.model_reward[s, a]
    target = r if terminal[s2] else r + learner.gamma * max_value(Q[s2])
    change = step_size(learner, s, a) * (target - Q[s][a])
    Q[s][a] += change
    return change


# -- Dyna-Q ------------------------------------------------------------------------------------------
def dyna_q_episode(world, learner, explore, Q, rng, ctx):
    """One Dyna-Q episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = target - Q[s][a]
        Q[s][a] += alpha * delta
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
def bonus_update(learner, Q, terminal, s, a) -> float:
    """Dyna-Q+'s planning update of (s, a): the model's reward plus kappa sqrt(tau), tau the real
    steps since the pair was last tried; a pair never tried leads back to s with reward 0."""
    s2, r = learner.model_next[s, a], learner.model_reward[s, a]
    if s2 < 0:
        s2, r = s, 0.0
    r += learner.kappa * math.sqrt(learner.clock[0] - learner.last_tried[s, a])
    target = r if terminal[s2] else r + learner.gamma * max_value(Q[s2])
    change = step_size(learner, s, a) * (target - Q[s][a])
    Q[s][a] += change
    return change


def dyna_q_plus_episode(world, learner, explore, Q, rng, ctx):
    """One Dyna-Q+ episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = target - Q[s][a]
        Q[s][a] += alpha * delta
        real += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        note_taken(learner, s, a)
        learn_model(learner, s, a, r, s2)
        learner.clock[0] += 1
        learner.last_tried[s, a] = learner.clock[0]
        for _ in range(learner.n_planning):
            ps = learner.seen[int(rng.random() * learner.n_seen[0])]
            pa = int(rng.random() * A)  # any action: the untried ones too (S&B sec. 8.3's footnote)
            bonus_update(learner, Q, terminal, ps, pa)
            planned += 1
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
            return t + 1, total, real + planned, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
    return world.max_steps, total, real + planned, True


# -- the priority queue (a binary max-heap over pairs p = s * A + a) -------------------------------
def _ranks_before(q, i, j) -> bool:
    """Entry i comes out before entry j: a higher priority, or the same one queued earlier."""
    return q.heap_prio[i] > q.heap_prio[j] or (q.heap_prio[i] == q.heap_prio[j] and q.heap_seq[i] < q.heap_seq[j])


def _swap(q, i, j) -> None:
    q.heap_pair[i], q.heap_pair[j] = q.heap_pair[j], q.heap_pair[i]
    q.heap_prio[i], q.heap_prio[j] = q.heap_prio[j], q.heap_prio[i]
    q.heap_seq[i], q.heap_seq[j] = q.heap_seq[j], q.heap_seq[i]
    q.heap_pos[q.heap_pair[i]] = i
    q.heap_pos[q.heap_pair[j]] = j


def _sift_up(q, i) -> None:
    while i > 0:
        parent = (i - 1) // 2
        if not _ranks_before(q, i, parent):
            return
        _swap(q, i, parent)
        i = parent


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


def _remove_at(q, i) -> None:
    q.heap_pos[q.heap_pair[i]] = -1
    n = q.heap_n[0] - 1
    q.heap_n[0] = n
    if i < n:
        q.heap_pair[i], q.heap_prio[i], q.heap_seq[i] = q.heap_pair[n], q.heap_prio[n], q.heap_seq[n]
        q.heap_pos[q.heap_pair[i]] = i
        _sift_down(q, i)
        _sift_up(q, i)


def queue_push(q, pair, priority) -> None:
    """Queue ``pair`` with ``priority``, or raise its priority if it is queued lower (increase-key);
    a full queue drops its last-ranked entry for a higher newcomer, or drops the newcomer."""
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


def queue_pop(q) -> int:
    """Take the top pair off the queue."""
    top = q.heap_pair[0]
    _remove_at(q, 0)
    return top


def add_predecessor(learner, s, a, s2) -> None:
    """Remember that (s, a) leads to s2, once (pool-allocated linked lists, one per state)."""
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


def sweep(learner, Q, terminal, s, a, r, s2):
    """Learn the real step (s, a, r, s2) into the model and queue (s, a), then make up to n_planning
    updates in priority order, queueing each updated state's predecessors by their errors; returns
    (updates made, the change of the real pair's update when it was the first one, else 0)."""
    gamma, A = learner.gamma, len(Q[0])
    book = learner.rule == SUTTON_BARTO
    learn_model(learner, s, a, r, s2)
    add_predecessor(learner, s, a, s2)
    if book:  # queued by its error, like any other pair
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        if abs(target - Q[s][a]) > learner.eta:
            queue_push(learner, s * A + a, abs(target - Q[s][a]))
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
            # The book's rule: only the pairs the model predicts lead to ps (a sample model's next
            # state may have moved on since the pair was seen to lead there).
            if not book or learner.model_next[qs, qa] == ps:
                priority = abs(learner.model_reward[qs, qa] + value_next - Q[qs][qa])
                if priority > learner.eta:
                    queue_push(learner, q, priority)
            node = learner.pool_next[node]
    return done, first


def prioritized_sweeping_episode(world, learner, explore, Q, rng, ctx):
    """One Prioritized Sweeping episode (the thesis's variant); returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, real, planned = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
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


# -- the parts ---------------------------------------------------------------------------------------
class _Planner(Learner):
    n_planning = Int(5, 0, 100_000, doc="planning updates (reflections) per real step")
    EPISODE_RECORDS = ("real_updates", "planning_updates")
    FINAL_STATE = ("model_next", "model_reward")  # the sample model each run ends with (-1: never tried)

    def _model(self, mdp) -> dict:
        S, A = mdp.n_states, mdp.n_actions
        return {"model_next": np.full((S, A), -1, dtype=np.int64), "model_reward": np.zeros((S, A))}


@register(episode=dyna_q_episode)
class DynaQ(_Planner):
    """Dyna-Q: Q-learning plus N planning updates a step from a sample model (S&B sec. 8.2)."""

    ARRAYS = ("visits", "model_next", "model_reward", "seen", "n_seen", "taken", "n_taken")

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        steps = int(np.sum(steps))
        return steps + 2 * (int(np.sum(updates)) - steps)  # one select a step, two draws a planning update

    def arrays(self, mdp) -> dict:
        S, A = mdp.n_states, mdp.n_actions
        return (
            super().arrays(mdp)
            | self._model(mdp)
            | {
                "seen": np.zeros(S, dtype=np.int64),
                "n_seen": np.zeros(1, dtype=np.int64),
                "taken": np.zeros(S * A, dtype=np.int64),
                "n_taken": np.zeros(S, dtype=np.int64),
            }
        )


@register(episode=dyna_q_plus_episode)
class DynaQPlus(DynaQ):
    """Dyna-Q+: Dyna-Q whose planning rewards carry a bonus kappa sqrt(tau) for pairs not tried for
    tau real steps, and may pick actions never tried in a state (S&B sec. 8.3, figs 8.4-8.5)."""

    kappa = Real(1e-3, 0.0, None, doc="the exploration bonus's weight: kappa sqrt(steps since last tried)")
    ARRAYS = (*DynaQ.ARRAYS, "last_tried", "clock")

    def arrays(self, mdp) -> dict:
        S, A = mdp.n_states, mdp.n_actions
        return super().arrays(mdp) | {
            "last_tried": np.zeros((S, A), dtype=np.int64),  # the run's step count when last tried
            "clock": np.zeros(1, dtype=np.int64),  # real steps taken in the run
        }


class _Capacity(Int):
    """A queue capacity: None (unbounded) or an integer >= 1."""

    def check(self, value):
        return None if value is None else super().check(value)

    def to_kernel(self, value):
        return -1 if value is None else int(value)

    def bad_values(self):
        return [0, -1, 1.5, "10"]


@register(episode=prioritized_sweeping_episode)
class PrioritizedSweeping(_Planner):
    """Prioritized Sweeping: the thesis's variant (sec. 7.2; the real pair first, then the queue) or
    Sutton & Barto's (sec. 8.4, ``rule="sutton-barto"``: every pair queued by its error)."""

    n_planning = Int(5, 1, 100_000, doc="reflections per real step, the real pair's update included (>= 1)")
    eta = Real(1e-4, 0.0, None, doc="a predecessor is queued only if its priority |delta| exceeds eta")
    capacity = _Capacity(None, 1, None, doc="most pairs the queue holds (None: no limit)")
    rule = Choice("thesis", PS_RULES, doc="'thesis' (sec. 7.2) or 'sutton-barto' (the book's sec. 8.4)")
    ARRAYS = (
        "visits",
        "model_next",
        "model_reward",
        "targets",
        "pred_head",
        "pool_pair",
        "pool_next",
        "n_pool",
        "heap_pair",
        "heap_prio",
        "heap_seq",
        "heap_pos",
        "heap_n",
        "heap_clock",
    )
    STEP_RECORDS = ("queue_length",)

    def arrays(self, mdp) -> dict:
        S, A = mdp.n_states, mdp.n_actions
        K = int(mdp.n_outcomes.max())  # a pair leads to at most this many states
        size = S * A if self.capacity is None else min(self.capacity, S * A)
        return (
            super().arrays(mdp)
            | self._model(mdp)
            | {
                "targets": np.full((S * A, K), -1, dtype=np.int64),
                "pred_head": np.full(S, -1, dtype=np.int64),
                "pool_pair": np.zeros(S * A * K, dtype=np.int64),
                "pool_next": np.zeros(S * A * K, dtype=np.int64),
                "n_pool": np.zeros(1, dtype=np.int64),
                "heap_pair": np.zeros(size, dtype=np.int64),
                "heap_prio": np.zeros(size),
                "heap_seq": np.zeros(size, dtype=np.int64),
                "heap_pos": np.full(S * A, -1, dtype=np.int64),
                "heap_n": np.zeros(1, dtype=np.int64),
                "heap_clock": np.zeros(1, dtype=np.int64),
            }
        )
