"""Chapter 5's live panels: SARSA against Q-learning on a cliff while the sliders move.

``on_off_panel(world)`` (epsilon-greedy: epsilon and alpha sliders) and
``on_off_panel(world, strategy="max-boltzmann")`` (epsilon, T and alpha) each re-run both learners
from the same seeds, several runs averaged, on every slider move, and show:

* left, the reward per episode and the falls off the cliff per episode (mean of the runs with the
  95 % t interval of the mean as a band, none from fewer than 5 runs; trailing mean over 10
  episodes);
* right, one maze per learner: run 0's state values ``max_a Q(s, a)`` (one colour scale for both),
  its greedy actions, its greedy path (solid) and the path the learner converges to in
  expectation (dashed, by dynamic programming: ``figures.behaviour_values``);
* below, one legend: the learners' colours, the two paths' line styles and what the band is.

What each slider moves: ``epsilon`` how often the agents explore, so the falls, the reward gap and
SARSA's path (it moves away from the edge as epsilon grows); ``alpha`` how fast and how noisily
both learn (the curves, run 0's values and paths); ``T`` how evenly Max-Boltzmann explores (the
falls: a hot T also tries the abyss). The dynamic-programming path of each setting is computed
once and kept for the session (``_expected_path``): a slider move only re-runs the learners.

``on_off_compute`` asks the library for the numbers, ``on_off_draw`` draws them (with a
``refresh`` that updates the artists in place), ``on_off_panel`` ties them to sliders.
"""

from __future__ import annotations

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from .. import figures, plot
from ..explore import EpsilonGreedy, MaxBoltzmann
from ..stats import MIN_BAND_RUNS, band_label
from ..worlds.mdp import greedy_path
from .panel import LivePanel, _fill_band, _mean_band, _slider

__all__ = ["ON_OFF_STRATEGIES", "on_off_compute", "on_off_draw", "on_off_status", "on_off_panel"]

ON_OFF_STRATEGIES = ("epsilon-greedy", "max-boltzmann")
NAMES = ("SARSA", "Q-learning")
WINDOW = 10  # trailing mean of the per-episode curves

_EXPECTED: dict = {}  # (world, gamma[, strategy, epsilon, T]) -> greedy path of the DP fixed point


def _strategy(strategy, epsilon, T):
    if strategy == "epsilon-greedy":
        return EpsilonGreedy(epsilon)
    if strategy == "max-boltzmann":
        return MaxBoltzmann(epsilon, T)
    raise ValueError(f"strategy must be one of {', '.join(map(repr, ON_OFF_STRATEGIES))}, got {strategy!r}")


def _expected_path(world, strategy, epsilon, T, gamma):
    """The greedy paths of the values SARSA and Q-learning converge to in expectation (DP),
    computed once per setting and kept for the session."""
    where = (id(world), world.name, world.text, float(gamma))
    sarsa_key = where + (strategy, round(float(epsilon), 6), round(float(T), 6))
    if sarsa_key not in _EXPECTED:
        explore = _strategy(strategy, epsilon, T)
        _EXPECTED[sarsa_key] = greedy_path(world, figures.behaviour_values(world, explore, gamma=gamma))
    if where not in _EXPECTED:
        _EXPECTED[where] = greedy_path(world, figures.behaviour_values(world, None, gamma=gamma))
    return _EXPECTED[sarsa_key], _EXPECTED[where]


def _smooth(data, window):
    c = np.cumsum(data, axis=1)
    out = c.copy()
    out[:, window:] = c[:, window:] - c[:, :-window]
    return out / np.minimum(np.arange(1, data.shape[1] + 1), window)


def on_off_compute(
    world, *, strategy="epsilon-greedy", epsilon=0.1, T=15.0, alpha=0.2, gamma=0.99, episodes=300, runs=10, seed=0
):
    """SARSA and Q-learning with the same strategy on ``world`` (``figures.on_off_comparison``).

    Returns a dict: ``comparison``; per learner (``"SARSA"``, ``"Q-learning"``) the curves
    ``reward`` and ``falls`` (mean, low, high: the mean over the runs of the trailing mean over 10
    episodes and its 95 % t interval; low and high None from fewer than 5 runs),
    ``values`` (run 0's max_a Q), ``policy`` (run 0's greedy actions), ``path`` (run 0's greedy path),
    ``expected`` (the greedy path of the learner's fixed point by DP), ``counts`` (greedy path
    lengths over the runs), ``total`` (mean total reward) and ``falls_total``.
    """
    explore = _strategy(strategy, epsilon, T)
    cmp = figures.on_off_comparison(world, explore, alpha=alpha, gamma=gamma, episodes=episodes, runs=runs, seed=seed)
    expected = dict(zip(NAMES, _expected_path(world, strategy, epsilon, T, gamma)))
    data = {"comparison": cmp, "shortest": len(world.shortest_path()) - 1}
    for name in NAMES:
        res = cmp[name]
        f = figures.falls(world, res)
        curves = {}
        for key, values in (("reward", res.reward.astype(float)), ("falls", f)):
            curves[key] = _mean_band(_smooth(values, WINDOW))
        data[name] = dict(
            curves=curves,
            values=_values(world, res.Q[0]),
            policy=res.greedy_policy(0),
            path=greedy_path(world, res.Q[0]),
            steps=figures.path_steps(world, res.Q[0]),
            expected=expected[name],
            counts=figures.path_counts(world, res.Q),
            total=float(res.reward.sum(axis=1).mean()),
            falls_total=float(f.sum(axis=1).mean()),
        )
    return data


def _values(world, Q):
    """max_a Q(s, a), NaN (blank) on Sutton & Barto's cliff cells: the agent never stays there."""
    v = Q.max(axis=1)
    v[world.states_of("C")] = np.nan
    return v


def _clim(world, data):
    alive = ~np.asarray(world.terminal)
    v = np.concatenate([data[n]["values"][alive] for n in NAMES])
    v = v[np.isfinite(v)]
    low, high = float(v.min()), float(v.max())
    return (low, high) if high > low else (low - 1.0, high + 1.0)


def _maze_title(name, data):
    steps = data[name]["steps"]
    return f"{name}, run 0: " + (f"greedy path {steps} steps" if steps > 0 else "greedy policy never reaches G")


def on_off_draw(fig, world, data):
    """Left: reward and falls per episode; right: a maze per learner. Returns ``refresh(data)``."""
    grid = fig.add_gridspec(2, 2, width_ratios=(1.0, 1.45))
    reward_ax = fig.add_subplot(grid[0, 0])
    falls_ax = fig.add_subplot(grid[1, 0], sharex=reward_ax)
    episodes = data["comparison"][NAMES[0]].episodes
    x = np.arange(1, episodes + 1)
    lines, bands = {}, {}
    for ax, key in ((reward_ax, "reward"), (falls_ax, "falls")):
        for name in NAMES:
            mean, low, high = data[name]["curves"][key]
            colour = figures.AGENT_COLOURS[name]
            (lines[name, key],) = ax.plot(x, mean, color=colour, lw=1.3, label=name)
            bands[name, key] = _fill_band(ax, x, low, high, color=colour, alpha=0.2)
        ax.grid(True, alpha=0.3)
    falls_ax.set_xlabel("episode")
    reward_ax.tick_params(labelbottom=False)
    reward_ax.set_ylabel("reward per episode")
    falls_ax.set_ylabel("falls per episode")
    reward_ax.set_title(f"mean of the runs, trailing mean over {WINDOW} episodes", fontsize="small")
    low_reward = -(data["shortest"] + 1) * 5
    notes = [
        ax.text(
            0.02,
            0.03 if ax is reward_ax else 0.97,
            "",
            transform=ax.transAxes,
            fontsize="x-small",
            color="#444444",
            va="bottom" if ax is reward_ax else "top",
        )
        for ax in (reward_ax, falls_ax)
    ]
    for ax in (reward_ax, falls_ax):
        ax.xaxis.set_major_locator(MaxNLocator(4))
        ax.yaxis.set_major_locator(MaxNLocator(3))
    mazes = {}
    low, high = _clim(world, data)
    for row, name in enumerate(NAMES):
        ax = fig.add_subplot(grid[row, 1])
        plot.maze(
            world,
            ax=ax,
            values=data[name]["values"],
            policy=data[name]["policy"],
            legend=False,
            colorbar=False,
            vmin=low,
            vmax=high,
            title=_maze_title(name, data),
        )
        heat, arrows = ax.images[1], ax.collections[-1]
        rc = world.coords[np.asarray(data[name]["path"])]
        (route,) = ax.plot(rc[:, 1], rc[:, 0], "-", color=figures.AGENT_COLOURS[name], lw=2.4, zorder=5)
        ec = world.coords[np.asarray(data[name]["expected"])]
        (expected,) = ax.plot(ec[:, 1], ec[:, 0] + 0.18, "--", color="black", lw=1.2, zorder=5)
        mazes[name] = (ax, heat, arrows, route, expected)
    # One colour scale for both mazes, one colour bar.
    bar = fig.colorbar(mazes[NAMES[0]][1], ax=[mazes[n][0] for n in NAMES], fraction=0.03, pad=0.02)
    bar.set_label("max_a Q(s, a) of run 0")
    bar.locator = MaxNLocator(3)
    bar.update_ticks()
    for name in NAMES[1:]:
        mazes[name][1].norm = mazes[NAMES[0]][1].norm
    # One compact legend below the panels: the learners' colours, the maze paths' line styles and
    # what the band is (or why there is none). Its handles never change, so a redraw only paints
    # it, at a fixed place (loc="best" would search on every draw).
    runs = data["comparison"][NAMES[0]].runs
    handles = [lines[name, "reward"] for name in NAMES] + [
        Line2D([], [], color="#555555", lw=2.4, label="run 0's greedy path"),
        Line2D([], [], color="black", ls="--", lw=1.2, label="path of the DP fixed point"),
        Patch(facecolor="#555555", alpha=0.25, lw=0, label=band_label(runs)),
    ]
    # The mazes' cell kinds (the heat map covers the free cells; the terminal ones keep their colour).
    kinds = [ch for ch in ("A", "C", "G") if np.any(world.cells == ch)]
    cells = [Patch(facecolor=plot.CELL_STYLE[ch][0], edgecolor="#888888", label=plot.CELL_STYLE[ch][1]) for ch in kinds]
    band_at = len(handles) - 1  # the band's entry, which refresh() rewrites
    handles += cells
    legend = fig.legend(
        handles=handles,
        loc="outside lower center",
        ncol=4,
        fontsize="small",
        frameon=False,
        handlelength=1.5,
        columnspacing=1.2,
    )
    band_handle, band_text = legend.legend_handles[band_at], legend.get_texts()[band_at]
    band_handle.set_visible(runs >= MIN_BAND_RUNS)

    def refresh(data):
        for ax, key in ((reward_ax, "reward"), (falls_ax, "falls")):
            for name in NAMES:
                mean, low, high = data[name]["curves"][key]
                lines[name, key].set_ydata(mean)
                colour = figures.AGENT_COLOURS[name]
                bands[name, key] = _fill_band(ax, x, low, high, bands[name, key], color=colour, alpha=0.2)
        runs = data["comparison"][NAMES[0]].runs
        band_text.set_text(band_label(runs))
        band_handle.set_visible(runs >= MIN_BAND_RUNS)
        lowest = min(float(data[n]["curves"]["reward"][0].min()) for n in NAMES)
        reward_ax.set_ylim(max(low_reward, lowest - 5), 5)
        notes[0].set_text(f"clipped below {low_reward:g} (lowest mean {lowest:,.0f})" if lowest < low_reward else "")
        # Falls: scaled to the episodes after the first few windows (a new agent on Sutton & Barto's
        # cliff falls a dozen times an episode); say so when that clips the start.
        skip = min(3 * WINDOW, episodes // 4)
        top = max(0.05, 1.1 * max(float(data[n]["curves"]["falls"][0][skip:].max()) for n in NAMES))
        highest = max(float(data[n]["curves"]["falls"][0].max()) for n in NAMES)
        falls_ax.set_ylim(0, top)
        notes[1].set_text(f"clipped above {top:.2g} (highest mean {highest:.3g})" if highest > top else "")
        mazes[NAMES[0]][1].set_clim(*_clim(world, data))  # the shared norm: both mazes, the bar
        for name in NAMES:
            ax, heat, arrows, route, expected = mazes[name]
            heat.set_data(plot.state_grid(world, data[name]["values"]))
            arrows.set_UVC(*plot.greedy_arrows(world, data[name]["policy"])[2:])
            rc = world.coords[np.asarray(data[name]["path"])]
            route.set_data(rc[:, 1], rc[:, 0])
            ec = world.coords[np.asarray(data[name]["expected"])]
            expected.set_data(ec[:, 1], ec[:, 0] + 0.18)
            ax.set_title(_maze_title(name, data), fontsize="small")

    refresh(data)
    return refresh


def on_off_status(world, data) -> str:
    """Per learner: total reward, falls, greedy paths over the runs; the expected paths."""
    runs = data["comparison"][NAMES[0]].runs
    shortest = data["shortest"]
    parts = []
    for name in NAMES:
        d = data[name]
        on_edge = d["counts"].get(shortest, 0)
        expected = len(d["expected"]) - 1 if world.kind_of(d["expected"][-1]) == "G" else -1
        parts.append(
            f"<b>{name}</b>: total reward {d['total']:,.0f}, {d['falls_total']:.1f} falls a run; greedy path on the "
            f"edge ({shortest} steps) in {on_edge} of {runs} runs; expected (DP): {expected} steps"
        )
    return "<br>".join(parts)


def on_off_panel(
    world, *, strategy="epsilon-greedy", epsilon=None, T=15.0, alpha=None, gamma=None, episodes=None, runs=None, seed=0
):
    """epsilon and alpha sliders (and T for ``strategy="max-boltzmann"``) over SARSA against
    Q-learning on a cliff. Defaults: the chapter's settings for the world and the strategy, at a
    scale that recomputes within the 50 ms budget (epsilon-greedy: 500 episodes, 6 runs, sized for
    the thesis's cliff; Max-Boltzmann: 200 episodes, 10 runs, sized for Sutton & Barto's, where its
    policies converge within that)."""
    settings = figures.cliff_settings(world)
    alpha = settings["alpha"] if alpha is None else alpha
    gamma = settings["gamma"] if gamma is None else gamma
    mb = strategy == "max-boltzmann"
    _strategy(strategy, 0.1, 1.0)  # refuse an unknown strategy before building anything
    epsilon = (
        (figures.THESIS_MAX_BOLTZMANN["epsilon"] if mb else figures.THESIS_EPSILON) if epsilon is None else epsilon
    )
    episodes = (200 if mb else 500) if episodes is None else episodes
    runs = (10 if mb else 6) if runs is None else runs
    controls = {
        "epsilon": _slider("float", epsilon, 0.0, 1.0 if mb else 0.5, 0.01, "epsilon"),
        "alpha": _slider("float", alpha, 0.05, 1.0, 0.05, "alpha"),
    }
    if mb:
        controls["T"] = _slider("float", T, 1.0, 50.0, 1.0, "T")

    def compute(**v):
        return on_off_compute(
            world,
            strategy=strategy,
            T=v.get("T", T),
            epsilon=v["epsilon"],
            alpha=v["alpha"],
            gamma=gamma,
            episodes=episodes,
            runs=runs,
            seed=seed,
        )

    return LivePanel(
        controls,
        compute,
        lambda fig, data: on_off_draw(fig, world, data),
        figsize=(10.5, 4.6),
        status=lambda data: on_off_status(world, data),
        title=f"SARSA (purple) against Q-learning (orange) on {world.name}, "
        f"{'Max-Boltzmann' if mb else 'epsilon-greedy'}, gamma={gamma:g}: {episodes} episodes, {runs} runs "
        f"({band_label(runs)}; solid path: run 0's greedy path; dashed: the path of the DP fixed point)",
    )


def _cliff(name):
    from ..worlds import problems

    return problems.load(name)


#: What ``make bench`` times (benchmarks/sliders.py): each panel at its defaults, one slider moved.
SLIDER_BENCHMARKS = {
    "ch5 SARSA vs Q-learning, epsilon-greedy (thesis cliff, epsilon slider)": (
        lambda: on_off_panel(_cliff("thesis-cliff")),
        [{"epsilon": e} for e in (0.05, 0.1, 0.15, 0.2, 0.1)],
    ),
    "ch5 SARSA vs Q-learning, epsilon-greedy (thesis cliff, alpha slider)": (
        lambda: on_off_panel(_cliff("thesis-cliff")),
        [{"alpha": a} for a in (0.1, 0.3, 0.5, 0.2)],
    ),
    "ch5 SARSA vs Q-learning, Max-Boltzmann (Sutton & Barto's cliff, T slider)": (
        lambda: on_off_panel(_cliff("sutton-cliff"), strategy="max-boltzmann"),
        [{"T": t} for t in (5.0, 10.0, 20.0, 15.0)],
    ),
}
