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
* ``Boltzmann``: one draw, scaled by the sum of the weights, against their running sum.
* ``MaxBoltzmann``: one draw ``u``; if ``u < epsilon`` one more draw for a Boltzmann choice,
  otherwise ``greedy_action``.
* ``FrequencyBased``, ``RecencyBased``, ``ErrorBased``: ``greedy_action`` on Q_exp (while
  exploring) or on Q; ``observe`` draws nothing.

``observe`` is called after the learner's update of the real step, and before the next ``select``
(for SARSA, whose next action is chosen before the update, ``observe`` comes after that choice: the
choice of ``a2`` in ``s2`` cannot see the step into ``s2``). It receives ``change``, how much the
step moved Q(s, a). Schedules (``decay``) read ``ctx.episode``, the run's global episode index.

Every built-in strategy also registers a ``policy`` function: its action probabilities in a state,
written into an array, drawing nothing (what Expected SARSA's target needs).

Adding a strategy: a ``Strategy`` subclass with its parameters declared, a ``select`` function
below, its twin in ``rlbook/fast/explore.py``, and the ``@register(select=...)`` line. The
conformance suite (``tests/test_conformance.py``) then tests it with every learner.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

from .greedy import greedy_action
from .parts import Int, Part, Real, entry, register


class Strategy(Part):
    """Base class of the exploration strategies. ``DRAWS``: the possible numbers of random draws
    of one ``select`` on a Q row without ties; ``rl.testing.check_part`` checks that every select
    draws one of them and that each of them occurs."""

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


def policy(explore, Q, s, ctx, out) -> None:
    """The strategy's action probabilities in state ``s``, written into ``out`` (one per action):
    what ``select`` would choose with, as the strategy stands now, drawing nothing. Expected
    SARSA's target and the DP view of a behaviour policy read them."""
    fn = _function(explore, "policy")
    if fn is None:
        raise TypeError(f"{type(explore).part.__name__} registers no policy (its action probabilities)")
    fn(explore, Q, s, ctx, out)


# -- schedules -------------------------------------------------------------------------------------
def annealed(value, decay, floor, episode) -> float:
    """A parameter annealed over the run's global episode index: ``max(floor, value * decay**episode)``
    (``decay = 1``: constant). ``math.pow`` in both backends, so the numbers agree to the bit."""
    if decay == 1.0:
        return value
    return max(floor, value * math.pow(decay, episode))


# -- undirected strategies ---------------------------------------------------------------------------
def greedy_select(explore, Q, s, rng, ctx) -> int:
    return greedy_action(Q[s], rng)


def uniform_select(explore, Q, s, rng, ctx) -> int:
    return int(rng.random() * len(Q[s]))


def epsilon_greedy_select(explore, Q, s, rng, ctx) -> int:
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return int(rng.random() * len(Q[s]))
    return greedy_action(Q[s], rng)


def boltzmann_action(Q_s, T, weights, rng) -> int:
    """Sample a from P(a) = exp(Q(a)/T) / sum_b exp(Q(b)/T) with one draw (thesis sec. 4.3).

    Safe for any Q and T > 0: the exponents are (Q(a) - max Q) / T <= 0, so nothing overflows, the
    best action weighs exactly 1 and the sum is at least 1. When T is tiny the other weights
    underflow to 0 and the choice becomes greedy among the tied best: the thesis's failure mode
    shows up as behaviour (no exploration), not as an error. ``weights`` is scratch space.
    """
    best = max(Q_s)
    total = 0.0
    for a in range(len(Q_s)):
        weights[a] = math.exp((Q_s[a] - best) / T)
        total += weights[a]
    u = rng.random() * total
    acc = 0.0
    for a in range(len(Q_s)):
        acc += weights[a]
        if u < acc:
            return a
    for a in range(len(Q_s) - 1, -1, -1):  # u rounded up to the total: the last action that can be chosen
        if weights[a] > 0.0:
            return a
    return 0


def boltzmann_select(explore, Q, s, rng, ctx) -> int:
    T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
    return boltzmann_action(Q[s], T, explore.weights, rng)


def max_boltzmann_select(explore, Q, s, rng, ctx) -> int:
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return boltzmann_action(Q[s], explore.T, explore.weights, rng)
    return greedy_action(Q[s], rng)


# -- their action probabilities (the ``policy`` role) -------------------------------------------------
def greedy_probabilities(Q_s, mass, out) -> None:
    """Add ``mass`` to the best actions of one row, shared equally among exact ties, as
    ``greedy_action`` breaks them."""
    best = max(Q_s)
    n_best = 0
    for a in range(len(Q_s)):
        if Q_s[a] == best:
            n_best += 1
    for a in range(len(Q_s)):
        if Q_s[a] == best:
            out[a] += mass / n_best


def boltzmann_probabilities(Q_s, T, mass, out) -> None:
    """Add ``mass`` times the Boltzmann probabilities of one row, the weights of ``boltzmann_action``."""
    best = max(Q_s)
    total = 0.0
    for a in range(len(Q_s)):
        total += math.exp((Q_s[a] - best) / T)
    for a in range(len(Q_s)):
        out[a] += mass * (math.exp((Q_s[a] - best) / T) / total)


def _fill(out, value) -> None:
    for a in range(len(out)):
        out[a] = value


def greedy_policy(explore, Q, s, ctx, out) -> None:
    _fill(out, 0.0)
    greedy_probabilities(Q[s], 1.0, out)


def uniform_policy(explore, Q, s, ctx, out) -> None:
    _fill(out, 1.0 / len(out))


def epsilon_greedy_policy(explore, Q, s, ctx, out) -> None:
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    _fill(out, epsilon / len(out))
    greedy_probabilities(Q[s], 1.0 - epsilon, out)


def boltzmann_policy(explore, Q, s, ctx, out) -> None:
    T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
    _fill(out, 0.0)
    boltzmann_probabilities(Q[s], T, 1.0, out)


def max_boltzmann_policy(explore, Q, s, ctx, out) -> None:
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    _fill(out, 0.0)
    boltzmann_probabilities(Q[s], explore.T, epsilon, out)
    greedy_probabilities(Q[s], 1.0 - epsilon, out)


# -- directed strategies (thesis sec. 4.5, after Thrun 1992 and Wiering 1999) -----------------------
# Each keeps an exploration value table, learnt like Q-learning with the value overwritten:
#     Q_exp(s, a) <- R_exp(s, a) + gamma_exp * max_b Q_exp(s', b)
# Q_exp starts at 0 and R_exp is negative for frequency and recency, so an untried pair looks
# best. For the first ``explore_episodes`` episodes the agent acts greedily on Q_exp; after that
# greedily on Q (the thesis never states its switch; EQUATIONS.md sec. 3 gives this reading).
def directed_select(explore, Q, s, rng, ctx) -> int:
    if ctx.episode < explore.explore_episodes:
        return greedy_action(explore.Q_exp[s], rng)
    return greedy_action(Q[s], rng)


def directed_policy(explore, Q, s, ctx, out) -> None:
    _fill(out, 0.0)
    greedy_probabilities(explore.Q_exp[s] if ctx.episode < explore.explore_episodes else Q[s], 1.0, out)


def _learn_exploration_value(explore, s, a, r_exp, s2) -> None:
    explore.Q_exp[s, a] = r_exp + explore.gamma_exp * max(explore.Q_exp[s2])


def frequency_observe(explore, s, a, r, s2, change, ctx) -> None:
    explore.count[s, a] += 1.0
    _learn_exploration_value(explore, s, a, -explore.count[s, a] / explore.c, s2)


def recency_observe(explore, s, a, r, s2, change, ctx) -> None:
    explore.clock[0] += 1
    _learn_exploration_value(explore, s, a, -explore.clock[0] / explore.c, s2)


def error_observe(explore, s, a, r, s2, change, ctx) -> None:
    _learn_exploration_value(explore, s, a, change / explore.c, s2)


# -- the parts ------------------------------------------------------------------------------------
def _decay():
    return Real(1.0, 0.0, 1.0, low_open=True, doc="annealing: the value of episode k is value * decay**k (1: constant)")


@register(select=greedy_select, policy=greedy_policy)
class Greedy(Strategy):
    """Always the best action by the current Q (random among ties): pure exploitation."""

    DRAWS = (0,)


@register(select=uniform_select, policy=uniform_policy)
class Uniform(Strategy):
    """Every action equally likely, whatever Q says: pure exploration."""

    DRAWS = (1,)


@register(select=epsilon_greedy_select, policy=epsilon_greedy_policy)
class EpsilonGreedy(Strategy):
    """With probability ``epsilon`` a uniformly random action, otherwise the greedy one.
    ``decay`` < 1 anneals epsilon over the run's episodes, down to ``floor``."""

    epsilon = Real(0.1, 0.0, 1.0, doc="probability of a uniformly random action")
    decay = _decay()
    floor = Real(0.0, 0.0, 1.0, doc="the least epsilon annealing goes down to")
    DRAWS = (1, 2)


@register(select=boltzmann_select, policy=boltzmann_policy)
class Boltzmann(Strategy):
    """Boltzmann-Gibbs (softmax) selection, P(a|s) proportional to exp(Q(s, a) / T): a high
    temperature ``T`` explores evenly, a low one is nearly greedy. ``decay`` anneals T to ``floor``."""

    T = Real(1.0, 0.0, None, low_open=True, doc="temperature (> 0)")
    decay = _decay()
    floor = Real(1e-3, 0.0, None, low_open=True, doc="the least temperature annealing goes down to")
    ARRAYS = ("weights",)
    DRAWS = (1,)

    def arrays(self, mdp):
        return {"weights": np.zeros(mdp.n_actions)}


@register(select=max_boltzmann_select, policy=max_boltzmann_policy)
class MaxBoltzmann(Strategy):
    """With probability ``epsilon`` a Boltzmann(T) choice, otherwise the greedy one (the thesis's
    Max-Boltzmann, sec. 4.4). ``decay`` anneals epsilon to ``floor``."""

    epsilon = Real(0.5, 0.0, 1.0, doc="probability of a Boltzmann choice instead of the greedy one")
    T = Real(15.0, 0.0, None, low_open=True, doc="temperature of the Boltzmann choice (> 0)")
    decay = _decay()
    floor = Real(0.0, 0.0, 1.0, doc="the least epsilon annealing goes down to")
    ARRAYS = ("weights",)
    DRAWS = (1, 2)

    def arrays(self, mdp):
        return {"weights": np.zeros(mdp.n_actions)}


class _Directed(Strategy):
    """What the directed strategies share: the exploration value table and the switch."""

    c = Real(1.0, 0.0, None, low_open=True, doc="scaling constant of the exploration reward (> 0)")
    gamma_exp = Real(0.9, 0.0, 1.0, doc="discount of the exploration values: how far ahead exploration looks")
    explore_episodes = Int(400, 0, doc="episodes of exploring by Q_exp before acting greedily on Q")
    DRAWS = (0, 1)


@register(select=directed_select, observe=frequency_observe, policy=directed_policy)
class FrequencyBased(_Directed):
    """Directed exploration by counts: R_exp(s, a) = -n(s, a) / c, so the least tried pairs (and the
    paths towards them, through gamma_exp) look best (thesis eq. 4.1)."""

    ARRAYS = ("Q_exp", "count")
    FINAL_STATE = ("Q_exp", "count")

    def arrays(self, mdp):
        return {"Q_exp": np.zeros((mdp.n_states, mdp.n_actions)), "count": np.zeros((mdp.n_states, mdp.n_actions))}


@register(select=directed_select, observe=recency_observe, policy=directed_policy)
class RecencyBased(_Directed):
    """Directed exploration by recency: R_exp(s, a) = -t / c with t the run's step counter, so the
    least recently tried pair looks best."""

    ARRAYS = ("Q_exp", "clock")
    FINAL_STATE = ("Q_exp",)

    def arrays(self, mdp):
        return {"Q_exp": np.zeros((mdp.n_states, mdp.n_actions)), "clock": np.zeros(1, dtype=np.int64)}


@register(select=directed_select, observe=error_observe, policy=directed_policy)
class ErrorBased(_Directed):
    """Directed exploration by learning progress: R_exp(s, a) = (Q_new(s, a) - Q_old(s, a)) / c, the
    change the real step made to its own Q value (whatever the learner), so pairs whose values
    still rise look best."""

    ARRAYS = ("Q_exp",)
    FINAL_STATE = ("Q_exp",)

    def arrays(self, mdp):
        return {"Q_exp": np.zeros((mdp.n_states, mdp.n_actions))}


def check_strategy(explore) -> Strategy:
    """Refuse anything that is not a Strategy instance, naming what was given."""
    if isinstance(explore, type) and issubclass(explore, Strategy):
        raise TypeError(f"explore must be a strategy instance such as {explore.__name__}(), got the class itself")
    if not isinstance(explore, Strategy):
        raise TypeError(f"explore must be an exploration strategy (e.g. rl.EpsilonGreedy(0.1)), got {explore!r}")
    return explore
