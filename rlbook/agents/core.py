"""What every learner shares: how an episode starts, how the world answers, and the run context.

The reference learners read the MDP tables as nested lists (``Tables`` from
``rlbook/worlds/mdp.py``); ``rlbook/fast/core.py`` is the numba twin over numpy arrays.

Order of random draws within one time step (both backends, every learner):

1. the exploration strategy chooses the action (see ``rlbook/explore.py`` for its draws);
2. the world samples the outcome: one ``rng.random()``, and only if the action has more than one
   possible outcome;
3. the learner's own draws, in its update: SARSA's next action (chosen before the update),
   Double Q-learning's coin, Dyna-Q's planning pairs.

An episode begins with one draw for the start state, and only if more than one state can start.

``ctx``, the run's context for one episode (a ``Context`` from ``rlbook/agents/loop.py``), carries
the run's global episode index (``ctx.episode``), the extra-records channel and the stop flag.
"""

from __future__ import annotations

import math
import threading

from ..workers import LINE, NEXT_RUN, PROGRESS, STOP  # noqa: F401 - the control array's slots, re-exported

POLL_MASK = 1023  # an episode looks at the stop flag every 1024 steps


def sample_start(tables, rng) -> int:
    """The first state of an episode."""
    if tables.first_start >= 0:
        return tables.first_start
    u = rng.random()
    s = 0
    while u >= tables.start_cum[s]:
        s += 1
    return s


def sample_outcome(cum_prob, s, a, u) -> int:
    """The outcome ``k`` of action ``a`` in ``s`` for a uniform draw ``u``: the first ``k`` with
    ``u < cum_prob[s][a][k]``. Learners call it only when the action has more than one outcome:

        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
    """
    k = 0
    while u >= cum_prob[s][a][k]:
        k += 1
    return k


def step_size(learner, s, a) -> float:
    """The learning rate of this update of (s, a): ``alpha``, or with annealing (``beta`` > 0)
    ``alpha / n(s, a)**beta`` where n counts this run's updates of the pair, this one included
    (Wiering 1999: 1/n**beta with alpha = 1; 1/2 < beta <= 1 keeps the stochastic-approximation
    conditions, sum alpha = inf and sum alpha**2 < inf)."""
    if learner.beta == 0.0:
        return learner.alpha
    learner.visits[s, a] += 1.0
    return learner.alpha / math.pow(learner.visits[s, a], learner.beta)


def stop_requested(ctx, t) -> bool:
    """Whether the run was asked to stop (looked at every 1024 steps, so a 10**9-step episode
    still stops within milliseconds). The episode then returns at once; the run is abandoned.

    Every episode calls it once before each real step, so it is also where a ``ChangingWorld``
    switches its phase (``rlbook/worlds/changing.py``): ``before_step`` is set for that run only."""
    switch = before_step.switch
    if switch is not None:
        switch(ctx, t)
    return (t & POLL_MASK) == POLL_MASK and ctx.control[STOP] != 0


class _BeforeStep(threading.local):
    switch = None  # a PhaseSwitch while a ChangingWorld runs in this thread


before_step = _BeforeStep()


def record_step(ctx, k, value) -> None:
    """Append ``value`` to the learner's ``k``-th per-step series (``STEP_RECORDS[k]``), if the run
    asked for per-step records; past the buffer's capacity the series is flagged as cut."""
    i = ctx.step_count[k]
    if i < ctx.step_extra.shape[0]:
        ctx.step_extra[i, k] = value
        ctx.step_count[k] = i + 1
    else:
        ctx.step_cut[k] = True
