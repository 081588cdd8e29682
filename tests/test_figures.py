"""The figure recipes (rlbook/figures/: the registry, then chapter 2's recipes in ch2.py): the
numbers behind each figure, and what the recipes draw. Each test checks a behaviour the chapter
reports, so a change that breaks the finding fails here before it reaches the notebook. The
primitives the recipes use are tested in their own layer (test_dp.py, test_worlds.py)."""

import math

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import rlbook as rl  # noqa: E402
from rlbook import figures  # noqa: E402
from rlbook.worlds import problems  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def maze():
    return problems.load("random-obstacles-20x20")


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
    assert reached and steps == len(maze.shortest_path()) - 1 and reward == 1.0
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
    assert len(figures.fig_2_5(experiment).axes) == 3
    assert len(figures.fig_2_6(experiment).axes) == 6
    assert len(figures.fig_2_7(comparison).axes) == 6
    assert len(figures.fig_2_8().axes) == 3
    assert len(figures.fig_2_3(horizons=range(1, 8), gammas=[0.5, 0.9]).axes) == 6
    assert len(figures.fig_learning_rate_weights().axes) == 1


def test_fig_2_5_plots_each_runs_counts_per_iteration(experiment):
    fig = figures.fig_2_5(experiment)
    for ax, key in zip(fig.axes, ("updates", "value_changes", "policy_changes")):
        lines = ax.lines[::2]  # each run: its line, then the dot on its last iteration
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
    assert {ax.get_title() for ax in fig.axes if ax.get_yscale() == "log"} == {
        rl.plot.PANEL_TITLES[p] for p in figures.ch2.LOG_PANELS
    }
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
    assert set(figures.FIGURES) == {"2.3", "2.5", "2.6", "2.7", "2.8"}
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
    assert list(listed)[-2:] == ["2.8", "10.2"]  # thesis order, not string order
    assert listed["10.2"] == "Fig 10.2: a test recipe over two lines."


def test_moved_primitives_stay_importable_from_figures():
    assert figures.exact_values is rl.dp.exact_values
    assert figures.random_walk is rl.worlds.examples.random_walk
    assert figures.reorder_states is rl.worlds.graph.reorder_states
    assert figures.goal_first_order is rl.worlds.graph.goal_first_order
