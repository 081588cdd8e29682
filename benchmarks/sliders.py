"""Slider latency of the chapter panels: what section 6 of ``benchmarks/run.py`` measures.

Each entry of ``BENCHMARK_DEMOS`` builds one chapter panel, moves one of its sliders through a
few values and returns the median (recompute, redraw) seconds of those moves, as the panel itself
timed them (``LivePanel.timings``). Budgets (DESIGN.md): recompute < 50 ms, redraw < 150 ms.
Timings are reported, never asserted.
"""

from __future__ import annotations

import numpy as np

from rlbook import widgets
from rlbook.worlds import problems
from rlbook.worlds.examples import batch_example


def time_panel(make_panel, changes):
    """Median compute and draw time of a panel over a sequence of slider changes."""
    panel = make_panel()
    computes, draws = [], []
    for change in changes:
        panel.update(**change)
        computes.append(panel.timings["compute"])
        draws.append(panel.timings["draw"])
    return float(np.median(computes)), float(np.median(draws))


def bench_value_iteration():
    world = problems.load("random-obstacles-20x20")
    return time_panel(lambda: widgets.dp_panel(world, gamma=0.9), [{"gamma": g} for g in (0.8, 0.85, 0.9, 0.95, 0.99)])


def bench_policy_iteration():
    world = problems.load("random-obstacles-20x20")
    return time_panel(
        lambda: widgets.dp_panel(world, method="policy", gamma=0.99),
        [{"residual": r} for r in (1e-4, 1e-3, 1e-2, 1e-1, 1.0)],
    )


def bench_control():
    world = problems.load("sutton-cliff")
    return time_panel(lambda: widgets.control_panel(world), [{"alpha": a} for a in (0.1, 0.3, 0.5, 0.7, 0.9)])


def bench_td_mc():
    return time_panel(lambda: widgets.td_mc_panel(batch_example()), [{"gamma": g} for g in (0.5, 0.7, 0.9, 0.95, 1.0)])


def bench_first_agent():
    world = problems.load("sutton-dyna-maze")
    return time_panel(
        lambda: widgets.first_agent_panel(world),
        [{"epsilon": e} for e in (0.0, 0.05, 0.2, 0.5, 1.0)] + [{"alpha": 0.5}, {"gamma": 1.0}],
    )


BENCHMARK_DEMOS = {
    "ch2 value iteration (20x20, gamma slider)": bench_value_iteration,
    "ch2 policy iteration (20x20, residual slider)": bench_policy_iteration,
    "ch2 SARSA vs Q-learning (cliff, alpha slider)": bench_control,
    "ch2 batch TD vs MC (fig 2.8, gamma slider)": bench_td_mc,
    "ch1 Q-learning on the Dyna maze (alpha/gamma/epsilon sliders)": bench_first_agent,
}


def _chapter_benchmarks():
    """Panels that chapter modules declare themselves: ``SLIDER_BENCHMARKS = {label: (make_panel,
    [slider changes, ...])}`` in ``rlbook/widgets/chN.py``; a new chapter needs no edit here."""
    found = {}
    for name in dir(widgets):
        module = getattr(widgets, name)
        for label, (make, changes) in getattr(module, "SLIDER_BENCHMARKS", {}).items():
            found[label] = lambda make=make, changes=changes: time_panel(make, changes)
    return found


BENCHMARK_DEMOS.update(_chapter_benchmarks())
