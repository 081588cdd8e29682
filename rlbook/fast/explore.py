"""Numba twin of ``rlbook/explore.py``: the strategies' ``select`` kernels, name for name, and the
generic ``select`` / ``observe`` the learners call.

The generic calls are resolved at compile time. The built-in strategies reach the kernels as one
shared named tuple, ``Builtin`` (below), so a learner's loop compiles once for all eight of them
and a switch on the strategy's kind picks the code at run time. Any other strategy's workspace is a
named tuple of its own class, and the overloads look that class up in the registry
(``rlbook/parts.py``) and inline its kernels: that learner's loop compiles once more, for it.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from .greedy import greedy_action, max_value
from .registry import kernel_of


@njit(cache=True, nogil=True, inline="always")
def annealed(value, decay, floor, episode):
    if decay == 1.0:
        return value
    return max(floor, value * math.pow(decay, float(episode)))  # a float exponent, as math.pow in Python


@njit(cache=True, nogil=True, inline="always")
def greedy_select(explore, Q, s, rng, ctx):
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def uniform_select(explore, Q, s, rng, ctx):
    return int(rng.random() * Q.shape[1])


@njit(cache=True, nogil=True, inline="always")
def epsilon_greedy_select(explore, Q, s, rng, ctx):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return int(rng.random() * Q.shape[1])
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def boltzmann_action(Q_s, T, weights, rng):
    best = max_value(Q_s)
    total = 0.0
    for a in range(Q_s.shape[0]):
        weights[a] = math.exp((Q_s[a] - best) / T)
        total += weights[a]
    u = rng.random() * total
    acc = 0.0
    for a in range(Q_s.shape[0]):
        acc += weights[a]
        if u < acc:
            return a
    for a in range(Q_s.shape[0] - 1, -1, -1):
        if weights[a] > 0.0:
            return a
    return 0


@njit(cache=True, nogil=True, inline="always")
def boltzmann_select(explore, Q, s, rng, ctx):
    T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
    return boltzmann_action(Q[s], T, explore.weights, rng)


@njit(cache=True, nogil=True, inline="always")
def max_boltzmann_select(explore, Q, s, rng, ctx):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    if rng.random() < epsilon:
        return boltzmann_action(Q[s], explore.T, explore.weights, rng)
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def directed_select(explore, Q, s, rng, ctx):
    if ctx.episode < explore.explore_episodes:
        return greedy_action(explore.Q_exp[s], rng)
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def _learn_exploration_value(explore, s, a, r_exp, s2):
    explore.Q_exp[s, a] = r_exp + explore.gamma_exp * max_value(explore.Q_exp[s2])


@njit(cache=True, nogil=True, inline="always")
def frequency_observe(explore, s, a, r, s2, change, ctx):
    explore.count[s, a] += 1.0
    _learn_exploration_value(explore, s, a, -explore.count[s, a] / explore.c, s2)


@njit(cache=True, nogil=True, inline="always")
def recency_observe(explore, s, a, r, s2, change, ctx):
    explore.clock[0] += 1
    _learn_exploration_value(explore, s, a, -explore.clock[0] / explore.c, s2)


@njit(cache=True, nogil=True, inline="always")
def error_observe(explore, s, a, r, s2, change, ctx):
    _learn_exploration_value(explore, s, a, change / explore.c, s2)


# -- their action probabilities (the ``policy`` role) -------------------------------------------------
@njit(cache=True, nogil=True, inline="always")
def greedy_probabilities(Q_s, mass, out):
    best = max_value(Q_s)
    n_best = 0
    for a in range(Q_s.shape[0]):
        if Q_s[a] == best:
            n_best += 1
    for a in range(Q_s.shape[0]):
        if Q_s[a] == best:
            out[a] += mass / n_best


@njit(cache=True, nogil=True, inline="always")
def boltzmann_probabilities(Q_s, T, mass, out):
    best = max_value(Q_s)
    total = 0.0
    for a in range(Q_s.shape[0]):
        total += math.exp((Q_s[a] - best) / T)
    for a in range(Q_s.shape[0]):
        out[a] += mass * (math.exp((Q_s[a] - best) / T) / total)


@njit(cache=True, nogil=True, inline="always")
def _fill(out, value):
    for a in range(out.shape[0]):
        out[a] = value


@njit(cache=True, nogil=True, inline="always")
def greedy_policy(explore, Q, s, ctx, out):
    _fill(out, 0.0)
    greedy_probabilities(Q[s], 1.0, out)


@njit(cache=True, nogil=True, inline="always")
def uniform_policy(explore, Q, s, ctx, out):
    _fill(out, 1.0 / out.shape[0])


@njit(cache=True, nogil=True, inline="always")
def epsilon_greedy_policy(explore, Q, s, ctx, out):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    _fill(out, epsilon / out.shape[0])
    greedy_probabilities(Q[s], 1.0 - epsilon, out)


@njit(cache=True, nogil=True, inline="always")
def boltzmann_policy(explore, Q, s, ctx, out):
    T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
    _fill(out, 0.0)
    boltzmann_probabilities(Q[s], T, 1.0, out)


@njit(cache=True, nogil=True, inline="always")
def max_boltzmann_policy(explore, Q, s, ctx, out):
    epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
    _fill(out, 0.0)
    boltzmann_probabilities(Q[s], explore.T, epsilon, out)
    greedy_probabilities(Q[s], 1.0 - epsilon, out)


@njit(cache=True, nogil=True, inline="always")
def directed_policy(explore, Q, s, ctx, out):
    _fill(out, 0.0)
    if ctx.episode < explore.explore_episodes:
        greedy_probabilities(explore.Q_exp[s], 1.0, out)
    else:
        greedy_probabilities(Q[s], 1.0, out)


# -- the generic calls ------------------------------------------------------------------------------
def select(explore, Q, s, rng, ctx):
    """Compiled code only: the strategy's action (see rlbook.explore.select)."""
    raise NotImplementedError("rlbook.fast.explore.select is called from compiled kernels only")


def observe(explore, s, a, r, s2, change, ctx):
    """Compiled code only: let the strategy learn from one real step (see rlbook.explore.observe)."""
    raise NotImplementedError("rlbook.fast.explore.observe is called from compiled kernels only")


def policy(explore, Q, s, ctx, out):
    """Compiled code only: the strategy's action probabilities (see rlbook.explore.policy)."""
    raise NotImplementedError("rlbook.fast.explore.policy is called from compiled kernels only")


def _is_builtin(workspace_type) -> bool:
    return isinstance(workspace_type, types.BaseNamedTuple) and workspace_type.instance_class is Builtin


@overload(select, inline="never", jit_options={"forceinline": True})
def _select(explore, Q, s, rng, ctx):
    fn = builtin_select if _is_builtin(explore) else kernel_of(explore, "select")

    def impl(explore, Q, s, rng, ctx):
        return fn(explore, Q, s, rng, ctx)

    return impl


@overload(observe, inline="never", jit_options={"forceinline": True})
def _observe(explore, s, a, r, s2, change, ctx):
    fn = builtin_observe if _is_builtin(explore) else kernel_of(explore, "observe", required=False)
    if fn is None:

        def nothing(explore, s, a, r, s2, change, ctx):  # undirected strategies learn nothing
            return None

        return nothing

    def impl(explore, s, a, r, s2, change, ctx):
        fn(explore, s, a, r, s2, change, ctx)

    return impl


@overload(policy, inline="never", jit_options={"forceinline": True})
def _policy(explore, Q, s, ctx, out):
    fn = builtin_policy if _is_builtin(explore) else kernel_of(explore, "policy")

    def impl(explore, Q, s, ctx, out):
        fn(explore, Q, s, ctx, out)

    return impl


# -- the built-in strategies compiled as one ---------------------------------------------------------
# Each strategy's own workspace class would make every learner's run loop compile once per strategy
# (8 strategies x 8 learners: about 570 CPU seconds cold). The built-in strategies are instead handed
# to the kernels in one shared named tuple, ``Builtin``, whose ``kind`` picks the strategy's code
# with a switch: every learner's loop compiles once, for all of them. The kind is constant for a
# run, so the branch is predicted and the switch costs next to nothing per step (BENCHMARKS.md).
# A strategy registered outside this table (a student's, a contributor's, a subclass) keeps its own
# workspace type and its own compiled loop.
class Builtin(NamedTuple):
    kind: int
    epsilon: float
    T: float
    decay: float
    floor: float
    c: float
    gamma_exp: float
    explore_episodes: int
    weights: object  # float64[n_actions]: Boltzmann's scratch row
    Q_exp: object  # float64[n_states, n_actions]: the directed strategies' exploration values
    count: object  # float64[n_states, n_actions]: frequency-based counts
    clock: object  # int64[1]: recency-based step counter


GREEDY, UNIFORM, EPSILON_GREEDY, BOLTZMANN, MAX_BOLTZMANN, FREQUENCY, RECENCY, ERROR = range(8)
# Neutral values for the fields a strategy does not have (its code never reads them).
_UNUSED = {"epsilon": 0.0, "T": 1.0, "decay": 1.0, "floor": 0.0, "c": 1.0, "gamma_exp": 0.0, "explore_episodes": 0}


@functools.cache
def _kinds() -> dict:
    from .. import explore as ref

    return {
        ref.Greedy: GREEDY,
        ref.Uniform: UNIFORM,
        ref.EpsilonGreedy: EPSILON_GREEDY,
        ref.Boltzmann: BOLTZMANN,
        ref.MaxBoltzmann: MAX_BOLTZMANN,
        ref.FrequencyBased: FREQUENCY,
        ref.RecencyBased: RECENCY,
        ref.ErrorBased: ERROR,
    }


def for_kernel(workspace):
    """The workspace a kernel receives for a strategy's ``workspace``: a built-in strategy's as a
    ``Builtin`` (its own values, neutral ones for the fields it lacks, empty arrays for the arrays
    it lacks), any other strategy's unchanged."""
    kind = _kinds().get(getattr(type(workspace), "part", None))
    if kind is None:
        return workspace
    own = workspace._asdict()
    scalars = {name: type(default)(own.get(name, default)) for name, default in _UNUSED.items()}
    return Builtin(
        kind=kind,
        **scalars,
        weights=own.get("weights", np.zeros(0)),
        Q_exp=own.get("Q_exp", np.zeros((0, 0))),
        count=own.get("count", np.zeros((0, 0))),
        clock=own.get("clock", np.zeros(0, dtype=np.int64)),
    )


# The shared switch is a function of its own, called from the learner's step. LLVM inlines it there
# only while it stays small, so the common strategies' code is written into it and the costly ones
# (a Boltzmann draw, a greedy pick on the exploration values, their learning) are calls that pass
# only what they use. Passing the whole ``Builtin`` tuple at every step (about 40 words) ran the cliff
# walk at 0.2x the C program; numba's IR inliner, which would avoid that, crashed on these kernels.
@njit(cache=True, nogil=True)
def _boltzmann_call(Q_s, T, weights, rng):
    return boltzmann_action(Q_s, T, weights, rng)


@njit(cache=True, nogil=True)
def _greedy_call(Q_s, rng):
    return greedy_action(Q_s, rng)


@njit(cache=True, nogil=True)
def _learn_exploration_value_call(Q_exp, gamma_exp, s, a, r_exp, s2):
    Q_exp[s, a] = r_exp + gamma_exp * max_value(Q_exp[s2])


@njit(cache=True, nogil=True, forceinline=True)
def builtin_select(explore, Q, s, rng, ctx):
    """The built-in strategies' ``select`` kernels above, one branch per kind, draw for draw."""
    kind = explore.kind
    if kind == UNIFORM:
        return int(rng.random() * Q.shape[1])
    if kind == EPSILON_GREEDY or kind == MAX_BOLTZMANN:
        epsilon = annealed(explore.epsilon, explore.decay, explore.floor, ctx.episode)
        if rng.random() < epsilon:
            if kind == EPSILON_GREEDY:
                return int(rng.random() * Q.shape[1])
            return _boltzmann_call(Q[s], explore.T, explore.weights, rng)  # Max-Boltzmann: T not annealed
    elif kind == BOLTZMANN:
        T = annealed(explore.T, explore.decay, explore.floor, ctx.episode)
        return _boltzmann_call(Q[s], T, explore.weights, rng)
    elif kind >= FREQUENCY and ctx.episode < explore.explore_episodes:
        return _greedy_call(explore.Q_exp[s], rng)
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, forceinline=True)
def builtin_observe(explore, s, a, r, s2, change, ctx):
    """The directed strategies' ``observe`` kernels above; the undirected ones learn nothing."""
    kind = explore.kind
    if kind < FREQUENCY:
        return
    if kind == FREQUENCY:
        explore.count[s, a] += 1.0
        r_exp = -explore.count[s, a] / explore.c
    elif kind == RECENCY:
        explore.clock[0] += 1
        r_exp = -explore.clock[0] / explore.c
    else:
        r_exp = change / explore.c
    _learn_exploration_value_call(explore.Q_exp, explore.gamma_exp, s, a, r_exp, s2)


@njit(cache=True, nogil=True)
def builtin_policy(explore, Q, s, ctx, out):
    """The built-in strategies' ``policy`` kernels above, one branch per kind."""
    kind = explore.kind
    if kind == GREEDY:
        greedy_policy(explore, Q, s, ctx, out)
    elif kind == UNIFORM:
        uniform_policy(explore, Q, s, ctx, out)
    elif kind == EPSILON_GREEDY:
        epsilon_greedy_policy(explore, Q, s, ctx, out)
    elif kind == BOLTZMANN:
        boltzmann_policy(explore, Q, s, ctx, out)
    elif kind == MAX_BOLTZMANN:
        max_boltzmann_policy(explore, Q, s, ctx, out)
    else:
        directed_policy(explore, Q, s, ctx, out)
