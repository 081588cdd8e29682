"""One-step control: SARSA and Q-learning (thesis sec. 2.8-2.9; Sutton & Barto ch. 6).

Both learn action values from one step of experience. After taking ``a`` in ``s`` and seeing the
reward ``r`` and the next state ``s2``, they move ``Q(s, a)`` a fraction ``alpha`` towards a target:

    SARSA (on-policy):      target = r + gamma * Q(s2, a2),   a2 the action it will take next
    Q-learning (off-policy): target = r + gamma * max_b Q(s2, b)
    Expected SARSA:          target = r + gamma * sum_b pi(b | s2) Q(s2, b)   (Sutton & Barto 6.6)
    Double Q-learning:       two tables; a coin picks the one to update, A say, towards
                             r + gamma * Q_B(s2, argmax_b Q_A(s2, b))          (Sutton & Barto 6.7)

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

from ..explore import observe, policy, select
from ..greedy import first_best_action, max_value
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
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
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
        s = s2
        if ahead:  # the others choose their next action at the top of the loop
            a = a2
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


def expected_sarsa_target(learner, explore, Q, r, s2, a2, ctx):
    """Expected SARSA bootstraps from the value of s2 under the strategy's action probabilities
    (its ``policy``), the average of what SARSA's a2 could be: no draw, less variance."""
    probs = learner.probs
    policy(explore, Q, s2, ctx, probs)
    # Summed as the best value plus the probability-weighted shortfalls: a greedy policy's mass
    # then adds exactly 0, so under a greedy strategy the target is Q-learning's to the last bit
    # (three tied actions at 1/3 each would not sum back to their value).
    best = max_value(Q[s2])
    expected = best
    for b in range(len(probs)):
        expected += probs[b] * (Q[s2][b] - best)
    return r + learner.gamma * expected


def double_q_update(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
    """Double Q-learning's update (its own, not a target: it moves one of two tables). One draw, a
    fair coin, picks the table to update; the other one values the first one's greedy choice, so
    one table's lucky overestimate is not also what it is judged by (maximisation bias). The run's
    Q, which the strategy acts on, is the mean of the two. Returns the change of that mean."""
    if rng.random() < 0.5:
        this, other = learner.Q_a, learner.Q_b
    else:
        this, other = learner.Q_b, learner.Q_a
    target = r if done else r + learner.gamma * other[s2][first_best_action(this[s2])]
    this[s][a] += alpha * (target - this[s][a])
    old = Q[s][a]
    Q[s][a] = 0.5 * (learner.Q_a[s][a] + learner.Q_b[s][a])
    return Q[s][a] - old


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


@register(episode=one_step_episode, target=expected_sarsa_target)
class ExpectedSarsa(OneStepLearner):
    """Expected SARSA: one-step TD control towards the expected next value under the strategy's
    own action probabilities (Sutton & Barto sec. 6.6). Under a greedy strategy it is Q-learning."""

    ARRAYS = ("visits", "probs")
    STRATEGY_ROLES = ("policy",)

    def arrays(self, mdp) -> dict:
        """``probs``: scratch space for the strategy's action probabilities in the next state."""
        return {**super().arrays(mdp), "probs": np.zeros(mdp.n_actions)}


@register(episode=one_step_episode, update=double_q_update)
class DoubleQLearning(OneStepLearner):
    """Double Q-learning (van Hasselt 2010; Sutton & Barto sec. 6.7): two tables, a fair coin picks
    the one to update, the other values its greedy choice. The strategy acts on their mean (the
    run's Q); both tables are in the result's ``final_state`` as ``Q_a`` and ``Q_b``."""

    ARRAYS = ("visits", "Q_a", "Q_b")
    FINAL_STATE = ("Q_a", "Q_b")

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        return int(np.sum(steps) + np.sum(updates))  # one select a step, one coin an update

    def arrays(self, mdp) -> dict:
        """``Q_a``, ``Q_b``: the two tables, both starting where Q does (q0, terminal states 0)."""
        start = self.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
        return {**super().arrays(mdp), "Q_a": start.copy(), "Q_b": start.copy()}
