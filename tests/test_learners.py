"""One-step learners: updates match hand-derived values, and the cliff walk shows the
on-policy/off-policy difference the course teaches (thesis ch. 5). Backend equality for every
registered learner and strategy is in ``test_conformance.py``."""

import numpy as np
import pytest
from helpers import chain

import rlbook as rl

RECORDS = ("steps", "reward", "updates", "truncated", "Q")

STRATEGIES = [rl.Greedy(), rl.Uniform(), rl.EpsilonGreedy(0.1), rl.EpsilonGreedy(0.6)]
AGENTS = [rl.Sarsa, rl.QLearning]


def assert_same(a, b):
    for field in RECORDS:
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_terminal_update_is_weighted_by_alpha(backend):
    # One step to a terminal with reward 1: Q moves alpha of the way to 1, it does not jump to 1.
    res = rl.run(chain([1.0]), rl.QLearning(alpha=0.5, gamma=1.0), episodes=1, backend=backend)
    assert res.Q[0, 0, 0] == 0.5
    res = rl.run(chain([1.0]), rl.QLearning(alpha=0.5, gamma=1.0), episodes=3, backend=backend)
    assert res.Q[0, 0, 0] == 0.875  # 1 - 0.5**3


@pytest.mark.parametrize("make", AGENTS, ids=lambda c: c.__name__)
@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_chain_values_by_hand(make, backend):
    # Chain 0 -> 1 -> 2(terminal), rewards 0 then 1, alpha 0.5, gamma 0.9, one action.
    # Episode 1: Q0 = 0 + 0.5*(0 + 0.9*0 - 0) = 0, Q1 = 0.5*(1 - 0) = 0.5.
    # Episode 2: Q0 = 0.5*(0.9*0.5) = 0.225, Q1 = 0.5 + 0.5*(1 - 0.5) = 0.75.
    res = rl.run(chain([0.0, 1.0]), make(alpha=0.5, gamma=0.9), episodes=2, backend=backend)
    np.testing.assert_allclose(res.Q[0, :2, 0], [0.225, 0.75], rtol=0, atol=1e-15)
    assert res.updates.tolist() == [[2, 2]]
    assert res.steps.tolist() == [[2, 2]]
    assert res.reward.tolist() == [[1.0, 1.0]]


def test_terminal_q_stays_zero():
    world = rl.problems.load("sutton-cliff")
    res = rl.run(world, rl.QLearning(q0=5.0), episodes=30, runs=2, seed=3)
    assert np.all(res.Q[:, world.to_mdp().terminal] == 0)


def test_greedy_ties_are_broken_uniformly():
    # With all values equal, the greedy choice must be uniform over the actions (not argmax's 0).
    from rlbook.explore import greedy_action

    rng = np.random.default_rng(0)
    counts = np.bincount([greedy_action([0.0, 0.0, 0.0, 0.0], rng) for _ in range(8000)], minlength=4)
    assert np.all(np.abs(counts - 2000) < 5 * np.sqrt(8000 * 0.25 * 0.75)), counts
    # A tie between two of four actions only ever picks those two.
    picks = {greedy_action([1.0, 3.0, 3.0, 2.0], rng) for _ in range(200)}
    assert picks == {1, 2}


def test_epsilon_greedy_explores_at_rate_epsilon():
    explore = rl.EpsilonGreedy(0.3)
    rng = np.random.default_rng(1)
    Q = [[0.0, 1.0, 0.0, 0.0]]
    n = 20000
    off = sum(explore.select(Q, 0, rng, None) != 1 for _ in range(n))
    # Non-greedy picks happen with probability epsilon * 3/4.
    p = 0.3 * 0.75
    assert abs(off / n - p) < 5 * np.sqrt(p * (1 - p) / n)


def test_greedy_agent_does_not_loop_forever_on_zero_ties():
    # A first-index argmax walks north into the wall forever on the cliff; random ties reach the goal.
    world = rl.problems.load("sutton-cliff", max_steps=5000)
    res = rl.run(world, rl.QLearning(explore=rl.Greedy()), episodes=5, runs=5, seed=0)
    assert not res.truncated.any()


def test_cliff_sarsa_safe_qlearning_optimal():
    """S&B Example 6.6 / thesis fig 5.1: epsilon 0.1, alpha 0.5. Over 20 seeded runs SARSA earns
    more reward online than Q-learning, and its greedy path is longer (it keeps off the edge)."""
    world = rl.problems.load("sutton-cliff")
    agents = {
        "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
        "Q-learning": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    }
    cmp = rl.compare(world, agents, episodes=500, runs=20, seed=2024)
    late = slice(100, None)
    sarsa_reward = cmp["SARSA"].reward[:, late].mean(axis=1)
    q_reward = cmp["Q-learning"].reward[:, late].mean(axis=1)
    assert sarsa_reward.mean() > q_reward.mean() + 10  # typically about -25 against -50
    assert (sarsa_reward > q_reward).mean() >= 0.9
    q_paths = [len(rl.greedy_path(world, Q)) - 1 for Q in cmp["Q-learning"].Q]
    sarsa_paths = [len(rl.greedy_path(world, Q)) - 1 for Q in cmp["SARSA"].Q]
    assert np.median(q_paths) == 13  # along the edge: the shortest path
    assert np.median(sarsa_paths) > 13
    assert np.mean(sarsa_paths) > np.mean(q_paths)
