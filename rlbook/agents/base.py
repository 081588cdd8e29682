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
    strategy ``explore``, the initial action value ``q0`` (optimism makes a greedy agent explore)
    and ``beta`` for an annealed learning rate (``step_size`` in ``rlbook/agents/core.py``).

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
    beta = Real(
        0.0,
        0.5,
        1.0,
        low_open=True,
        also=(0.0,),
        doc="learning-rate annealing (Wiering 1999): the step size is alpha / n(s, a)**beta, with n the "
        "visits of the pair in this run; 0 keeps alpha constant",
    )

    ARRAYS = ("visits",)
    # Whether the numba run loop inlines the episode (rlbook/fast/loop.py): worth it only where a
    # step costs about as much as a call's arguments, the one-step learners.
    INLINE_EPISODE = False
    # Roles the learner's code calls on its strategy beyond select and observe (Expected SARSA:
    # "policy"); a strategy without them is refused by name (rlbook/parts.py, check_roles).
    STRATEGY_ROLES: tuple = ()
    EPISODE_RECORDS: tuple = ()
    STEP_RECORDS: tuple = ()

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        """The documented draws of one run on a deterministic world with one start state, given its
        per-episode records, when every ``select`` draws once: one select per step.
        Learners that draw more (planning) override it; ``rl.testing.check_part`` counts."""
        return int(np.sum(steps))

    def arrays(self, mdp) -> dict:
        """``visits``: per pair, how often this run has updated it (for the annealed step size)."""
        return {"visits": np.zeros((mdp.n_states, mdp.n_actions))}

    def parts(self) -> tuple:
        """The learner and the parts it uses (its strategy): what must have a kernel on numba."""
        return (self, self.explore)

    def initial_q(self, n_states: int, n_actions: int, terminal) -> np.ndarray:
        Q = np.full((n_states, n_actions), self.q0)
        Q[terminal] = 0.0  # a terminal state's value is 0 by definition
        return Q


Agent = Learner  # the name the first chapters used
