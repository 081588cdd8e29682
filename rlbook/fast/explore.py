"""Numba twin of ``rlbook/explore.py``: the strategies' ``select`` kernels, name for name, and the
generic ``select`` / ``observe`` the learners call.

The generic calls are resolved at compile time: a strategy's workspace is a named tuple of its own
class (``EpsilonGreedy.Workspace``), and the overloads below look that class up in the registry
(``rlbook/parts.py``) and inline the strategy's kernel. A learner kernel therefore compiles once per
strategy, with no run-time dispatch left in the step.
"""

from __future__ import annotations

from numba import njit
from numba.extending import overload

from .greedy import greedy_action
from .registry import kernel_of


@njit(cache=True, nogil=True, inline="always")
def greedy_select(explore, Q, s, rng, ctx):
    return greedy_action(Q[s], rng)


@njit(cache=True, nogil=True, inline="always")
def uniform_select(explore, Q, s, rng, ctx):
    return int(rng.random() * Q.shape[1])


@njit(cache=True, nogil=True, inline="always")
def epsilon_greedy_select(explore, Q, s, rng, ctx):
    if rng.random() < explore.epsilon:
        return int(rng.random() * Q.shape[1])
    return greedy_action(Q[s], rng)


# -- the generic calls ------------------------------------------------------------------------------
def select(explore, Q, s, rng, ctx):
    """Compiled code only: the strategy's action (see rlbook.explore.select)."""
    raise NotImplementedError("rlbook.fast.explore.select is called from compiled kernels only")


def observe(explore, s, a, r, s2, change, ctx):
    """Compiled code only: let the strategy learn from one real step (see rlbook.explore.observe)."""
    raise NotImplementedError("rlbook.fast.explore.observe is called from compiled kernels only")


@overload(select, inline="never")
def _select(explore, Q, s, rng, ctx):
    fn = kernel_of(explore, "select")

    def impl(explore, Q, s, rng, ctx):
        return fn(explore, Q, s, rng, ctx)

    return impl


@overload(observe, inline="never")
def _observe(explore, s, a, r, s2, change, ctx):
    fn = kernel_of(explore, "observe", required=False)
    if fn is None:

        def nothing(explore, s, a, r, s2, change, ctx):  # undirected strategies learn nothing
            return None

        return nothing

    def impl(explore, s, a, r, s2, change, ctx):
        fn(explore, s, a, r, s2, change, ctx)

    return impl
