"""Grid worlds, rewards, the problem library and the maze generators.

The compiled tables are checked cell by cell on small hand-made maps, where the right answer can
be worked out on paper; the problem library is checked for the properties the thesis's
experiments rely on (sizes, shortest paths, which goal is optimal).
"""

import math

import numpy as np
import pytest

from rlbook import dp
from rlbook.worlds import MDP, GridWorld, Rewards, examples, generators, graph, problems
from rlbook.worlds.grid import LEGEND
from rlbook.worlds.mdp import greedy_path as library_greedy_path
from rlbook.worlds.mdp import policy_path

N4, E4, S4, W4 = range(4)
N8, NE8, E8, SE8, S8, SW8, W8, NW8 = range(8)


def outcomes(world, row, col, action):
    """{(next_row, next_col): (probability, reward)} of one state-action pair."""
    mdp = world.to_mdp()
    s = world.state_of(row, col)
    out = {}
    for k in range(mdp.n_outcomes[s, action]):
        cell = world.cell_of(int(mdp.next_state[s, action, k]))
        assert cell not in out, "outcomes with the same next state and reward must be merged"
        out[cell] = (round(float(mdp.prob[s, action, k]), 12), float(mdp.reward[s, action, k]))
    return out


def optimal_values(mdp, gamma, sweeps=3000):
    """Plain value iteration over the outcome tables (independent of rlbook.dp)."""
    V = np.zeros(mdp.n_states)
    for _ in range(sweeps):
        Q = np.sum(mdp.prob * (mdp.reward + gamma * V[mdp.next_state]), axis=2)
        new = Q.max(axis=1)
        new[mdp.terminal] = 0.0
        if np.max(np.abs(new - V)) < 1e-12:
            break
        V = new
    return V, Q


def greedy_path(world, gamma):
    """Follow the optimal policy of a deterministic world from the start to a terminal."""
    mdp = world.to_mdp()
    _, Q = optimal_values(mdp, gamma)
    s = int(world.start_states[0])
    path = [s]
    for _ in range(world.n_states):
        if mdp.terminal[s]:
            break
        a = int(np.argmax(Q[s]))
        s = int(mdp.next_state[s, a, 0])
        path.append(s)
    return path


REWARDS = Rewards(goal=5, subgoal=2, step=-2, obstacle=-7, wall=-3, abyss=-50, cliff=-100, gradient=1)


# -- the map, states and deterministic moves ------------------------------------------------------


def test_states_are_non_wall_cells_in_row_major_order():
    w = GridWorld.from_text("S.#\n..G", rewards=REWARDS)
    assert w.n_states == 5 and w.n_actions == 4 and w.shape == (2, 3)
    assert w.coords.tolist() == [[0, 0], [0, 1], [1, 0], [1, 1], [1, 2]]
    assert [w.cell_of(s) for s in range(5)] == [(0, 0), (0, 1), (1, 0), (1, 1), (1, 2)]
    assert w.state_of(1, 2) == 4
    assert w.to_mdp().state_names == ["(0,0)", "(0,1)", "(1,0)", "(1,1)", "(1,2)"]
    assert w.cells[0, 2] == "#" and w.text == "S.#\n..G"
    assert w.action_names == ("N", "E", "S", "W")
    assert w.action_deltas.tolist() == [[-1, 0], [0, 1], [1, 0], [0, -1]]
    assert w.start_states.tolist() == [0] and w.terminal.tolist() == [False] * 4 + [True]
    with pytest.raises(ValueError, match="wall"):
        w.state_of(0, 2)
    with pytest.raises(ValueError, match="row"):
        w.state_of(5, 0)


def test_moves_into_walls_boundary_and_goal():
    w = GridWorld.from_text("S.#\n..G", rewards=REWARDS)
    assert outcomes(w, 0, 1, E4) == {(0, 1): (1.0, -3.0)}  # into '#': stay, wall reward
    assert outcomes(w, 0, 0, N4) == {(0, 0): (1.0, -3.0)}  # off the map: same
    assert outcomes(w, 0, 0, E4) == {(0, 1): (1.0, -2.0)}  # a free cell: step
    assert outcomes(w, 1, 1, E4) == {(1, 2): (1.0, 5.0)}  # the goal: goal reward
    assert outcomes(w, 0, 1, W4) == {(0, 0): (1.0, -2.0)}  # entering the start is a step


def test_drawn_border_changes_nothing_but_the_shape():
    bare = GridWorld.from_text("S.#\n..G", rewards=REWARDS)
    framed = GridWorld.from_text("#####\n#S.##\n#..G#\n#####", rewards=REWARDS)
    assert framed.n_states == bare.n_states and framed.shape == (4, 5)
    a, b = bare.to_mdp(), framed.to_mdp()
    np.testing.assert_array_equal(a.next_state, b.next_state)
    np.testing.assert_array_equal(a.reward, b.reward)


def test_terminal_states_absorb_and_every_row_of_probabilities_sums_to_one():
    w = GridWorld.from_text("S.A\n.oG\nCg.", rewards=REWARDS, slip=[2, 10, 76, 10, 2])
    mdp = w.to_mdp()
    P, _ = mdp.dense()
    np.testing.assert_allclose(P.sum(axis=2), 1.0, atol=1e-12)
    for s in np.flatnonzero(mdp.terminal):
        assert np.all(P[s, :, s] == 1.0) and np.all(mdp.reward[s] == 0.0)
    assert sorted(w.kind_of(s) for s in np.flatnonzero(w.terminal)) == ["A", "G", "g"]


def test_each_cell_type_gives_its_reward():
    w = GridWorld.from_text("So.\nAgC\n..G", rewards=REWARDS)
    assert outcomes(w, 0, 0, E4) == {(0, 1): (1.0, -7.0)}  # penetrative obstacle: crossable
    assert outcomes(w, 0, 1, E4) == {(0, 2): (1.0, -2.0)}  # ... and one can leave it
    assert outcomes(w, 0, 0, S4) == {(1, 0): (1.0, -50.0)}  # abyss
    assert outcomes(w, 0, 1, S4) == {(1, 1): (1.0, 2.0)}  # sub-goal
    assert outcomes(w, 0, 2, S4) == {(0, 0): (1.0, -100.0)}  # cliff: back to the start
    assert w.terminal[w.state_of(1, 0)] and w.terminal[w.state_of(1, 1)]
    assert not w.terminal[w.state_of(1, 2)]  # the cliff cell is not terminal


def test_cliff_with_two_starts_splits_the_return_evenly():
    w = GridWorld.from_text("S.S\n.C.\n..G", rewards=REWARDS)
    assert outcomes(w, 0, 1, S4) == {(0, 0): (0.5, -100.0), (0, 2): (0.5, -100.0)}
    np.testing.assert_allclose(w.to_mdp().start[[0, 2]], [0.5, 0.5])


def test_diagonal_moves_cannot_squeeze_between_two_walls():
    w = GridWorld.from_text("...\nS#.\n#G.", actions=8, rewards=REWARDS)
    assert outcomes(w, 1, 0, SE8) == {(1, 0): (1.0, -3.0)}
    w = GridWorld.from_text("S.\n#G", actions=8, rewards=REWARDS)
    assert outcomes(w, 0, 0, SE8) == {(1, 1): (1.0, 5.0)}  # one wall corner: allowed


# -- slip ------------------------------------------------------------------------------------------

OPEN_3X3 = "...\n.S.\n..G"


def test_slip_4_actions_thesis_percentages():
    w = GridWorld.from_text(OPEN_3X3, slip=[2, 10, 76, 10, 2], rewards=REWARDS)
    assert outcomes(w, 1, 1, N4) == {
        (0, 1): (0.76, -2.0),
        (1, 2): (0.1, -2.0),
        (1, 0): (0.1, -2.0),
        (2, 1): (0.04, -2.0),
    }  # opposite: 2 % + 2 %
    assert outcomes(w, 1, 1, E4) == {
        (1, 2): (0.76, -2.0),
        (0, 1): (0.1, -2.0),
        (2, 1): (0.1, -2.0),
        (1, 0): (0.04, -2.0),
    }


def test_slip_8_actions_tilts_and_sides():
    w = GridWorld.from_text(OPEN_3X3, actions=8, slip=[2, 5, 86, 5, 2], rewards=REWARDS)
    assert w.action_names == ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
    assert outcomes(w, 1, 1, N8) == {
        (0, 1): (0.86, -2.0),
        (0, 0): (0.05, -2.0),
        (0, 2): (0.05, -2.0),
        (1, 0): (0.02, -2.0),
        (1, 2): (0.02, -2.0),
    }
    assert outcomes(w, 1, 1, NE8) == {
        (0, 2): (0.86, -2.0),
        (0, 1): (0.05, -2.0),
        (1, 2): (0.05, -2.0),
        (0, 0): (0.02, -2.0),
        (2, 2): (0.02, 5.0),
    }


def test_slip_into_walls_merges_the_bumps():
    # In the top-left corner, N and W both bump: one outcome "stay" with their summed probability.
    w = GridWorld.from_text(OPEN_3X3, slip=[2, 10, 76, 10, 2], rewards=REWARDS)
    assert outcomes(w, 0, 0, N4) == {(0, 0): (0.86, -3.0), (0, 1): (0.1, -2.0), (1, 0): (0.04, -2.0)}


def test_slip_percentages_and_probabilities_are_the_same():
    a = GridWorld.from_text(OPEN_3X3, slip=[2, 10, 76, 10, 2]).to_mdp()
    b = GridWorld.from_text(OPEN_3X3, slip=[0.02, 0.1, 0.76, 0.1, 0.02]).to_mdp()
    np.testing.assert_array_equal(a.next_state, b.next_state)
    np.testing.assert_allclose(a.prob, b.prob, atol=1e-15)


def test_no_move_ever_jumps_two_cells():
    for name in problems.grid_names():
        w = problems.load(name)
        if w.wind is not None or w.teleports:
            continue  # wind and teleports move the agent further on purpose (test_wind_teleport.py)
        mdp = w.to_mdp()
        valid = np.arange(mdp.next_state.shape[2])[None, None, :] < mdp.n_outcomes[:, :, None]
        s = np.broadcast_to(np.arange(w.n_states)[:, None, None], valid.shape)[valid]
        t = mdp.next_state[valid]
        jump = np.abs(w.coords[s] - w.coords[t]).max(axis=1)
        back_to_start = np.isin(t, w.start_states) & (mdp.reward[valid] == w.rewards.cliff)
        assert np.all((jump <= 1) | back_to_start), name


def test_deterministic_worlds_have_one_outcome_per_action():
    w = problems.load("maze-15x15", slip=None)
    assert w.to_mdp().n_outcomes.max() == 1
    assert problems.load("maze-15x15").to_mdp().n_outcomes.max() == 5


# -- slides ----------------------------------------------------------------------------------------


def test_slides_move_the_agent_whatever_it_does():
    w = GridWorld.from_text("S>>G", rewards=REWARDS, slip=[2, 10, 76, 10, 2])
    for a in range(4):
        assert outcomes(w, 0, 1, a) == {(0, 2): (1.0, -2.0)}
        assert outcomes(w, 0, 2, a) == {(0, 3): (1.0, 5.0)}


# -- topology ------------------------------------------------------------------------------------


def test_topology_rewards_downhill_punishes_uphill_and_blocks_steep_moves():
    heights = [[1, 0, 0], [1, 6, 0], [3, 0, 0]]
    w = GridWorld.from_text("S..\n...\n..G", topology=heights, max_gradient=math.atan(2.5), rewards=REWARDS)
    assert w.n_actions == 8  # the topology implies 8 actions
    assert outcomes(w, 0, 0, E8) == {(0, 1): (1.0, -2.0 + math.atan(1))}  # 1 -> 0: downhill
    assert outcomes(w, 1, 0, S8) == {(2, 0): (1.0, -2.0 + math.atan(-2))}  # 1 -> 3: uphill
    assert outcomes(w, 1, 0, E8) == {(1, 0): (1.0, -3.0)}  # 1 -> 6: too steep, a bump
    assert outcomes(w, 1, 1, W8) == {(1, 1): (1.0, -3.0)}  # 6 -> 1: too steep downhill too
    free = GridWorld.from_text("S..\n...\n..G", topology=heights, rewards=REWARDS)
    assert outcomes(free, 1, 0, E8) == {(1, 1): (1.0, -2.0 + math.atan(-5))}


def test_topology_as_digit_text():
    a = GridWorld.from_text("S.\n.G", topology="10\n21", rewards=REWARDS).to_mdp()
    b = GridWorld.from_text("S.\n.G", topology=[[1, 0], [2, 1]], rewards=REWARDS).to_mdp()
    np.testing.assert_array_equal(a.reward, b.reward)


# -- rewards -------------------------------------------------------------------------------------


def test_reward_presets():
    assert Rewards.preset("binary").as_dict() == dict(
        goal=1, subgoal=0, step=0, obstacle=0, wall=0, abyss=0, cliff=0, gradient=0
    )
    std = Rewards.preset("standard")
    assert (std.goal, std.step, std.wall, std.obstacle, std.abyss) == (1, -1, -1, -1, -100)
    assert Rewards.preset("sutton").goal == -1 and Rewards.preset("sutton").cliff == -100
    assert Rewards.preset("walls-harder").wall == -10
    assert Rewards.of({"cliff": -50}, default=Rewards.sutton()) == Rewards.sutton().replace(cliff=-50)


@pytest.mark.parametrize(
    "bad, error, pattern",
    [
        (dict(goal=float("nan")), ValueError, "rewards.goal"),
        (dict(step="x"), TypeError, "rewards.step"),
        (dict(wall=float("inf")), ValueError, "rewards.wall"),
    ],
)
def test_reward_values_must_be_finite_numbers(bad, error, pattern):
    with pytest.raises(error, match=pattern):
        Rewards(**bad)
    with pytest.raises(error, match=pattern):
        GridWorld.from_text("SG", rewards=bad)


def test_reward_argument_errors():
    with pytest.raises(ValueError, match="rewards.*'binary'"):
        GridWorld.from_text("SG", rewards="no-such-preset")
    with pytest.raises(ValueError, match="rewards has unknown field"):
        GridWorld.from_text("SG", rewards={"gaol": 1})
    with pytest.raises(TypeError, match="rewards must be"):
        GridWorld.from_text("SG", rewards=3)


# -- validation ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, kwargs, error, pattern",
    [
        ("S..\n..\n..G", {}, ValueError, r"text must be a rectangular map: row 1 has 2"),
        ("", {}, ValueError, "text must contain a map"),
        ("\n  \n", {}, ValueError, "text must contain a map"),
        ("S.\nxG", {}, ValueError, r"text has an unknown character 'x' at row 1, col 0.*'#'"),
        ("...\n..G", {}, ValueError, "text must contain at least one start"),
        ("S#G", {}, ValueError, r"text must let the agent reach a terminal.*\(0, 0\)"),
        ("S..", {}, ValueError, "text must contain a terminal"),
        ("<SG", {}, ValueError, r"slide '<' at \(row, col\) = \(0, 0\) that points into a wall"),
        (3, {}, TypeError, "text must be a string"),
        ("SG", dict(actions=5), ValueError, r"actions must be one of 4, 8, got 5"),
        ("SG", dict(actions="4"), TypeError, "actions must be an integer"),
        ("SG", dict(slip=[10, 80, 10]), ValueError, "slip must have 5 entries"),
        ("SG", dict(slip=[2, 10, 76, 10, 3]), ValueError, "slip must sum to 100 .* or 1"),
        ("SG", dict(slip=[-2, 14, 76, 10, 2]), ValueError, "slip must contain numbers >= 0"),
        ("SG", dict(slip=[2, 10, float("nan"), 10, 2]), ValueError, "slip must contain finite"),
        ("SG", dict(slip="76"), TypeError, "slip must be"),
        ("SG", dict(slip=76), TypeError, "slip must be"),
        ("SG", dict(max_steps=0), ValueError, r"max_steps must be an integer in \[1, 2\*\*62\], got 0"),
        ("SG", dict(max_steps=2.5), TypeError, "max_steps must be an integer"),
        ("SG", dict(topology=[[1, 2, 3]]), ValueError, r"topology must have the map's shape \(1, 2\)"),
        ("SG", dict(topology=[[1, float("nan")]]), ValueError, "topology must contain only finite"),
        ("SG", dict(topology=[[1, 2]], actions=4), ValueError, "actions must be 8 when the topology"),
        ("SG", dict(max_gradient=1.0), ValueError, "max_gradient needs a topology"),
        ("SG", dict(topology=[[1, 2]], max_gradient=2.0), ValueError, r"max_gradient must be in \(0, 1.5708\]"),
        ("SG", dict(name=3), TypeError, "name must be a string"),
    ],
)
def test_bad_inputs_are_rejected_with_a_message_naming_the_parameter(text, kwargs, error, pattern):
    with pytest.raises(error, match=pattern):
        GridWorld.from_text(text, **kwargs)


def test_unknown_character_message_lists_the_legend():
    with pytest.raises(ValueError) as info:
        GridWorld.from_text("S?G")
    for ch in LEGEND:
        assert repr(ch) in str(info.value)


def test_every_start_must_reach_a_terminal():
    with pytest.raises(ValueError, match=r"\(0, 3\)"):
        GridWorld.from_text("SG#S")


# -- replace, repr -------------------------------------------------------------------------------


def test_replace_keeps_the_map_and_changes_the_option():
    w = problems.load("sutton-cliff")
    w8 = w.replace(actions=8)
    assert w8.n_actions == 8 and w8.text == w.text and w8.rewards == w.rewards
    assert w.replace(rewards={"cliff": -10}).rewards.cliff == -10
    assert w.replace(rewards={"cliff": -10}).rewards.step == -1


def test_replace_switches_the_topology_on_and_off():
    w = problems.load("topology-12x12")
    assert w.n_actions == 8 and w.heights is not None and w.max_gradient is not None
    flat = w.replace(topology=None)
    assert flat.n_actions == 4 and flat.heights is None and flat.max_gradient is None
    assert np.array_equal(w.replace(max_steps=7).heights, w.heights)


def test_maps_can_be_indented_strings_or_lists():
    a = GridWorld.from_text("""
        S.
        .G
    """)
    b = GridWorld.from_text(["S.", ".G"])
    assert a.text == b.text == "S.\n.G"


def test_repr_names_the_world_and_shows_the_map():
    r = repr(problems.load("sutton-cliff"))
    assert "sutton-cliff" in r and "48 states" in r and "SCCCCCCCCCCG" in r


# -- the problem library -------------------------------------------------------------------------


def test_every_grid_problem_loads_and_can_end():
    assert set(problems.grid_names()) <= set(problems.names())
    for name in problems.grid_names():
        w = problems.load(name)
        assert isinstance(w, GridWorld) and w.name == name
        assert isinstance(w.to_mdp(), MDP)
        for s in w.start_states:
            assert w.continuing or w.shortest_path(source=int(s), targets=np.flatnonzero(w.terminal)), name
        again = GridWorld.from_text(problems.text(name), teleports=w.teleports or None, continuing=w.continuing)
        assert again.text == problems.text(name)


def test_required_problems_are_registered():
    required = {
        "sutton-cliff",
        "sutton-dyna-maze",
        "thesis-cliff",
        "two-path-10x10",
        "maze-15x15",
        "random-obstacles-20x20",
        "hidden-goal",
        "hidden-goal-hard",
        "delayed-reward-hill",
        "random-10x10",
        "random-15x15",
        "random-100x100",
        "kaelbling-optimality",
        "batch-td-mc",
    }
    assert required <= set(problems.names())


def test_unknown_problem_lists_the_names():
    with pytest.raises(ValueError, match="name must be one of the problems.*'sutton-cliff'"):
        problems.load("no-such-problem")
    with pytest.raises(TypeError, match="unknown setting"):
        problems.load("sutton-cliff", gamma=1.0)


def test_sutton_cliff():
    w = problems.load("sutton-cliff")
    assert w.shape == (4, 12) and w.n_states == 48 and w.n_actions == 4
    assert len(w.shortest_path()) - 1 == 13
    assert w.cell_of(int(w.start_states[0])) == (3, 0) and w.kind_of(w.state_of(3, 11)) == "G"
    assert outcomes(w, 2, 5, S4) == {(3, 0): (1.0, -100.0)}
    assert outcomes(w, 2, 5, E4) == {(2, 6): (1.0, -1.0)}
    V, _ = optimal_values(w.to_mdp(), gamma=1.0)
    assert V[w.start_states[0]] == pytest.approx(-13.0)


def test_sutton_dyna_maze_layout():
    w = problems.load("sutton-dyna-maze")
    assert w.shape == (6, 9) and w.n_states == 54 - 7
    walls = {tuple(rc) for rc in np.argwhere(w.cells == "#")}
    assert walls == {(1, 2), (2, 2), (3, 2), (4, 5), (0, 7), (1, 7), (2, 7)}
    assert w.cell_of(int(w.start_states[0])) == (2, 0) and w.cells[0, 8] == "G"
    assert len(w.shortest_path()) - 1 == 14
    V, _ = optimal_values(w.to_mdp(), gamma=0.95)
    assert V[w.start_states[0]] == pytest.approx(0.95**13)  # reward 1 on the 14th step


def test_thesis_cliff_has_a_long_terminal_abyss():
    w = problems.load("thesis-cliff")
    abyss = w.states_of("A")
    assert abyss.size == 20 and np.all(w.terminal[abyss])
    assert outcomes(w, 2, 5, S4)[(3, 5)] == (0.98, -100.0)
    # near-deterministic, yet the edge is still the optimal path
    path = greedy_path(w, gamma=0.99)
    assert len(path) - 1 == 23 and all(w.cell_of(s)[0] >= 2 for s in path)


def test_two_path_maze_prefers_the_short_way_when_discounted():
    w = problems.load("two-path-10x10")
    assert w.shape == (10, 10)
    assert len(greedy_path(w, gamma=0.9)) - 1 == 13
    # the long way exists: with the top corridor blocked the goal is 23 steps away
    blocked = w.text.splitlines()
    blocked[0] = "....#....."
    assert len(GridWorld.from_text("\n".join(blocked)).shortest_path()) - 1 == 23


@pytest.mark.parametrize("name", ["hidden-goal", "hidden-goal-hard"])
def test_hidden_goal_pays_off_through_the_pain(name):
    w = problems.load(name)
    assert w.states_of("g").size == 2 and w.states_of("G").size == 1 and w.states_of("o").size >= 2
    path = greedy_path(w, gamma=0.99)
    assert w.kind_of(path[-1]) == "G" and any(w.kind_of(s) == "o" for s in path)
    # ... while the sub-optimal goals are at least as close, and painless
    g_path = w.shortest_path(targets=w.states_of("g"))
    assert len(g_path) <= len(path) and not any(w.kind_of(s) == "o" for s in g_path)


def test_delayed_reward_hill():
    w = problems.load("delayed-reward-hill")
    path = greedy_path(w, gamma=0.99)  # gamma < 1 breaks the tie with bumping in place
    assert w.cell_of(path[1]) == (5, 4) and w.cell_of(path[2]) == (5, 5)  # forward, forward
    assert w.kind_of(path[-1]) == "G" and len(path) - 1 == 5
    start = int(w.start_states[0])
    mdp = w.to_mdp()
    assert w.kind_of(int(mdp.next_state[start, N4, 0])) == "^"  # left: over an edge
    p = w.state_of(5, 4)
    assert w.kind_of(int(mdp.next_state[p, S4, 0])) == "v"  # forward-right
    V, _ = optimal_values(mdp, gamma=1.0)
    for cell, end in (((4, 3), "g"), ((6, 4), "A"), ((5, 5), "G")):
        s = w.state_of(*cell)
        assert V[s] == {"g": w.rewards.subgoal, "A": w.rewards.abyss, "G": w.rewards.goal}[end]


def test_problem_defaults_follow_the_thesis():
    m15 = problems.load("maze-15x15")
    assert m15.n_actions == 8 and m15.slip.tolist() == [0.02, 0.05, 0.86, 0.05, 0.02]
    assert m15.rewards == Rewards.standard()
    big = problems.load("random-100x100")
    assert big.shape == (100, 100) and big.n_actions == 8
    assert problems.load("two-path-10x10").rewards == Rewards.binary()
    assert problems.info("sutton-cliff")["settings"]["gamma"] == 1.0


def test_load_overrides():
    w = problems.load("maze-15x15", actions=4, slip=None, rewards="binary", max_steps=50)
    assert w.n_actions == 4 and w.slip is None and w.rewards == Rewards.binary() and w.max_steps == 50
    w = problems.load("sutton-cliff", rewards={"cliff": -50})
    assert w.rewards.cliff == -50 and w.rewards.goal == -1
    with pytest.raises(ValueError, match="slip must"):
        problems.load("sutton-cliff", slip=[1, 2, 3])


def test_random_problems_are_fixed_but_reseedable():
    assert problems.text("random-15x15") == problems.text("random-15x15")
    assert problems.text("random-15x15", seed=1) != problems.text("random-15x15")
    assert problems.load("random-10x10", seed=3).text == problems.text("random-10x10", seed=3)
    with pytest.raises(ValueError, match="seed is only for the random problems"):
        problems.text("sutton-cliff", seed=1)


def test_non_grid_problems_come_from_examples():
    with pytest.raises(ValueError, match="not a grid problem"):
        problems.text("batch-td-mc")
    assert isinstance(problems.load("kaelbling-optimality"), MDP)
    assert problems.load("batch-td-mc") is not None


# -- generators ----------------------------------------------------------------------------------


def test_random_maze_is_seeded_and_ignores_the_global_random_state():
    np.random.seed(1)
    a = generators.random_maze(12, 9, density=0.3, seed=42)
    np.random.seed(2)
    np.random.random(10)
    b = generators.random_maze(12, 9, density=0.3, seed=42)
    assert a == b and a != generators.random_maze(12, 9, density=0.3, seed=43)
    rows = a.splitlines()
    assert len(rows) == 12 and {len(r) for r in rows} == {9}
    assert rows[0][0] == "S" and rows[-1][-1] == "G"


@pytest.mark.parametrize("density", [0.2, 0.45, 0.7])
def test_random_mazes_are_always_solvable(density):
    for seed in range(60):
        text = generators.random_maze(10, 13, density=density, seed=seed, tries=3)
        w = GridWorld.from_text(text)  # raises if the goal were unreachable
        assert w.shortest_path()


def test_perfect_maze_is_seeded_and_solvable():
    for seed in range(20):
        text = generators.perfect_maze(11, 15, seed=seed, loops=0.1 * (seed % 3))
        assert text == generators.perfect_maze(11, 15, seed=seed, loops=0.1 * (seed % 3))
        assert GridWorld.from_text(text).shortest_path()


def test_random_heights_are_seeded_and_in_range():
    z = generators.random_heights(8, 9, seed=5, levels=6)
    assert z.shape == (8, 9) and z.min() >= 0 and z.max() <= 5
    np.testing.assert_array_equal(z, generators.random_heights(8, 9, seed=5, levels=6))


@pytest.mark.parametrize(
    "kwargs, error, pattern",
    [
        (dict(rows=1, cols=5), ValueError, "rows must be an integer in"),
        (dict(rows=5, cols=5, density=1.0), ValueError, r"density must be in \[0, 1\)"),
        (dict(rows=5, cols=5, density=-0.1), ValueError, "density"),
        (dict(rows=5, cols=5, seed=1.5), TypeError, "seed must be an integer"),
        (dict(rows=5, cols=5, obstacle="x"), ValueError, "obstacle must be"),
        (dict(rows=5, cols=5, start=(0, 0), goal=(0, 0)), ValueError, "start and goal must be different"),
        (dict(rows=5, cols=5, goal=(9, 0)), ValueError, "goal"),
    ],
)
def test_generator_errors(kwargs, error, pattern):
    with pytest.raises(error, match=pattern):
        generators.random_maze(**kwargs)


# -- graph searches (rlbook/worlds/graph.py) -----------------------------------------------------


def test_bfs_distances_and_parents_on_a_small_graph():
    # 0 -> 1 -> 2 -> 3, 0 -> 2, and 4 on its own
    indptr, indices = graph._csr([0, 1, 2, 0, 0], [1, 2, 3, 2, 1], 5)  # a duplicate edge 0 -> 1
    assert indices[indptr[0] : indptr[1]].tolist() == [1, 2]  # deduplicated and sorted
    dist, parent = graph.bfs(indptr, indices, [0])
    assert dist.tolist() == [0, 1, 1, 2, -1]
    assert parent.tolist() == [-1, 0, 0, 2, -1]
    back, _ = graph.bfs(*graph.reverse(indptr, indices), [3])
    assert back.tolist() == [2, 2, 1, 0, -1]


def test_distance_to_terminal_counts_the_fewest_moves():
    w = GridWorld.from_text("""
        S..#G
        .#...
        .....
    """)
    dist = graph.distance_to_terminal(w)
    assert dist[w.terminal].tolist() == [0]
    assert dist[int(w.start_states[0])] == len(w.shortest_path()) - 1
    for s in range(w.n_states):  # one BFS backwards, one forwards: the same count
        assert dist[s] == len(w.shortest_path(source=s)) - 1


def test_goal_first_order_and_reordering_change_only_the_numbering():
    maze = problems.load("random-obstacles-20x20")
    order = graph.goal_first_order(maze)
    assert sorted(order.tolist()) == list(range(maze.n_states))
    dist = graph.distance_to_terminal(maze)
    assert np.all(np.diff(dist[order]) >= 0) and maze.terminal[order[0]]
    reordered = graph.reorder_states(maze, order)
    V = dp.value_iteration(maze, gamma=0.99, residual=1e-12).V
    V_new = dp.value_iteration(reordered, gamma=0.99, residual=1e-12).V
    np.testing.assert_allclose(V_new[np.argsort(order)], V, atol=1e-9)
    assert reordered.state_names[0] == maze.to_mdp().state_names[order[0]]
    with pytest.raises(ValueError, match="permutation"):
        graph.reorder_states(maze, np.zeros(maze.n_states, dtype=np.int64))


def test_cell_graph_connects_free_neighbours_only():
    cells = np.array([list("S.#"), list("#.G")])
    indptr, indices = graph.cell_graph(cells != "#")
    assert indices[indptr[1] : indptr[2]].tolist() == [0, 4]  # (0,1): west and south
    assert indptr[3] == indptr[2]  # (0,2) is a wall: no edges
    assert generators.reachable(cells, (0, 0), (1, 2))
    assert not generators.reachable(np.array([list("S#G")]), (0, 0), (0, 2))


def test_policy_path_follows_the_policy_and_stops_on_a_loop():
    w = problems.load("sutton-cliff")
    east = np.full(w.n_states, 1, dtype=np.int64)  # 0 N, 1 E, 2 S, 3 W
    start = int(w.start_states[0])
    assert policy_path(w, east) == [start, start]  # into the cliff: back to S
    north = np.zeros(w.n_states, dtype=np.int64)
    path = policy_path(w, north, max_steps=2)
    assert len(path) == 3  # two steps up from S
    path = policy_path(w, north)
    assert path[-1] == path[-2]  # bumping the top wall: a loop
    Q = np.zeros((w.n_states, w.n_actions))
    Q[:, 2] = 1.0
    assert library_greedy_path(w, Q) == policy_path(w, np.full(w.n_states, 2, dtype=np.int64))
    with pytest.raises(ValueError, match="policy must hold one integer action per state"):
        policy_path(w, np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match=r"policy actions must be in \[0, 3\]"):
        policy_path(w, np.full(w.n_states, 4))


def test_greedy_path_takes_the_lowest_index_among_exact_ties():
    w = problems.load("sutton-cliff")
    Q = np.zeros((w.n_states, w.n_actions))  # all tied: action 0 (north) everywhere
    assert library_greedy_path(w, Q) == policy_path(w, np.zeros(w.n_states, dtype=np.int64))


def test_random_walk_true_values():
    mdp = examples.random_walk(5)
    assert mdp.state_names == ["left", "A", "B", "C", "D", "E", "right"] and mdp.start[3] == 1.0
    V = dp.exact_values(mdp, np.zeros(mdp.n_states, dtype=np.int64), 1.0)
    np.testing.assert_allclose(V[1:6], np.arange(1, 6) / 6)
