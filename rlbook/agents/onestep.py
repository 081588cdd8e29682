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

from .base import Agent
from .core import sample_outcome, sample_start


def sarsa_episode(tables, explore, memory, alpha, gamma, Q, rng):
    """One SARSA episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = tables[:5]
    s = sample_start(tables, rng)
    a = explore.select(Q, s, rng, memory)
    total, updates = 0.0, 0
    for t in range(tables.max_steps):
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        if terminal[s2]:
            delta = r - Q[s][a]
            Q[s][a] += alpha * delta
            explore.observe(memory, s, a, r, s2, delta)
            return t + 1, total, updates + 1, False
        a2 = explore.select(Q, s2, rng, memory)
        delta = r + gamma * Q[s2][a2] - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        explore.observe(memory, s, a, r, s2, delta)
        s, a = s2, a2
    return tables.max_steps, total, updates, True


def qlearning_episode(tables, explore, memory, alpha, gamma, Q, rng):
    """One Q-learning episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = tables[:5]
    s = sample_start(tables, rng)
    total, updates = 0.0, 0
    for t in range(tables.max_steps):
        a = explore.select(Q, s, rng, memory)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        if terminal[s2]:
            delta = r - Q[s][a]
            Q[s][a] += alpha * delta
            explore.observe(memory, s, a, r, s2, delta)
            return t + 1, total, updates + 1, False
        delta = r + gamma * max(Q[s2]) - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        explore.observe(memory, s, a, r, s2, delta)
        s = s2
    return tables.max_steps, total, updates, True


class Sarsa(Agent):
    """SARSA: on-policy one-step TD control. ``rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))``"""

    reference_episode = staticmethod(sarsa_episode)
    fast_run = ("onestep", "sarsa_run")


class QLearning(Agent):
    """Q-learning: off-policy one-step TD control, bootstrapping from the greedy next value."""

    reference_episode = staticmethod(qlearning_episode)
    fast_run = ("onestep", "qlearning_run")
