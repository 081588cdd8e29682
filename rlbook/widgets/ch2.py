"""Chapter 2's live panels: dynamic programming, the optimality models, batch TD against batch
Monte Carlo, SARSA against Q-learning.

Each panel is a ``*_compute`` (the numbers, from the library or from the chapter's figure
recipes, so the panel and the figure cannot disagree), a ``*_draw`` (the figure, with a
``refresh`` that updates it in place) and a ``*_panel`` that ties them to sliders.
"""

from __future__ import annotations

import numpy as np

from .. import dp, figures, plot
from ..worlds.mdp import greedy_path
from .panel import LivePanel, _slider

__all__ = [
    "dp_compute",
    "dp_draw",
    "dp_panel",
    "optimality_draw",
    "optimality_panel",
    "td_mc_compute",
    "td_mc_draw",
    "td_mc_panel",
    "control_compute",
    "control_draw",
    "control_panel",
]


# -- dynamic programming (section 2.5) -----------------------------------------------------------


def dp_compute(world, *, method="value", gamma=0.9, residual=1e-3, eval_sweeps=None):
    """Value or policy iteration with the given discount and Bellman residual."""
    if method == "value":
        return dp.value_iteration(world, gamma=gamma, residual=residual)
    return dp.policy_iteration(world, gamma=gamma, residual=residual, eval_sweeps=eval_sweeps)


def dp_draw(fig, world, result, method):
    left, right = fig.subplots(1, 2, width_ratios=(1.25, 1))
    plot.maze(world, ax=left, values=result.V, policy=result.policy, legend=False, title="greedy policy on V")
    heat, arrows = left.images[1], left.collections[-1]
    lines = []
    for key, style in (("value_changes", "o-"), ("policy_changes", "s-")):
        lines += right.plot(*_history(result, key), style, ms=3, label=key.replace("_", " "))
    right.set_xlabel("sweep" if method == "value" else "policy-iteration iteration")
    right.set_ylabel("states")
    right.legend(fontsize="small")
    right.set_title("changes per " + ("sweep" if method == "value" else "iteration"))

    def refresh(result):
        heat.set_data(plot.state_grid(world, result.V))
        heat.autoscale()
        arrows.set_UVC(*plot.greedy_arrows(world, result.policy)[2:])
        for line, key in zip(lines, ("value_changes", "policy_changes")):
            line.set_data(*_history(result, key))
        right.relim()
        right.autoscale_view()

    return refresh


def _history(result, key):
    y = result.history[key]
    return np.arange(1, len(y) + 1), y


def dp_panel(world, *, method="value", gamma=0.9, residual=1e-3):
    """gamma and residual sliders over value iteration (``method="value"``) or policy iteration."""
    controls = {
        "gamma": _slider("float", gamma, 0.0, 0.999, 0.001, "gamma", readout_format=".3f"),
        "residual": _slider("log", residual, -6, 2, 0.25, "residual"),
    }

    def status(res):
        return (
            f"{res.sweeps} sweeps, {res.iterations} iterations, {res.updates} state updates, converged: {res.converged}"
        )

    return LivePanel(
        controls,
        lambda **v: dp_compute(world, method=method, **v),
        lambda fig, res: dp_draw(fig, world, res, method),
        figsize=(8.6, 3.7),
        status=status,
        title=f"{'Value' if method == 'value' else 'Policy'} iteration on {world.name}",
    )


# -- optimality models (section 2.2, fig 2.3) -----------------------------------------------------


def optimality_draw(fig, data, labels=None):
    # One y axis per model: h-step sums, discounted values and gains have different scales.
    axes = fig.subplots(1, 3)
    bars = []
    for ax, (_model, (_choice, q)) in zip(axes, data.items()):
        names = labels or [f"a{a}" for a in range(len(q))]
        bars.append(ax.bar(names, q))
        ax.tick_params(axis="x", labelsize="small")

    def refresh(data):
        for ax, bar, (model, (choice, q)) in zip(axes, bars, data.items()):
            names = labels or [f"a{a}" for a in range(len(q))]
            for a, rect in enumerate(bar):
                rect.set_height(q[a])
                rect.set_color("tab:green" if a == choice else "tab:gray")
            ax.set_title(f"{model}: {names[choice]}")
            ax.relim()
            ax.autoscale_view()

    refresh(data)
    return refresh


def optimality_panel(mdp, *, horizon=4, gamma=0.9, labels=None):
    """Horizon and gamma sliders: which branch do the three optimality models choose?"""
    controls = {
        "horizon": _slider("int", horizon, 1, 30, 1, "horizon h"),
        "gamma": _slider("float", gamma, 0.0, 0.99, 0.01, "gamma"),
    }

    def status(data):
        names = labels or [f"a{a}" for a in range(len(next(iter(data.values()))[1]))]
        return ", ".join(f"{m}: {names[c]}" for m, (c, _) in data.items())

    return LivePanel(
        controls,
        lambda **v: figures.optimality_choices(mdp=mdp, **v),
        lambda fig, d: optimality_draw(fig, d, labels),
        figsize=(8.6, 2.8),
        status=status,
        title="Three optimality models: the worth of each first action (green: the choice)",
    )


# -- batch TD versus batch Monte Carlo (section 2.6, fig 2.8) -------------------------------------


def td_mc_compute(example, *, gamma=1.0):
    """Batch TD(0) and batch Monte Carlo values: fig 2.8's computation (``figures.batch_td_mc``),
    stopped at the prediction learners' default residual (1e-10) to stay quick under a slider."""
    data = figures.batch_td_mc(gamma=gamma, residual=1e-10, example=example)
    return {"TD(0)": data["TD(0)"].V, "Monte Carlo": data["Monte Carlo"].V}


def td_mc_draw(fig, data, names):
    ax = fig.subplots()
    x = np.arange(len(names))
    bars = [ax.bar(x + (i - 0.5) * 0.38, V, width=0.38, label=label) for i, (label, V) in enumerate(data.items())]
    ax.set_xticks(x, names)
    ax.set_ylabel("batch estimate of V(s)")
    ax.legend()

    def refresh(data):
        for bar, V in zip(bars, data.values()):
            for rect, v in zip(bar, V):
                rect.set_height(v)
        ax.relim()
        ax.autoscale_view()

    return refresh


def td_mc_panel(example, *, gamma=1.0):
    """A gamma slider over batch TD(0) and batch Monte Carlo on the recorded episodes of fig 2.8."""
    names = list(getattr(example, "state_names", None) or [f"s{i}" for i in range(example.n_states)])
    controls = {"gamma": _slider("float", gamma, 0.0, 1.0, 0.01, "gamma")}

    def status(data):
        td, mc = data["TD(0)"], data["Monte Carlo"]
        return f"V({names[0]}): TD {td[0]:.4f}, MC {mc[0]:.4f}"

    return LivePanel(
        controls,
        lambda **v: td_mc_compute(example, **v),
        lambda fig, d: td_mc_draw(fig, d, names),
        figsize=(7, 3),
        status=status,
        title="Batch TD(0) against batch Monte Carlo",
    )


# -- SARSA and Q-learning (sections 2.8-2.9) ------------------------------------------------------


def control_compute(world, *, alpha=0.5, gamma=1.0, epsilon=0.1, episodes=200, runs=5, seed=0):
    """SARSA against Q-learning: the computation of the chapter's cliff figures
    (``figures.cliff_comparison``), at a scale a slider can wait for."""
    return figures.cliff_comparison(
        alpha=alpha, gamma=gamma, epsilon=epsilon, episodes=episodes, runs=runs, seed=seed, world=world
    )


def control_draw(fig, world, cmp, window=10):
    grid = fig.add_gridspec(2, 2, height_ratios=(1, 1))
    curve = fig.add_subplot(grid[:, 0])
    lines = [curve.plot(*_smoothed(res, window), label=name)[0] for name, res in cmp.items()]
    curve.set_xlabel("episode")
    curve.set_ylabel(f"reward per episode\n(mean of runs, {window}-episode average)")
    curve.legend()
    mazes = []
    for row, (name, res) in enumerate(cmp.items()):
        ax = fig.add_subplot(grid[row, 1])
        plot.maze(
            world,
            ax=ax,
            policy=res.greedy_policy(0),
            path=greedy_path(world, res.Q[0]),
            legend=False,
            title=f"{name}: greedy path of run 0",
        )
        arrows = ax.collections[-1]
        mazes.append((arrows, ax.lines[0], ax.lines[1]))

    def refresh(cmp):
        for line, res in zip(lines, cmp.results.values()):
            line.set_data(*_smoothed(res, window))
        curve.relim()
        curve.autoscale_view()
        for (arrows, path, ends), res in zip(mazes, cmp.results.values()):
            arrows.set_UVC(*plot.greedy_arrows(world, res.greedy_policy(0))[2:])
            rc = world.coords[greedy_path(world, res.Q[0])]
            path.set_data(rc[:, 1], rc[:, 0])
            ends.set_data(rc[[0, -1], 1], rc[[0, -1], 0])

    return refresh


def _smoothed(res, window):
    mean = res.mean("reward")
    return np.arange(window, len(mean) + 1), np.convolve(mean, np.ones(window) / window, mode="valid")


def control_panel(world, *, alpha=0.5, gamma=1.0, epsilon=0.1, episodes=200, runs=5, seed=0):
    """alpha, gamma and epsilon sliders over SARSA and Q-learning on ``world``."""
    controls = {
        "alpha": _slider("float", alpha, 0.01, 1.0, 0.01, "alpha"),
        "gamma": _slider("float", gamma, 0.0, 1.0, 0.01, "gamma"),
        "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "epsilon"),
    }

    def status(cmp):
        parts = [
            f"{name}: mean reward of the last 50 episodes {res.reward[:, -50:].mean():.1f}" for name, res in cmp.items()
        ]
        return "; ".join(parts)

    return LivePanel(
        controls,
        lambda **v: control_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, cmp: control_draw(fig, world, cmp),
        figsize=(8.6, 4.0),
        status=status,
        title=f"SARSA and Q-learning on {world.name}",
    )
