"""Chapter 7's live panels: planning while the sliders move.

``ps_panel()``: Prioritized Sweeping on the 10x10 maze of figs 7.2-7.3, with sliders for the
number of reflections N and the threshold eta. It shows

* left, the steps per episode (mean of the runs, with the 95 % t interval of the mean as a band,
  none from fewer than 5 runs) against Q-learning on the same
  seeds (dashed: computed once per session, no slider moves it) and the shortest path;
* right, run 0's queue after every real step, with the queue's capacity;
* below, the totals: real steps, value updates per real step, how often the queue was empty.

What each slider moves: ``eta`` decides what enters the queue at all (above about 0.2 nothing but
the real pair does: PS becomes Q-learning; near 0 the queue fills to its capacity); ``N`` how
many pairs leave it per step (the curve falls faster, the queue drains faster, and each step
costs up to N updates).

``dyna_panel()``: Dyna-Q on Sutton & Barto's maze with a slider for its n planning steps. Left, the
steps per episode from episode 2 with the curves of n = 0, 5 and 50 in grey (their fig 8.2,
computed once per session); right, run 0's values after two episodes (their fig 8.3's idea).

``*_compute`` asks the library for the numbers, ``*_draw`` draws them (with a ``refresh`` that
updates the artists in place) and ``*_panel`` ties them to sliders.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import LogNorm
from matplotlib.ticker import FormatStrFormatter, LogLocator, MaxNLocator, NullLocator

from .. import figures, plot
from ..stats import band_label
from .panel import LivePanel, _fill_band, _mean_band, _slider

__all__ = [
    "ps_compute",
    "ps_draw",
    "ps_status",
    "ps_panel",
    "dyna_compute",
    "dyna_draw",
    "dyna_status",
    "dyna_panel",
    "SLIDER_BENCHMARKS",
]

_BASELINES: dict = {}  # (world, settings) -> what no slider changes: computed once per session
DYNA_REFERENCE_NS = (0, 5, 50)
DYNA_CLIP = 800  # Sutton & Barto's fig 8.2 shows 0-800 steps per episode


def _key(world, *settings):
    return (id(world), world.name, world.text, *settings)


# =============================================================================================
# Prioritized Sweeping: N and eta
# =============================================================================================
def _q_learning_curve(world, alpha, gamma, epsilon, episodes, runs, seed):
    """Q-learning's steps per episode on the same seeds (the panel's fixed baseline)."""
    key = _key(world, "q", alpha, gamma, epsilon, episodes, runs, seed)
    if key not in _BASELINES:
        from ..agents.onestep import QLearning
        from ..explore import EpsilonGreedy
        from ..run import run

        res = run(
            world,
            QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
            episodes=episodes,
            runs=runs,
            seed=seed,
        )
        _BASELINES[key] = (res.mean("steps"), float(res.steps.sum(axis=1).mean()))
    return _BASELINES[key]


def ps_compute(
    world,
    *,
    n_planning=5,
    eta=0.1,
    capacity=50,
    alpha=0.2,
    gamma=0.99,
    epsilon=0.1,
    episodes=25,
    runs=8,
    seed=0,
):
    """PS(``n_planning``) with threshold ``eta`` on ``world``, with the queue recorded per real step.

    Returns a dict: ``result`` (the RunResult), ``steps`` (mean, low, high per episode: the mean
    over the runs and its 95 % t interval, low and high None from fewer than 5 runs),
    ``queue`` (run 0's queue after every real step), ``goal`` (run 0's first goal visit, in real
    steps), ``empty`` (share of all real steps that ended with an empty queue), ``total`` (real
    steps per run), ``per_step`` (value updates per real step), ``q_steps`` and ``q_total``
    (Q-learning on the same seeds), ``shortest`` and ``capacity``.
    """
    from ..agents.planning import PrioritizedSweeping
    from ..explore import EpsilonGreedy
    from ..run import run

    agent = PrioritizedSweeping(
        alpha=alpha,
        gamma=gamma,
        explore=EpsilonGreedy(epsilon),
        n_planning=int(n_planning),
        eta=float(eta),
        capacity=capacity,
    )
    res = run(world, agent, episodes=episodes, runs=runs, seed=seed, step_records=True)
    q_steps, q_total = _q_learning_curve(world, alpha, gamma, epsilon, episodes, runs, seed)
    queue = res.step_series("queue_length", 0)
    counts = [res.step_series("queue_length", r) for r in range(res.runs)]
    return {
        "result": res,
        "steps": _mean_band(res.steps),
        "queue": queue,
        "goal": int(res.steps[0, 0]),
        "empty": float(np.mean(np.concatenate(counts) == 0)),
        "total": float(res.steps.sum(axis=1).mean()),
        "per_step": float(res.updates.sum() / res.steps.sum()),
        "q_steps": q_steps,
        "q_total": q_total,
        "shortest": len(world.shortest_path()) - 1,
        "capacity": capacity,
        "n_planning": int(n_planning),
        "eta": float(eta),
    }


def ps_draw(fig, world, data):
    """Left: steps per episode against Q-learning; right: run 0's queue. Returns ``refresh(data)``."""
    curve, queue_ax = fig.subplots(1, 2, width_ratios=(1.0, 1.25))
    res = data["result"]
    x = np.arange(1, res.episodes + 1)
    mean, low, high = data["steps"]
    (line,) = curve.plot(x, mean, color="#1b9e77", lw=1.6, label="PS (mean of the runs)")
    band = [_fill_band(curve, x, low, high, color="#1b9e77", alpha=0.25)]
    curve.plot(x, data["q_steps"], color="#666666", ls="--", lw=1.2, label="Q-learning (same seeds)")
    curve.axhline(data["shortest"], color="black", ls=":", lw=1, label=f"shortest path ({data['shortest']} steps)")
    curve.set_yscale("log")
    curve.set_ylim(data["shortest"] * 0.7, 3000)
    curve.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 3.0)))
    curve.yaxis.set_major_formatter(FormatStrFormatter("%g"))
    curve.yaxis.set_minor_locator(NullLocator())  # few ticks: axis drawing is most of a redraw
    curve.xaxis.set_major_locator(MaxNLocator(5))
    curve.set_xlabel("episode")
    curve.set_ylabel("steps per episode (log scale)")
    curve.set_title(f"steps per episode ({res.runs} runs)", fontsize="medium")
    curve.grid(True, alpha=0.3)
    legend = curve.legend(fontsize="small", loc="upper right", title=band_label(res.runs), title_fontsize="x-small")

    q = data["queue"]
    (qline,) = queue_ax.step(np.arange(1, q.size + 1), q, where="pre", color="#1b9e77", lw=0.8)
    goal = queue_ax.axvline(data["goal"], color="tab:green", ls=":", lw=1.2, label="first goal visit")
    cap = data["capacity"]
    if cap:
        queue_ax.axhline(cap, color="black", ls="--", lw=0.8, label=f"capacity ({cap})")
        queue_ax.set_ylim(0, cap * 1.15)
    queue_ax.set_xlabel("real step of run 0 (all its episodes in turn)")
    queue_ax.set_ylabel("pairs in the queue after the step")
    queue_ax.grid(True, alpha=0.3)
    queue_ax.legend(fontsize="small", loc="upper right")
    queue_ax.xaxis.set_major_locator(MaxNLocator(5))
    queue_ax.yaxis.set_major_locator(MaxNLocator(5))

    def title(data):
        return (
            f"run 0's queue: PS(N = {data['n_planning']}), eta = {data['eta']:g}; "
            f"empty after {100 * np.mean(data['queue'] == 0):.0f} % of its steps"
        )

    queue_ax.set_title(title(data), fontsize="medium")

    def refresh(data):
        mean, low, high = data["steps"]
        line.set_ydata(mean)
        band[0] = _fill_band(curve, x, low, high, band[0], color="#1b9e77", alpha=0.25)
        legend.get_title().set_text(band_label(data["result"].runs))
        q = data["queue"]
        qline.set_data(np.arange(1, q.size + 1), q)
        goal.set_xdata([data["goal"], data["goal"]])
        queue_ax.set_xlim(0, q.size + 1)
        if not cap:
            queue_ax.set_ylim(0, max(1, q.max()) * 1.15)
        queue_ax.set_title(title(data), fontsize="medium")

    refresh(data)
    return refresh


def ps_status(data) -> str:
    """Totals that move with both sliders."""
    return (
        f"PS(N = {data['n_planning']}, eta = {data['eta']:g}): {data['total']:,.0f} real steps per run "
        f"(Q-learning: {data['q_total']:,.0f}); {data['per_step']:.2f} value updates per real step; "
        f"the queue was empty after {100 * data['empty']:.0f} % of all real steps"
    )


def ps_panel(
    world=None, *, n_planning=5, eta=0.1, capacity=50, alpha=0.2, gamma=0.99, epsilon=0.1, episodes=25, runs=8, seed=0
):
    """N and eta sliders over Prioritized Sweeping on the maze of figs 7.2-7.3 (``random-10x10``,
    binary reward), at a scale that recomputes within the 50 ms budget (25 episodes, 8 runs)."""
    world = figures.eta_world() if world is None else world
    controls = {
        "n_planning": _slider("int", n_planning, 1, 50, 1, "N (reflections per step)"),
        "eta": _slider("float", eta, 0.0, 0.3, 0.01, "eta (threshold)"),
    }

    def compute(**v):
        return ps_compute(
            world,
            **v,
            capacity=capacity,
            alpha=alpha,
            gamma=gamma,
            epsilon=epsilon,
            episodes=episodes,
            runs=runs,
            seed=seed,
        )

    return LivePanel(
        controls,
        compute,
        lambda fig, data: ps_draw(fig, world, data),
        figsize=(10.5, 3.8),
        status=ps_status,
        title=f"Prioritized Sweeping on {world.name} (binary reward, alpha={alpha:g}, gamma={gamma:g}, "
        f"epsilon-greedy {epsilon:g}, capacity {capacity}): {episodes} episodes, {runs} runs",
    )


# =============================================================================================
# Dyna-Q: n planning steps on the Dyna maze
# =============================================================================================
def _dyna_agent(n, alpha, gamma, epsilon):
    from ..agents.planning import DynaQ
    from ..explore import EpsilonGreedy

    return DynaQ(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon), n_planning=int(n))


def _dyna_references(world, alpha, gamma, epsilon, episodes, runs, seed):
    """Steps per episode of n = 0, 5, 50 (Sutton & Barto's three curves), once per session."""
    key = _key(world, "dyna", alpha, gamma, epsilon, episodes, runs, seed)
    if key not in _BASELINES:
        from ..run import run

        _BASELINES[key] = {
            n: run(world, _dyna_agent(n, alpha, gamma, epsilon), episodes=episodes, runs=runs, seed=seed).mean("steps")
            for n in DYNA_REFERENCE_NS
        }
    return _BASELINES[key]


def dyna_compute(world, *, n_planning=5, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=10, seed=0):
    """Dyna-Q(``n_planning``) on ``world``: ``result``, ``steps`` (mean, low, high per episode: the
    mean over the runs and its 95 % t interval, low and high None from fewer than 5 runs),
    ``values`` (run 0's max_a Q after two episodes), ``valued`` (how many states have a value then),
    ``early`` (mean steps of episodes 2-10), ``settled`` (the episode from which the
    mean stays within 20 % of its last 10 episodes), ``references`` (n = 0, 5, 50)."""
    from ..run import run

    agent = _dyna_agent(n_planning, alpha, gamma, epsilon)
    res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    two = run(world, agent, episodes=2, runs=1, seed=seed).Q[0].max(axis=1)
    mean = res.mean("steps")
    return {
        "result": res,
        "steps": _mean_band(res.steps),
        "values": two,
        "valued": int(np.sum(two > 0)),
        "early": float(res.steps[:, 1:10].mean()),
        "settled": figures.settled_episode(mean, last=10),
        "references": _dyna_references(world, alpha, gamma, epsilon, episodes, runs, seed),
        "n_planning": int(n_planning),
        "shortest": len(world.shortest_path()) - 1,
    }


def dyna_draw(fig, world, data):
    """Left: steps per episode from episode 2 (grey: n = 0, 5, 50); right: run 0's values after two
    episodes. Returns ``refresh(data)``."""
    curve, board = fig.subplots(1, 2, width_ratios=(1.0, 1.1))
    res = data["result"]
    x = np.arange(2, res.episodes + 1)
    for n, ref in data["references"].items():
        curve.plot(x, np.minimum(ref[1:], DYNA_CLIP), color="#aaaaaa", lw=1.0)
        curve.annotate(
            f"n={n}",
            (x[0], min(ref[1], DYNA_CLIP)),
            xytext=(-2, 0),
            textcoords="offset points",
            ha="right",
            va="center",
            fontsize="x-small",
            color="#777777",
        )
    mean, low, high = data["steps"]
    (line,) = curve.plot(x, mean[1:], color="#d95f02", lw=1.8, label="Dyna-Q, this n")
    band = [_fill_band(curve, x, *_from_episode_2(low, high), color="#d95f02", alpha=0.25)]
    curve.plot([], [], color="#aaaaaa", label="n = 0, 5, 50 (Sutton & Barto)")
    curve.axhline(data["shortest"], color="black", ls=":", lw=1, label=f"shortest path ({data['shortest']})")
    curve.set_ylim(0, DYNA_CLIP)
    curve.set_xlim(-2, res.episodes + 1)
    curve.set_xlabel("episode (from episode 2)")
    curve.set_ylabel(f"steps per episode (clipped at {DYNA_CLIP})")
    curve.grid(True, alpha=0.3)
    legend = curve.legend(fontsize="small", loc="upper right", title=band_label(res.runs), title_fontsize="x-small")
    curve.set_title(f"learning curve ({res.runs} runs)", fontsize="medium")
    curve.xaxis.set_major_locator(MaxNLocator(5))
    curve.yaxis.set_major_locator(MaxNLocator(4))
    norm = LogNorm(vmin=1e-6, vmax=1.0)
    plot.maze(
        world,
        ax=board,
        values=data["values"],
        legend=False,
        norm=norm,
        colorbar_label="V(s) after 2 episodes\n(log scale; blank: 0)",
    )
    heat = board.images[1]
    heat.colorbar.ax.yaxis.set_minor_locator(NullLocator())

    def title(data):
        return f"run 0 after 2 episodes: {data['valued']} of {world.n_states - 1} states valued"

    board.set_title(title(data), fontsize="medium")

    def refresh(data):
        mean, low, high = data["steps"]
        line.set_ydata(mean[1:])
        band[0] = _fill_band(curve, x, *_from_episode_2(low, high), band[0], color="#d95f02", alpha=0.25)
        legend.get_title().set_text(band_label(data["result"].runs))
        heat.set_data(plot.state_grid(world, data["values"]))
        board.set_title(title(data), fontsize="medium")

    return refresh


def _from_episode_2(low, high):
    """The band's edges from episode 2 on (what the Dyna curve shows), or None, None: no band."""
    return (None, None) if low is None else (low[1:], high[1:])


def dyna_status(data) -> str:
    refs = data["references"]
    others = ", ".join(f"n = {n}: {ref[1:10].mean():.0f}" for n, ref in refs.items())
    return (
        f"Dyna-Q(n = {data['n_planning']}): episodes 2-10 take {data['early']:.0f} steps on average ({others}); "
        f"within 20 % of its final level from episode {data['settled']}; "
        f"{data['n_planning'] + 1} value updates per real step"
    )


def dyna_panel(world=None, *, n_planning=5, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=10, seed=0):
    """An n slider over Dyna-Q on Sutton & Barto's maze (their Example 8.1 settings)."""
    from ..worlds import problems

    world = problems.load("sutton-dyna-maze") if world is None else world
    controls = {"n_planning": _slider("int", n_planning, 0, 100, 1, "n (planning steps per real step)")}

    def compute(**v):
        return dyna_compute(
            world, **v, alpha=alpha, gamma=gamma, epsilon=epsilon, episodes=episodes, runs=runs, seed=seed
        )

    return LivePanel(
        controls,
        compute,
        lambda fig, data: dyna_draw(fig, world, data),
        figsize=(10.0, 3.6),
        status=dyna_status,
        title=f"Dyna-Q on {world.name} (alpha={alpha:g}, gamma={gamma:g}, epsilon-greedy {epsilon:g}): "
        f"{episodes} episodes, {runs} runs",
    )


#: What ``make bench`` times (benchmarks/sliders.py): each panel at its defaults, one slider moved.
SLIDER_BENCHMARKS = {
    "ch7 Prioritized Sweeping (random-10x10, N slider)": (
        lambda: ps_panel(),
        [{"n_planning": n} for n in (2, 3, 8, 5)],
    ),
    "ch7 Prioritized Sweeping (random-10x10, eta slider)": (
        lambda: ps_panel(),
        [{"eta": e} for e in (0.0, 0.05, 0.2, 0.1)],
    ),
    "ch7 Dyna-Q on the Dyna maze (n slider)": (
        lambda: dyna_panel(),
        [{"n_planning": n} for n in (0, 2, 10, 5)],
    ),
}
