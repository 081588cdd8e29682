"""A toy strategy and a toy learner, registered from outside the package exactly as a student
would: a part class with its parameters declared, a reference function, a numba kernel, and one
``@rl.register`` line each. ``tests/test_registry.py`` shows that this is all it takes; the
conformance suite then tests them like every built-in part.

* ``LeastTried``: take the action tried least often in this state (its own per-run count table),
  ties broken by one draw. It observes every real step (the sum of |change| per pair).
* ``MixedTarget``: a one-step learner written as a new one would be, a target function and its
  twin: half SARSA's target, half Q-learning's (it reads the next action, so it looks ahead).
* ``VisitQ``: Q-learning with the step size 1 / (visits of (s, a)) ** beta (its own per-run visit
  table), recording per episode the largest |delta| and the episode index it was given (the run's global
  index, which schedules read) and, per step, the state.
"""

import numpy as np
from numba import njit

import rlbook as rl
from rlbook.agents.core import record_step, sample_outcome, sample_start, stop_requested
from rlbook.explore import observe, select
from rlbook.fast import core as fast_core
from rlbook.fast import explore as fast_explore
from rlbook.fast import greedy as fast_greedy
from rlbook.fast import onestep as fast_onestep
from rlbook.greedy import max_value


# -- the strategy --------------------------------------------------------------------------------
def least_tried_select(explore, Q, s, rng, ctx):
    tries = explore.tries
    fewest, n = tries[s, 0], 1
    for a in range(1, tries.shape[1]):
        if tries[s, a] < fewest:
            fewest, n = tries[s, a], 1
        elif tries[s, a] == fewest:
            n += 1
    pick = int(rng.random() * n)
    for a in range(tries.shape[1]):
        if tries[s, a] == fewest:
            if pick == 0:
                tries[s, a] += 1
                return a
            pick -= 1
    return -1


def least_tried_observe(explore, s, a, r, s2, change, ctx):
    explore.moved[s, a] += abs(change)


@njit(inline="always")
def least_tried_select_kernel(explore, Q, s, rng, ctx):
    tries = explore.tries
    fewest, n = tries[s, 0], 1
    for a in range(1, tries.shape[1]):
        if tries[s, a] < fewest:
            fewest, n = tries[s, a], 1
        elif tries[s, a] == fewest:
            n += 1
    pick = int(rng.random() * n)
    for a in range(tries.shape[1]):
        if tries[s, a] == fewest:
            if pick == 0:
                tries[s, a] += 1
                return a
            pick -= 1
    return -1


@njit(inline="always")
def least_tried_observe_kernel(explore, s, a, r, s2, change, ctx):
    explore.moved[s, a] += abs(change)


@rl.register(
    select=least_tried_select,
    observe=least_tried_observe,
    kernel={"select": least_tried_select_kernel, "observe": least_tried_observe_kernel},
)
class LeastTried(rl.Strategy):
    """The action tried least often in this state; ties by one draw."""

    ARRAYS = ("tries", "moved")
    DRAWS = (1,)

    def arrays(self, mdp):
        return {
            "tries": np.zeros((mdp.n_states, mdp.n_actions), dtype=np.int64),
            "moved": np.zeros((mdp.n_states, mdp.n_actions)),
        }


# A strategy with no kernel: runs on the reference backend only.
def coin_select(explore, Q, s, rng, ctx):
    return 0 if rng.random() < explore.p else int(rng.random() * len(Q[s]))


@rl.register(select=coin_select, kernel=None)
class Coin(rl.Strategy):
    """Action 0 with probability p, else uniform."""

    p = rl.Real(0.5, 0.0, 1.0)
    DRAWS = (1, 2)


# -- the learner -----------------------------------------------------------------------------------
def visit_q_episode(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    visits, beta, gamma = learner.visits, learner.beta, learner.gamma
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began
        ctx.episode_extra[0], ctx.episode_extra[1] = 0.0, ctx.episode
        return 0, 0.0, 0, False
    total, updates, biggest = 0.0, 0, 0.0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        record_step(ctx, 0, s)
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        visits[s, a] += 1.0
        alpha = 1.0 / visits[s, a] ** beta
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = target - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        biggest = max(biggest, abs(delta))
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = biggest, ctx.episode
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = biggest, ctx.episode
    return world.max_steps, total, updates, True


@njit(inline="always")
def visit_q_kernel(world, learner, explore, Q, rng, ctx):
    next_state, cum_prob, reward, n_outcomes, terminal = (
        world.next_state,
        world.cum_prob,
        world.reward,
        world.n_outcomes,
        world.terminal,
    )
    visits, beta, gamma = learner.visits, learner.beta, learner.gamma
    s = fast_core.sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began
        ctx.episode_extra[0], ctx.episode_extra[1] = 0.0, ctx.episode
        return 0, 0.0, 0, False
    total, updates, biggest = 0.0, 0, 0.0
    for t in range(world.max_steps):
        if fast_core.stop_requested(ctx, t):
            break
        fast_core.record_step(ctx, 0, s)
        a = fast_explore.select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s, a] == 1 else fast_core.sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s, a, k], reward[s, a, k]
        total += r
        visits[s, a] += 1.0
        alpha = 1.0 / visits[s, a] ** beta
        target = r if terminal[s2] else r + gamma * fast_greedy.max_value(Q[s2])
        delta = target - Q[s, a]
        Q[s, a] += alpha * delta
        updates += 1
        biggest = max(biggest, abs(delta))
        fast_explore.observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0], ctx.episode_extra[1] = biggest, ctx.episode
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0], ctx.episode_extra[1] = biggest, ctx.episode
    return world.max_steps, total, updates, True


@rl.register(episode=visit_q_episode, kernel=visit_q_kernel)
class VisitQ(rl.Learner):
    """Q-learning with step size 1 / visits(s, a) ** beta; alpha is unused."""

    beta = rl.Real(0.8, 0.5, 1.0, low_open=True, doc="decay of the step size with visits")
    ARRAYS = ("visits",)
    EPISODE_RECORDS = ("max_delta", "episode_index")
    STEP_RECORDS = ("state",)

    def arrays(self, mdp):
        return {"visits": np.zeros((mdp.n_states, mdp.n_actions))}


# -- a one-step learner: only its target ---------------------------------------------------------------
def mixed_target(learner, explore, Q, r, s2, a2, ctx):
    return r + learner.gamma * 0.5 * (Q[s2][a2] + max_value(Q[s2]))


@njit(inline="always")
def mixed_target_kernel(learner, explore, Q, r, s2, a2, ctx):
    return r + learner.gamma * 0.5 * (Q[s2, a2] + fast_greedy.max_value(Q[s2]))


@rl.register(
    episode=rl.agents.onestep.one_step_episode,
    target=mixed_target,
    kernel={"episode": fast_onestep.one_step_episode, "target": mixed_target_kernel},
)
class MixedTarget(rl.agents.onestep.OneStepLearner):
    """Bootstraps from the mean of SARSA's and Q-learning's next values."""

    TARGET_READS_NEXT_ACTION = True
