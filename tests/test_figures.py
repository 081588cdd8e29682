"""The figure recipes (rlbook/figures/: the registry, then chapter 2's recipes in ch2.py): the
numbers behind each figure, and what the recipes draw. Each test checks a behaviour the chapter
reports, so a change that breaks the finding fails here before it reaches the notebook. The
primitives the recipes use are tested in their own layer (test_dp.py, test_worlds.py)."""

import math

import numpy as np
import pytest

import rlbook as rl
from rlbook import figures
from rlbook.worlds import problems

pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


@pytest.fixture(scope="module")
def maze():
    return figures.residual_world()  # the chapter's reading: the goal pays 100


@pytest.fixture(scope="module")
def experiment(maze):
    return figures.residual_experiment(maze, residuals=(math.inf, 1.0, 0.01), episodes=45)


@pytest.fixture(scope="module")
def comparison(maze):
    return figures.dp_comparison(maze, episodes=45)


# -- fig 2.3 -----------------------------------------------------------------------------------
def test_three_optimality_models_pick_three_branches():
    choices = figures.optimality_choices(horizon=4, gamma=0.9)
    assert {m: a for m, (a, _) in choices.items()} == {"finite horizon": 0, "discounted": 1, "average reward": 2}
    np.testing.assert_allclose(choices["finite horizon"][1], [4.0, 0.0, 0.0])
    np.testing.assert_allclose(choices["discounted"][1], [16.2, 10 * 0.9**5 / 0.1, 11 * 0.9**6 / 0.1], atol=1e-8)
    np.testing.assert_allclose(choices["average reward"][1], [2.0, 10.0, 11.0], atol=1e-5)


@pytest.mark.parametrize("horizon, branch", [(5, 0), (6, 1), (16, 1), (40, 2)])
def test_finite_horizon_choice_moves_with_the_horizon(horizon, branch):
    assert figures.optimality_choices(horizon=horizon)["finite horizon"][0] == branch


def test_a_large_discount_prefers_the_plus_11_loop():
    assert figures.optimality_choices(gamma=0.95)["discounted"][0] == 2
    assert figures.optimality_choices(gamma=0.5)["discounted"][0] == 0


# -- the policy runner ---------------------------------------------------------------------------
def test_policy_runner_solves_and_truncates(maze):
    runner = figures.PolicyRunner(maze, max_steps=500)
    best = rl.value_iteration(maze, gamma=0.99, residual=1e-10).policy
    steps, reward, reached = runner(best)
    assert reached and steps == len(maze.shortest_path()) - 1 and reward == figures.GOAL_REWARD
    path = runner.path(best)
    assert path[-1] in maze.states_of("G") and len(path) - 1 == steps
    steps, reward, reached = runner(np.zeros(maze.n_states, dtype=np.int64))  # north into the wall
    assert (steps, reward, reached) == (500, 0.0, False)


def test_goal_first_runs_sweep_the_renumbered_maze_and_map_back(maze):
    run = figures.run_value_iteration(maze, episodes=5, order="goal-first")
    plain = figures.run_value_iteration(maze, episodes=5)
    # The final policy is optimal in both numberings; the goal-first sweep gets there sooner.
    assert run.optimal and plain.optimal and run.iterations < plain.iterations
    with pytest.raises(ValueError, match="order must be"):
        figures.run_value_iteration(maze, order="backwards")


# -- figs 2.5-2.6 ------------------------------------------------------------------------------
def test_every_residual_converges_to_the_optimal_policy(experiment):
    for run in experiment.values():
        assert run.converged and run.optimal
        assert run.policy_changes[-1] == 0
        assert run.reached[run.iterations - 1 :].all()  # solved from the last iteration on


def test_the_residual_world_is_the_obstacle_maze_with_the_goal_read_as_100(maze):
    plain = problems.load("random-obstacles-20x20")
    assert maze.rewards.goal == 100.0 and maze.rewards.obstacle == plain.rewards.obstacle == -1.0
    assert np.array_equal(maze.cells, plain.cells)
    assert figures.residual_world(goal=1.0).rewards == plain.rewards


def test_one_sweep_means_one_sweep_per_iteration(experiment, maze):
    run = experiment["one sweep (res=inf)"]
    assert np.all(run.sweeps == 1)
    assert np.all(run.updates == int((~maze.terminal).sum()))


def test_a_small_residual_reaches_the_goal_sooner_and_earns_more(experiment):
    inf, one, small = (experiment[k] for k in ("one sweep (res=inf)", "res=1", "res=0.01"))
    assert small.first_success < one.first_success < inf.first_success
    assert small.reward.sum() > one.reward.sum() > inf.reward.sum()
    assert small.iterations < inf.iterations
    # ... at the price of more value updates
    assert small.updates.sum() > inf.updates.sum()


def test_no_updates_after_convergence(experiment):
    for run in experiment.values():
        assert np.all(run.updates_per_episode[run.iterations :] == 0)
        assert run.updates_per_episode[: run.iterations].sum() == run.updates.sum()


def test_thesis_protocol_from_north_is_the_library_policy_iteration(maze):
    # With a residual at or below 0.1 and the library's start policy, the thesis's protocol is
    # rl.policy_iteration, iteration for iteration.
    mdp = maze.to_mdp()
    for residual in (0.1, 1e-3):
        mine = figures.thesis_policy_iteration(mdp, residual=residual, start="north")
        lib = rl.policy_iteration(mdp, gamma=0.99, residual=residual, change_threshold=0.1, record_policies=True)
        np.testing.assert_array_equal(mine["policy"], lib.history["policy"])
        for key in ("sweeps", "updates", "value_changes", "policy_changes"):
            np.testing.assert_array_equal(mine[key], lib.history[key])
        np.testing.assert_array_equal(mine["V"], lib.V)


def test_large_residuals_wait_until_no_value_moves_by_more_than_0_1_for_two_iterations(experiment):
    run = experiment["one sweep (res=inf)"]
    assert run.policy_changes[-1] == 0 and np.all(run.value_changes[-2:] == 0)
    # The policy stood still earlier too, while values were still moving: the policy alone
    # would have stopped too soon.
    early = np.flatnonzero(run.policy_changes[:-2] == 0)
    assert early.size and np.all(run.value_changes[early] > 0)


def test_the_chosen_reading_pins_the_chapters_numbers(experiment):
    # goal = 100, start from the random policy, maze skipped in the first two episodes.
    one, small = experiment["one sweep (res=inf)"], experiment["res=0.01"]
    assert (one.iterations, one.first_success, one.first_optimal) == (41, 10, 30)
    assert (small.iterations, small.first_success) == (8, 2)
    assert small.failed_episodes == 0 and not small.attempted[:2].any() and small.attempted[2:].all()
    assert small.reward[:2].sum() == 0 and small.best_reward == 100.0
    assert one.start == small.start == "random" and one.skip == 2


@pytest.fixture(scope="module")
def readings():
    return {(row["goal"], row["start"]): row for row in figures.residual_readings()}


def test_readings_of_the_goal_reward_and_the_start_policy(readings):
    every = {key: all(row["matches"].values()) for key, row in readings.items()}
    # The chapter's reading reproduces all four findings; so does a goal of 1000 (the notebook
    # prefers 100 for the scale of the thesis's reward axis); nothing else does.
    assert {key for key, ok in every.items() if ok} == {(100.0, "random"), (1000.0, "random")}
    chosen = readings[(100.0, "random")]
    assert (chosen["res=0.1 iterations"], chosen["res=0.1 first_success"]) == (8, 2)
    assert (chosen["one sweep (res=inf) iterations"], chosen["one sweep (res=inf) first_optimal"]) == (41, 30)
    # The old reading (goal 1 as printed, start from north everywhere): a slow first success.
    old = readings[(1.0, "north")]
    assert (old["res=0.1 iterations"], old["res=0.1 first_success"]) == (25, 24)
    assert not old["matches"]["runs reach the goal from episode 3"]
    # Goal 1 from the random policy: the goal is reached early, but the residual 0.1 takes 13
    # iterations and leaves a policy that is not optimal everywhere (its value errors outweigh 1).
    literal = readings[(1.0, "random")]
    assert literal["res=0.1 iterations"] == 13 and literal["res=0.1 first_success"] == 3
    assert not literal["res=0.1 optimal"]
    # Starting from north everywhere, no goal reward reaches the goal before iteration 12.
    for goal in (10.0, 100.0, 1000.0):
        assert readings[(goal, "north")]["res=0.1 first_success"] == 12


def test_the_reading_holds_on_other_mazes():
    robust = figures.residual_robustness(seeds=range(1, 4))
    for row in robust.values():
        assert row["one sweep (res=inf)"][0] == 41
        iterations, first, optimal = row["res=0.1"]
        assert iterations <= 10 and first <= 3 and optimal
        assert all(optimal for _, _, optimal in row.values())


def test_describe_steps_run_length_encodes():
    run = figures.DPRun(
        label="x",
        method="policy",
        residual=1.0,
        order="state",
        converged=True,
        sweeps=np.ones(4),
        updates=np.ones(4),
        value_changes=np.ones(4),
        policy_changes=np.ones(4),
        policies=np.zeros((4, 2)),
        steps=np.array([9, 9, 5, 5, 5]),
        reward=np.zeros(5),
        reached=np.array([False, False, True, True, True]),
        updates_per_episode=np.zeros(5),
        cpu_time=np.zeros(5),
    )
    assert figures.describe_steps(run) == "1-2: truncated, 3-4: 5"


def test_fig_2_6_can_draw_the_thesiss_cpu_panels(experiment):
    fig = figures.fig_2_6(experiment, cpu=True)
    assert [ax.get_title() for ax in fig.axes] == [rl.plot.PANEL_TITLES[p] for p in figures.ch2.CPU_PANELS]


# -- fig 2.7 -----------------------------------------------------------------------------------
def test_value_iteration_needs_fewer_updates_than_policy_iteration(comparison):
    vi, pi = comparison["value iteration"], comparison["policy iteration"]
    assert vi.updates.sum() * 10 < pi.updates.sum()
    assert vi.optimal and pi.optimal


def test_goal_first_sweeps_let_value_iteration_solve_the_maze_at_once(comparison):
    vi = comparison["value iteration, goal-first sweep"]
    assert vi.first_success == 1 and vi.reached.all()
    assert vi.iterations < comparison["value iteration"].iterations / 3
    assert vi.reward.sum() > comparison["policy iteration, goal-first sweep"].reward.sum()


# -- sweep by sweep (Sutton & Barto's Example 4.1 and Fig 4.1) ------------------------------------
def test_two_array_sweeps_give_sutton_and_bartos_fig_4_1():
    grid = figures.sutton_grid()
    V = figures.sweep_values(grid, 3, method="evaluation")
    live = ~grid.terminal
    assert np.all(V[0] == 0) and np.all(V[1][live] == -1.0)
    state = grid.state_of
    assert V[2][state(0, 1)] == -1.75 and V[2][state(1, 1)] == -2.0  # by hand in the chapter
    assert (V[3][state(0, 1)], V[3][state(0, 2)], V[3][state(0, 3)]) == (-2.4375, -2.9375, -3.0)
    limit = figures.sweep_limit(grid)
    np.testing.assert_allclose([limit[state(0, 1)], limit[state(0, 3)], limit[state(1, 1)]], [-14, -22, -18])
    # Value iteration: V_k = -min(k, distance to the nearest corner).
    Vv = figures.sweep_values(grid, 3, method="value")
    assert (Vv[3][state(0, 1)], Vv[3][state(1, 1)], Vv[3][state(0, 3)]) == (-1.0, -2.0, -3.0)
    # Greedy on V_3 is already optimal with two arrays, not yet in place.
    assert figures.greedy_is_optimal(grid, V[3])
    assert not figures.greedy_is_optimal(grid, figures.sweep_values(grid, 3, in_place=True)[3])


def test_in_place_sweeps_read_the_values_written_earlier_in_the_sweep():
    grid = figures.sutton_grid()
    V1 = figures.sweep_values(grid, 1, in_place=True)[1]
    state = grid.state_of
    assert (V1[state(0, 1)], V1[state(0, 2)], V1[state(0, 3)]) == (-1.0, -1.25, -1.3125)
    with pytest.raises(ValueError, match="method must be one of"):
        figures.sweep_values(grid, 1, method="policy")


def test_fig_sweeps_draws_every_k_with_labelled_colour_bars():
    fig = figures.fig_sweeps(ks=(0, 1, math.inf))
    maps = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in maps] == ["k = 0", "k = 1", "k = inf"] * 2
    bars = [ax for ax in fig.axes if not ax.get_title()]
    assert len(bars) == 2 and all(bar.get_ylabel() == "V_k(s)" for bar in bars)
    assert len(maps[1].texts) >= 14  # the numbers of the 14 states


# -- eq 2.6 ------------------------------------------------------------------------------------
def test_in_place_evaluation_obeys_the_residual_bound():
    world = problems.load("random-obstacles-20x20", slip=(2, 10, 76, 10, 2))
    uniform = np.full((world.n_states, world.n_actions), 0.25)
    rows = figures.evaluation_bound(world, uniform, gamma=0.9, residuals=(1.0, 0.01, 1e-4))
    for _eps, _sweeps, error, bound, thesis_bound in rows:
        assert error <= bound <= thesis_bound
    assert rows[0][2] > rows[1][2] > rows[2][2] > 0  # a smaller residual, a smaller error
    for _eps, _sweeps, loss, bound in figures.greedy_loss(world, gamma=0.9, residuals=(1.0, 0.01)):
        assert 0 <= loss <= bound


# -- fig 2.8 -----------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [1.0, 0.9, 0.5])
def test_batch_td_and_mc_disagree_on_s1_exactly_as_the_thesis_says(gamma):
    data = figures.batch_td_mc(gamma=gamma)
    assert data["Monte Carlo"].V[0] == pytest.approx(0.0, abs=1e-9)
    assert data["TD(0)"].V[0] == pytest.approx(0.75 * (gamma + gamma**2), abs=1e-8)
    np.testing.assert_allclose(data["TD(0)"].V, data["model"], atol=1e-8)
    # both agree where the data leaves no choice: V(s2) is the mean return seen from s2
    assert data["TD(0)"].V[1] == pytest.approx(data["Monte Carlo"].V[1], abs=1e-8)


# -- eq 2.9 and online prediction ----------------------------------------------------------------
@pytest.mark.parametrize("alpha", [0.1, 0.5, 1.0])
def test_learning_rate_weights_and_the_initial_value_sum_to_one(alpha):
    w = figures.learning_rate_weights(alpha, 12)
    assert w.sum() + (1 - alpha) ** 12 == pytest.approx(1.0)
    assert np.all(np.diff(w) <= 0)


def test_online_td_beats_mc_early_on_the_random_walk():
    errors = figures.td_mc_online(td_alphas=(0.1,), mc_alphas=(0.02,), episodes=50, runs=20, seed=1)
    td, mc = errors["TD(0) alpha=0.1"], errors["MC alpha=0.02"]
    assert td[0] == pytest.approx(mc[0])  # the same start, V0 = 0.5
    assert td[50] < mc[50] < td[0]


# -- the cliff ---------------------------------------------------------------------------------
def test_q_learning_takes_the_edge_and_sarsa_the_safe_way():
    world = problems.load("sutton-cliff")
    cmp = figures.cliff_comparison(episodes=300, runs=4, seed=0)
    q_paths = [rl.greedy_path(world, q) for q in cmp["Q-learning"].Q]
    assert all(len(p) - 1 == 13 for p in q_paths)  # along the edge
    assert cmp["SARSA"].reward.sum() > cmp["Q-learning"].reward.sum()  # but SARSA earns more online


# -- the recipes draw --------------------------------------------------------------------------
def test_recipes_return_figures(experiment, comparison):
    assert fig_2_5_labels(figures.fig_2_5(experiment))
    assert len(figures.fig_2_5(experiment).axes) == 3
    assert len(figures.fig_2_6(experiment).axes) == 6
    assert len(figures.fig_2_7(comparison).axes) == 6
    assert len(figures.fig_2_8().axes) == 3
    assert len(figures.fig_2_3(horizons=range(1, 8), gammas=[0.5, 0.9]).axes) == 6
    assert len(figures.fig_learning_rate_weights().axes) == 1


def fig_2_5_labels(fig):
    return all(ax.get_ylabel() and ax.get_xlabel() for ax in fig.axes)


def test_fig_2_5_plots_each_runs_counts_per_iteration(experiment):
    fig = figures.fig_2_5(experiment)
    # the thesis's last iterations (7 and 42) are marked for comparison
    assert sorted({line.get_xdata()[0] for line in fig.axes[0].lines if line.get_linestyle() == ":"}) == [7, 42]
    for ax, key in zip(fig.axes, ("updates", "value_changes", "policy_changes")):
        lines = [line for line in ax.lines if line.get_label() in experiment]  # not the dots and markers
        assert [line.get_label() for line in lines] == list(experiment)
        for line, run in zip(lines, experiment.values()):
            np.testing.assert_array_equal(line.get_ydata(), getattr(run, key))


def test_fig_2_6_draws_the_episode_records_with_the_learning_curve_panels(experiment):
    fig = figures.fig_2_6(experiment)
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == [rl.plot.PANEL_TITLES[p] for p in figures.ch2.EPISODE_PANELS]
    by_title = dict(zip(titles, fig.axes))
    reward = by_title["Reward per episode"]
    for line, run in zip(reward.lines, experiment.values()):
        np.testing.assert_array_equal(line.get_ydata(), run.reward)
    for line, run in zip(by_title["Accumulated value updates"].lines, experiment.values()):
        np.testing.assert_array_equal(line.get_ydata(), np.cumsum(run.updates_per_episode))
    assert {ax.get_title() for ax in fig.axes if ax.get_yscale() in ("log", "symlog")} == {
        rl.plot.PANEL_TITLES[p] for p in figures.ch2.LOG_PANELS
    }
    assert all(ax.get_ylabel() for ax in fig.axes)  # every panel says what it counts
    assert fig.get_suptitle().startswith("Fig 2.6")
    # The last DP iteration is marked on the accumulated updates.
    dots = by_title["Accumulated value updates"].collections[-1].get_offsets()
    np.testing.assert_array_equal(dots[:, 0], [run.iterations for run in experiment.values()][-1:])
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == list(experiment)


def test_fig_2_7_dashes_the_goal_first_sweeps_and_colours_by_method(comparison):
    fig = figures.fig_2_7(comparison)
    lines = fig.axes[0].lines
    assert [line.get_label() for line in lines] == list(comparison)
    for line, label in zip(lines, comparison):
        assert line.get_linestyle() == ("--" if "goal-first" in label else "-")
        assert line.get_color() == ("tab:red" if label.startswith("value") else "tab:blue")


# -- the registry ------------------------------------------------------------------------------
def test_figure_registry():
    # Chapter 2's recipes (other chapters' modules register theirs in the same registry).
    assert {key for key in figures.FIGURES if key.startswith("2.")} == {"2.3", "2.5", "2.6", "2.7", "2.8"}
    assert figures.FIGURES["2.5"] is figures.fig_2_5
    assert len(figures.figure("2.8").axes) == 3  # what `rlbook figure 2.8` draws
    with pytest.raises(ValueError, match="2.5"):
        figures.figure("9.9")


def test_recipe_registers_and_refuses_a_second_recipe_for_a_number(monkeypatch):
    monkeypatch.setattr(figures, "FIGURES", dict(figures.FIGURES))  # restored after the test

    @figures.recipe("10.2")
    def fig_10_2(scale=1):
        """Fig 10.2: a test recipe
        over two lines.

        Details."""
        return scale

    assert figures.figure("10.2", scale=3) == 3
    with pytest.raises(ValueError, match="already has a recipe"):
        figures.recipe("10.2")(lambda: None)
    listed = figures.listing()
    keys = list(listed)
    assert keys[-1] == "10.2"  # thesis order, not string order ("10.2" < "2.8" as strings)
    assert keys == sorted(keys, key=lambda k: tuple(int(p) for p in k.split(".")))
    assert listed["10.2"] == "Fig 10.2: a test recipe over two lines."


def test_moved_primitives_stay_importable_from_figures():
    assert figures.exact_values is rl.dp.exact_values
    assert figures.random_walk is rl.worlds.examples.random_walk
    assert figures.reorder_states is rl.worlds.graph.reorder_states
    assert figures.goal_first_order is rl.worlds.graph.goal_first_order
