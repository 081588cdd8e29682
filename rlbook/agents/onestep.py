"""One-step control: SARSA and Q-learning (thesis sec. 2.8-2.9; Sutton & Barto ch. 6).

Both learn action values from one step of experience. After taking ``a`` in ``s`` and seeing the
reward ``r`` and the next state ``s2``, they move ``Q(s, a)`` a fraction ``alpha`` towards a target:

    SARSA (on-policy):      target = r + gamma * Q(s2, a2),   a2 the action it will take next
    Q-learning (off-policy): target = r + gamma * max_b Q(s2, b)

    Q(s, a) <- Q(s, a) + alpha * (target - Q(s, a))

A terminal ``s2`` has value 0, so there the target is ``r`` alone (still weighted by alpha).

Every one-step learner shares one episode, ``one_step_episode``: it owns the start, the stop poll,
the draws, the records and the terminal rule, and asks the learner for its **target** (a function
registered as ``target=``). A learner that updates more than one number a step (two tables, say)
registers an ``update=`` instead, which does the whole update and returns how much it moved
Q(s, a). A new one-step learner is then a target function here and its twin in
``rlbook/fast/onestep.py``, which says the same thing line for line.
"""

from __future__ import annotations

import numpy as np

from ..explore import observe, select
from ..greedy import max_value
from ..parts import entry, register
from .base import Learner
from .core import sample_outcome, sample_start, step_size, stop_requested

NO_ACTION = -1  # a2 when none is chosen yet: the next state is terminal, or the learner looks back


def one_step_episode(world, learner, explore, Q, rng, ctx):
    """One episode of a one-step learner; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    update = learner_role(learner, "update") or target_update
    ahead = looks_ahead(learner)  # SARSA: the target needs a2, so a2 is chosen before the update
    s = sample_start(world, rng)
    a = select(explore, Q, s, rng, ctx) if ahead else NO_ACTION
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        if not ahead:  # Q-learning: choose from the Q table that the last update left
            a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)  # alpha, or annealed (beta > 0)
        done = terminal[s2]
        a2 = select(explore, Q, s2, rng, ctx) if ahead and not done else NO_ACTION
        change = update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx)
        updates += 1
        observe(explore, s, a, r, s2, change, ctx)
        if done:
            return t + 1, total, updates, False
        s, a = s2, a2
    return world.max_steps, total, updates, True


one_step_episode.needs_one_of = ("target", "update")  # register() refuses a learner with neither


def target_update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    """The one-step update: move Q(s, a) a fraction alpha towards the learner's target, which is
    r alone when s2 is terminal. Returns the change of Q(s, a)."""
    target = r if done else learner_role(learner, "target")(learner, explore, Q, r, s2, a2, ctx)
    change = alpha * (target - Q[s][a])
    Q[s][a] += change
    return change


def learner_role(learner, role):
    """The registered reference function ``role`` of the learner whose workspace this is, or None."""
    return entry(type(learner).part).reference.get(role)


def looks_ahead(learner) -> bool:
    """Whether the learner's target reads the next action (``TARGET_READS_NEXT_ACTION``)."""
    return type(learner).part.TARGET_READS_NEXT_ACTION


# -- the targets -------------------------------------------------------------------------------------
def sarsa_target(learner, explore, Q, r, s2, a2, ctx):
    """SARSA bootstraps from the action it will take next."""
    return r + learner.gamma * Q[s2][a2]


def qlearning_target(learner, explore, Q, r, s2, a2, ctx):
    """Q-learning bootstraps from the best next action, whatever it will take."""
    return r + learner.gamma * max_value(Q[s2])


class OneStepLearner(Learner):
    """A learner built on ``one_step_episode``: it registers a ``target`` (or an ``update``).

    ``TARGET_READS_NEXT_ACTION``: True when the target needs a2 (the next action is then chosen
    before the update, from the Q table before it); False chooses it after the update."""

    TARGET_READS_NEXT_ACTION = False
    INLINE_EPISODE = True

    @classmethod
    def expected_draws(cls, steps, truncated, updates) -> int:
        # One select per step; a learner that looks ahead also chooses the next action after the
        # last step of a truncated episode (it picks a2 before it knows the episode is cut).
        return int(np.sum(steps) + (np.sum(truncated) if cls.TARGET_READS_NEXT_ACTION else 0))


@register(episode=one_step_episode, target=sarsa_target)
class Sarsa(OneStepLearner):
    """SARSA: on-policy one-step TD control. ``rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))``"""

    TARGET_READS_NEXT_ACTION = True


@register(episode=one_step_episode, target=qlearning_target)
class QLearning(OneStepLearner):
    """Q-learning: off-policy one-step TD control, bootstrapping from the greedy next value."""
