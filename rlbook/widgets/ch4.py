"""Chapter 4's live panels: how much to explore, moved by a slider.

* ``epsilon_panel``: epsilon-greedy Q-learning on the 15x15 maze (figs 4.2-4.4). The ``epsilon``
  slider re-runs the averaged runs and moves the learning curve, the learned values and greedy
  arrows, and the marker on the full sweep; the ``goal`` menu switches between the chapter's reading
  of the goal reward (100) and the literal one (1), where no epsilon beats the greedy agent.
* ``boltzmann_panel``: Boltzmann Q-learning on the hidden-goal task (figs 4.7-4.8). The ``T``
  slider moves the reward curve, the values and arrows (towards the sub-goal g at a small T,
  through the painful cells to G at a balanced one), the marker on the temperature sweep and the
  count of runs that found and learned G.
* ``max_boltzmann_panel``: Max-Boltzmann on the hidden-goal task (fig 4.9's strategy): ``epsilon``
  (how often to explore) and ``T`` (how evenly), against plain Boltzmann at the same T and
  epsilon-greedy at the same epsilon, both re-run with it.

Each panel re-runs a small multi-run comparison on every move (numba, all cores; tens of
milliseconds at the defaults). The heavy sweeps behind the marker panels are the chapter's figure
experiments, passed in (or taken from ``rlbook.figures``' session cache): a slider never recomputes
them. ``*_compute`` asks the library for the numbers, ``*_draw`` draws them and returns a
``refresh`` that updates the artists in place, ``*_panel`` ties them to sliders.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from matplotlib.ticker import FormatStrFormatter, LogLocator, MaxNLocator, NullLocator

from .. import figures, plot
from ..explore import Boltzmann, EpsilonGreedy, MaxBoltzmann
from ..greedy import first_best
from ..run import run
from ..stats import band_label
from .panel import LivePanel, _fill_band, _interval_text, _mean_band, _slider

__all__ = [
    "epsilon_compute",
    "epsilon_draw",
    "epsilon_panel",
    "boltzmann_compute",
    "boltzmann_draw",
    "boltzmann_panel",
    "max_boltzmann_compute",
    "max_boltzmann_draw",
    "max_boltzmann_panel",
]

WINDOW = 10  # trailing mean of the per-episode curves
GOALS = (1.0, 100.0)


@cache
def _world(problem, goal):
    return figures.ch4_world(problem, goal=goal)


def _run(world, explore, episodes, runs, seed, max_steps=None):
    return run(
        world,
        figures.q_agent(explore),
        episodes=episodes,
        runs=runs,
        seed=seed,
        n_jobs=-1,
        max_steps=max_steps,
        progress=False,
    )


@cache
def _baseline(problem, goal, parameter, value, episodes, runs, seed, max_steps):
    """A reference run the panel keeps for the session (the greedy agent of the epsilon panel)."""
    explore = {"epsilon": EpsilonGreedy, "T": Boltzmann}[parameter](value)
    return _run(_world(problem, goal), explore, episodes, runs, seed, max_steps)


def _smoothed(res, record):
    x = res.curves()[record].astype(np.float64)
    return _mean_band(plot._moving_average(x, WINDOW))  # mean, low, high (None: too few runs)


def _mean_q(res):
    return res.Q.mean(axis=0)


def _arrows(world, Q):
    """Greedy arrows of a Q table, one per non-terminal state; none (NaN) where Q was never moved."""
    x, y, u, v = plot.greedy_arrows(world, first_best(Q))
    keep = ~np.asarray(world.terminal) & (world.cells[world.coords[:, 0], world.coords[:, 1]] != "C")
    moved = np.any(Q != 0.0, axis=1)[keep]
    return x, y, np.where(moved, u, np.nan), np.where(moved, v, np.nan)


def _log_slider(value, description, lo=-1.0, hi=2.5, step=0.05):
    """A slider over log10 of the value (0.1 to about 300 by default), read out as a plain number."""
    import ipywidgets as w

    return w.FloatLogSlider(
        value=value,
        base=10,
        min=lo,
        max=hi,
        step=step,
        description=description,
        readout_format=".3g",
        continuous_update=False,
        style={"description_width": "initial"},
    )


def _few_ticks(ax, log=True):
    """Few tick labels (drawing text is most of a redraw)."""
    if log:
        ax.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 3.0)))
        ax.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.yaxis.set_minor_locator(NullLocator())
    else:
        ax.yaxis.set_major_locator(MaxNLocator(5))
    ax.xaxis.set_major_locator(MaxNLocator(4))


class _Band:
    """A mean line with its band (the 95 % t interval of the mean over the runs; none from fewer
    than 5 runs) that can be redrawn in place."""

    def __init__(self, ax, x, mean, low, high, **style):
        self.ax, self.x, self.style = ax, x, style
        (self.line,) = ax.plot(x, mean, **style)
        self.band = _fill_band(ax, x, low, high, color=self.line.get_color(), alpha=0.22)

    def update(self, mean, low, high):
        self.line.set_data(self.x, mean)
        self.band = _fill_band(self.ax, self.x, low, high, self.band, color=self.line.get_color(), alpha=0.22)


def _board(ax, world, Q, title, label):
    plot.maze(world, ax=ax, values=Q.max(axis=1), legend=False, colorbar_label=label, title=title)
    x, y, u, v = _arrows(world, Q)
    arrows = ax.quiver(
        x,
        y,
        u,
        v,
        angles="xy",
        scale_units="xy",
        scale=2.4,
        pivot="tail",
        width=0.005,
        headwidth=4,
        headlength=4,
        headaxislength=3.5,
        zorder=3,
    )
    heat = ax.images[1]
    heat.colorbar.ax.yaxis.set_major_locator(MaxNLocator(4))  # few tick labels: text is most of a redraw
    plot.steady_colorbar(heat.colorbar)  # its label stays put when a redraw widens the tick labels

    def refresh(Q, title):
        heat.set_data(plot.state_grid(world, Q.max(axis=1)))
        heat.autoscale()
        arrows.set_UVC(*_arrows(world, Q)[2:])
        ax.set_title(title, fontsize="medium")

    ax.set_title(title, fontsize="medium")
    return refresh


# -- epsilon-greedy on the 15x15 maze (figs 4.2-4.4) -------------------------------------------------
def epsilon_compute(*, epsilon=0.05, goal=100.0, episodes=200, runs=8, seed=0, max_steps=5000):
    """epsilon-greedy Q-learning on the 15x15 maze with the goal reward ``goal``: ``runs`` runs of
    ``episodes`` episodes (episodes cut at ``max_steps``), and the greedy agent (kept)."""
    world = _world("maze-15x15", float(goal))
    return {
        "goal": float(goal),
        "epsilon": float(epsilon),
        "result": _run(world, EpsilonGreedy(epsilon), episodes, runs, seed, max_steps),
        "greedy": _baseline("maze-15x15", float(goal), "epsilon", 0.0, episodes, runs, seed, max_steps),
    }


def _sweep_line(sweeps, goal):
    sw = (sweeps or {}).get(float(goal))
    if sw is None:
        return np.array([np.nan]), np.array([np.nan])
    return np.asarray(sw.values), sw.total("steps")[0] / sw.episodes


def epsilon_draw(fig, data, sweeps=None):
    """Left: steps per episode (trailing mean, 95 % interval of the mean) at this epsilon and of the greedy agent;
    middle: the mean learned values and greedy arrows; right (with ``sweeps``): the full sweep's
    mean steps per episode against epsilon, a marker at the slider's epsilon."""
    ncols = 3 if sweeps else 2
    axes = fig.subplots(1, ncols, width_ratios=(1.0, 1.05, 0.8)[:ncols])
    curve, board = axes[0], axes[1]
    res, base = data["result"], data["greedy"]
    x = np.arange(1, res.episodes + 1)
    now = _Band(curve, x, *_smoothed(res, "steps"), color="tab:blue", label=f"ε = {data['epsilon']:g}")
    greedy = _Band(curve, x, *_smoothed(base, "steps"), color="tab:red", ls="--", lw=1.0, label="greedy (ε = 0)")
    fastest = figures.expected_steps(_world("maze-15x15", data["goal"]))["fastest"]
    curve.axhline(fastest, color="tab:green", ls=":", lw=1, label=f"fastest policy ({fastest:.1f})")
    curve.set_yscale("log")
    _few_ticks(curve)
    curve.set_xlabel("episode")
    curve.set_ylabel(f"steps per episode (log)\nmean of {res.runs} runs, trailing {WINDOW}-episode mean")
    legend = curve.legend(fontsize="small", loc="upper right", title=band_label(res.runs), title_fontsize="x-small")
    world = _world("maze-15x15", data["goal"])
    refresh_board = _board(board, world, _mean_q(res), _board_title(data), "max_a Q(s, a), mean of the runs")
    marker = None
    shown_goal = [data["goal"]]
    if sweeps:
        ax = axes[2]
        (sweep_line,) = ax.plot(*_sweep_line(sweeps, data["goal"]), "o-", ms=3, color="tab:gray")
        marker = ax.axvline(data["epsilon"], color="tab:blue", lw=1.5)
        sw = next(iter(sweeps.values()))
        ax.set_xscale("symlog", linthresh=0.01, linscale=0.6)
        ax.set_xlim(-0.002, 1.05)
        ax.set_yscale("log")
        _few_ticks(ax)
        ax.set_xticks([0, 0.01, 0.1, 1.0], ["0", ".01", ".1", "1"])
        ax.set_xlabel("ε (symlog axis)")
        ax.set_ylabel(f"mean steps per episode\nover {sw.episodes} episodes")
        ax.set_title(f"fig 4.3's sweep, {sw.runs} runs (computed once)", fontsize="small")

    def refresh(data):
        res, base = data["result"], data["greedy"]
        now.update(*_smoothed(res, "steps"))
        greedy.update(*_smoothed(base, "steps"))
        legend.texts[0].set_text(f"ε = {data['epsilon']:g}")
        curve.relim()
        curve.autoscale_view()
        refresh_board(_mean_q(res), _board_title(data))
        if marker is not None:
            marker.set_xdata([data["epsilon"]] * 2)
            if data["goal"] != shown_goal[0]:  # another sweep: new data, new y range
                shown_goal[0] = data["goal"]
                sweep_line.set_data(*_sweep_line(sweeps, data["goal"]))
                axes[2].relim()
                axes[2].autoscale_view(scalex=False)

    return refresh


def _board_title(data):
    return f"goal reward {data['goal']:g}: values and greedy arrows"


def _epsilon_status(data):
    res, base = data["result"], data["greedy"]
    total = _interval_text(res.steps.sum(axis=1))
    last = min(20, res.episodes)
    cut = int(res.truncated.sum())
    return (
        f"ε = {data['epsilon']:g}, goal reward {data['goal']:g}: {total} steps in "
        f"{res.episodes} episodes (greedy: {base.steps.sum(axis=1).mean():,.0f}); last {last} episodes "
        f"{res.steps[:, -last:].mean():.1f} steps each" + (f"; {cut} episodes cut at the step limit" if cut else "")
    )


def epsilon_panel(*, epsilon=0.05, goal=100.0, episodes=200, runs=8, seed=0, sweeps=None):
    """An epsilon slider and a goal-reward menu over epsilon-greedy Q-learning on the 15x15 maze.
    ``sweeps``: ``{goal: figures.epsilon_sweep(...)}``, drawn with a marker at the slider's epsilon."""
    import ipywidgets as w

    controls = {
        "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "ε"),
        "goal": w.Dropdown(
            options=list(GOALS), value=float(goal), description="goal reward", layout={"width": "170px"}
        ),
    }
    return LivePanel(
        controls,
        lambda **v: epsilon_compute(episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, data: epsilon_draw(fig, data, sweeps),
        figsize=(11.5 if sweeps else 8.8, 3.7),
        status=_epsilon_status,
        title=f"ε-greedy Q-learning on the 15x15 maze: {runs} runs of {episodes} episodes per move "
        f"({band_label(runs)})",
    )


# -- Boltzmann on the hidden-goal task (figs 4.7-4.8) -----------------------------------------------
def boltzmann_compute(*, T=10.0, episodes=300, runs=10, seed=0):
    """Boltzmann Q-learning on the hidden-goal task: ``runs`` runs of ``episodes`` episodes."""
    world = _world("hidden-goal", None)
    res = _run(world, Boltzmann(T), episodes, runs, seed)
    return {
        "T": float(T),
        "result": res,
        "found": figures.found_goal(res),
        "exploits": figures.exploits_goal(res, world),
    }


def _sweep_shares(sweep):
    world = _world(sweep.problem, None)
    return np.asarray(sweep.values), np.array([figures.exploits_goal(r, world).mean() * 100 for r in sweep.results])


def _reward_lines(ax, world, episodes):
    paths = figures.hidden_goal_paths(world)
    best = figures.path_reward(world, paths["optimal"])
    sub = figures.path_reward(world, paths["without G"])
    ax.axhline(best, color="black", ls=":", lw=1, label=f"optimal path ({best:+.0f})")
    ax.axhline(sub, color="tab:blue", ls=":", lw=1, label=f"nearest g ({sub:+.0f})")


def _hidden_board_title(data):
    res = data["result"]
    return f"T = {data['T']:.3g}: greedy path to G in {int(data['exploits'].sum())}/{res.runs} runs"


def boltzmann_draw(fig, data, sweep=None):
    """Left: reward per episode (trailing mean, 95 % interval of the mean); middle: mean values and greedy arrows;
    right (with ``sweep``, fig 4.8's): the share of runs whose greedy path goes to G against T."""
    ncols = 3 if sweep is not None else 2
    axes = fig.subplots(1, ncols, width_ratios=(1.0, 0.9, 0.8)[:ncols])
    curve, board = axes[0], axes[1]
    res = data["result"]
    world = _world("hidden-goal", None)
    x = np.arange(1, res.episodes + 1)
    now = _Band(curve, x, *_smoothed(res, "reward"), color="tab:purple", label="Boltzmann")
    _reward_lines(curve, world, res.episodes)
    curve.set_ylim(-120, 90)
    _few_ticks(curve, log=False)
    curve.set_xlabel("episode")
    curve.set_ylabel(f"reward per episode\nmean of {res.runs} runs, trailing {WINDOW}-episode mean")
    curve.legend(fontsize="small", loc="lower right", title=band_label(res.runs), title_fontsize="x-small")
    refresh_board = _board(board, world, _mean_q(res), _hidden_board_title(data), "max_a Q(s, a), mean of runs")
    marker = None
    if sweep is not None:
        ax = axes[2]
        ax.plot(*_sweep_shares(sweep), "s-", ms=3, color="tab:green")
        marker = ax.axvline(data["T"], color="tab:purple", lw=1.5)
        ax.set_xscale("log")
        ax.set_ylim(-3, 103)
        ax.set_xlabel("T (log axis)")
        ax.set_ylabel("runs whose final greedy\npath goes to G [%]")
        ax.set_title(f"fig 4.8's sweep, {sweep.runs} runs (computed once)", fontsize="small")

    def refresh(data):
        res = data["result"]
        now.update(*_smoothed(res, "reward"))
        refresh_board(_mean_q(res), _hidden_board_title(data))
        if marker is not None:
            marker.set_xdata([data["T"]] * 2)

    return refresh


def _boltzmann_status(data):
    res = data["result"]
    last = min(50, res.episodes)
    return (
        f"T = {data['T']:g}: {int(data['found'].sum())} of {res.runs} runs entered G at least once, "
        f"{int(data['exploits'].sum())} learned to go there; mean reward of the last {last} episodes "
        f"{res.reward[:, -last:].mean():+.1f} (optimal +76, nearest sub-goal -6)"
    )


def boltzmann_panel(*, T=10.0, episodes=300, runs=10, seed=0, sweep=None):
    """A temperature slider over Boltzmann Q-learning on the hidden-goal task. ``sweep``:
    ``figures.hidden_goal_sweep(...)`` (fig 4.8's), drawn with a marker at the slider's T."""
    controls = {"T": _log_slider(T, "T")}
    return LivePanel(
        controls,
        lambda **v: boltzmann_compute(episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, data: boltzmann_draw(fig, data, sweep),
        figsize=(11.5 if sweep is not None else 8.4, 3.7),
        status=_boltzmann_status,
        title=f"Boltzmann Q-learning on the hidden-goal task: {runs} runs of {episodes} episodes per move "
        f"({band_label(runs)})",
    )


# -- Max-Boltzmann on the hidden-goal task (fig 4.9's strategy) -------------------------------------
MB_NAMES = ("Max-Boltzmann", "Boltzmann (same T)", "ε-greedy (same ε)")


def max_boltzmann_compute(*, epsilon=0.6, T=15.0, episodes=250, runs=8, seed=0):
    """Max-Boltzmann(epsilon, T) on the hidden-goal task, with plain Boltzmann(T) and
    epsilon-greedy(epsilon) from the same seeds."""
    world = _world("hidden-goal", None)
    strategies = (MaxBoltzmann(epsilon, T), Boltzmann(T), EpsilonGreedy(epsilon))
    results = {name: _run(world, s, episodes, runs, seed) for name, s in zip(MB_NAMES, strategies)}
    return {
        "epsilon": float(epsilon),
        "T": float(T),
        "results": results,
        "exploits": {name: figures.exploits_goal(r, world) for name, r in results.items()},
    }


def max_boltzmann_draw(fig, data):
    """Left: reward per episode of the three strategies (trailing mean, 95 % interval of the mean); right:
    Max-Boltzmann's mean values and greedy arrows."""
    curve, board = fig.subplots(1, 2, width_ratios=(1.25, 0.9))
    world = _world("hidden-goal", None)
    first = data["results"][MB_NAMES[0]]
    x = np.arange(1, first.episodes + 1)
    styles = {
        MB_NAMES[0]: dict(color="tab:orange", lw=1.8),
        MB_NAMES[1]: dict(color="tab:purple", lw=1.0),
        MB_NAMES[2]: dict(color="#444444", lw=1.0, ls="--"),
    }
    bands = {n: _Band(curve, x, *_smoothed(r, "reward"), label=n, **styles[n]) for n, r in data["results"].items()}
    _reward_lines(curve, world, first.episodes)
    curve.set_ylim(-120, 90)
    _few_ticks(curve, log=False)
    curve.set_xlabel("episode")
    curve.set_ylabel(f"reward per episode\nmean of {first.runs} runs, trailing {WINDOW}-episode mean")
    curve.legend(fontsize="small", loc="lower right", ncol=2, title=band_label(first.runs), title_fontsize="x-small")
    refresh_board = _board(board, world, _mean_q(first), _mb_title(data), "max_a Q(s, a), mean of runs")

    def refresh(data):
        for n, r in data["results"].items():
            bands[n].update(*_smoothed(r, "reward"))
        refresh_board(_mean_q(data["results"][MB_NAMES[0]]), _mb_title(data))

    return refresh


def _mb_title(data):
    res = data["results"][MB_NAMES[0]]
    return f"Max-Boltzmann: greedy path to G in {int(data['exploits'][MB_NAMES[0]].sum())}/{res.runs} runs"


def _mb_status(data):
    parts = []
    for name, res in data["results"].items():
        parts.append(
            f"{name}: {res.reward.sum(axis=1).mean():+,.0f} total, G learned in "
            f"{int(data['exploits'][name].sum())}/{res.runs}"
        )
    return f"ε = {data['epsilon']:g}, T = {data['T']:g} &mdash; " + "; ".join(parts)


def max_boltzmann_panel(*, epsilon=0.6, T=15.0, episodes=250, runs=8, seed=0):
    """epsilon and T sliders over Max-Boltzmann Q-learning on the hidden-goal task, with plain
    Boltzmann at the same T and epsilon-greedy at the same epsilon for comparison."""
    controls = {
        "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "ε"),
        "T": _log_slider(T, "T"),
    }
    return LivePanel(
        controls,
        lambda **v: max_boltzmann_compute(episodes=episodes, runs=runs, seed=seed, **v),
        max_boltzmann_draw,
        figsize=(9.6, 3.7),
        status=_mb_status,
        title=f"Max-Boltzmann on the hidden-goal task: {runs} runs of {episodes} episodes per move "
        f"({band_label(runs)})",
    )


#: What ``make bench`` times (benchmarks/sliders.py): each panel at its defaults, one slider moved.
def _with_sweeps():
    """The epsilon panel as the chapter shows it, with both goal readings' sweeps (small ones here:
    a sweep is computed once, before any slider moves, and only its drawing is timed)."""
    sweeps = {g: figures.epsilon_sweep((0.0, 0.01, 0.05, 0.1, 0.3, 1.0), episodes=200, runs=4, goal=g) for g in GOALS}
    return epsilon_panel(sweeps=sweeps)


def _with_hidden_sweep():
    return boltzmann_panel(sweep=figures.hidden_goal_sweep((0.1, 1.0, 3.0, 10.0, 30.0), episodes=200, runs=4))


SLIDER_BENCHMARKS = {
    "ch4 epsilon-greedy on the 15x15 maze (epsilon slider)": (
        lambda: epsilon_panel(),
        [{"epsilon": e} for e in (0.02, 0.05, 0.1, 0.2, 0.05)],
    ),
    "ch4 epsilon-greedy with the sweep, as in the chapter (epsilon slider, goal menu)": (
        _with_sweeps,
        [{"epsilon": e} for e in (0.02, 0.05, 0.1, 0.2, 0.05)] + [{"goal": 1.0}, {"goal": 100.0}],
    ),
    "ch4 Boltzmann on the hidden-goal task (T slider)": (
        lambda: boltzmann_panel(),
        [{"T": t} for t in (3.0, 5.0, 10.0, 15.0, 10.0)],
    ),
    "ch4 Boltzmann with fig 4.8's sweep, as in the chapter (T slider)": (
        _with_hidden_sweep,
        [{"T": t} for t in (3.0, 5.0, 10.0, 15.0, 10.0)],
    ),
    "ch4 Max-Boltzmann on the hidden-goal task (epsilon and T sliders)": (
        lambda: max_boltzmann_panel(),
        [{"epsilon": 0.5}, {"epsilon": 0.7}, {"T": 10.0}, {"T": 20.0}, {"epsilon": 0.6}],
    ),
}
