"""Numba twin of ``rlbook/agents/onestep.py``: the one-step episode and the learners' targets,
line for line.

The generic ``update``, ``target`` and ``looks_ahead`` below are resolved at compile time from the
learner's workspace class (``rlbook/fast/registry.py``), so each learner's episode compiles to its
own straight code: ``looks_ahead`` is a constant, and its untaken branches are removed.

The episode is inlined into the run loop (the learner's ``INLINE_EPISODE``, ``rlbook/fast/loop.py``);
called as a function it would cost about 0.5 us an episode (its arguments passed at every call), as
much as an average cliff-walk episode of 20 steps.
"""

from __future__ import annotations

from numba import njit
from numba.extending import overload

from .core import nonnegative, sample_outcome, sample_start, step_size, stop_requested
from .explore import observe, policy, select
from .greedy import first_best_action, max_value
from .registry import kernel_of

NO_ACTION = -1


@njit(cache=True, nogil=True, inline="always")
def one_step_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    ahead = looks_ahead(learner)
    s = nonnegative(sample_start(world, rng))
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = nonnegative(select(explore, Q, s, rng, ctx)) if ahead else NO_ACTION
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        if not ahead:
            a = nonnegative(select(explore, Q, s, rng, ctx))
        k = 0 if n_outcomes[s, a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = nonnegative(next_state[s, a, k]), reward[s, a, k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        done = terminal[s2]
        a2 = nonnegative(select(explore, Q, s2, rng, ctx)) if ahead and not done else NO_ACTION
        change = update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx)
        updates += 1
        observe(explore, s, a, r, s2, change, ctx)
        if done:
            return t + 1, total, updates, False
        s = s2
        if ahead:  # a2 is an action here: telling numba so spares a negative-index check a step
            a = nonnegative(a2)
    return world.max_steps, total, updates, True


@njit(cache=True, nogil=True, inline="always")
def target_update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    target_value = r if done else target(learner, explore, Q, r, s2, a2, ctx)
    change = alpha * (target_value - Q[s, a])
    Q[s, a] += change
    return change


# -- the targets -------------------------------------------------------------------------------------
@njit(cache=True, nogil=True, inline="always")
def sarsa_target(learner, explore, Q, r, s2, a2, ctx):
    return r + learner.gamma * Q[s2, a2]


@njit(cache=True, nogil=True, inline="always")
def qlearning_target(learner, explore, Q, r, s2, a2, ctx):
    return r + learner.gamma * max_value(Q[s2])


@njit(cache=True, nogil=True, inline="always")
def expected_sarsa_target(learner, explore, Q, r, s2, a2, ctx):
    probs = learner.probs
    policy(explore, Q, s2, ctx, probs)
    best = max_value(Q[s2])
    expected = best
    for b in range(probs.shape[0]):
        expected += probs[b] * (Q[s2, b] - best)
    return r + learner.gamma * expected


@njit(cache=True, nogil=True, inline="always")
def double_q_update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    if rng.random() < 0.5:
        this, other = learner.Q_a, learner.Q_b
    else:
        this, other = learner.Q_b, learner.Q_a
    target_value = r if done else r + learner.gamma * other[s2, first_best_action(this[s2])]
    this[s, a] += alpha * (target_value - this[s, a])
    old = Q[s, a]
    Q[s, a] = 0.5 * (learner.Q_a[s, a] + learner.Q_b[s, a])
    return Q[s, a] - old


# -- the learner's roles, looked up at compile time ----------------------------------------------------
def update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    """Compiled code only: the learner's ``update`` kernel, or ``target_update`` around its target."""
    raise NotImplementedError("rlbook.fast.onestep.update is called from compiled kernels only")


def target(learner, explore, Q, r, s2, a2, ctx):
    """Compiled code only: the learner's ``target`` kernel."""
    raise NotImplementedError("rlbook.fast.onestep.target is called from compiled kernels only")


def looks_ahead(learner):
    """Compiled code only: the learner's ``TARGET_READS_NEXT_ACTION``, as a compile-time constant."""
    raise NotImplementedError("rlbook.fast.onestep.looks_ahead is called from compiled kernels only")


@overload(update, inline="never", jit_options={"forceinline": True})
def _update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    fn = kernel_of(learner, "update", required=False) or target_update

    def impl(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
        return fn(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx)

    return impl


@overload(target, inline="never", jit_options={"forceinline": True})
def _target(learner, explore, Q, r, s2, a2, ctx):
    fn = kernel_of(learner, "target")

    def impl(learner, explore, Q, r, s2, a2, ctx):
        return fn(learner, explore, Q, r, s2, a2, ctx)

    return impl


@overload(looks_ahead, inline="never", jit_options={"forceinline": True})
def _looks_ahead(learner):
    ahead = bool(learner.instance_class.part.TARGET_READS_NEXT_ACTION)

    def impl(learner):
        return ahead

    return impl
