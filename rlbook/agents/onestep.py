"""One-step control: SARSA and Q-learning (thesis sec. 2.8-2.9; Sutton & Barto ch. 6).

Both learn action values from one step of experience. After taking ``a`` in ``s`` and seeing the
reward ``r`` and the next state ``s2``, they move ``Q(s, a)`` a fraction ``alpha`` towards a target:

    SARSA (on-policy):      target = r + gamma * Q(s2, a2),   a2 the action it will take next
    Q-learning (off-policy): target = r + gamma * max_b Q(s2, b)

    Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))

A terminal ``s2`` has value 0, so there the target is ``r`` alone (still weighted by alpha).
The numba twins in ``rlbook/fast/onestep.py`` say the same thing line for line.
"""

from __future__ import annotations

import numpy as np

from ..explore import observe, select
from ..greedy import max_value
from ..parts import register
from .base import Learner
from .core import sample_outcome, sample_start, step_size, stop_requested


def sarsa_episode(world, learner, explore, Q, rng, ctx):
    """One SARSA episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma = learner.gamma
    s = sample_start(world, rng)
    a = select(explore, Q, s, rng, ctx)
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        if terminal[s2]:
            delta = r - Q[s][a]
            Q[s][a] += alpha * delta
            observe(explore, s, a, r, s2, alpha * delta, ctx)
            return t + 1, total, updates + 1, False
        a2 = select(explore, Q, s2, rng, ctx)
        delta = r + gamma * Q[s2][a2] - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        s, a = s2, a2
    return world.max_steps, total, updates, True


def qlearning_episode(world, learner, explore, Q, rng, ctx):
    """One Q-learning episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma = learner.gamma
    s = sample_start(world, rng)
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        if terminal[s2]:
            delta = r - Q[s][a]
            Q[s][a] += alpha * delta
            observe(explore, s, a, r, s2, alpha * delta, ctx)
            return t + 1, total, updates + 1, False
        delta = r + gamma * max_value(Q[s2]) - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        s = s2
    return world.max_steps, total, updates, True


@register(episode=sarsa_episode)
class Sarsa(Learner):
    """SARSA: on-policy one-step TD control. ``rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))``"""

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        # One select per step, plus the next action chosen after the last step of a truncated
        # episode (SARSA picks a2 before it knows the episode is cut).
        return int(np.sum(steps) + np.sum(truncated))


@register(episode=qlearning_episode)
class QLearning(Learner):
    """Q-learning: off-policy one-step TD control, bootstrapping from the greedy next value."""
