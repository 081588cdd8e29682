"""Live panels: a slider move recomputes once, with the new value, and the figure shows the new
numbers (its artists are updated in place); the figure reaches a browser."""

import importlib.util
from pathlib import Path

import ipywidgets
import numpy as np
import pytest
from matplotlib.colors import to_rgba

import rlbook as rl
from rlbook import figures, widgets
from rlbook.worlds.examples import batch_example, optimality_example


@pytest.fixture(scope="module")
def world():
    return rl.problems.load("random-obstacles-20x20")


@pytest.fixture(scope="module")
def cliff():
    return rl.problems.load("sutton-cliff")


def count_computes(panel):
    """Wrap the panel's compute so the test sees every call and its slider values."""
    calls = []
    compute = panel.compute
    panel.compute = lambda **v: calls.append(v) or compute(**v)
    return calls


def arrow_directions(quiver):
    return np.column_stack([np.ravel(quiver.U), np.ravel(quiver.V)])


# -- the framework -------------------------------------------------------------------------------
def test_a_panel_is_sliders_a_figure_and_a_status_line(world):
    panel = widgets.dp_panel(world, gamma=0.9)
    assert isinstance(panel, widgets.LivePanel)
    assert set(panel.controls) == {"gamma", "residual"}
    assert isinstance(panel.controls["gamma"], ipywidgets.FloatSlider)
    assert isinstance(panel.controls["residual"], ipywidgets.FloatLogSlider)
    assert panel.values() == {"gamma": 0.9, "residual": pytest.approx(1e-3)}
    assert panel.view in panel.widget.children and panel.status in panel.widget.children


def test_update_with_values_moves_the_slider_and_recomputes_once(world):
    panel = widgets.dp_panel(world, method="policy", gamma=0.99)
    before = panel.data
    calls = count_computes(panel)
    panel.update(residual=0.1)
    assert panel.controls["residual"].value == pytest.approx(0.1)
    assert len(calls) == 1 and calls[0]["residual"] == pytest.approx(0.1)
    after = panel.data
    assert after.sweeps < before.sweeps  # a looser residual: fewer evaluation sweeps
    # The right panel plots the new history; the status line reports the new counts.
    value_line, policy_line = panel.figure.axes[1].lines
    np.testing.assert_array_equal(value_line.get_ydata(), after.history["value_changes"])
    np.testing.assert_array_equal(policy_line.get_ydata(), after.history["policy_changes"])
    assert f"{after.sweeps} sweeps, {after.iterations} iterations" in panel.status.value


def test_canvas_embeds_no_broken_image(world):
    # ipympl writes the embedded PNG without its "data:" prefix when a figure is drawn before it
    # is displayed; a browser then shows an empty 0x0 canvas. The panels must not embed that.
    panel = widgets.dp_panel(world)
    url = getattr(panel.view, "_data_url", None)
    assert url is None or url.startswith("data:image/png;base64,")


# -- chapter 2 -----------------------------------------------------------------------------------
def test_gamma_slider_recomputes_values_and_policy(world):
    panel = widgets.dp_panel(world, gamma=0.9)
    before = panel.data
    heat = panel.figure.axes[0].images[1]
    arrows = panel.figure.axes[0].collections[-1]
    directions_before = arrow_directions(arrows)
    calls = count_computes(panel)
    panel.controls["gamma"].value = 0.5  # what a user's slider move does
    assert len(calls) == 1 and calls[0]["gamma"] == 0.5
    after = panel.data
    assert not np.allclose(before.V, after.V)
    np.testing.assert_array_equal(after.V, rl.value_iteration(world, gamma=0.5, residual=1e-3).V)
    # The maze heatmap and arrows show the new values and policy: the same artists, updated in place.
    assert panel.figure.axes[0].images[1] is heat and panel.figure.axes[0].collections[-1] is arrows
    np.testing.assert_allclose(heat.get_array().compressed(), rl.plot.state_grid(world, after.V).compressed())
    np.testing.assert_allclose(
        arrow_directions(arrows), np.column_stack(rl.plot.greedy_arrows(world, after.policy)[2:])
    )
    assert not np.array_equal(before.policy, after.policy)
    assert not np.allclose(arrow_directions(arrows), directions_before)


def test_optimality_panel_follows_the_horizon_and_gamma():
    mdp = optimality_example()
    panel = widgets.optimality_panel(mdp, horizon=4, gamma=0.9)
    finite = panel.figure.axes[0]
    assert finite.get_title() == "finite horizon: a0"
    panel.update(horizon=6)  # six steps: the +10 branch pays first
    data = figures.optimality_choices(mdp=mdp, horizon=6, gamma=0.9)
    assert finite.get_title() == "finite horizon: a1"
    np.testing.assert_allclose([bar.get_height() for bar in finite.patches], data["finite horizon"][1])
    assert [bar.get_facecolor() for bar in finite.patches] == [
        to_rgba(c) for c in ("tab:gray", "tab:green", "tab:gray")
    ]
    panel.update(gamma=0.5)
    assert panel.figure.axes[1].get_title() == "discounted: a0"
    assert panel.status.value == "finite horizon: a1, discounted: a0, average reward: a2"


def test_td_mc_panel_shows_the_batch_estimates_for_the_new_gamma():
    panel = widgets.td_mc_panel(batch_example(), gamma=1.0)
    td_bars, mc_bars = panel.figure.axes[0].containers
    assert td_bars[0].get_height() == pytest.approx(1.5, abs=1e-8)  # 0.75 * (1 + 1)
    panel.controls["gamma"].value = 0.5
    assert td_bars[0].get_height() == pytest.approx(0.75 * (0.5 + 0.25), abs=1e-8)
    assert mc_bars[0].get_height() == pytest.approx(0.0, abs=1e-9)  # the one return seen from s1
    np.testing.assert_allclose(
        [bar.get_height() for bar in td_bars], figures.batch_td_mc(gamma=0.5)["TD(0)"].V, atol=1e-8
    )
    assert panel.status.value == "V(s1): TD 0.5625, MC 0.0000"


def test_control_panel_reruns_the_cliff_comparison_with_the_new_alpha(cliff):
    panel = widgets.control_panel(cliff, alpha=0.5, episodes=60, runs=3)
    curve = panel.figure.axes[0]
    before = [line.get_ydata().copy() for line in curve.lines]
    calls = count_computes(panel)
    panel.update(alpha=0.2)
    assert len(calls) == 1 and calls[0]["alpha"] == 0.2
    cmp = figures.cliff_comparison(alpha=0.2, gamma=1.0, epsilon=0.1, episodes=60, runs=3, seed=0, world=cliff)
    for line, old, (name, res) in zip(curve.lines, before, cmp.items()):
        mean = res.mean("reward")
        np.testing.assert_allclose(line.get_ydata(), np.convolve(mean, np.ones(10) / 10, mode="valid"))
        assert not np.allclose(line.get_ydata(), old), name
    # Each maze shows the new run 0: its greedy path and its greedy actions.
    for ax, res in zip(panel.figure.axes[1:], cmp.results.values()):
        rc = cliff.coords[rl.greedy_path(cliff, res.Q[0])]
        np.testing.assert_array_equal(ax.lines[0].get_xdata(), rc[:, 1])
        np.testing.assert_array_equal(ax.lines[0].get_ydata(), rc[:, 0])
        np.testing.assert_allclose(
            arrow_directions(ax.collections[-1]),
            np.column_stack(rl.plot.greedy_arrows(cliff, res.greedy_policy(0))[2:]),
        )


# -- chapter 1 -----------------------------------------------------------------------------------
def test_first_agent_panel_follows_epsilon():
    world = rl.problems.load("sutton-dyna-maze")
    panel = widgets.first_agent_panel(world, episodes=20, runs=4)
    line = panel.figure.axes[0].lines[0]
    before = line.get_ydata().copy()
    panel.update(epsilon=1.0)  # the random walker: far more steps per episode
    res = panel.data["result"]
    np.testing.assert_array_equal(line.get_ydata(), res.mean("steps"))
    assert line.get_ydata().mean() > before.mean()
    assert panel.data["paths"] == [rl.greedy_path(world, q) for q in res.Q]
    assert f"of {res.runs} runs end with a shortest greedy path (14 steps)" in panel.status.value


# -- the latency benchmarks (benchmarks/sliders.py, outside the package) --------------------------
def load_benchmark_sliders():
    path = Path(__file__).resolve().parent.parent / "benchmarks" / "sliders.py"
    spec = importlib.util.spec_from_file_location("benchmark_sliders", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_benchmark_hooks_time_every_slider_move_of_a_real_panel():
    sliders = load_benchmark_sliders()
    assert not hasattr(widgets, "BENCHMARK_DEMOS")  # benchmarks are not part of the library
    assert all(callable(demo) for demo in sliders.BENCHMARK_DEMOS.values())
    seen = []

    def make_panel():
        panel = widgets.td_mc_panel(batch_example())
        compute = panel.compute
        panel.compute = lambda **v: seen.append(v["gamma"]) or compute(**v)
        return panel

    compute, draw = sliders.time_panel(make_panel, [{"gamma": 0.5}, {"gamma": 0.9}, {"gamma": 0.7}])
    assert seen == [0.5, 0.9, 0.7]  # one recompute per move, in order
    assert 0 < compute < 1 and 0 < draw < 1
