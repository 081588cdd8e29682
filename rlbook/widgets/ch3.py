"""Chapter 3's live panels: the discount and the learning rate on the two-path maze, the learning
rate as a discount on a chain, and a reward function of your own on the 15x15 maze.

What each slider changes on screen:

* ``discount_panel`` (figs 3.3-3.6): ``alpha`` moves both agents. With gamma = 1 a large alpha
  evens the values out within the panel's episodes: the gamma = 1 curve climbs, its value map
  turns flat yellow with arrows in every direction, and the status line counts the runs that
  still prefer the short way. ``gamma`` sets the second agent's discount: its value map fades
  with the distance to the goal as gamma^d.
* ``chain_panel`` (fig 3.5): ``alpha`` and ``episodes`` move the values along a chain of states:
  the bars (repeated updates) and the dots (the closed form r P[Binomial(n, alpha) >= k]).
* ``reward_panel`` (fig 3.7): ``step``, ``wall`` and ``gamma`` define the reward function and
  the discount of a Q-learning agent on the stochastic 15x15 maze; its learning curve is drawn
  against the thesis's standard reward (computed once, when the panel is made), its values and
  greedy actions on the maze.

Each panel is a ``*_compute`` (the numbers, from the library and the chapter's figure module), a
``*_draw`` (the figure, returning a ``refresh`` that updates it in place) and a ``*_panel`` that
ties them to sliders. ``SLIDER_BENCHMARKS`` lists them for ``make bench``.
"""

from __future__ import annotations

import numpy as np

from .. import plot
from ..agents.onestep import QLearning
from ..explore import EpsilonGreedy
from ..figures import ch3 as figs
from ..results import Comparison
from ..run import run
from ..stats import band_label
from ..worlds import problems
from .panel import LivePanel, _fill_band, _mean_band, _slider

__all__ = [
    "discount_compute",
    "discount_draw",
    "discount_status",
    "discount_panel",
    "chain_compute",
    "chain_draw",
    "chain_status",
    "chain_panel",
    "reward_compute",
    "reward_draw",
    "reward_status",
    "reward_panel",
    "SLIDER_BENCHMARKS",
]

SMOOTH = 20  # trailing-mean window of the panels' learning curves (episodes)


def _curve(steps, smooth=SMOOTH):
    """The episodes, the mean over runs of the trailing mean of ``steps`` (runs, episodes) and its
    95 % t interval (low, high; None from fewer than 5 runs, ``panel._mean_band``)."""
    data = np.asarray(steps, dtype=np.float64)
    c = np.cumsum(data, axis=1)
    out = c.copy()
    out[:, smooth:] = c[:, smooth:] - c[:, :-smooth]
    data = out / np.minimum(np.arange(1, data.shape[1] + 1), smooth)
    return (np.arange(1, data.shape[1] + 1), *_mean_band(data))


def _band(ax, x, low, high, color, old=None):
    return _fill_band(ax, x, low, high, old, color=color, alpha=0.2)


def _legend_title(runs):
    return f"trailing mean over {SMOOTH} episodes; {band_label(runs)}"


def _arrows(ax, world, Q):
    """The tied greedy actions of ``Q`` as one quiver (redrawn whole: the number of arrows changes)."""
    x, y, u, v = plot.greedy_arrows(world, Q)
    rows, cols = world.shape
    return ax.quiver(
        x,
        y,
        u,
        v,
        angles="xy",
        scale_units="xy",
        scale=2.4,
        pivot="tail",
        width=0.004 * 10 / max(10, min(rows, cols)) ** 0.5,
        headwidth=4,
        headlength=4,
        headaxislength=3.5,
        zorder=3,
    )


# -- gamma = 1 against gamma on the two-path maze (figs 3.3-3.6) --------------------------------------
def discount_compute(world, *, alpha=0.5, gamma=0.9, epsilon=0.1, episodes=600, runs=8, seed=0):
    """Q-learning with gamma = 1 and with ``gamma`` (same alpha, epsilon and seeds) on ``world``.

    Returns a dict: ``comparison`` (labels ``"gamma=1"`` and ``"gamma=<gamma>"``), per label
    ``values`` (the mean over runs of max_a Q(s, a)), ``Q`` (the mean Q table, for the arrows),
    ``short`` (runs whose greedy policy strictly prefers the 13-step way), ``flat`` (mean share of
    states without any preference) and ``last`` (mean steps of the last 50 episodes)."""
    agents = {"gamma=1": 1.0, f"gamma={gamma:g}": gamma}
    results = {}
    for label, g in agents.items():
        agent = QLearning(alpha=alpha, gamma=g, explore=EpsilonGreedy(epsilon))
        results[label] = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    out = {"comparison": Comparison(results), "runs": runs}
    for label, res in results.items():
        out[label] = {
            "values": res.Q.max(axis=2).mean(axis=0),
            "Q": res.Q.mean(axis=0),
            "short": int(sum(figs.prefers_short_way(world, q) for q in res.Q)),
            "flat": float(np.mean([figs.no_preference_share(world, q) for q in res.Q])),
            "last": float(res.steps[:, -50:].mean()),
        }
    return out


def discount_draw(fig, world, data):
    grid = fig.add_gridspec(1, 3, width_ratios=(1.25, 1, 1))
    curve = fig.add_subplot(grid[0, 0])
    labels = list(data["comparison"].names())
    colours = ("tab:blue", "tab:orange")
    lines, bands = [], []
    for label, colour in zip(labels, colours):
        x, mean, low, high = _curve(data["comparison"][label].steps)
        lines.append(curve.plot(x, mean, color=colour, label=label)[0])
        bands.append(_band(curve, x, low, high, colour))
    curve.axhline(figs.SHORT_WAY, color="black", ls=":", lw=1, label="short way (13)")
    curve.set_yscale("log")
    curve.set_ylim(10, 3000)
    curve.set_xlabel("episode")
    curve.set_ylabel("steps per episode")
    legend = curve.legend(fontsize="small", title=_legend_title(data["runs"]), title_fontsize="x-small")
    mazes = []
    for k, label in enumerate(labels):
        ax = fig.add_subplot(grid[0, 1 + k])
        plot.maze(
            world,
            ax=ax,
            values=data[label]["values"],
            vmin=0,
            vmax=1,
            legend=False,
            colorbar_label="mean max_a Q(s,a)" if k == 1 else None,
            colorbar=k == 1,
        )
        mazes.append([ax, ax.images[1], _arrows(ax, world, data[label]["Q"])])
        ax.set_title(label, fontsize="medium")

    def refresh(data):
        new = list(data["comparison"].names())
        for i, (label, line, colour) in enumerate(zip(new, lines, colours)):
            x, mean, low, high = _curve(data["comparison"][label].steps)
            line.set_data(x, mean)
            line.set_label(label)
            bands[i] = _band(curve, x, low, high, colour, bands[i])
        curve.set_xlim(1, len(x))
        for text, label in zip(legend.get_texts(), new):
            text.set_text(label)
        legend.get_title().set_text(_legend_title(data["runs"]))
        for entry, label in zip(mazes, new):
            ax, heat, arrows = entry
            heat.set_data(plot.state_grid(world, data[label]["values"]))
            arrows.remove()
            entry[2] = _arrows(ax, world, data[label]["Q"])
            ax.set_title(label, fontsize="medium")

    return refresh


def discount_status(data) -> str:
    runs = data["runs"]
    parts = []
    for label in data["comparison"].names():
        d = data[label]
        parts.append(
            f"<b>{label}</b>: {d['short']}/{runs} runs prefer the short way, {100 * d['flat']:.0f} % of the states "
            f"prefer nothing, last 50 episodes {d['last']:.1f} steps"
        )
    return "; ".join(parts)


def discount_panel(world=None, *, alpha=0.5, gamma=0.9, epsilon=0.1, episodes=600, runs=8, seed=0):
    """alpha and gamma sliders over Q-learning with gamma = 1 and with gamma on the two-path maze."""
    world = problems.load("two-path-10x10") if world is None else world
    controls = {
        "alpha": _slider("float", alpha, 0.05, 1.0, 0.05, "alpha"),
        "gamma": _slider("float", gamma, 0.5, 1.0, 0.01, "gamma (second agent)"),
    }
    return LivePanel(
        controls,
        lambda **v: discount_compute(world, epsilon=epsilon, episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, d: discount_draw(fig, world, d),
        figsize=(11.5, 3.8),
        status=discount_status,
        title=f"Q-learning on {world.name}: gamma = 1 against gamma ({runs} runs of {episodes} episodes)",
    )


# -- the learning rate as a discount (fig 3.5) --------------------------------------------------------
def chain_compute(*, alpha=0.5, episodes=10, length=25, horizon=100):
    """The values of a chain of ``length`` states after ``episodes`` episodes: repeated updates
    (``table``, all episodes up to ``horizon``) and the closed form at ``episodes`` (``closed``)."""
    table = figs.chain_table(alpha, max(horizon, episodes), k=length)
    closed = figs.chain_closed_form(alpha, episodes, k=length)[-1]
    return {"alpha": alpha, "episodes": episodes, "table": table, "closed": closed, "values": table[episodes - 1]}


CHAIN_SHOWN = (1, 3, 13)


def chain_draw(fig, data):
    left, right = fig.subplots(1, 2, width_ratios=(1.2, 1))
    k = np.arange(1, data["values"].size + 1)
    bars = left.bar(k, data["values"], color="#8fc1e8", label="repeated updates")
    (dots,) = left.plot(k, data["closed"], "k.", ms=8, label="r P[Bin(n, alpha) >= k]")
    left.set_ylim(0, 1.05)
    left.set_xlabel("k: steps from the goal")
    left.set_ylabel("V_n(S_k) [units of r]")
    left.legend(fontsize="small", loc="upper right")
    title = left.set_title("")
    lines = []
    n = np.arange(1, data["table"].shape[0] + 1)
    for j, colour in zip(CHAIN_SHOWN, ("tab:green", "tab:blue", "tab:purple")):
        lines.append(right.plot(n, data["table"][:, j - 1], color=colour, label=f"V(S{j})")[0])
    marker = right.axvline(data["episodes"], color="black", ls=":", lw=1)
    right.set_ylim(0, 1.05)
    right.set_xlabel("episode n")
    right.set_ylabel("V_n(S_k) [units of r]")
    right.set_title("the values episode by episode (dotted: n)", fontsize="medium")
    right.legend(fontsize="small", loc="lower right")

    def refresh(data):
        for rect, v in zip(bars, data["values"]):
            rect.set_height(v)
        dots.set_ydata(data["closed"])
        for line, j in zip(lines, CHAIN_SHOWN):
            line.set_ydata(data["table"][:, j - 1])
        marker.set_xdata([data["episodes"], data["episodes"]])
        title.set_text(f"after n={data['episodes']} episodes, alpha={data['alpha']:g}")

    refresh(data)
    return refresh


def chain_status(data) -> str:
    v = data["values"]
    front = data["alpha"] * data["episodes"]
    return (
        f"V(S1), V(S2), V(S3) = {v[0]:.4f}, {v[1]:.4f}, {v[2]:.4f}; the reward has travelled about "
        f"n alpha = {front:.1f} states back (the mean of Binomial(n, alpha))"
    )


def chain_panel(*, alpha=0.5, episodes=10, length=25):
    """alpha and episode sliders over the values of a chain to the goal (fig 3.5, gamma = 1)."""
    controls = {
        "alpha": _slider("float", alpha, 0.05, 1.0, 0.05, "alpha"),
        "episodes": _slider("int", episodes, 1, 100, 1, "episodes n"),
    }
    return LivePanel(
        controls,
        lambda **v: chain_compute(length=length, **v),
        chain_draw,
        figsize=(10, 3.4),
        status=chain_status,
        title=f"The learning rate as a discount: a chain of {length} states, gamma = 1",
    )


# -- a reward function of your own (fig 3.7) ------------------------------------------------------------
def _reward_run(world, step, wall, gamma, alpha, epsilon, episodes, runs, seed):
    rewards = {"goal": 1.0, "step": step, "wall": wall, "obstacle": wall}
    agent = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    return run(world.replace(rewards=rewards), agent, episodes=episodes, runs=runs, seed=seed)


def reward_compute(world, *, step=-1.0, wall=-1.0, gamma=0.99, alpha=0.2, epsilon=0.1, episodes=100, runs=5, seed=0):
    """Q-learning on ``world`` with goal 1, the given step and wall (and obstacle) rewards and
    discount. Returns ``result``, ``values`` (mean over runs of max_a Q(s, a)) and ``Q`` (mean Q)."""
    res = _reward_run(world, step, wall, gamma, alpha, epsilon, episodes, runs, seed)
    return {"result": res, "values": res.Q.max(axis=2).mean(axis=0), "Q": res.Q.mean(axis=0)}


def reward_draw(fig, world, data, reference):
    left, right = fig.subplots(1, 2, width_ratios=(1.2, 1))
    x, mean, low, high = _curve(reference.steps)
    left.plot(x, mean, color="tab:green", label="standard reward (step -1, walls -1, gamma 0.99)")
    _band(left, x, low, high, "tab:green")
    x, mean, low, high = _curve(data["result"].steps)
    (line,) = left.plot(x, mean, color="tab:purple", label="yours")
    band = [_band(left, x, low, high, "tab:purple")]
    left.set_yscale("log")
    left.set_ylim(10, 5000)
    left.set_xlabel("episode")
    left.set_ylabel("steps per episode")
    legend = left.legend(fontsize="small", title=_legend_title(data["result"].runs), title_fontsize="x-small")
    plot.maze(world, ax=right, values=data["values"], legend=False, colorbar_label="mean max_a Q(s,a)")
    heat = right.images[1]
    arrows = [_arrows(right, world, data["Q"])]
    right.set_title("your agent's values and greedy actions", fontsize="medium")

    def refresh(data):
        x, mean, low, high = _curve(data["result"].steps)
        line.set_data(x, mean)
        band[0] = _band(left, x, low, high, "tab:purple", band[0])
        legend.get_title().set_text(_legend_title(data["result"].runs))
        heat.set_data(plot.state_grid(world, data["values"]))
        heat.autoscale()
        arrows[0].remove()
        arrows[0] = _arrows(right, world, data["Q"])

    return refresh


def reward_status(data, reference) -> str:
    res = data["result"]
    mine, std = res.steps.sum(axis=1).mean(), reference.steps.sum(axis=1).mean()
    return (
        f"yours: {mine:,.0f} steps in {res.episodes} episodes ({mine / std:.2f} x the standard reward's "
        f"{std:,.0f}); last 20 episodes {res.steps[:, -20:].mean():.1f} steps; {int(res.truncated.sum())} "
        "episodes cut at max_steps"
    )


def reward_panel(world=None, *, step=-1.0, wall=-1.0, gamma=0.99, alpha=0.2, epsilon=0.1, episodes=100, runs=5, seed=0):
    """step, wall and gamma sliders over a Q-learning agent on the stochastic 15x15 maze, drawn
    against the thesis's standard reward (run once, when the panel is made)."""
    # The closed room of maze-15x15 (unreachable from S) is walled up: it would only show zeros.
    world = figs.walled_unreachable(problems.load("maze-15x15") if world is None else world)
    settings = dict(alpha=alpha, epsilon=epsilon, episodes=episodes, runs=runs, seed=seed)
    reference = _reward_run(world, -1.0, -1.0, 0.99, **settings)
    controls = {
        "step": _slider("float", step, -2.0, 0.0, 0.1, "step reward"),
        "wall": _slider("float", wall, -20.0, 0.0, 0.5, "wall/obstacle reward"),
        "gamma": _slider("float", gamma, 0.8, 1.0, 0.01, "gamma"),
    }
    return LivePanel(
        controls,
        lambda **v: reward_compute(world, **settings, **v),
        lambda fig, d: reward_draw(fig, world, d, reference),
        figsize=(10, 3.8),
        status=lambda d: reward_status(d, reference),
        title=f"Design a reward on {world.name}: Q-learning, alpha {alpha:g}, epsilon {epsilon:g} "
        f"({runs} runs of {episodes} episodes)",
    )


#: The panels ``make bench`` times (benchmarks/sliders.py): label -> (make the panel, slider moves).
SLIDER_BENCHMARKS = {
    "ch3 gamma=1 against gamma, two-path maze (alpha slider)": (
        discount_panel,
        [{"alpha": a} for a in (0.3, 0.4, 0.5, 0.6, 0.5)],
    ),
    "ch3 gamma=1 against gamma, two-path maze (gamma slider)": (
        discount_panel,
        [{"gamma": g} for g in (0.8, 0.85, 0.9, 0.95, 0.9)],
    ),
    "ch3 learning rate as a discount, chain (alpha/episodes sliders)": (
        chain_panel,
        [{"alpha": 0.3}, {"alpha": 0.7}, {"episodes": 20}, {"episodes": 50}, {"alpha": 0.5}],
    ),
    "ch3 reward design, 15x15 maze (step/wall/gamma sliders)": (
        reward_panel,
        [{"wall": -5.0}, {"wall": -1.0}, {"step": -0.5}, {"step": -1.0}, {"gamma": 0.95}, {"gamma": 0.99}],
    ),
}
