"""Chapter 2's live panels: sweep by sweep, dynamic programming, the optimality models, batch TD
against batch Monte Carlo, SARSA against Q-learning.

Each panel is a ``*_compute`` (the numbers, from the library or from the chapter's figure
recipes, so the panel and the figure cannot disagree), a ``*_draw`` (the figure, with a
``refresh`` that updates it in place) and a ``*_panel`` that ties them to sliders. What each
control changes on screen:

* ``sweep_panel``: ``k`` the values (colours, numbers), the greedy arrows and the distances to the
  limit in the status line; ``sweep`` (two arrays / in place) the same, from k = 1 on;
* ``dp_panel``: ``gamma`` the values and the greedy policy; ``residual`` the per-iteration counts
  on the right and the sweep and iteration counts in the status line (and the values a little);
* ``optimality_panel``: ``horizon`` the finite-horizon bars, ``gamma`` the discounted bars;
* ``td_mc_panel``: ``gamma`` the two estimates of V(s1) and V(s2);
* ``control_panel``: ``alpha``, ``gamma``, ``epsilon`` the learning curves and the greedy paths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import dp, figures, plot
from ..worlds.mdp import greedy_path
from .panel import LivePanel, _slider

__all__ = [
    "sweep_compute",
    "sweep_draw",
    "sweep_panel",
    "DPView",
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

# Slider-latency benchmarks of this chapter's panels (benchmarks/sliders.py finds them here).
SLIDER_BENCHMARKS = {
    "ch2 sweep by sweep (4x4 grid, k slider)": (
        lambda: sweep_panel(),
        [{"k": k} for k in (0, 1, 2, 3, 10)] + [{"in_place": True}],
    ),
}


# -- sweep by sweep (section 2.5; Sutton & Barto's Fig 4.1) --------------------------------------

_SWEEP_TITLES = {"evaluation": "policy evaluation, random policy", "value": "value iteration"}


class _SweepCache:
    """The values after every sweep, computed once per sweep kind (the slider only looks them up)."""

    def __init__(self, world, gamma, k_max):
        self.world, self.gamma, self.k_max = world, gamma, k_max
        self.limits = {m: figures.sweep_limit(world, method=m, gamma=gamma) for m in figures.SWEEP_METHODS}
        self._histories = {}

    def history(self, method, in_place):
        key = (method, bool(in_place))
        if key not in self._histories:
            self._histories[key] = figures.sweep_values(
                self.world, self.k_max, method=method, gamma=self.gamma, in_place=in_place
            )
        return self._histories[key]

    def colour_range(self, method):
        live = ~np.asarray(self.world.terminal)
        values = np.concatenate([self.history(method, p)[:, live].ravel() for p in (False, True)])
        values = np.concatenate([values, self.limits[method][live]])
        return float(values.min()), float(max(values.max(), 0.0))


def sweep_compute(cache, *, k=1, in_place=False):
    """The values after ``k`` sweeps of both methods, how far they are from their limits and
    whether their greedy policies are already optimal."""
    k = int(k)
    if not 0 <= k <= cache.k_max:
        raise ValueError(f"k must be an integer in [0, {cache.k_max}], got {k}")
    V_star = cache.limits["value"]
    out = {"k": k, "in_place": bool(in_place), "values": {}, "error": {}, "optimal": {}}
    for method in figures.SWEEP_METHODS:
        V = cache.history(method, in_place)[k]
        out["values"][method] = V
        out["error"][method] = float(np.abs(V - cache.limits[method]).max())
        out["optimal"][method] = figures.greedy_is_optimal(cache.world, V, gamma=cache.gamma, V_star=V_star)
    return out


def sweep_draw(fig, cache, data):
    axes = fig.subplots(1, 2)
    drawn = {}
    for ax, method in zip(axes, figures.SWEEP_METHODS):
        vmin, vmax = cache.colour_range(method)
        drawn[method] = figures.draw_sweep(
            ax, cache.world, data["values"][method], gamma=cache.gamma, vmin=vmin, vmax=vmax, colorbar=True
        )

    def refresh(data):
        for ax, method in zip(axes, figures.SWEEP_METHODS):
            figures.draw_sweep(ax, cache.world, data["values"][method], gamma=cache.gamma, drawn=drawn[method])
            ax.set_title(f"{_SWEEP_TITLES[method]}: k = {data['k']}", fontsize="medium")

    refresh(data)
    return refresh


def sweep_panel(world=None, *, k=1, in_place=False, gamma=1.0, k_max=20):
    """A slider over the sweep k (and a toggle between two-array and in-place sweeps): the values
    of policy evaluation (random policy) and value iteration after k sweeps, and their greedy
    actions, as in Sutton & Barto's Fig 4.1. ``world`` defaults to their 4x4 grid."""
    import ipywidgets as w

    world = figures.sutton_grid() if world is None else world
    cache = _SweepCache(world, gamma, int(k_max))
    controls = {
        "k": _slider("int", k, 0, int(k_max), 1, "sweeps k"),
        "in_place": w.ToggleButtons(
            options=[("two arrays (S&B)", False), ("in place (thesis)", True)],
            value=bool(in_place),
            description="sweep",
            style={"description_width": "initial", "button_width": "11em"},
        ),
    }

    def status(d):
        yes = {True: "yes", False: "no"}
        return (
            f"after k = {d['k']} sweeps ({'in place' if d['in_place'] else 'two arrays'}): "
            f"largest distance to the limit {d['error']['evaluation']:.3f} (evaluation), "
            f"{d['error']['value']:.3f} (value iteration); greedy policy optimal: "
            f"{yes[d['optimal']['evaluation']]} (evaluation), {yes[d['optimal']['value']]} (value iteration)"
        )

    return LivePanel(
        controls,
        lambda **v: sweep_compute(cache, **v),
        lambda fig, d: sweep_draw(fig, cache, d),
        figsize=(9.4, 4.0),
        status=status,
        title=f"Sweep by sweep on {world.name}, gamma = {gamma:g}: V_k (colour, numbers) and its greedy actions",
    )


# -- dynamic programming (section 2.5) -----------------------------------------------------------

CHANGE_THRESHOLD = 0.1  # the thesis's: a value "change" is a move by more than 0.1


@dataclass
class DPView:
    """What the DP panel shows: the final values and policy, and per iteration (policy iteration)
    or per sweep (value iteration) the value and policy changes."""

    V: np.ndarray
    policy: np.ndarray
    value_changes: np.ndarray
    policy_changes: np.ndarray
    sweeps: int
    iterations: int
    updates: int
    converged: bool
    first_success: int | None = None


def dp_compute(world, *, method="value", gamma=0.9, residual=1e-3, start=figures.START):
    """Value iteration (``method="value"``), or policy iteration as the residual experiment runs it
    (``"policy"``: from the ``start`` policy, values carried over, ``figures.run_policy_iteration``)."""
    if method == "value":
        res = dp.value_iteration(world, gamma=gamma, residual=residual, change_threshold=CHANGE_THRESHOLD)
        return DPView(
            V=res.V,
            policy=res.policy,
            value_changes=res.history["value_changes"],
            policy_changes=res.history["policy_changes"],
            sweeps=res.sweeps,
            iterations=res.iterations,
            updates=res.updates,
            converged=res.converged,
        )
    run = figures.run_policy_iteration(
        world,
        residual=residual,
        gamma=gamma,
        episodes=None,
        max_steps=world.n_states,
        start=start,
        skip=0,
        change_threshold=CHANGE_THRESHOLD,
        check_optimal=False,
    )
    return DPView(
        V=run.V,
        policy=run.policies[-1],
        value_changes=run.value_changes,
        policy_changes=run.policy_changes,
        sweeps=int(run.sweeps.sum()),
        iterations=run.iterations,
        updates=int(run.updates.sum()),
        converged=run.converged,
        first_success=run.first_success,
    )


def dp_draw(fig, world, view, method):
    grid = fig.add_gridspec(2, 2, width_ratios=(1.25, 1))
    left = fig.add_subplot(grid[:, 0])
    plot.maze(world, ax=left, values=view.V, policy=view.policy, legend=False, title="V and its greedy policy")
    heat, arrows = left.images[1], left.collections[-1]
    heat.colorbar.set_label("V(s)")
    unit = "sweep" if method == "value" else "policy-iteration iteration"
    # One axis each: a single large count of value changes would flatten the policy changes.
    rights = {}
    for row, (key, label) in enumerate(
        (("value_changes", f"values moved by > {CHANGE_THRESHOLD:g}"), ("policy_changes", "actions changed"))
    ):
        ax = fig.add_subplot(grid[row, 1])
        (line,) = ax.plot(*_history(view, key), "o-" if row == 0 else "s-", ms=3, color=f"C{row}")
        ax.set_yscale("symlog", linthresh=1)
        ax.set_ylabel(f"{label}\n(symlog)", fontsize="small")
        ax.set_title(f"{label} per {unit.split()[-1]}", fontsize="small")
        ax.grid(True, alpha=0.3)
        rights[key] = (ax, line)
    rights["policy_changes"][0].set_xlabel(unit)

    def refresh(view):
        heat.set_data(plot.state_grid(world, view.V))
        heat.autoscale()
        arrows.set_UVC(*plot.greedy_arrows(world, view.policy)[2:])
        for key, (ax, line) in rights.items():
            line.set_data(*_history(view, key))
            ax.relim()
            ax.autoscale_view()

    return refresh


def _history(view, key):
    y = np.asarray(getattr(view, key))
    return np.arange(1, len(y) + 1), y


def dp_panel(world, *, method="value", gamma=0.9, residual=1e-3, start=figures.START):
    """gamma and residual sliders over value iteration (``method="value"``) or policy iteration."""
    controls = {
        "gamma": _slider("float", gamma, 0.0, 0.999, 0.001, "gamma", readout_format=".3f"),
        "residual": _slider("log", residual, -6, 2, 0.25, "residual"),
    }

    def status(v):
        text = f"{v.sweeps} sweeps, {v.iterations} iterations, {v.updates:,} value updates, converged: {v.converged}"
        if method == "policy":
            first = "never" if v.first_success is None else f"iteration {v.first_success}"
            text += f"; first policy to reach the goal: {first}"
        return text

    return LivePanel(
        controls,
        lambda **v: dp_compute(world, method=method, start=start, **v),
        lambda fig, res: dp_draw(fig, world, res, method),
        figsize=(8.8, 4.0),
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
