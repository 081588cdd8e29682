"""Live panels: a slider move recomputes once and redraws in place; the figure reaches a browser."""

import numpy as np
import pytest

import rlbook as rl

widgets = pytest.importorskip("rlbook.widgets")


@pytest.fixture(scope="module")
def world():
    return rl.problems.load("random-obstacles-20x20")


def test_gamma_slider_recomputes_values_and_policy(world):
    panel = widgets.dp_panel(world, gamma=0.9)
    before = panel.data
    calls = []
    compute = panel.compute
    panel.compute = lambda **v: calls.append(v) or compute(**v)
    panel.controls["gamma"].value = 0.5          # what a user's slider move does
    assert len(calls) == 1 and calls[0]["gamma"] == 0.5
    after = panel.data
    assert not np.allclose(before.V, after.V)
    np.testing.assert_array_equal(after.V, rl.value_iteration(world, gamma=0.5, residual=1e-3).V)
    # The maze heatmap shows the new values (the figure is updated in place, not rebuilt).
    heat = panel.figure.axes[0].images[1]
    np.testing.assert_allclose(heat.get_array().compressed(),
                               rl.plot.state_grid(world, after.V).compressed())
    assert panel.timings["compute"] >= 0 and panel.timings["draw"] > 0


def test_update_with_values_moves_the_slider_and_recomputes_once(world):
    panel = widgets.dp_panel(world, method="policy", gamma=0.99)
    calls = []
    compute = panel.compute
    panel.compute = lambda **v: calls.append(v) or compute(**v)
    panel.update(residual=0.1)
    assert panel.controls["residual"].value == pytest.approx(0.1)
    assert len(calls) == 1


def test_canvas_embeds_no_broken_image(world):
    # ipympl writes the embedded PNG without its "data:" prefix when a figure is drawn before it
    # is displayed; a browser then shows an empty 0x0 canvas. The panels must not embed that.
    panel = widgets.dp_panel(world)
    url = getattr(panel.view, "_data_url", None)
    assert url is None or url.startswith("data:image/png;base64,")


@pytest.mark.parametrize("name", sorted(widgets.BENCHMARK_DEMOS))
def test_every_benchmarked_demo_runs(name):
    recompute, redraw = widgets.BENCHMARK_DEMOS[name]()
    assert recompute > 0 and redraw > 0
