"""Live panels: a slider move recomputes once, with the new value, and the figure shows the new
numbers (its artists are updated in place); the figure reaches a browser."""

import importlib.util
from pathlib import Path

import ipywidgets
import numpy as np
import pytest
from matplotlib.collections import FillBetweenPolyCollection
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
    # The right panels plot the new history; the status line reports the new counts.
    value_line, policy_line = (dp_axis(panel, key).lines[0] for key in ("values moved", "actions changed"))
    np.testing.assert_array_equal(value_line.get_ydata(), after.value_changes)
    np.testing.assert_array_equal(policy_line.get_ydata(), after.policy_changes)
    assert f"{after.sweeps} sweeps, {after.iterations} iterations" in panel.status.value


def test_canvas_embeds_no_broken_image(world):
    # ipympl writes the embedded PNG without its "data:" prefix when a figure is drawn before it
    # is displayed; a browser then shows an empty 0x0 canvas. The panels must not embed that.
    panel = widgets.dp_panel(world)
    url = getattr(panel.view, "_data_url", None)
    assert url is None or url.startswith("data:image/png;base64,")


# -- chapter 2 (rlbook/widgets/ch2.py) ------------------------------------------------------------
# Each slider of a chapter-2 panel must change what is on screen: the plotted data or the status line.


def dp_axis(panel, label):
    """The axes of a DP panel whose y label starts with ``label`` (the right-hand count plots)."""
    (ax,) = [ax for ax in panel.figure.axes if ax.get_ylabel().startswith(label)]
    return ax


def sweep_view(panel):
    """Copies of what the sweep panel shows: both heatmaps, their numbers and arrows, the status."""
    maps = [ax for ax in panel.figure.axes if ax.images]
    return {
        "heat": [ax.images[1].get_array().filled(np.nan).copy() for ax in maps],
        "numbers": [[t.get_text() for t in ax.texts if t.get_visible()] for ax in maps],
        "arrows": [arrow_directions(ax.collections[-1]).copy() for ax in maps],
        "titles": [ax.get_title() for ax in maps],
        "status": panel.status.value,
    }


def test_sweep_panel_shows_the_values_and_greedy_actions_after_k_sweeps():
    panel = widgets.sweep_panel(k=1)
    assert set(panel.controls) == {"k", "in_place"} and not panel.controls["k"].continuous_update
    grid = figures.sutton_grid()
    maps = [ax for ax in panel.figure.axes if ax.images]
    assert len(maps) == 2 and all(ax.images[1].colorbar.ax.get_ylabel() == "V_k(s)" for ax in maps)
    before = sweep_view(panel)
    calls = count_computes(panel)
    panel.controls["k"].value = 3  # a slider move
    assert len(calls) == 1 and calls[0] == {"k": 3, "in_place": False}
    after = sweep_view(panel)
    for key in ("numbers", "titles", "status"):
        assert after[key] != before[key], key
    for key in ("heat", "arrows"):
        assert not _same(after[key], before[key]), key
    # What is drawn is the library's sweeps: Sutton & Barto's -2.44 next to a corner after 3 sweeps.
    V3 = figures.sweep_values(grid, 3)[3]
    np.testing.assert_allclose(maps[0].images[1].get_array().compressed(), rl.plot.state_grid(grid, V3).compressed())
    assert "-2.44" in after["numbers"][0] and after["titles"][0].endswith("k = 3")
    assert "greedy policy optimal: yes (evaluation), yes (value iteration)" in after["status"]
    np.testing.assert_allclose(
        arrow_directions(maps[0].collections[-1]),
        np.column_stack(rl.plot.greedy_arrows(grid, rl.dp.q_from_v(grid.to_mdp(), V3, 1.0))[2:]),
    )


def test_sweep_panel_toggle_switches_between_two_arrays_and_in_place():
    panel = widgets.sweep_panel(k=3)
    before = sweep_view(panel)
    panel.controls["in_place"].value = True
    after = sweep_view(panel)
    assert not _same(after["heat"], before["heat"]) and after["status"] != before["status"]
    assert "(in place)" in after["status"] and "no (evaluation)" in after["status"]
    # At k = 0 both kinds of sweep show the zero start: the toggle then changes only the status text.
    panel.update(k=0)
    zero = sweep_view(panel)
    panel.update(in_place=False)
    assert _same(sweep_view(panel)["heat"], zero["heat"]) and sweep_view(panel)["status"] != zero["status"]
    with pytest.raises(ValueError, match="k must be"):
        widgets.sweep_compute(widgets.ch2._SweepCache(figures.sutton_grid(), 1.0, 5), k=6)


def _same(a, b):
    """Two lists of float arrays hold the same numbers (NaN where the maps have no state)."""
    return all(np.array_equal(x, y, equal_nan=True) for x, y in zip(a, b))


def test_policy_iteration_panel_residual_and_gamma_change_counts_and_values():
    maze = figures.residual_world()
    panel = widgets.dp_panel(maze, method="policy", gamma=0.99, residual=0.1)
    assert panel.data.iterations == 8 and panel.data.first_success == 2  # the chapter's numbers
    assert "first policy to reach the goal: iteration 2" in panel.status.value
    value_ax, policy_ax = dp_axis(panel, "values moved by > 0.1"), dp_axis(panel, "actions changed")
    assert value_ax is not policy_ax  # one axis each: the value counts cannot flatten the policy counts
    assert value_ax.get_yscale() == policy_ax.get_yscale() == "symlog"
    panel.update(residual=100.0)  # the goal reward: every evaluation is one sweep
    assert panel.data.iterations == panel.data.sweeps == 41
    np.testing.assert_array_equal(policy_ax.lines[0].get_ydata(), panel.data.policy_changes)
    assert policy_ax.get_ylim()[1] < 10 * panel.data.policy_changes.max()
    assert "41 sweeps, 41 iterations" in panel.status.value
    heat = panel.figure.axes[0].images[1]
    before = heat.get_array().compressed().copy()
    panel.update(gamma=0.9)
    assert not np.allclose(heat.get_array().compressed(), before)
    assert heat.colorbar.ax.get_ylabel() == "V(s)"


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


# -- chapter 1 (owned by the chapter-1 author; rlbook/widgets/ch1.py) -----------------------------
# Each slider of the first-agent panel must change what is on screen: the plotted data (learning
# curve, value heatmap, greedy path) or the numbers of the status line.


@pytest.fixture(scope="module")
def dyna():
    return rl.problems.load("sutton-dyna-maze")


def first_agent_view(panel):
    """Copies of everything the ch1 panel shows: curve, heatmap, path, title and status line."""
    curve, board = panel.figure.axes[:2]
    return {
        "curve": curve.lines[0].get_ydata().copy(),
        "heat": board.images[1].get_array().filled(np.nan).copy(),
        "path": board.lines[0].get_xydata().copy(),
        "title": board.get_title(),
        "status": panel.status.value,
    }


def assert_view_matches_data(panel, world):
    data = panel.data
    curve, board = panel.figure.axes[:2]
    np.testing.assert_array_equal(curve.lines[0].get_ydata(), data["result"].mean("steps"))
    np.testing.assert_array_equal(
        board.images[1].get_array().filled(np.nan), rl.plot.state_grid(world, data["values"]).filled(np.nan)
    )
    rc = world.coords[data["paths"][0]]
    np.testing.assert_array_equal(board.lines[0].get_xydata(), rc[:, ::-1].astype(float))
    assert f"V(S) = max_a Q(S, a) = {np.mean(data['v_start']):.3g}" in panel.status.value
    assert f"V*(S) = {data['v_star']:.3g}" in panel.status.value


def test_first_agent_panel_has_three_throttled_sliders_and_a_static_picture(dyna):
    panel = widgets.first_agent_panel(dyna, episodes=50, runs=4)
    assert set(panel.controls) == {"alpha", "gamma", "epsilon"}
    assert all(not c.continuous_update for c in panel.controls.values())
    bundle = panel._repr_mimebundle_()
    assert bundle["image/png"] and "live panel" in bundle["text/plain"]
    board = panel.figure.axes[1]
    assert board.images[1].colorbar.ax.get_ylabel().startswith("V(s) = max_a Q(s, a)")
    curve = panel.figure.axes[0]
    assert curve.get_xlabel() == "episode" and curve.get_ylabel().startswith("steps per episode")
    assert [line.get_ydata()[0] for line in curve.lines[1:]] == [14]  # the shortest-path line
    assert_view_matches_data(panel, dyna)


@pytest.mark.parametrize(
    "slider, value, changes",
    [
        # epsilon changes behaviour: the curve, the greedy path and every number of the status line
        ("epsilon", 1.0, {"curve", "heat", "status"}),
        # alpha changes how far the goal's value travelled: the heatmap and V(S) (and the curve a little)
        ("alpha", 1.0, {"heat", "status"}),
        # gamma changes what the values are worth: the heatmap, V(S) and V*(S) = gamma**13
        ("gamma", 0.5, {"heat", "status"}),
    ],
)
def test_each_first_agent_slider_changes_the_picture_and_the_status(dyna, slider, value, changes):
    panel = widgets.first_agent_panel(dyna, episodes=50, runs=4)
    before = first_agent_view(panel)
    calls = count_computes(panel)
    panel.controls[slider].value = value  # what a user's slider move does
    assert len(calls) == 1 and calls[0][slider] == value
    assert panel.error is None
    after = first_agent_view(panel)
    for key in changes:
        if isinstance(before[key], str):
            assert after[key] != before[key], key
        else:
            assert not np.array_equal(after[key], before[key], equal_nan=True), key
    assert_view_matches_data(panel, dyna)


def test_gamma_moves_the_predicted_start_value_and_alpha_the_learned_one(dyna):
    panel = widgets.first_agent_panel(dyna, episodes=50, runs=4)
    v0, star0 = float(np.mean(panel.data["v_start"])), panel.data["v_star"]
    assert star0 == pytest.approx(0.95**13)
    panel.update(gamma=0.5)
    assert panel.data["v_star"] == pytest.approx(0.5**13)
    assert f"V*(S) = {0.5**13:.3g}" in panel.status.value
    panel.update(gamma=0.95, alpha=1.0)  # deterministic maze: alpha = 1 copies each target whole
    assert np.mean(panel.data["v_start"]) > 100 * v0
    assert panel.data["v_star"] == pytest.approx(star0)


def test_first_agent_panel_runs_the_library_experiment(dyna):
    panel = widgets.first_agent_panel(dyna, episodes=50, runs=4)
    panel.update(epsilon=0.3)
    agent = rl.QLearning(alpha=0.1, gamma=0.95, explore=rl.EpsilonGreedy(0.3))
    res = rl.run(dyna, agent, episodes=50, runs=4, seed=0)
    np.testing.assert_array_equal(panel.data["result"].steps, res.steps)
    np.testing.assert_array_equal(panel.data["result"].Q, res.Q)
    assert panel.data["paths"] == [rl.greedy_path(dyna, q) for q in res.Q]
    np.testing.assert_array_equal(panel.data["v_start"], res.Q[:, int(dyna.start_states[0])].max(axis=1))
    best = sum(len(p) - 1 == 14 and bool(dyna.terminal[p[-1]]) for p in panel.data["paths"])
    assert f"{best} of 4 runs end with a shortest greedy path (14 steps)" in panel.status.value


def test_first_agent_panel_on_a_step_cost_world_uses_a_linear_scale(dyna):
    step_world = dyna.replace(rewards=dict(step=-1, wall=-1, goal=0))
    panel = widgets.first_agent_panel(step_world, episodes=50, runs=4)
    heat = panel.figure.axes[1].images[1]
    assert heat.norm.vmin == pytest.approx(float(panel.data["v_star_all"][~step_world.terminal].min()))
    assert heat.norm.vmax == 0.0
    panel.update(gamma=0.8)
    assert heat.norm.vmin == pytest.approx(float(panel.data["v_star_all"][~step_world.terminal].min()))
    assert panel.data["v_star"] == pytest.approx(-(1 - 0.8**13) / (1 - 0.8))
    assert panel.error is None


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


# -- the bands of every live panel: the 95 % t interval of the mean, none from fewer than 5 runs ---
# A panel's band must be rl.stats.band of the per-run curves it averages (to 1e-9), its legend or
# title must say so (rl.stats.band_label), and from fewer than rl.stats.MIN_BAND_RUNS runs no band
# may be visible, with the label saying why.


def trailing_mean(values, window):
    """Each run's mean over the last ``window`` episodes (fewer at the start), by a plain loop."""
    values = np.asarray(values, dtype=float)
    return np.stack([values[:, max(0, i - window + 1) : i + 1].mean(axis=1) for i in range(values.shape[1])], axis=1)


def visible_bands(ax):
    return [c for c in ax.collections if isinstance(c, FillBetweenPolyCollection) and c.get_visible()]


def band_edges(band, x):
    """The lower and upper edge of a fill_between band at each of ``x``."""
    v = band.get_paths()[0].vertices
    at = [v[np.isclose(v[:, 0], xi), 1] for xi in x]
    return np.array([y.min() for y in at]), np.array([y.max() for y in at])


def assert_bands(ax, expected, exact=True):
    """``ax`` shows, for each ``(x, per-run values)`` of ``expected``, the band rl.stats.band gives
    (and, with ``exact``, no other); with fewer than 5 runs that curve has no band."""
    pool = visible_bands(ax)
    want = [(x, values) for x, values in expected if values.shape[0] >= rl.stats.MIN_BAND_RUNS]
    if exact:
        assert len(pool) == len(want)
    for x, values in want:
        _, low, high = rl.stats.band(values)
        found = [
            b
            for b in pool
            if len(b.get_paths()[0].vertices) == 2 * len(x) + 3
            and np.allclose(band_edges(b, x), (low, high), rtol=0, atol=1e-9)
        ]
        assert found, "no band equals rl.stats.band of the curve"
        pool.remove(found[0])


def band_text(runs):
    return rl.stats.band_label(runs)


def test_the_band_helpers_are_rl_stats_band():
    rng = np.random.default_rng(3)
    values = rng.normal(size=(7, 40)) * 50
    mean, low, high = widgets.panel._mean_band(values)
    for got, want in zip((mean, low, high), rl.stats.band(values)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
    assert widgets.panel._mean_band(values[:4])[1:] == (None, None)  # 4 runs: no band
    i = rl.stats.interval(values[:, 0])
    assert (
        widgets.panel._interval_text(values[:, 0], ".3f") == f"{i.mean:.3f} (95 % interval {i.low:.3f} to {i.high:.3f})"
    )
    assert widgets.panel._interval_text(values[:4, 0], ".3f") == f"{values[:4, 0].mean():.3f}"


def test_first_agent_band_is_the_95_interval_and_follows_the_sliders(dyna, monkeypatch):
    panel = widgets.first_agent_panel(dyna, episodes=30, runs=6)
    curve = panel.figure.axes[0]
    x = np.arange(1, 31)
    assert_bands(curve, [(x, panel.data["result"].steps)])
    assert curve.get_legend().get_title().get_text() == band_text(6)
    assert band_text(6).endswith("interval of the mean over 6 runs")
    # The t factor is computed when the panel is built, not on a redraw.
    import scipy.stats

    monkeypatch.setattr(scipy.stats.t, "ppf", lambda *a, **k: pytest.fail("t.ppf on a redraw"))
    panel.update(epsilon=0.5)
    monkeypatch.undo()
    assert panel.error is None
    assert_bands(curve, [(x, panel.data["result"].steps)])
    few = widgets.first_agent_panel(dyna, episodes=30, runs=4)
    assert visible_bands(few.figure.axes[0]) == []
    assert few.figure.axes[0].get_legend().get_title().get_text().startswith("no band: 4 runs are too few")
    few.update(epsilon=0.5)
    assert visible_bands(few.figure.axes[0]) == []


def test_chapter_3_bands():
    from rlbook.widgets import ch3

    panel = widgets.discount_panel(episodes=60, runs=5)
    curve = panel.figure.axes[0]
    x = np.arange(1, 61)

    def expected(data):
        return [(x, trailing_mean(data["comparison"][n].steps, ch3.SMOOTH)) for n in data["comparison"].names()]

    assert_bands(curve, expected(panel.data))
    assert band_text(5) in curve.get_legend().get_title().get_text()
    panel.update(alpha=0.3)
    assert_bands(curve, expected(panel.data))
    few = widgets.discount_panel(episodes=60, runs=3)
    assert visible_bands(few.figure.axes[0]) == []
    assert "no band: 3 runs are too few" in few.figure.axes[0].get_legend().get_title().get_text()
    reward = widgets.reward_panel(episodes=30, runs=5)
    left = reward.figure.axes[0]
    assert len(visible_bands(left)) == 2  # the standard reward's and yours
    reward.update(step=-0.5)
    assert_bands(left, [(np.arange(1, 31), trailing_mean(reward.data["result"].steps, ch3.SMOOTH))], exact=False)
    assert len(visible_bands(left)) == 2


def test_chapter_4_bands():
    from rlbook.widgets import ch4

    eps = widgets.epsilon_panel(episodes=40, runs=5)
    x = np.arange(1, 41)

    def eps_expected(data):
        return [(x, trailing_mean(data[k].steps, ch4.WINDOW)) for k in ("result", "greedy")]

    assert_bands(eps.figure.axes[0], eps_expected(eps.data))
    eps.update(epsilon=0.2)
    assert_bands(eps.figure.axes[0], eps_expected(eps.data))
    assert band_text(5) in eps.title and "±1 SE" not in eps.title
    assert "95 % interval" in eps.status.value and "±" not in eps.status.value
    boltz = widgets.boltzmann_panel(episodes=50, runs=5)
    boltz.update(T=3.0)
    assert_bands(boltz.figure.axes[0], [(np.arange(1, 51), trailing_mean(boltz.data["result"].reward, ch4.WINDOW))])
    assert boltz.figure.axes[0].get_legend().get_title().get_text() == band_text(5)
    mb = widgets.max_boltzmann_panel(episodes=40, runs=3)
    mb.update(T=3.0)
    assert visible_bands(mb.figure.axes[0]) == [] and "no band: 3 runs" in mb.title


def test_chapter_5_bands_and_legend(cliff):
    from rlbook.widgets import ch5

    panel = widgets.on_off_panel(cliff, episodes=60, runs=5)
    x = np.arange(1, 61)

    def check(panel):
        cmp = panel.data["comparison"]
        assert_bands(panel.figure.axes[0], [(x, trailing_mean(cmp[n].reward, ch5.WINDOW)) for n in ch5.NAMES])
        falls = [(x, trailing_mean(figures.falls(cliff, cmp[n]), ch5.WINDOW)) for n in ch5.NAMES]
        assert_bands(panel.figure.axes[1], falls)

    check(panel)
    panel.update(epsilon=0.3)
    check(panel)
    # One legend: a line per learner, the two path styles, and what the band is.
    (legend,) = panel.figure.legends
    texts = [t.get_text() for t in legend.get_texts()]
    assert texts[:2] == list(ch5.NAMES) and "run 0's greedy path" in texts[2] and "DP fixed point" in texts[3]
    assert texts[4] == band_text(5) and legend.legend_handles[4].get_visible()
    assert band_text(5) in panel.title and "standard error" not in panel.title
    few = widgets.on_off_panel(cliff, episodes=60, runs=3)
    few.update(alpha=0.5)
    assert visible_bands(few.figure.axes[0]) == visible_bands(few.figure.axes[1]) == []
    (legend,) = few.figure.legends
    assert legend.get_texts()[4].get_text().startswith("no band: 3 runs are too few")
    assert not legend.legend_handles[4].get_visible()


def test_chapter_6_bands():
    hill = figures.hill_world()
    panel = widgets.hill_panel(hill, episodes=30, runs=5)
    left = panel.figure.axes[0]
    x = np.arange(1, 31)

    def expected(data):
        return [(x, trailing_mean(data[n]["fuel"], 10)) for n in widgets.ch6._LEARNERS]

    assert_bands(left, expected(panel.data))
    panel.update(theta=1.0)
    assert_bands(left, expected(panel.data))
    assert left.get_legend().get_title().get_text() == band_text(5)
    few = widgets.hill_panel(hill, episodes=30, runs=4)
    assert visible_bands(few.figure.axes[0]) == []
    assert few.figure.axes[0].get_legend().get_title().get_text().startswith("no band: 4 runs")


def test_chapter_7_bands():
    ps = widgets.ps_panel(episodes=8, runs=5)
    ps.update(eta=0.0)
    assert_bands(ps.figure.axes[0], [(np.arange(1, 9), ps.data["result"].steps)])
    assert ps.figure.axes[0].get_legend().get_title().get_text() == band_text(5)
    dyna = widgets.dyna_panel(episodes=8, runs=5)
    dyna.update(n_planning=10)
    assert_bands(dyna.figure.axes[0], [(np.arange(2, 9), dyna.data["result"].steps[:, 1:])])
    few = widgets.dyna_panel(episodes=8, runs=4)
    few.update(n_planning=10)
    assert visible_bands(few.figure.axes[0]) == []
    assert few.figure.axes[0].get_legend().get_title().get_text().startswith("no band: 4 runs")


def test_chapter_8_bands():
    from rlbook.widgets import ch8

    panel = widgets.closing_panel(runs=5, problem="sutton-dyna-maze")

    def check(panel):
        families = panel.data["families"].values()
        x = [np.arange(1, d["result"].episodes + 1) for d in families]
        per_run = {
            0: [trailing_mean(d["result"].steps, ch8.SMOOTH) for d in families],
            1: [np.cumsum(d["result"].reward, axis=1) for d in families],
            2: [np.cumsum(d["result"].updates, axis=1).astype(float) for d in families],
        }
        for k, values in per_run.items():
            assert_bands(panel.figure.axes[k], list(zip(x, values)))

    check(panel)
    panel.update(planning="PS(10)")
    check(panel)
    assert band_text(5) in panel.figure.axes[0].get_legend().get_title().get_text()
    assert band_text(5) in panel.title and "95 % interval" in panel.status.value


# -- layout: the panels fit the notebook column and keep their layout (issue 21) --------------------
def _colorbar_panel(scale):
    """Chapter 4's values board beside a plot with a y label, as the epsilon panel with its sweep."""
    from rlbook.widgets import ch4

    world = rl.GridWorld.from_text("S....\n.#...\n....G", name="strip")
    rng = np.random.default_rng(0)
    base = rng.random((world.n_states, world.n_actions))

    def draw(fig, data):
        board, right = fig.subplots(1, 2)
        refresh = ch4._board(board, world, data, "values", "max_a Q(s, a), mean of the runs")
        right.plot([0, 1], [0, 1])
        right.set_ylabel("mean steps per episode\nover 100 episodes")
        return lambda data: refresh(data, "values")

    return widgets.LivePanel({"scale": scale}, lambda scale: base * scale, draw, figsize=(6.5, 3.0))


def test_a_colorbar_label_never_runs_into_the_next_plot_after_a_redraw():
    # issue 21: after a redraw with wider tick labels (-1000 where 0.5 was) ch 4's colour-bar label
    # moved right, over the next plot's y label; the layout is fixed at the first draw.
    slider = ipywidgets.FloatSlider(value=1.0, min=-2000.0, max=2000.0)
    panel = _colorbar_panel(slider)
    fig = panel.figure
    for scale in (1.0, -1234.5, 0.001, 1e6):
        panel.update(scale=scale)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        board, right = fig.axes[0], fig.axes[1]
        bar = board.images[1].colorbar.ax
        label = bar.yaxis.label.get_window_extent(renderer)
        ticks = [t.get_window_extent(renderer) for t in bar.get_yticklabels() if t.get_text()]
        other = right.yaxis.label.get_window_extent(renderer)
        assert label.x1 < other.x0, f"scale {scale}: the colour-bar label runs into the next y label"
        assert all(t.x1 <= label.x0 + 1 for t in ticks), f"scale {scale}: tick labels run into the bar's label"


def test_a_wide_panel_is_drawn_within_a_notebook_column():
    # issue 21: panels 11-12 inches wide (1100-1200 px) did not fit JupyterLab's column beside the
    # file browser; a panel is drawn at most 7 inches (700 px) wide, its text a little smaller.
    from rlbook.widgets import panel as framework

    slider = ipywidgets.IntSlider(value=1, min=0, max=3)

    def draw(fig, k):
        axes = fig.subplots(1, 3)
        lines = [ax.plot([0, 1], [0, k])[0] for ax in axes]
        for ax in axes:
            ax.set_title("a title", fontsize="medium")
        return lambda k: [line.set_ydata([0, k]) for line in lines]

    wide = widgets.LivePanel({"k": slider}, lambda k: k, draw, figsize=(11.5, 3.7))
    assert wide.figure.get_figwidth() * wide.figure.dpi <= 700
    assert wide.figure.get_figheight() == 3.7 and wide.font_scale == framework.FONT_FLOOR
    small = wide.figure.axes[0].title.get_fontsize()
    wide.update(k=3)  # new ticks keep the panel's smaller size
    assert {t.get_fontsize() for ax in wide.figure.axes for t in ax.get_yticklabels()} == {
        wide.figure.axes[0].get_yticklabels()[0].get_fontsize()
    }
    narrow = widgets.LivePanel({"k": ipywidgets.IntSlider(value=1)}, lambda k: k, draw, figsize=(6.0, 3.0))
    assert narrow.figure.get_figwidth() == 6.0 and narrow.font_scale == 1.0
    assert small < narrow.figure.axes[0].title.get_fontsize()
    # A chapter's wide panel (chapter 6's, 10.5 inches as written) fits too.
    cad = widgets.cad_panel()
    assert cad.figure.get_figwidth() * cad.figure.dpi <= 700
