"""One-step learners: updates match hand-derived values, and the cliff walk shows the
on-policy/off-policy difference the course teaches (thesis ch. 5). Backend equality for every
registered learner and strategy is in ``test_conformance.py``."""

import numpy as np
import pytest
from helpers import chain

import rlbook as rl

RECORDS = ("steps", "reward", "updates", "truncated", "Q")

STRATEGIES = [rl.Greedy(), rl.Uniform(), rl.EpsilonGreedy(0.1), rl.EpsilonGreedy(0.6)]
AGENTS = [rl.Sarsa, rl.QLearning, rl.ExpectedSarsa]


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


# -- Expected SARSA -------------------------------------------------------------------------------------
def test_expected_sarsa_target_by_hand():
    # Q(s2) = [1, 3, 3, 0] under epsilon-greedy(0.2): probabilities 0.05, 0.45, 0.45, 0.05, so the
    # expected next value is 0.05 * 1 + 0.9 * 3 + 0.05 * 0 = 2.75; r = 1, gamma = 0.5: 2.375.
    from types import SimpleNamespace

    from rlbook.agents.onestep import expected_sarsa_target

    shape = SimpleNamespace(n_states=2, n_actions=4)
    agent = rl.ExpectedSarsa(gamma=0.5, explore=rl.EpsilonGreedy(0.2))
    learner, explore = agent.workspace(shape), agent.explore.workspace(shape)
    Q = [[0.0] * 4, [1.0, 3.0, 3.0, 0.0]]
    target = expected_sarsa_target(learner, explore, Q, 1.0, 1, -1, SimpleNamespace(episode=0))
    assert target == pytest.approx(2.375, abs=1e-15)


@pytest.mark.parametrize("world_name", ["sutton-cliff", "thesis-cliff", "maze-15x15"])
@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_expected_sarsa_under_a_greedy_strategy_is_q_learning(world_name, backend):
    """To the last bit, ties included (three tied actions at 1/3 each must not change the sum)."""
    world = rl.problems.load(world_name, max_steps=400)
    episodes = 40 if backend == "numba" else 8
    for q0 in (0.0, 1.0):
        kw = dict(alpha=0.5, gamma=0.95, explore=rl.Greedy(), q0=q0)
        options = dict(episodes=episodes, runs=2, seed=1, backend=backend, progress=False)
        assert_same(rl.run(world, rl.ExpectedSarsa(**kw), **options), rl.run(world, rl.QLearning(**kw), **options))


def test_expected_sarsa_differs_from_both_under_exploration():
    world = rl.problems.load("sutton-cliff")
    kw = dict(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
    res = {L: rl.run(world, L(**kw), episodes=100, runs=2, seed=3, progress=False).Q for L in AGENTS}
    assert not np.array_equal(res[rl.ExpectedSarsa], res[rl.Sarsa])
    assert not np.array_equal(res[rl.ExpectedSarsa], res[rl.QLearning])


# -- Double Q-learning ------------------------------------------------------------------------------------
def maximisation_bias(n_b=8):
    """Sutton & Barto's Example 6.7 with one action count everywhere: in A, action 0 goes left to B
    and the others end the episode with 0; every action in B ends it with -1.1 or +0.9 (mean
    -0.1), so going left is worse, though the max over B's noisy estimates says otherwise."""
    P, R = np.zeros((4, n_b, 4)), np.zeros((4, n_b, 4))
    P[0, 0, 1] = 1.0
    P[0, 1:, 2] = 1.0
    P[1, :, 2], R[1, :, 2] = 0.5, -1.1
    P[1, :, 3], R[1, :, 3] = 0.5, 0.9
    P[2, :, 2] = P[3, :, 3] = 1.0
    return rl.MDP(P, R, terminal=np.array([False, False, True, True]), name="maximisation-bias")


def test_double_q_learning_escapes_the_maximisation_bias():
    # 200 seeded runs x 100 episodes (fixed seeds: the numbers are the same every time):
    # Q-learning goes left in 56 % of the early episodes, Double Q-learning in 15 %
    # (the optimum with epsilon 0.1 is 0.1 / 8 = 1.25 %).
    world = maximisation_bias()
    left = {}
    for L in (rl.QLearning, rl.DoubleQLearning):
        res = rl.run(world, L(alpha=0.1, gamma=1.0, explore=rl.EpsilonGreedy(0.1)), episodes=100, runs=200, seed=0)
        left[L] = float((res.steps == 2).mean())
    assert left[rl.QLearning] > 0.45 and left[rl.DoubleQLearning] < 0.2, left


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_double_q_keeps_both_tables_and_acts_on_their_mean(backend):
    world = rl.problems.load("sutton-cliff", max_steps=300)
    res = rl.run(world, rl.DoubleQLearning(alpha=0.5, q0=1.0), episodes=5, runs=3, seed=4, backend=backend)
    Q_a, Q_b = res.final_state["Q_a"], res.final_state["Q_b"]
    assert Q_a.shape == Q_b.shape == res.Q.shape
    np.testing.assert_array_equal(res.Q, 0.5 * (Q_a + Q_b))
    assert not np.array_equal(Q_a, Q_b)  # the coin updated them apart
    # A pair whose mean moved moved in at least one of the tables.
    moved = res.Q != np.where(world.to_mdp().terminal[None, :, None], 0.0, 1.0)
    assert np.all(moved <= ((Q_a != 1.0) | (Q_b != 1.0)))
