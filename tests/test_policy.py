"""The strategies' ``policy`` role: the action probabilities ``select`` chooses with, drawing
nothing. Both backends give the same numbers to the bit; they match hand-derived values, and the
frequencies of many seeded selects (a chi-square test over fixed seeds)."""

from types import SimpleNamespace

import numpy as np
import pytest
import toy_parts
from scipy import stats

import rlbook as rl
from rlbook import explore as ref
from rlbook.agents.loop import Context

STRATEGIES = [
    rl.Greedy(),
    rl.Uniform(),
    rl.EpsilonGreedy(0.3),
    rl.EpsilonGreedy(0.5, decay=0.9, floor=0.1),
    rl.Boltzmann(2.0),
    rl.Boltzmann(5.0, decay=0.95, floor=0.5),
    rl.MaxBoltzmann(0.4, 3.0),
    rl.FrequencyBased(explore_episodes=3),
    rl.RecencyBased(explore_episodes=3),
    rl.ErrorBased(explore_episodes=3),
]
Q = np.array([[1.0, 3.0, 3.0, 0.0], [-2.0, 0.5, -1.0, 0.25], [0.0, 0.0, 0.0, 0.0]])


def Ctx(episode):
    """The run's context as the kernels get it (a type of the package's own: a test-defined type
    would end up in the on-disk cache's index, which other processes could not load)."""
    return Context(
        episode,
        np.zeros(0),
        np.zeros((0, 0)),
        np.zeros(0, dtype=np.int64),
        np.zeros(0, dtype=np.bool_),
        np.zeros(4, dtype=np.int64),
    )


def workspace(strategy, seed=0):
    ws = strategy.workspace(SimpleNamespace(n_states=Q.shape[0], n_actions=Q.shape[1]))
    if hasattr(ws, "Q_exp"):  # some exploration values, with a tie in row 0
        ws.Q_exp[:] = np.random.default_rng(seed).integers(-2, 1, ws.Q_exp.shape)
    return ws


def reference_policy(ws, s, episode):
    out = np.zeros(Q.shape[1])
    ref.policy(ws, [list(row) for row in Q], s, Ctx(episode), out)
    return out


@pytest.fixture(scope="module")
def fast_policy():
    from numba import njit

    from rlbook.fast import explore as fast

    @njit
    def run(explore, Q, s, ctx, out):
        fast.policy(explore, Q, s, ctx, out)

    def call(ws, s, episode):
        out = np.zeros(Q.shape[1])
        run(fast.for_kernel(ws), Q, s, Ctx(episode), out)
        return out

    return call


@pytest.mark.parametrize("strategy", STRATEGIES, ids=repr)
def test_both_backends_give_the_same_probabilities(strategy, fast_policy):
    ws = workspace(strategy)
    for s in range(Q.shape[0]):
        for episode in (0, 2, 5):
            p = reference_policy(ws, s, episode)
            np.testing.assert_array_equal(p, fast_policy(ws, s, episode))
            assert abs(p.sum() - 1.0) < 1e-12 and (p >= 0).all()


def test_probabilities_by_hand():
    # Row 0 is [1, 3, 3, 0]: actions 1 and 2 tie for best.
    assert reference_policy(workspace(rl.Greedy()), 0, 0).tolist() == [0.0, 0.5, 0.5, 0.0]
    np.testing.assert_allclose(reference_policy(workspace(rl.EpsilonGreedy(0.2)), 0, 0), [0.05, 0.45, 0.45, 0.05])
    w = np.exp(np.array([1.0, 3.0, 3.0, 0.0]) / 2.0)
    np.testing.assert_allclose(reference_policy(workspace(rl.Boltzmann(2.0)), 0, 0), w / w.sum(), rtol=1e-14)
    mb = 0.4 * w / w.sum() + 0.6 * np.array([0.0, 0.5, 0.5, 0.0])
    np.testing.assert_allclose(reference_policy(workspace(rl.MaxBoltzmann(0.4, 2.0)), 0, 0), mb, rtol=1e-14)
    # epsilon annealed over the episodes: 0.5 * 0.9**5, floored at 0.1 -> 0.295245 at episode 5.
    eps = 0.5 * 0.9**5
    got = reference_policy(workspace(rl.EpsilonGreedy(0.5, decay=0.9, floor=0.1)), 1, 5)
    np.testing.assert_allclose(got, [eps / 4, eps / 4 + 1 - eps, eps / 4, eps / 4], rtol=1e-14)
    # A directed strategy acts on Q_exp while it explores, on Q after.
    ws = workspace(rl.FrequencyBased(explore_episodes=3))
    ws.Q_exp[1] = [0.0, -1.0, -1.0, 0.0]
    assert reference_policy(ws, 1, 2).tolist() == [0.5, 0.0, 0.0, 0.5]
    assert reference_policy(ws, 1, 3).tolist() == [0.0, 1.0, 0.0, 0.0]


@pytest.mark.parametrize("strategy", STRATEGIES, ids=repr)
def test_select_chooses_with_these_probabilities(strategy):
    ws = workspace(strategy)
    n = 4000
    for s in range(Q.shape[0]):
        p = reference_policy(ws, s, 2)
        rng = np.random.default_rng(100 + s)
        counts = np.bincount([ref.select(ws, Q, s, rng, Ctx(2)) for _ in range(n)], minlength=Q.shape[1])
        assert (counts[p == 0] == 0).all(), (s, counts, p)
        live = p > 0
        if live.sum() > 1:
            assert stats.chisquare(counts[live], n * p[live]).pvalue > 1e-3, (s, counts, p)


def test_a_strategy_without_a_policy_says_so():
    ws = toy_parts.LeastTried().workspace(SimpleNamespace(n_states=3, n_actions=4))
    with pytest.raises(TypeError, match="LeastTried registers no policy"):
        ref.policy(ws, Q, 0, Ctx(0), np.zeros(4))
