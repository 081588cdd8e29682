"""Prediction (rlbook/agents/prediction.py): batch TD vs batch MC (fig. 2.8), online TD(0) and MC."""

import numpy as np
import pytest

from rlbook import MDP
from rlbook.agents.prediction import mc_batch, monte_carlo, td0, td0_batch
from rlbook.dp import policy_evaluation
from rlbook.worlds.examples import batch_example


# ---------------------------------------------------------------------------------------------
# Fig. 2.8, exactly
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.99, 1.0])
def test_fig_2_8_batch_mc_and_batch_td(gamma):
    ex = batch_example()
    assert ex.state_names == ["s1", "s2", "s3", "s4", "s5"]
    td = td0_batch(ex.episodes, ex.n_states, gamma=gamma, residual=1e-12)
    mc = mc_batch(ex.episodes, ex.n_states, gamma=gamma, residual=1e-12)
    every = mc_batch(ex.episodes, ex.n_states, gamma=gamma, first_visit=False, residual=1e-12)
    assert td.converged and mc.converged
    assert abs(mc.V[0] - 0.0) < 1e-9  # MC: the one return from s1 was 0
    assert abs(td.V[0] - 0.75 * (gamma + gamma**2)) < 1e-9  # TD: gamma * V(s2)
    for V in (td.V, mc.V, every.V):  # they agree on s2 and s3
        assert abs(V[1] - 0.75 * (1 + gamma)) < 1e-9
        assert abs(V[2] - 1.0) < 1e-9
        assert np.all(V[3:] == 0.0)  # terminal states
    # Batch TD finds the exact values of the maximum-likelihood model of the data.
    model = policy_evaluation(ex.to_mdp(), np.zeros(5, dtype=np.int64), gamma=gamma, residual=1e-13)
    np.testing.assert_allclose(td.V, model.V, atol=1e-9)
    assert td.history.shape[1] == 5 and np.array_equal(td.history[-1], td.V)


def test_batch_updates_once_per_pass():
    ex = batch_example()
    one = td0_batch(ex.episodes, ex.n_states, gamma=1.0, alpha=0.1, max_passes=1)
    # All increments were computed with V = 0: s2 got 0.1 * (0 + 1 + 1 + 1), s1 and s3 only their rewards.
    np.testing.assert_allclose(one.V, [0.0, 0.3, 0.3, 0.0, 0.0])
    assert not one.converged and one.updates == 8 and one.history.shape == (2, 5)


def test_first_visit_and_every_visit_mc_differ_on_revisits():
    # One episode: s0 -(1)-> s0 -(0)-> s1 (terminal). Returns from s0: G0 = 1, G1 = 0 (gamma = 1).
    episodes = [[(0, 1.0, 0), (0, 0.0, 1)]]
    first = mc_batch(episodes, 2, gamma=1.0, first_visit=True, residual=1e-12)
    every = mc_batch(episodes, 2, gamma=1.0, first_visit=False, residual=1e-12)
    assert abs(first.V[0] - 1.0) < 1e-9
    assert abs(every.V[0] - 0.5) < 1e-9


# ---------------------------------------------------------------------------------------------
# Online TD(0) and Monte Carlo on the random walk (Sutton & Barto example 6.2)
# ---------------------------------------------------------------------------------------------
def random_walk(n=5, max_steps=10_000):
    """States 0..n+1, the ends terminal; start in the middle; +1 for stepping off the right end."""
    S = n + 2
    P = np.zeros((S, 1, S))
    R = np.zeros((S, 1, S))
    for s in range(1, n + 1):
        P[s, 0, s - 1] = P[s, 0, s + 1] = 0.5
    R[n, 0, n + 1] = 1.0
    P[0, 0, 0] = P[S - 1, 0, S - 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[[0, S - 1]] = True
    true_V = np.r_[0.0, np.arange(1, n + 1) / (n + 1), 0.0]
    return MDP(P, R, terminal=terminal, start=(n + 1) // 2, max_steps=max_steps), true_V


def test_online_td0_converges_near_true_values():
    mdp, true_V = random_walk()
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    finals = [td0(mdp, policy, alpha=0.05, gamma=1.0, episodes=300, seed=seed).V for seed in range(20)]
    mean = np.mean(finals, axis=0)
    assert np.abs(mean - true_V).max() < 0.04
    rms = np.sqrt(np.mean((np.array(finals) - true_V) ** 2))
    assert rms < 0.1
    # ... and it learned: the start values (0) were far off.
    assert np.sqrt(np.mean(true_V**2)) > 0.4


@pytest.mark.parametrize("first_visit", [True, False])
def test_online_monte_carlo_sample_average_converges(first_visit):
    mdp, true_V = random_walk()
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    finals = [
        monte_carlo(mdp, policy, gamma=1.0, episodes=200, seed=seed, first_visit=first_visit).V for seed in range(15)
    ]
    assert np.abs(np.mean(finals, axis=0) - true_V).max() < 0.04


def test_monte_carlo_sample_average_is_the_mean_return():
    # Every episode from state 0 goes to the terminal with reward 1 or 0 (prob 0.5): sample
    # average after n episodes = fraction of 1s, which we recompute from the recorded history.
    P = np.zeros((2, 1, 2))
    P[0, 0, 1] = 1.0
    P[1, 0, 1] = 1.0
    mdp_det = MDP(P, np.ones((2, 1, 2)), terminal=np.array([False, True]))
    res = monte_carlo(mdp_det, np.zeros(2, dtype=np.int64), gamma=0.9, episodes=5, seed=0)
    np.testing.assert_allclose(res.history[:, 0], [0, 1, 1, 1, 1, 1])
    res = monte_carlo(mdp_det, np.zeros(2, dtype=np.int64), gamma=0.9, episodes=5, seed=0, alpha=0.5)
    np.testing.assert_allclose(res.history[:, 0], [0, 0.5, 0.75, 0.875, 0.9375, 0.96875])


def test_td0_and_mc_by_hand_with_discount():
    # 0 -> 1 -> 2 (terminal), reward 1 a step, gamma 0.5, alpha 1: TD needs two episodes to carry
    # V1 back into V0; MC sees the whole return at once.
    P = np.zeros((3, 1, 3))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    mdp = MDP(P, np.ones((3, 1, 3)), terminal=np.array([False, False, True]))
    policy = np.zeros(3, dtype=np.int64)
    td = td0(mdp, policy, alpha=1.0, gamma=0.5, episodes=2, seed=0)
    np.testing.assert_allclose(td.history, [[0, 0, 0], [1, 1, 0], [1.5, 1, 0]])
    assert td.updates == 4 and list(td.steps) == [2, 2] and not td.truncated.any()
    mc = monte_carlo(mdp, policy, gamma=0.5, episodes=1, seed=0)
    np.testing.assert_allclose(mc.V, [1.5, 1, 0])


def test_stochastic_policy_td0():
    # Two actions from the middle state: left (reward 0) and right (reward 1), both terminal.
    P = np.zeros((3, 2, 3))
    P[1, 0, 0] = P[1, 1, 2] = 1.0
    P[0, :, 0] = P[2, :, 2] = 1.0
    R = np.zeros((3, 2, 3))
    R[1, 1, 2] = 1.0
    mdp = MDP(P, R, terminal=np.array([True, False, True]), start=1)
    policy = np.array([[0.5, 0.5], [0.25, 0.75], [0.5, 0.5]])
    res = td0(mdp, policy, alpha=0.01, gamma=1.0, episodes=3000, seed=3)
    assert abs(res.V[1] - 0.75) < 0.05


# ---------------------------------------------------------------------------------------------
# Randomness, bounds, terminal states
# ---------------------------------------------------------------------------------------------
def test_same_seed_same_numbers_and_no_global_random_state():
    mdp, _ = random_walk()
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    np.random.seed(1)
    a = td0(mdp, policy, alpha=0.1, gamma=1.0, episodes=20, seed=7)
    np.random.seed(2)
    b = td0(mdp, policy, alpha=0.1, gamma=1.0, episodes=20, seed=7)
    np.testing.assert_array_equal(a.history, b.history)
    c = td0(mdp, policy, alpha=0.1, gamma=1.0, episodes=20, seed=np.random.default_rng(7))
    np.testing.assert_array_equal(a.history, c.history)
    d = td0(mdp, policy, alpha=0.1, gamma=1.0, episodes=20, seed=8)
    assert not np.array_equal(a.history, d.history)


def test_deterministic_world_and_policy_draw_nothing():
    # A deterministic chain, one start state and a deterministic policy: no random numbers used.
    P = np.zeros((3, 2, 3))
    P[0, :, 1] = P[1, :, 2] = P[2, :, 2] = 1.0
    mdp = MDP(P, np.ones((3, 2, 3)), terminal=np.array([False, False, True]))
    rng = np.random.default_rng(0)
    before = rng.bit_generator.state
    td0(mdp, np.zeros(3, dtype=np.int64), alpha=0.5, gamma=1.0, episodes=3, seed=rng)
    monte_carlo(mdp, np.zeros(3, dtype=np.int64), gamma=1.0, episodes=3, seed=rng)
    assert rng.bit_generator.state == before


def test_one_draw_per_stochastic_step():
    mdp, _ = random_walk()  # single start, deterministic policy, 2 outcomes/step
    rng = np.random.default_rng(5)
    res = td0(mdp, np.zeros(mdp.n_states, dtype=np.int64), alpha=0.1, gamma=1.0, episodes=4, seed=rng)
    reference = np.random.default_rng(5)
    reference.random(int(res.steps.sum()))
    assert rng.random() == reference.random()


def test_terminal_values_stay_zero_and_episodes_are_bounded():
    mdp, _ = random_walk(max_steps=3)
    V0 = np.ones(mdp.n_states)
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    for res in (
        td0(mdp, policy, alpha=0.2, gamma=0.9, episodes=30, seed=1, V0=V0),
        monte_carlo(mdp, policy, gamma=0.9, episodes=30, seed=1, V0=V0),
    ):
        assert np.all(res.history[:, mdp.terminal] == 0.0)
        assert res.history.shape == (31, mdp.n_states)
        assert res.steps.max() <= 3
        assert res.truncated.any() and not res.truncated.all()
        assert np.all(res.steps[res.truncated] == 3)


# ---------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, error, message",
    [
        ({"alpha": 0.0}, ValueError, r"alpha must be in \(0, 1\], got 0.0"),
        ({"alpha": 1.5}, ValueError, r"alpha must be in \(0, 1\], got 1.5"),
        ({"gamma": 1.1}, ValueError, r"gamma must be in \[0, 1\], got 1.1"),
        ({"episodes": 0}, ValueError, r"episodes must be an integer in \[1, inf\], got 0"),
        ({"seed": -1}, ValueError, r"seed must be an integer in \[0, inf\], got -1"),
        ({"seed": "x"}, TypeError, r"seed must be an integer"),
        ({"V0": np.zeros(2)}, ValueError, r"V0 must be 7 finite numbers"),
    ],
)
def test_online_bad_inputs(kwargs, error, message):
    mdp, _ = random_walk()
    args = {"alpha": 0.1, "gamma": 1.0, "episodes": 5, "seed": 0, **kwargs}
    with pytest.raises(error, match=message):
        td0(mdp, np.zeros(mdp.n_states, dtype=np.int64), **args)


def test_online_bad_policy_and_mc_alpha():
    mdp, _ = random_walk()
    with pytest.raises(ValueError, match=r"policy must have shape \(7,\)"):
        monte_carlo(mdp, np.zeros(3, dtype=np.int64), gamma=1.0, episodes=5, seed=0)
    with pytest.raises(ValueError, match=r"policy\[0, :\] must sum to 1"):
        td0(mdp, np.full((7, 1), 0.5), alpha=0.1, gamma=1.0, episodes=5, seed=0)
    with pytest.raises(ValueError, match=r"alpha must be in \(0, 1\], got 2.0"):
        monte_carlo(mdp, np.zeros(7, dtype=np.int64), gamma=1.0, episodes=5, seed=0, alpha=2.0)


@pytest.mark.parametrize(
    "episodes, n_states, message",
    [
        ([[(0, 1.0, 5)]], 3, r"episodes\[0\]\[0\] next_state must be an integer in \[0, 2\], got 5"),
        ([[(0, 1.0)]], 3, r"episodes\[0\]\[0\] must be a \(state, reward, next_state\) triple"),
        ([[]], 3, r"episodes\[0\] must hold at least one transition"),
        ([], 3, r"episodes must hold at least one episode"),
        ([[(0, float("nan"), 1)]], 3, r"episodes\[0\]\[0\] reward"),
        ([[(0, 1.0, 1)]], 0, r"n_states must be an integer in \[1, inf\], got 0"),
    ],
)
def test_batch_bad_inputs(episodes, n_states, message):
    for f in (td0_batch, mc_batch):
        with pytest.raises(ValueError, match=message):
            f(episodes, n_states, gamma=0.9)
    with pytest.raises(ValueError, match=r"residual must be in \(0, inf\], got 0.0"):
        td0_batch([[(0, 1.0, 1)]], 2, gamma=0.9, residual=0.0)
