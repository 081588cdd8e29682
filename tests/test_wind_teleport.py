"""Sutton & Barto's classic extras as map features: teleport cells (Example 3.5) reproduce the
book's value tables by DP, and the windy grid world (Example 6.5) has the book's 15-step optimal
path; bad wind and teleport settings are refused by name."""

import numpy as np
import pytest

import rlbook as rl

# Sutton & Barto, Figure 3.2 (random policy) and Figure 3.5 (optimal), gamma = 0.9, one decimal.
BOOK_RANDOM = [
    [3.3, 8.8, 4.4, 5.3, 1.5],
    [1.5, 3.0, 2.3, 1.9, 0.5],
    [0.1, 0.7, 0.7, 0.4, -0.4],
    [-1.0, -0.4, -0.4, -0.6, -1.2],
    [-1.9, -1.3, -1.2, -1.4, -2.0],
]
BOOK_OPTIMAL = [
    [22.0, 24.4, 22.0, 19.4, 17.5],
    [19.8, 22.0, 19.8, 17.8, 16.0],
    [17.8, 19.8, 17.8, 16.0, 14.4],
    [16.0, 17.8, 16.0, 14.4, 13.0],
    [14.4, 16.0, 14.4, 13.0, 11.7],
]


def test_teleport_grid_reproduces_the_books_value_tables():
    world = rl.problems.load("sutton-teleport")
    random_policy = np.full((world.n_states, world.n_actions), 0.25)
    V = rl.policy_evaluation(world, random_policy, gamma=0.9, residual=1e-10).V
    np.testing.assert_array_equal(np.round(V.reshape(5, 5), 1), BOOK_RANDOM)
    # The linear solve agrees with the sweeps.
    np.testing.assert_allclose(rl.dp.exact_values(world, random_policy, 0.9), V, atol=1e-8)
    V_star = rl.value_iteration(world, gamma=0.9, residual=1e-10).V
    np.testing.assert_array_equal(np.round(V_star.reshape(5, 5), 1), BOOK_OPTIMAL)
    assert not world.terminal.any()


def test_every_action_from_a_teleport_cell_jumps():
    world = rl.problems.load("sutton-teleport")
    mdp = world.to_mdp()
    a_cell, a_dest = world.state_of(0, 1), world.state_of(4, 1)
    assert np.all(mdp.n_outcomes[a_cell] == 1)
    assert np.all(mdp.next_state[a_cell, :, 0] == a_dest) and np.all(mdp.reward[a_cell, :, 0] == 10.0)
    # A bump into the edge costs -1 and leaves the agent in place.
    corner = world.state_of(4, 0)
    assert mdp.next_state[corner, 3, 0] == corner and mdp.reward[corner, 3, 0] == -1.0


def test_windy_grid_has_the_books_15_step_path():
    world = rl.problems.load("sutton-windy")
    assert len(world.shortest_path()) - 1 == 15
    vi = rl.value_iteration(world, gamma=1.0)
    start = world.state_of(3, 0)
    assert vi.V[start] == -15.0
    path = rl.greedy_path(world, vi.Q)
    assert len(path) - 1 == 15 and world.kind_of(path[-1]) == "G"
    # Sarsa learns it, as in the book's figure 6.3 (within a few steps of optimal after 170 episodes).
    res = rl.run(world, rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)), episodes=170, runs=5, seed=0)
    assert res.steps[:, -20:].mean() < 25


def test_wind_pushes_up_from_the_origin_column_and_stops_at_the_edge():
    world = rl.problems.load("sutton-windy")
    mdp = world.to_mdp()
    # From (3, 6) (wind 2) moving east: lands at (3, 7) then two up: (1, 7).
    s = world.state_of(3, 6)
    assert world.cell_of(int(mdp.next_state[s, 1, 0])) == (1, 7)
    # From the top row in a windy column, the push stops at the edge.
    s = world.state_of(0, 6)
    assert world.cell_of(int(mdp.next_state[s, 2, 0])) == (0, 6)  # south one, then up two, capped


def test_stochastic_wind_splits_into_thirds():
    world = rl.problems.load("sutton-windy", wind_noise=True)
    mdp = world.to_mdp()
    s = world.state_of(5, 4)  # wind 1: pushes 0, 1 or 2 after moving west to (5, 3)
    cells = sorted(world.cell_of(int(mdp.next_state[s, 3, k])) for k in range(mdp.n_outcomes[s, 3]))
    assert cells == [(3, 3), (4, 3), (5, 3)]
    np.testing.assert_allclose(mdp.prob[s, 3, : mdp.n_outcomes[s, 3]], [1 / 3] * 3)
    calm = world.state_of(5, 0)  # no wind: deterministic
    assert np.all(mdp.n_outcomes[calm] == 1)


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        (dict(wind=[0, -1, 0]), ValueError, r"non-negative integers, got -1 in column 1"),
        (dict(wind=[0, 1.5, 0]), ValueError, r"non-negative integers, got 1.5 in column 1"),
        (dict(wind=[0, 1]), ValueError, r"one strength per column \(3\)"),
        (dict(wind="0a1"), ValueError, "one digit per column"),
        (dict(wind_noise=True), ValueError, "wind_noise=True needs a wind"),
        (dict(teleports={"1": ((0, 0), 1.0)}), ValueError, "the map has no cell '1'"),
    ],
)
def test_bad_wind_and_teleports_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        rl.GridWorld.from_text("S.G", **kwargs)


def test_teleport_cells_need_destinations_and_terminals_are_required_unless_continuing():
    with pytest.raises(ValueError, match=r"teleport cell\(s\) \['1'\]"):
        rl.GridWorld.from_text("S1G")
    with pytest.raises(ValueError, match="leads into a wall"):
        rl.GridWorld.from_text("S1#G", teleports={"1": ((0, 2), 1.0)})
    with pytest.raises(ValueError, match="continuing=True"):
        rl.GridWorld.from_text("S..")
    assert rl.GridWorld.from_text("S..", continuing=True).n_states == 3


def test_a_huge_wind_is_refused_at_once():
    import time

    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="wind strengths must be at most 1000, got 1000000000000 in column 1"):
        rl.GridWorld.from_text("S..\n..G", wind=[0, 10**12, 0])
    assert time.perf_counter() - t0 < 1.0
