r"""n-step SARSA (Sutton & Barto sec. 7.2): SARSA whose target looks n steps ahead.

After the step into ``S_{t+1}``, the pair taken n - 1 steps before, ``(S_tau, A_tau)`` with
tau = t - n + 1, moves towards the n-step return

    G = R_{tau+1} + gamma R_{tau+2} + ... + gamma^(h-tau-1) R_h  (+ gamma^(h-tau) Q(S_h, A_h))

where h = min(tau + n, T) and the last term is there only when h = tau + n < T (the episode has
not ended by then). When the episode ends at T, the pairs still waiting (the last n - 1) are
updated at once, each with the rewards up to T and no bootstrap. When the episode is cut at the
step limit instead, they are updated with the rewards up to the cut and a bootstrap on the pair
it was cut at (the book leaves a cut episode open; this is the return an unbounded episode would
have used had it been n steps shorter).

n = 1 is SARSA to the last bit: the same draws (the next action is chosen before the update), the
same arithmetic. The last n + 1 states, actions and rewards are kept in ring buffers. Draws: one
select per step, the next action chosen before the update (also after the last step of a cut
episode), one outcome draw where the action has several. The strategy observes each real step with
the change of the update made at that step (0 while the first n - 1 steps wait). The numba twin is
``rlbook/fast/nstep.py``.
"""

from __future__ import annotations

import numpy as np

from ..explore import observe, select
from ..parts import Int, register
from .base import Learner
from .core import sample_outcome, sample_start, step_size, stop_requested


def n_step_update(learner, Q, tau, h, bootstrap) -> float:
    """Move Q(S_tau, A_tau) towards the return of rewards tau+1..h, plus gamma^(h-tau) Q(S_h, A_h)
    if ``bootstrap``; returns the change."""
    m = learner.buf_r.shape[0]
    G, discount = 0.0, 1.0
    for i in range(tau + 1, h + 1):
        G += discount * learner.buf_r[i % m]
        discount *= learner.gamma
    if bootstrap:
        G += discount * Q[learner.buf_s[h % m]][learner.buf_a[h % m]]
    s, a = learner.buf_s[tau % m], learner.buf_a[tau % m]
    change = step_size(learner, s, a) * (G - Q[s][a])
    Q[s][a] += change
    return change


def n_step_sarsa_episode(world, learner, explore, Q, rng, ctx):
    """One n-step SARSA episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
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
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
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
        if done:  # T = t + 1: the pairs still waiting get the rest of the rewards, no bootstrap
            for rest in range(max(0, tau + 1), t + 1):
                n_step_update(learner, Q, rest, t + 1, False)
                updates += 1
            return t + 1, total, updates, False
    cut = world.max_steps  # cut: the waiting pairs bootstrap on the pair the episode was cut at
    for rest in range(max(0, cut - n + 1), cut):
        n_step_update(learner, Q, rest, cut, True)
        updates += 1
    return cut, total, updates, True


@register(episode=n_step_sarsa_episode)
class NStepSarsa(Learner):
    """n-step SARSA: on-policy TD control towards the n-step return (Sutton & Barto sec. 7.2)."""

    n = Int(4, 1, 10_000, doc="steps of real reward before the return bootstraps")
    ARRAYS = ("visits", "buf_s", "buf_a", "buf_r")

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        return int(np.sum(steps) + np.sum(truncated))  # as SARSA: a2 is chosen before a cut episode ends

    def arrays(self, mdp) -> dict:
        m = self.n + 1  # the states, actions and rewards of the last n + 1 steps
        return super().arrays(mdp) | {
            "buf_s": np.zeros(m, dtype=np.int64),
            "buf_a": np.zeros(m, dtype=np.int64),
            "buf_r": np.zeros(m),
        }
