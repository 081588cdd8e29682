"""Chapter 1's live panel: a first agent (Q-learning) learns a maze while the sliders move.

Each slider shows on screen:

* ``epsilon`` changes what the agent does: the learning curve, the greedy path, the count of runs
  that end on a shortest path;
* ``alpha`` changes how far the goal's value has travelled back after the episodes: the value
  heatmap and the start value ``V(S) = max_a Q(S, a)`` in the status line;
* ``gamma`` changes what the values are worth: the heatmap, ``V(S)`` and the value it converges
  to, ``V*(S)`` (the return of a best path: ``gamma**13`` on the Dyna maze), both in the status line.

``first_agent_compute`` asks the library for the numbers, ``first_agent_draw`` draws them (with a
``refresh`` that updates the artists in place) and ``first_agent_panel`` ties them to sliders.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm, Normalize
from matplotlib.ticker import FormatStrFormatter, LogLocator, NullLocator

from .. import plot
from ..agents.onestep import QLearning
from ..dp import value_iteration
from ..explore import EpsilonGreedy
from ..stats import band_label
from ..worlds.mdp import greedy_path
from .panel import LivePanel, _fill_band, _mean_band, _slider

__all__ = ["first_agent_compute", "first_agent_draw", "first_agent_status", "first_agent_panel"]

LOG_FLOOR = 1e-8  # the smallest value the log colour scale shows (smaller ones get its colour)


def first_agent_compute(world, *, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=30, seed=0):
    """Q-learning with epsilon-greedy exploration on ``world``, ``runs`` runs of ``episodes`` episodes.

    Returns a dict: ``result`` (the RunResult), ``paths`` (each run's greedy path), ``shortest``
    (steps of a shortest path), ``start`` (the start state), ``v_start`` (each run's
    ``max_a Q(start, a)``), ``v_star`` (the optimal ``V*(start)`` by value iteration at this gamma),
    ``v_star_all`` (``V*`` of every state) and ``values`` (run 0's ``max_a Q(s, a)`` per state).
    """
    from ..run import run

    agent = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    start = int(world.start_states[0])
    v_star = value_iteration(world, gamma=gamma, residual=1e-10).V
    return {
        "result": res,
        "paths": [greedy_path(world, q) for q in res.Q],
        "shortest": len(world.shortest_path()) - 1,
        "start": start,
        "v_start": res.Q[:, start, :].max(axis=1),
        "v_star": float(v_star[start]),
        "v_star_all": v_star,
        "values": res.Q[0].max(axis=1),
    }


def _reaches_goal(world, path):
    return bool(world.terminal[path[-1]])


def _path_title(world, path):
    if _reaches_goal(world, path):
        return f"run 0: V(s) and greedy path ({len(path) - 1} steps)"
    return "run 0: V(s); greedy policy loops"


def _log_scale(world) -> bool:
    """Values span decades where no reward is negative: a log colour scale; otherwise linear."""
    return float(np.min(world.to_mdp().reward)) >= 0.0


def _limits(world, data):
    """The linear colour scale: from the lowest optimal value to 0 (or the highest)."""
    v = np.asarray(data["v_star_all"])[~np.asarray(world.terminal)]
    return float(min(v.min(), 0.0)), float(max(v.max(), 0.0))


def first_agent_draw(fig, world, data):
    """Left: mean steps per episode (log scale, band: the 95 % t interval of the mean over the runs,
    none from fewer than 5 runs) against the shortest path; right: run 0's state values
    ``max_a Q(s, a)`` as a heatmap, with its greedy path.

    Returns ``refresh(data)``, which updates the same artists in place.
    """
    curve, board = fig.subplots(1, 2, width_ratios=(1.0, 1.15))
    res = data["result"]
    x = np.arange(1, res.episodes + 1)

    style = dict(color="tab:blue", alpha=0.25)
    mean, low, high = _mean_band(res.steps)
    (line,) = curve.plot(x, mean, color="tab:blue", label=f"mean of {res.runs} runs")
    band = [_fill_band(curve, x, low, high, **style)]
    curve.axhline(data["shortest"], color="tab:green", ls="--", label=f"shortest path ({data['shortest']} steps)")
    curve.set_yscale("log")
    curve.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    curve.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    curve.yaxis.set_minor_locator(NullLocator())  # few ticks: axis drawing is most of a redraw
    curve.set_xlabel("episode")
    curve.set_ylabel("steps per episode (log scale)")
    curve.set_title("learning curve")
    curve.grid(True, alpha=0.3)
    legend = curve.legend(fontsize="small", loc="upper right", title=band_label(res.runs), title_fontsize="x-small")

    log = _log_scale(world)
    norm = LogNorm(vmin=LOG_FLOOR, vmax=1.0) if log else Normalize(*_limits(world, data))
    label = "V(s) = max_a Q(s, a)" + (" (log scale; blank: 0)" if log else "")
    path = data["paths"][0]
    plot.maze(
        world,
        ax=board,
        values=data["values"],
        path=path,
        legend=False,
        norm=norm,
        colorbar_label=label,
        title=_path_title(world, path),
    )
    heat = board.images[1]
    if log:
        heat.colorbar.ax.yaxis.set_minor_locator(NullLocator())
    route, ends = board.lines[0], board.lines[1]

    def refresh(data):
        res = data["result"]
        mean, low, high = _mean_band(res.steps)
        line.set_data(x, mean)
        band[0] = _fill_band(curve, x, low, high, band[0], **style)
        legend.get_title().set_text(band_label(res.runs))
        curve.relim()
        curve.autoscale_view()
        heat.set_data(plot.state_grid(world, data["values"]))
        if not log:
            heat.set_clim(*_limits(world, data))
        path = data["paths"][0]
        rc = world.coords[np.asarray(path, dtype=np.int64)]
        route.set_data(rc[:, 1], rc[:, 0])
        ends.set_data(rc[[0, -1], 1], rc[[0, -1], 0])
        board.set_title(_path_title(world, path))

    return refresh


def first_agent_status(world, data) -> str:
    """The panel's status line: the start value against its optimum, the greedy paths, the last
    episodes' length. Every number moves with at least one slider."""
    res, shortest = data["result"], data["shortest"]
    best = sum(_reaches_goal(world, p) and len(p) - 1 == shortest for p in data["paths"])
    v, v_star = float(np.mean(data["v_start"])), data["v_star"]
    share = f" ({100 * v / v_star:.3g} % of it)" if v_star > 0 else ""
    last = min(10, res.episodes)
    return (
        f"V(S) = max_a Q(S, a) = {v:.3g} (mean of {res.runs} runs); "
        f"converged it would be V*(S) = {v_star:.3g}{share}<br>"
        f"{best} of {res.runs} runs end with a shortest greedy path ({shortest} steps); "
        f"last {last} episodes: {res.steps[:, -last:].mean():.1f} steps per episode"
    )


def first_agent_panel(world, *, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=30, seed=0):
    """alpha, gamma and epsilon sliders over Q-learning on a maze (chapter 1): the learning curve,
    run 0's values and greedy path, and a status line with V(S), V*(S) and the greedy paths."""
    controls = {
        "alpha": _slider("float", alpha, 0.01, 1.0, 0.01, "alpha"),
        "gamma": _slider("float", gamma, 0.5, 1.0, 0.01, "gamma"),
        "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "epsilon"),
    }
    return LivePanel(
        controls,
        lambda **v: first_agent_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, data: first_agent_draw(fig, world, data),
        figsize=(9.4, 3.6),
        status=lambda data: first_agent_status(world, data),
        title=f"Q-learning on {world.name}: {episodes} episodes, {runs} runs",
    )
