"""Exploration strategies: how an agent turns its action values into a choice (thesis ch. 4).

A strategy is a small part (``rlbook/parts.py``): it declares its parameters, and it is registered
with a ``select`` function written to be read, here, and its numba twin of the same name in
``rlbook/fast/explore.py``. During a run the strategy's code receives its *workspace* ``explore``
(its parameters by name, e.g. ``explore.epsilon``, and any per-run arrays it declared), the Q table,
the state, the random stream and the run's context ``ctx`` (``ctx.episode`` is the run's global
episode index, for schedules). A strategy that learns from experience (the directed ones, to come)
also registers an ``observe`` function, called after every real step.

The order of random draws (the contract both backends keep):

* ``greedy_action`` (``rlbook/greedy.py``): no draw when one action is best; with ``n`` tied best
  actions, one ``u = rng.random()`` and the ``floor(u * n)``-th of the tied actions (in index order).
* ``Greedy``: ``greedy_action`` only.
* ``Uniform``: one draw, action ``floor(u * n_actions)``.
* ``EpsilonGreedy``: one draw ``u``; if ``u < epsilon`` one more draw for a uniform action,
  otherwise ``greedy_action``.

``observe`` is called after the learner's update of the real step, and before the next ``select``.

Adding a strategy: a ``Strategy`` subclass with its parameters declared, a ``select`` function
below, its twin in ``rlbook/fast/explore.py``, and the ``@register(select=...)`` line. The
conformance suite (``tests/test_conformance.py``) then tests it with every learner.
"""

from __future__ import annotations

from types import SimpleNamespace

from .greedy import greedy_action
from .parts import Part, Real, entry, register


class Strategy(Part):
    """Base class of the exploration strategies. ``DRAWS``: the possible numbers of random draws
    of one ``select`` on a Q row without ties (the conformance suite counts them)."""

    example = "rl.EpsilonGreedy(0.1)"
    DRAWS: tuple = ()

    def select(self, Q, s, rng, episode: int = 0) -> int:
        """One choice by hand, outside a run: ``rl.EpsilonGreedy(0.3).select(Q, s, rng)``.

        A fresh workspace each call, so a strategy that learns starts from scratch every time."""
        Q = [list(map(float, row)) for row in Q]
        ws = self.workspace(SimpleNamespace(n_states=len(Q), n_actions=len(Q[0])))
        return select(ws, Q, s, rng, SimpleNamespace(episode=episode))


# -- the generic calls the learners make ---------------------------------------------------------
_FUNCTIONS: dict = {}


def _function(workspace, role):
    """The registered reference function ``role`` of the part whose workspace this is (cached)."""
    key = (type(workspace), role)
    fn = _FUNCTIONS.get(key, _FUNCTIONS)
    if fn is _FUNCTIONS:
        fn = entry(type(workspace).part).reference.get(role)
        _FUNCTIONS[key] = fn
    return fn


def select(explore, Q, s, rng, ctx) -> int:
    """The strategy's action in state ``s``."""
    return _function(explore, "select")(explore, Q, s, rng, ctx)


def observe(explore, s, a, r, s2, change, ctx) -> None:
    """Let the strategy learn from one real step (``change``: how much the step moved Q(s, a))."""
    fn = _function(explore, "observe")
    if fn is not None:
        fn(explore, s, a, r, s2, change, ctx)


# -- the strategies ------------------------------------------------------------------------------
def greedy_select(explore, Q, s, rng, ctx) -> int:
    return greedy_action(Q[s], rng)


def uniform_select(explore, Q, s, rng, ctx) -> int:
    return int(rng.random() * len(Q[s]))


def epsilon_greedy_select(explore, Q, s, rng, ctx) -> int:
    if rng.random() < explore.epsilon:
        return int(rng.random() * len(Q[s]))
    return greedy_action(Q[s], rng)


@register(select=greedy_select)
class Greedy(Strategy):
    """Always the best action by the current Q (random among ties): pure exploitation."""

    DRAWS = (0,)


@register(select=uniform_select)
class Uniform(Strategy):
    """Every action equally likely, whatever Q says: pure exploration."""

    DRAWS = (1,)


@register(select=epsilon_greedy_select)
class EpsilonGreedy(Strategy):
    """With probability ``epsilon`` a uniformly random action, otherwise the greedy one."""

    epsilon = Real(0.1, 0.0, 1.0, doc="probability of a uniformly random action")
    DRAWS = (1, 2)


def check_strategy(explore) -> Strategy:
    """Refuse anything that is not a Strategy instance, naming what was given."""
    if isinstance(explore, type) and issubclass(explore, Strategy):
        raise TypeError(f"explore must be a strategy instance such as {explore.__name__}(), got the class itself")
    if not isinstance(explore, Strategy):
        raise TypeError(f"explore must be an exploration strategy (e.g. rl.EpsilonGreedy(0.1)), got {explore!r}")
    return explore
