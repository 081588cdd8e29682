"""The learner base class: the parameters every control learner shares, declared once.

A learner object only *describes* a learner (like a scikit-learn estimator): it stores its
parameters as given, checked when built (``rlbook/parts.py``). ``rl.run`` hands its registered
episode function, or that function's numba twin, a workspace per run (``learner.alpha``,
``learner.gamma``, ... and any arrays the learner declared), the strategy's workspace, the run's
Q table, its random stream and its context (``rlbook/agents/loop.py``).
"""

from __future__ import annotations

import numpy as np

from ..explore import EpsilonGreedy, Strategy
from ..parts import Part, PartParam, Real


class Learner(Part):
    """A tabular control learner: learning rate ``alpha``, discount ``gamma``, an exploration
    strategy ``explore`` and the initial action value ``q0`` (optimism makes a greedy agent explore).

    ``EPISODE_RECORDS`` / ``STEP_RECORDS``: names of the extra series the learner writes per
    episode (``ctx.episode_extra[k]``) and per step (``record_step(ctx, k, value)``).
    """

    example = "rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))"
    alpha = Real(0.5, 0.0, 1.0, low_open=True, doc="learning rate (step size)")
    gamma = Real(1.0, 0.0, 1.0, doc="discount factor")
    explore = PartParam(
        lambda: EpsilonGreedy(0.1),
        lambda: Strategy,
        noun="exploration strategy",
        doc="how the learner chooses its actions",
    )
    q0 = Real(0.0, doc="initial action value of every non-terminal state")

    EPISODE_RECORDS: tuple = ()
    STEP_RECORDS: tuple = ()

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        """The documented draws of one run on a deterministic world with one start state, given its
        per-episode records, when every ``select`` draws once: one select per step.
        Learners that draw more (planning) override it; the conformance suite counts."""
        return int(np.sum(steps))

    def parts(self) -> tuple:
        """The learner and the parts it uses (its strategy): what must have a kernel on numba."""
        return (self, self.explore)

    def initial_q(self, n_states: int, n_actions: int, terminal) -> np.ndarray:
        Q = np.full((n_states, n_actions), self.q0)
        Q[terminal] = 0.0  # a terminal state's value is 0 by definition
        return Q


Agent = Learner  # the name the first chapters used
