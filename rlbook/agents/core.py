"""What every learner shares: how an episode starts and how the world answers an action.

The reference learners read the MDP tables as nested lists (``Tables`` from
``rlbook/worlds/mdp.py``); ``rlbook/fast/core.py`` is the numba twin over numpy arrays.

Order of random draws within one time step (both backends, every learner):

1. the exploration strategy chooses the action (see ``rlbook/explore.py`` for its draws);
2. the world samples the outcome: one ``rng.random()``, and only if the action has more than one
   possible outcome.

An episode begins with one draw for the start state, and only if more than one state can start.
"""

from __future__ import annotations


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
