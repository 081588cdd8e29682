"""Plots: they draw what they are given (counted in the returned artists), without pyplot state."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from matplotlib.quiver import Quiver

from rlbook import plot, stats
from rlbook.worlds import GridWorld, problems

SMALL = "S.#\n.oG\n.AC"  # 8 states, 2 of them terminal (G = 4, A = 6)


pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


@pytest.fixture
def world():
    return GridWorld.from_text(SMALL)


def quivers(ax):
    return [c for c in ax.collections if isinstance(c, Quiver)]


def test_policy_arrows_one_per_non_terminal_state(world):
    policy = np.array([1, 2, 0, 1, 0, 3, 2, 1])  # an action for every state
    ax = plot.policy_arrows(world, policy)
    (q,) = quivers(ax)
    # terminal states and the cliff cell (the agent never stays there) get no arrow
    assert q.N == world.n_states - int(world.terminal.sum()) - 1 == 5
    # the arrow at the start (state 0) points east: +x in data coordinates
    assert (q.X[0], q.Y[0], q.U[0], q.V[0]) == (0.0, 0.0, 1.0, 0.0)


def test_q_table_draws_every_tied_greedy_action(world):
    Q = np.zeros((world.n_states, 4))
    Q[0] = [1, 1, 0, 1]  # three tied maxima
    Q[1] = [0, 2, 0, 0]  # one
    Q[2] = [0.5, 0.5, 0.5, 0.5]  # four
    Q[3] = [-1, -3, -1, -2]  # two
    ax = plot.maze(world, policy=Q)
    # state 5 is all zero (four ties); the terminal states 4 and 6 and the cliff cell 7 get none
    assert quivers(ax)[0].N == 3 + 1 + 4 + 2 + 4


def test_eight_action_arrows_are_unit_length():
    w = GridWorld.from_text("S..\n...\n..G", actions=8)
    ax = plot.maze(w, policy=np.full(w.n_states, 1))  # NE everywhere
    q = quivers(ax)[0]
    np.testing.assert_allclose(np.hypot(q.U, q.V), 1.0)
    np.testing.assert_allclose(q.V, -np.sqrt(0.5))  # up the page = row - 1


def test_values_heatmap_masks_walls_and_terminals_and_adds_a_colorbar(world):
    V = np.arange(world.n_states, dtype=float)
    ax = plot.value_heatmap(world, V)
    assert len(ax.images) == 2 and len(ax.figure.axes) == 2  # cells, heatmap; colorbar axes
    heat = ax.images[1].get_array()
    assert heat.mask[0, 2] and heat.mask[1, 2] and heat.mask[2, 1]  # wall, G, A
    assert heat[1, 1] == V[world.state_of(1, 1)]


def test_trajectory_line_goes_through_the_cells(world):
    states = [world.state_of(0, 0), world.state_of(1, 0), world.state_of(1, 1), world.state_of(1, 2)]
    ax = plot.trajectory(world, states)
    line = ax.lines[0]
    assert list(line.get_xdata()) == [0, 0, 1, 2] and list(line.get_ydata()) == [0, 1, 1, 1]


def test_legend_lists_the_cell_types_present(world):
    ax = plot.maze(world)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["start", "wall", "goal", "obstacle (penetrative)", "abyss (terminal)", "cliff (back to start)"]
    assert any(t.get_text() == "S" for t in ax.texts)


def test_drawing_into_a_given_ax_leaves_the_current_figure_alone(world):
    fig, ax = plt.subplots()
    current = plt.figure()  # now pyplot's current figure
    returned = plot.maze(world, ax=ax, values=np.zeros(world.n_states), policy=np.zeros(8, int), title="t")
    assert returned is ax and ax.get_title() == "t"
    assert current.axes == [] and plt.gcf() is current


def test_plot_input_errors(world):
    with pytest.raises(ValueError, match=r"values must have shape \(8,\)"):
        plot.maze(world, values=np.zeros(5))
    with pytest.raises(ValueError, match=r"policy must hold actions in \[0, 3\]"):
        plot.maze(world, policy=np.full(8, 4))
    with pytest.raises(ValueError, match="policy must have shape"):
        plot.maze(world, policy=np.zeros((8, 3)))
    with pytest.raises(TypeError, match="world must be a GridWorld"):
        plot.maze(world.to_mdp())


def test_a_large_maze_is_drawn_with_a_few_artists():
    w = problems.load("random-100x100")
    Q = np.random.default_rng(0).random((w.n_states, w.n_actions))
    ax = plot.maze(w, values=Q.max(axis=1), policy=Q)
    assert len(ax.images) == 2 and len(quivers(ax)) == 1 and quivers(ax)[0].N == w.n_states - 1
    assert len(ax.patches) == 0 and len(ax.texts) <= 2


# -- learning curves -----------------------------------------------------------------------------


def _curves():
    rng = np.random.default_rng(1)
    return {
        "Q-learning": dict(
            reward=rng.normal(size=(4, 30)), steps=rng.integers(10, 50, (4, 30)), cpu_time=rng.random((4, 30))
        ),
        "SARSA": dict(
            reward=rng.normal(size=(4, 30)), steps=rng.integers(10, 50, (4, 30)), cpu_time=rng.random((4, 30))
        ),
    }


def _five_runs():
    rng = np.random.default_rng(5)
    return {"Q-learning": dict(reward=rng.normal(size=(5, 30)), steps=rng.integers(10, 50, (5, 30)),
                               cpu_time=rng.random((5, 30)))}  # fmt: skip


def test_learning_curves_six_panels_means_and_bands():
    curves = _curves()
    fig = plot.learning_curves(curves)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in axes] == [
        "Reward per episode",
        "Accumulated reward",
        "Steps per episode",
        "Accumulated steps",
        "CPU time per episode [s]",
        "Accumulated CPU time [s]",
    ]
    reward_ax, cum_reward_ax = axes[0], axes[1]
    q_line = reward_ax.lines[0]
    np.testing.assert_allclose(q_line.get_ydata(), curves["Q-learning"]["reward"].mean(axis=0))
    np.testing.assert_allclose(
        cum_reward_ax.lines[0].get_ydata(), np.cumsum(curves["Q-learning"]["reward"], axis=1).mean(axis=0)
    )
    # 4 runs: too few for an interval, so no band, and the title says why
    assert sum(isinstance(c, PolyCollection) for c in reward_ax.collections) == 0
    assert "no band: 4 runs are too few" in fig.get_suptitle()
    five = _five_runs()
    fig5 = plot.learning_curves(five)
    (band,) = [c for c in fig5.axes[0].collections if isinstance(c, PolyCollection)]
    _, low, high = stats.band(five["Q-learning"]["reward"])
    vertices = band.get_paths()[0].vertices
    np.testing.assert_allclose(vertices[1:31, 1], low)  # the lower edge, episode by episode
    assert fig5.get_suptitle() == "Learning curves: mean of 5 runs (band: 95 % interval of the mean)"
    titled = plot.learning_curves(_curves(), title="mine")
    assert any("no band: 4 runs" in t.get_text() for t in titled.axes[0].texts)
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["Q-learning", "SARSA"]


def test_learning_curves_no_spread_smoothing_and_given_axes():
    curves = {"const": dict(reward=np.ones((3, 10)), steps=np.arange(10.0)[None, :].repeat(3, 0))}
    fig, axes = plt.subplots(1, 2)
    out = plot.learning_curves(curves, axes=axes, panels=("reward", "steps"), spread=None, smooth=3)
    assert out is fig
    assert not any(isinstance(c, PolyCollection) for ax in axes for c in ax.collections)
    np.testing.assert_allclose(axes[0].lines[0].get_ydata(), 1.0)
    # trailing mean over 3 episodes (fewer at the start) of 0, 1, 2, ...
    np.testing.assert_allclose(axes[1].lines[0].get_ydata()[:4], [0, 0.5, 1, 2])


def test_learning_curves_accept_result_objects_and_single_runs():
    class Result:
        reward = np.array([1.0, 2.0, 3.0])

    fig = plot.learning_curves({"one": Result()}, panels=("cum_reward",))
    np.testing.assert_allclose(fig.axes[0].lines[0].get_ydata(), [1, 3, 6])


def test_learning_curves_log_panels_line_styles_and_layout():
    curves = _curves()
    fig = plot.learning_curves(
        curves,
        panels=("reward", "steps", "cum_steps"),
        log=("steps", "cum_steps"),
        styles={"SARSA": {"linestyle": "--", "linewidth": 3}},
        colors=["k", "r"],
        ncols=3,
        figsize=(9, 3),
    )
    axes = fig.axes
    assert len(axes) == 3 and tuple(fig.get_size_inches()) == (9, 3)
    assert len({ax.get_position().y0 for ax in axes}) == 1  # one row of three
    assert [ax.get_yscale() for ax in axes] == ["linear", "log", "log"]
    q, sarsa = axes[0].lines
    assert (q.get_linestyle(), q.get_linewidth(), q.get_color()) == ("-", 1.4, "k")
    assert (sarsa.get_linestyle(), sarsa.get_linewidth(), sarsa.get_color()) == ("--", 3, "r")
    with pytest.raises(ValueError, match="log must be one of"):
        plot.learning_curves(curves, panels=("reward",), log=("steps",))


def test_learning_curve_errors():
    with pytest.raises(ValueError, match="panels must be one of"):
        plot.learning_curves(_curves(), panels=("rewards",))
    with pytest.raises(ValueError, match="spread must be one of"):
        plot.learning_curves(_curves(), spread="var")
    with pytest.raises(ValueError, match=r"curves\['x'\] has no 'steps'"):
        plot.learning_curves({"x": dict(reward=np.zeros((2, 3)))}, panels=("steps",))
    with pytest.raises(ValueError, match="axes must hold at least 6"):
        plot.learning_curves(_curves(), axes=plt.subplots(1, 2)[1])
    with pytest.raises(ValueError, match="smooth must be an integer"):
        plot.learning_curves(_curves(), smooth=0)


def test_learning_curves_label_every_axis_and_say_what_the_line_is():
    fig = plot.learning_curves(_curves())
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in axes] == [plot.PANEL_YLABELS[p] for p in plot.PANELS]
    assert all(ax.get_xlabel() == "episode" for ax in axes)
    assert (
        fig.get_suptitle()
        == "Learning curves: mean of 4 runs (no band: 4 runs are too few for an interval (at least 5))"
    )
    std = plot.learning_curves(_five_runs(), spread="std")
    assert std.get_suptitle() == "Learning curves: mean of 5 runs (band: \u00b1 1 standard deviation)"
    assert plot.learning_curves(_curves(), spread="sem", title="mine").get_suptitle() == "mine"


def test_learning_curves_put_the_smoothing_window_in_the_legend():
    (legend,) = plot.learning_curves(_curves(), smooth=10).legends
    assert legend.get_title().get_text() == "per-episode panels: trailing mean over 10 episodes"
    (legend,) = plot.learning_curves(_curves()).legends
    assert legend.get_title().get_text() == ""


def test_learning_curves_say_when_a_panel_is_clipped():
    curves = {"a": dict(reward=np.array([[-900.0, -400.0, -120.0, -20.0, -15.0]]))}
    fig = plot.learning_curves(curves, panels=("reward",), ylim={"reward": (-150, 0)})
    ax = fig.axes[0]
    assert ax.get_ylim() == (-150, 0)
    (note,) = ax.texts
    assert note.get_text() == "clipped at -150: 2 points below (extreme -900)"
    np.testing.assert_array_equal(ax.collections[-1].get_offsets(), [[1, -150], [2, -150]])
    unclipped = plot.learning_curves(curves, panels=("reward",), ylim={"reward": (-1000, 0)})
    assert not unclipped.axes[0].texts
    with pytest.raises(ValueError, match="ylim must be one of"):
        plot.learning_curves(curves, panels=("reward",), ylim={"steps": (0, 1)})


def test_cpu_panels_that_show_timer_noise_become_update_counts():
    rng = np.random.default_rng(0)
    noisy = {
        "fast": dict(
            reward=np.zeros((2, 20)),
            steps=np.full((2, 20), 30),
            cpu_time=rng.random((2, 20)) * 2e-5,
            updates=np.full((2, 20), 30),
        )
    }
    fig = plot.learning_curves(noisy)
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert axes[4].get_title().startswith("Value updates per episode\n(in place of CPU time:")
    assert axes[5].get_title().startswith("Accumulated value updates")
    assert axes[4].get_ylabel() == "value updates per episode"
    np.testing.assert_allclose(axes[5].lines[0].get_ydata(), np.arange(1, 21) * 30)
    # Real CPU times, or no update counts to show instead, or cpu_noise=None: CPU time it is.
    slow = {"slow": dict(noisy["fast"], cpu_time=np.full((2, 20), 0.01))}
    assert plot.learning_curves(slow).axes[4].get_title() == "CPU time per episode [s]"
    bare = {"bare": {k: v for k, v in noisy["fast"].items() if k != "updates"}}
    assert plot.learning_curves(bare).axes[4].get_title() == "CPU time per episode [s]"
    assert plot.learning_curves(noisy, cpu_noise=None).axes[4].get_title() == "CPU time per episode [s]"


def test_a_log_panel_with_zeros_gets_a_symlog_axis():
    curves = {"a": dict(updates=np.array([[400.0, 400.0, 0.0, 0.0]]), steps=np.array([[10.0, 20.0, 30.0, 40.0]]))}
    fig = plot.learning_curves(curves, panels=("updates", "steps"), log=("updates", "steps"))
    assert [ax.get_yscale() for ax in fig.axes] == ["symlog", "log"]


def test_credit_assignment_curves():
    lam = 0.9
    n = np.arange(1, 21)
    ax = plot.credit_assignment({"lambda=0.9": (1 - lam) * lam ** (n - 1)})
    np.testing.assert_allclose(ax.lines[0].get_xdata(), n)


@pytest.mark.timeout(120)
def test_a_comparisons_plot_returns_a_figure_that_a_script_can_save(tmp_path):
    # issue 21: in a plain script `cmp.plot()` showed nothing; it returns the Figure, and its
    # docstring says how to save or show it.
    from matplotlib.figure import Figure

    import rlbook as rl

    world = rl.GridWorld.from_text("S..\n..G")
    agents = {"Q": rl.QLearning(explore=rl.EpsilonGreedy(0.1)), "S": rl.Sarsa(explore=rl.EpsilonGreedy(0.1))}
    cmp = rl.compare(world, agents, episodes=5, runs=3, seed=0, backend="reference", progress=False)
    fig = cmp.plot()
    assert isinstance(fig, Figure) and len([ax for ax in fig.axes if ax.lines]) == 6
    fig.savefig(tmp_path / "curves.png")
    assert (tmp_path / "curves.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert isinstance(cmp["Q"].plot(), Figure)
    for method in (rl.Comparison.plot, rl.RunResult.plot):
        assert "savefig" in method.__doc__ and "plt.show()" in method.__doc__


# A plain script that draws a figure and neither saves nor shows it: under Agg nothing could appear,
# and before issue 21 nothing said so. Run as a script runs (no pytest, no IPython in the child).
UNSHOWN_SCRIPT = """
import sys
import numpy as np
from rlbook import plot
curves = {"a": dict(reward=np.ones((2, 4)), steps=np.ones((2, 4)), cpu_time=np.ones((2, 4)))}
fig = plot.learning_curves(curves)
if sys.argv[1] == "save":
    fig.savefig(sys.argv[2])
"""


@pytest.mark.timeout(180)
@pytest.mark.parametrize("mode", ["drop", "save"])
def test_a_script_that_never_shows_its_figure_is_told_how(tmp_path, mode):
    import os
    import subprocess
    import sys

    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, "-c", UNSHOWN_SCRIPT, mode, str(tmp_path / "c.png")],
        capture_output=True, text=True, timeout=150, env=env,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    if mode == "drop":
        assert "never shown or saved" in proc.stderr and "fig.savefig(" in proc.stderr and "'Agg'" in proc.stderr
    else:
        assert "never shown" not in proc.stderr and (tmp_path / "c.png").exists()


def test_tied_greedy_actions_are_named_in_the_mazes_legend():
    import rlbook as rl

    world = rl.GridWorld.from_text("S..\n..G")
    Q = np.zeros((world.n_states, world.n_actions))
    texts = [t.get_text() for t in plot.maze(world, policy=Q).get_legend().get_texts()]
    assert "several arrows: tied greedy actions" in texts
    single = np.argmax(np.arange(world.n_actions)[None, :] * np.ones((world.n_states, 1)), axis=1)
    texts = [t.get_text() for t in plot.maze(world, policy=single).get_legend().get_texts()]
    assert "several arrows: tied greedy actions" not in texts
