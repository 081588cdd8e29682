"""Sutton & Barto's small MDPs in the problem library: the gambler's problem against its known
values, the maximisation-bias MDP against what Q-learning and Double Q-learning do on it."""

import numpy as np
import pytest

import rlbook as rl

pytestmark = pytest.mark.timeout(300)


def test_the_gamblers_values_are_the_books():
    # With p_h = 0.4 the bold policy is optimal: V(50) = p_h, V(25) = p_h^2, V(75) = p_h + (1 - p_h) p_h.
    world = rl.problems.load("sutton-gambler")
    dp = rl.value_iteration(world, gamma=1.0, residual=1e-13)
    np.testing.assert_allclose(dp.V[[25, 50, 75]], [0.16, 0.4, 0.64], atol=1e-10)
    # The values are the Bellman optimality fixed point: one backup in numpy on the dense tables.
    backup = np.max(np.einsum("sat,sat->sa", world.P, world.R + dp.V[None, None, :]), axis=1)
    backup[world.terminal] = 0.0
    np.testing.assert_allclose(backup, dp.V, atol=1e-10)
    with pytest.raises(ValueError, match="p_heads"):
        rl.problems.load("sutton-gambler", p_heads=1.5)


def test_q_learning_goes_left_more_often_than_double_q_on_the_max_bias_mdp():
    world = rl.problems.load("sutton-max-bias")
    left = {}
    for L in (rl.QLearning, rl.DoubleQLearning):
        res = rl.run(world, L(alpha=0.1, gamma=1.0, explore=rl.EpsilonGreedy(0.1)), episodes=20, runs=200, seed=0)
        left[L] = float((res.steps == 2).mean())  # left takes two steps, right one
    # 200 seeded runs, early episodes: Q-learning 21 %, Double Q-learning 12 %; the optimum is 1 %.
    assert left[rl.QLearning] > 0.17 and left[rl.DoubleQLearning] < 0.14, left
