r"""Chapter 7 (thesis pp.66-72): planning with a learned model, Dyna-Q and Prioritized Sweeping.

========  =========================================================================================
7.1       direct and indirect learning: real experience improves the values and the model, the
          model's simulated experience improves the values again (a diagram, ``fig_7_1``)
7.2       the Prioritized Sweeping queue over time for eta in {0.3, 0.2, 0.1, 0.05, 0}
          (``eta_experiment``, ``fig_7_2``)
7.3       the same runs: steps per episode, value updates per real step, CPU time (``fig_7_3``)
7.4       model-based against model-free on the 15x15 maze with 8 actions: PS(5), PS(10),
          Dyna-Q(10), Watkins Q(0.8), SARSA(0.8) (``model_experiment``, ``fig_7_4``)
7.5       why PS looked slower: its queue runs empty (the same runs, ``fig_7_5``)
========  =========================================================================================

and Sutton & Barto's Dyna maze (their fig 8.2: Dyna-Q with n = 0, 5 and 50 planning steps,
``dyna_maze_experiment``, ``fig_dyna_maze``; their fig 8.3, the values after two episodes,
``fig_dyna_values``).

What the readings are and why (the extracted text lost digits; the notebook says the same):

* figs 7.2-7.3: the "small 1x1 maze" is a 10x10 maze (``random-10x10``, binary reward: the text
  discusses eta against the goal reward 1 of the binary reward); the queue holds 50 pairs ("5
  elements": 500 would exceed the maze's 308 pairs, so it could never be "filled up"); 5
  reflections a step (the text's digit; 50 gives the same ordering, see the sensitivity run);
  eta in {0.3, 0.2, 0.1, 0.05, 0} (".5" is 0.05: the list falls); the thesis's standard settings
  alpha = 0.2, gamma = 0.99, epsilon-greedy 0.1; 30 episodes;
* figs 7.4-7.5: ``maze-15x15`` with 8 actions and its slip, the binary reward (with the step cost
  the queue never runs empty, against fig 7.5); eta = 0.1 for both PS agents (".1"), 10
  reflections for PS(10) and Dyna-Q(10) ("1"), lambda = 0.8 for the trace learners, 20 episodes
  ("2 episodes"; the model-based agents "converged around episode 15").

Every number these functions return is deterministic (seeded) except ``cpu_time``, which is only
ever plotted (fig 7.3's right panel), never printed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import plot
from ..worlds import problems
from . import colours, new_figure, recipe

__all__ = [
    "ETA_VALUES",
    "ETA_SETTINGS",
    "MODEL_SETTINGS",
    "DYNA_MAZE_SETTINGS",
    "PLANNING_COLOURS",
    "fig_7_1",
    "queue_series",
    "empty_share",
    "reflections_per_step",
    "settled_episode",
    "EtaExperiment",
    "eta_world",
    "eta_agents",
    "eta_experiment",
    "fig_7_2",
    "fig_7_3",
    "ModelExperiment",
    "model_world",
    "model_agents",
    "model_experiment",
    "fig_7_4",
    "fig_7_5",
    "DynaMazeExperiment",
    "dyna_maze_experiment",
    "fig_dyna_maze",
    "fig_dyna_values",
]

#: Figs 7.2-7.3, the thesis's order ("from the top").
ETA_VALUES = (0.3, 0.2, 0.1, 0.05, 0.0)
#: Figs 7.2-7.3: the readings (module docstring).
ETA_SETTINGS = dict(
    problem="random-10x10", alpha=0.2, gamma=0.99, epsilon=0.1, n_planning=5, capacity=50, episodes=30, runs=30
)
#: Figs 7.4-7.5: the readings (module docstring). ``runs``: the figure's default; the chapter runs 20.
MODEL_SETTINGS = dict(
    problem="maze-15x15", rewards="binary", alpha=0.2, gamma=0.99, epsilon=0.1, eta=0.1, lam=0.8, episodes=20, runs=50
)
#: Sutton & Barto's Example 8.1 (their fig 8.2).
DYNA_MAZE_SETTINGS = dict(alpha=0.1, gamma=0.95, epsilon=0.1, ns=(0, 5, 50), episodes=50, runs=30)

#: One colour per agent of figs 7.4-7.5, the same in every picture of the chapter.
PLANNING_COLOURS = {
    "PS(5)": "#1b9e77",
    "PS(10)": "#66a61e",
    "Dyna-Q(10)": "#d95f02",
    "Watkins Q(0.8)": "#7570b3",
    "SARSA(0.8)": "#e7298a",
    "Q-learning": "#666666",
}


# =============================================================================================
# Fig 7.1: direct and indirect learning
# =============================================================================================
@recipe("7.1")
def fig_7_1():
    """Fig 7.1: real experience improves the values directly (direct RL) and the model (model
    learning); the model's simulated experience improves the values again (indirect RL, planning)."""
    from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

    fig, ax = new_figure(figsize=(7.6, 3.9))
    boxes = {
        "policy": (0.5, 0.85, "policy / Q table"),
        "experience": (0.14, 0.2, "real experience\n(s, a, r, s')"),
        "model": (0.86, 0.2, "model\nModel(s, a) = (s', r)"),
    }
    for x, y, text in boxes.values():
        ax.add_patch(
            FancyBboxPatch((x - 0.13, y - 0.09), 0.26, 0.18, boxstyle="round,pad=0.01", fc="#eef3fb", ec="#335", lw=1.2)
        )
        ax.text(x, y, text, ha="center", va="center", fontsize=10)

    def arrow(a, b, label, where, colour="#333", style="-|>", ls="-", rad=0.0):
        ax.add_patch(
            FancyArrowPatch(
                a,
                b,
                arrowstyle=style,
                mutation_scale=14,
                color=colour,
                lw=1.6,
                ls=ls,
                connectionstyle=f"arc3,rad={rad}",
            )
        )
        ax.text(*where, label, ha="center", va="center", fontsize=9, color=colour)

    arrow((0.2, 0.3), (0.42, 0.76), "direct RL\n(Q-learning on\nthe real step)", (0.4, 0.5), "#1b6")
    arrow((0.27, 0.2), (0.73, 0.2), "model learning", (0.5, 0.14), "#555")
    arrow((0.8, 0.3), (0.58, 0.76), "indirect RL (planning)\non simulated steps", (0.82, 0.56), "#d95f02")
    arrow((0.44, 0.76), (0.13, 0.3), "acting", (0.16, 0.6), "#999", ls="--", rad=0.3)
    ax.set_xlim(0, 1)
    ax.set_ylim(0.02, 1.0)
    ax.axis("off")
    ax.set_title("Fig 7.1: direct and indirect learning (after the thesis's fig 7.1)", fontsize="medium")
    return fig


# =============================================================================================
# The records: queue lengths, empty queues, reflections
# =============================================================================================
def queue_series(res, run=-1) -> np.ndarray:
    """The queue length after every real step of one run (all its episodes in order); ``run=-1``
    is the last run, the one the thesis plots ("averaging does not make sense")."""
    return res.step_series("queue_length", int(run) % res.runs)


def empty_share(res) -> np.ndarray:
    """Per run and episode, the share of real steps after which the queue was empty: an array
    (runs, episodes) read off the per-step queue lengths."""
    out = np.zeros(res.steps.shape)
    for r in range(res.runs):
        q = res.step_series("queue_length", r)
        ends = np.cumsum(res.steps[r])
        starts = ends - res.steps[r]
        for e in range(res.episodes):
            out[r, e] = float(np.mean(q[starts[e] : ends[e]] == 0))
    return out


def reflections_per_step(res) -> np.ndarray:
    """Per run and episode, value updates per real step: N + 1 for Dyna-Q(N), at most N for PS(N)
    (fewer when its queue runs empty), 1 for Q-learning."""
    return res.updates / res.steps


def settled_episode(mean, last=5, within=0.2) -> int:
    """The first episode (1-based) from which the mean curve stays within ``within`` of the mean
    of its last ``last`` episodes; the length of the curve + 1 if it never does before the end."""
    level = float(np.mean(mean[-last:]))
    ok = np.asarray(mean) <= (1 + within) * level
    bad = np.flatnonzero(~ok)
    return int(bad[-1] + 2) if bad.size else 1


def _episode_axis(ax):
    """Whole episodes on the x axis."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("episode")


def _mean_se(data):
    data = np.asarray(data, dtype=float)
    return data.mean(axis=0), data.std(axis=0) / np.sqrt(data.shape[0])


def _band(ax, x, data, colour, label, smooth=1, **kw):
    data = plot._moving_average(np.asarray(data, dtype=float), smooth)
    mean, se = _mean_se(data)
    (line,) = ax.plot(x, mean, color=colour, lw=1.5, label=label, **kw)
    if data.shape[0] > 1:
        ax.fill_between(x, mean - se, mean + se, color=colour, alpha=0.2, lw=0)
    return line


# =============================================================================================
# Figs 7.2-7.3: the threshold eta
# =============================================================================================
def eta_world(problem=ETA_SETTINGS["problem"]):
    """The maze of figs 7.2-7.3: ``random-10x10`` (binary reward, 4 actions, deterministic)."""
    return problems.load(problem)


def eta_agents(etas=ETA_VALUES, *, n_planning=5, capacity=50, alpha=0.2, gamma=0.99, epsilon=0.1, q_learning=True):
    """``{"eta = 0.3": PS, ...}`` with the same settings, plus ``"Q-learning"`` as the baseline."""
    from ..agents.onestep import QLearning
    from ..agents.planning import PrioritizedSweeping
    from ..explore import EpsilonGreedy

    base = dict(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    agents = {
        f"eta = {eta:g}": PrioritizedSweeping(**base, n_planning=n_planning, eta=eta, capacity=capacity) for eta in etas
    }
    if q_learning:
        agents["Q-learning"] = QLearning(**base)
    return agents


@dataclass
class EtaExperiment:
    """PS with several thresholds eta on one maze, same seeds, plus Q-learning."""

    world: object
    etas: tuple
    settings: dict
    comparison: object

    def names(self) -> list:
        return [f"eta = {eta:g}" for eta in self.etas]

    def summary(self) -> dict:
        """Per eta: total real steps (mean and standard error over the runs), mean steps of episodes
        2-10, value updates per real step, planning updates, the share of real steps after which
        the queue was empty, the largest queue, and after the first goal visit, how many real steps
        until the queue first held ``capacity`` pairs (median over the runs that got there) and in
        how many runs it did."""
        cap = self.settings["capacity"]
        out = {}
        for eta, name in zip(self.etas, self.names()):
            res = self.comparison[name]
            total = res.steps.sum(axis=1)
            fill = []
            for r in range(res.runs):
                q = res.step_series("queue_length", r)
                after = q[res.steps[r, 0] :]
                full = np.flatnonzero(after >= cap) if cap else np.zeros(0, dtype=np.int64)
                fill.append(int(full[0]) + 1 if full.size else -1)
            fill = np.asarray(fill)
            queue = np.concatenate([res.step_series("queue_length", r) for r in range(res.runs)])
            out[eta] = dict(
                total_steps=float(total.mean()),
                total_steps_se=float(total.std() / np.sqrt(res.runs)),
                first_episode=float(res.steps[:, 0].mean()),
                early_steps=float(res.steps[:, 1:10].mean()),
                last_steps=float(res.steps[:, -5:].mean()),
                updates_per_step=float(res.updates.sum() / res.steps.sum()),
                total_updates=float(res.updates.sum(axis=1).mean()),
                planning_updates=float(res.episode_records["planning_updates"].sum(axis=1).mean()),
                empty=float(np.mean(queue == 0)),
                queue_max=int(queue.max()),
                filled_runs=int(np.sum(fill > 0)),
                filled_after=float(np.median(fill[fill > 0])) if np.any(fill > 0) else float("nan"),
            )
        return out


def eta_experiment(
    etas=ETA_VALUES,
    *,
    world=None,
    n_planning=ETA_SETTINGS["n_planning"],
    capacity=ETA_SETTINGS["capacity"],
    alpha=ETA_SETTINGS["alpha"],
    gamma=ETA_SETTINGS["gamma"],
    epsilon=ETA_SETTINGS["epsilon"],
    episodes=ETA_SETTINGS["episodes"],
    runs=ETA_SETTINGS["runs"],
    seed=0,
    n_jobs=-1,
) -> EtaExperiment:
    """Figs 7.2-7.3: Prioritized Sweeping with each threshold eta (and Q-learning) on the same
    seeds, with the queue length recorded after every real step."""
    from ..run import compare

    world = eta_world() if world is None else world
    agents = eta_agents(etas, n_planning=n_planning, capacity=capacity, alpha=alpha, gamma=gamma, epsilon=epsilon)
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, step_records=True)
    settings = dict(
        n_planning=n_planning, capacity=capacity, alpha=alpha, gamma=gamma, epsilon=epsilon, episodes=episodes
    )
    return EtaExperiment(world, tuple(etas), settings, cmp)


def _eta_colours(etas):
    return dict(zip(etas, colours(len(etas))))


@recipe("7.2")
def fig_7_2(experiment=None, *, run=-1, **kwargs):
    """Fig 7.2: the number of pairs in the Prioritized Sweeping queue after every real step of one
    run, for eta = 0.3, 0.2, 0.1, 0.05 and 0 from the top (the thesis plots its last run)."""
    exp = eta_experiment(**kwargs) if experiment is None else experiment
    fig, axes = new_figure(len(exp.etas), 1, figsize=(10, 1.45 * len(exp.etas) + 1.2), sharex=True, sharey=True)
    axes = np.atleast_1d(axes)
    cap = exp.settings["capacity"]
    tint = _eta_colours(exp.etas)
    first = exp.comparison[exp.names()[0]]
    r = int(run) % first.runs
    for ax, eta, name in zip(axes, exp.etas, exp.names()):
        res = exp.comparison[name]
        q = queue_series(res, r)
        x = np.arange(1, q.size + 1)
        ax.fill_between(x, 0, q, step="pre", color=tint[eta], alpha=0.35, lw=0)
        ax.step(x, q, where="pre", color=tint[eta], lw=0.9)
        goal = int(res.steps[r, 0])
        ax.axvline(goal, color="tab:green", ls=":", lw=1.2)
        if cap:
            ax.axhline(cap, color="black", ls="--", lw=0.8)
        empty = float(np.mean(q == 0))
        ax.text(
            0.99,
            0.92,
            f"eta = {eta:g}: {res.steps[r].sum()} real steps, queue empty after {100 * empty:.0f} % of them",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize="small",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=1.5),
        )
        ax.set_ylabel("pairs in\nqueue")
        ax.grid(True, alpha=0.3)
    axes[0].text(
        int(first.steps[r, 0]),
        cap * 1.05 if cap else 1,
        " first goal visit (end of episode 1)",
        color="tab:green",
        fontsize="x-small",
        va="bottom",
    )
    if cap:
        axes[-1].text(1, cap, f" capacity {cap}", fontsize="x-small", va="bottom")
        axes[0].set_ylim(0, cap * 1.3)
    axes[-1].set_xlabel(f"real step (every episode of run {r} in turn)")
    s = exp.settings
    fig.suptitle(
        f"Fig 7.2: the queue of PS({s['n_planning']}) on {exp.world.name}, one run "
        f"(alpha={s['alpha']:g}, gamma={s['gamma']:g}, epsilon={s['epsilon']:g}, capacity {cap})",
        fontsize="medium",
    )
    return fig


@recipe("7.3")
def fig_7_3(experiment=None, **kwargs):
    """Fig 7.3: steps per episode, value updates per real step and CPU time per real step of PS
    for each eta, against Q-learning.

    Mean of the runs, bands ±1 standard error; the CPU time is pooled over every run. It is
    measured on this machine with a wall clock and moves by a factor of two or three from one run
    of the cell to the next on a busy machine: read its order of magnitude only."""
    exp = eta_experiment(**kwargs) if experiment is None else experiment
    fig, axes = new_figure(1, 3, figsize=(14, 4.2), width_ratios=(1.2, 1.2, 0.8))
    tint = _eta_colours(exp.etas)
    runs = exp.comparison[exp.names()[0]].runs
    episodes = exp.comparison[exp.names()[0]].episodes
    x = np.arange(1, episodes + 1)
    shortest = len(exp.world.shortest_path()) - 1
    items = [(name, tint[eta], {}) for eta, name in zip(exp.etas, exp.names())]
    if "Q-learning" in exp.comparison.names():
        items.append(("Q-learning", "#666666", {"ls": "--"}))
    for name, colour, style in items:
        res = exp.comparison[name]
        _band(axes[0], x, res.steps, colour, name, **style)
        _band(axes[1], x, reflections_per_step(res), colour, name, **style)
    per_step = [1e6 * exp.comparison[n].cpu_time.sum() / exp.comparison[n].steps.sum() for n, _, _ in items]
    axes[2].bar(range(len(items)), per_step, color=[c for _, c, _ in items])
    axes[2].set_xticks(range(len(items)), [n.replace("eta = ", "") for n, _, _ in items], rotation=30, fontsize="small")
    axes[2].set_yscale("log")
    axes[2].set_xlabel("eta (last bar: Q-learning)")
    axes[2].set_ylabel("CPU time per real step [µs] (log scale)")
    axes[2].set_title("measured CPU time (varies run to run)", fontsize="medium")
    axes[0].axhline(shortest, color="black", ls=":", lw=1)
    axes[0].annotate(
        f"shortest path, {shortest} steps",
        (1, shortest),
        xytext=(2, -3),
        textcoords="offset points",
        ha="left",
        va="top",
        fontsize="x-small",
    )
    axes[0].set_yscale("log")
    axes[0].set_ylim(bottom=shortest * 0.75)
    axes[0].set_ylabel("steps per episode (log scale)")
    axes[0].set_title("steps per episode", fontsize="medium")
    axes[1].set_ylabel("value updates per real step")
    axes[1].set_title(f"cost per step (N = {exp.settings['n_planning']} at most)", fontsize="medium")
    for ax in axes[:2]:
        _episode_axis(ax)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize="small", loc="upper right")
    s = exp.settings
    fig.suptitle(
        f"Fig 7.3: PS({s['n_planning']}) with five thresholds eta on {exp.world.name}, capacity "
        f"{s['capacity']} (mean of {runs} runs, bands ±1 standard error)",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Figs 7.4-7.5: model-based against model-free
# =============================================================================================
def model_world(problem=MODEL_SETTINGS["problem"], rewards=MODEL_SETTINGS["rewards"]):
    """The maze of figs 7.4-7.5: ``maze-15x15`` (8 actions, slip [2, 5, 86, 5, 2] %), binary reward."""
    return problems.load(problem, rewards=rewards)


def model_agents(
    *,
    alpha=MODEL_SETTINGS["alpha"],
    gamma=MODEL_SETTINGS["gamma"],
    epsilon=MODEL_SETTINGS["epsilon"],
    eta=MODEL_SETTINGS["eta"],
    lam=MODEL_SETTINGS["lam"],
    capacity=None,
    q_learning=True,
) -> dict:
    """The five agents of fig 7.4 (PS(5), PS(10), Dyna-Q(10), Watkins Q(0.8), SARSA(0.8)) with the
    same settings, plus plain Q-learning as the baseline they all improve on."""
    from ..agents.onestep import QLearning
    from ..agents.planning import DynaQ, PrioritizedSweeping
    from ..agents.traces import QLambda, SarsaLambda
    from ..explore import EpsilonGreedy

    base = dict(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    agents = {
        "PS(5)": PrioritizedSweeping(**base, n_planning=5, eta=eta, capacity=capacity),
        "PS(10)": PrioritizedSweeping(**base, n_planning=10, eta=eta, capacity=capacity),
        "Dyna-Q(10)": DynaQ(**base, n_planning=10),
        f"Watkins Q({lam:g})": QLambda(**base, lam=lam),
        f"SARSA({lam:g})": SarsaLambda(**base, lam=lam),
    }
    if q_learning:
        agents["Q-learning"] = QLearning(**base)
    return agents


@dataclass
class ModelExperiment:
    """The agents of fig 7.4 on one maze, same seeds; PS's queue recorded after every real step."""

    world: object
    settings: dict
    comparison: object

    def names(self) -> list:
        return list(self.comparison.names())

    def planners(self) -> list:
        return [n for n in self.names() if "queue_length" in self.comparison[n].step_records]

    def summary(self) -> dict:
        """Per agent: total real steps (mean and standard error over the runs), mean steps of the
        first and the last 5 episodes, the episode from which the mean stays within 20 % of its
        last 5 episodes, value updates in total and per real step; for PS also the share of real
        steps after which the queue was empty (all episodes, and from episode 2 on, after the
        first goal visit) and whether its first episodes equal Q-learning's."""
        out = {}
        q = self.comparison["Q-learning"] if "Q-learning" in self.names() else None
        for name in self.names():
            res = self.comparison[name]
            total = res.steps.sum(axis=1)
            mean = res.mean("steps")
            d = dict(
                total_steps=float(total.mean()),
                total_steps_se=float(total.std() / np.sqrt(res.runs)),
                first_steps=float(res.steps[:, 0].mean()),
                last_steps=float(res.steps[:, -5:].mean()),
                settled=settled_episode(mean),
                total_updates=float(res.updates.sum(axis=1).mean()),
                updates_per_step=float(res.updates.sum() / res.steps.sum()),
            )
            if name in self.planners():
                share = empty_share(res)
                d["empty"] = float(np.sum(share * res.steps) / res.steps.sum())
                d["empty_after_goal"] = float(np.sum(share[:, 1:] * res.steps[:, 1:]) / res.steps[:, 1:].sum())
                if q is not None:
                    d["first_episode_is_q_learning"] = bool(np.array_equal(res.steps[:, 0], q.steps[:, 0]))
            out[name] = d
        return out


def model_experiment(
    *,
    world=None,
    agents=None,
    episodes=MODEL_SETTINGS["episodes"],
    runs=MODEL_SETTINGS["runs"],
    seed=0,
    n_jobs=-1,
    **agent_settings,
) -> ModelExperiment:
    """Figs 7.4-7.5: the agents of ``model_agents(**agent_settings)`` (or ``agents``) on the
    maze of ``model_world()`` (or ``world``), with PS's queue length recorded per real step."""
    from ..run import compare

    world = model_world() if world is None else world
    agents = model_agents(**agent_settings) if agents is None else agents
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, step_records=True)
    settings = {k: v for k, v in MODEL_SETTINGS.items() if k not in ("problem", "runs", "episodes")}
    settings |= agent_settings | dict(episodes=episodes, runs=runs, seed=seed)
    return ModelExperiment(world, settings, cmp)


def _agent_colour(name, i):
    return PLANNING_COLOURS.get(name, colours(8)[i % 8])


@recipe("7.4")
def fig_7_4(experiment=None, **kwargs):
    """Fig 7.4: Prioritized Sweeping, Dyna-Q and two trace learners on the 15x15 maze with 8
    actions: steps per episode, accumulated steps and value updates per episode (in place of the
    thesis's CPU time; mean of the runs, bands ±1 standard error)."""
    exp = model_experiment(**kwargs) if experiment is None else experiment
    fig, axes = new_figure(1, 3, figsize=(14, 4.3))
    names = exp.names()
    first = exp.comparison[names[0]]
    x = np.arange(1, first.episodes + 1)
    shortest = len(exp.world.shortest_path()) - 1
    for i, name in enumerate(names):
        res = exp.comparison[name]
        style = {"ls": "--"} if name == "Q-learning" else {}
        colour = _agent_colour(name, i)
        _band(axes[0], x, res.steps, colour, name, **style)
        _band(axes[1], x, np.cumsum(res.steps, axis=1), colour, name, **style)
        _band(axes[2], x, res.updates, colour, name, **style)
    axes[0].axhline(shortest, color="black", ls=":", lw=1)
    axes[0].annotate(
        f"shortest path, {shortest} steps",
        (first.episodes, shortest),
        xytext=(0, -3),
        textcoords="offset points",
        ha="right",
        va="top",
        fontsize="x-small",
    )
    axes[0].set_ylim(bottom=shortest * 0.7)
    for ax, ylabel, title in (
        (axes[0], "steps per episode (log scale)", "steps per episode"),
        (axes[1], "accumulated real steps (log scale)", "accumulated steps"),
        (axes[2], "value updates per episode (log scale)", "cost: value updates per episode"),
    ):
        ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize="medium")
        _episode_axis(ax)
        ax.grid(True, alpha=0.3, which="both")
    axes[0].legend(fontsize="small", loc="lower left")
    s = exp.settings
    fig.suptitle(
        f"Fig 7.4: model-based against model-free on {exp.world.name} ({exp.world.n_actions} actions, slip; "
        f"binary reward; alpha={s['alpha']:g}, gamma={s['gamma']:g}, epsilon-greedy {s['epsilon']:g}, PS eta="
        f"{s['eta']:g}; mean of {first.runs} runs, bands ±1 standard error)",
        fontsize="medium",
    )
    return fig


@recipe("7.5")
def fig_7_5(experiment=None, *, run=-1, **kwargs):
    """Fig 7.5: why PS looked slower. Top: the queue of PS(5) and PS(10) after every real step of
    one run (the thesis plots its last run). Bottom: over all runs, the share of real steps after
    which the queue was empty, and the value updates each agent made per real step."""
    exp = model_experiment(**kwargs) if experiment is None else experiment
    planners = exp.planners()
    fig = new_figure(figsize=(13, 6.6))[0]
    fig.clear()
    grid = fig.add_gridspec(2, max(2, len(planners)), height_ratios=(1, 1))
    first = exp.comparison[exp.names()[0]]
    r = int(run) % first.runs
    top = []
    for j, name in enumerate(planners):
        ax = fig.add_subplot(grid[0, j], sharey=top[0] if top else None)
        res = exp.comparison[name]
        q = queue_series(res, r)
        x = np.arange(1, q.size + 1)
        colour = _agent_colour(name, j)
        ax.fill_between(x, 0, q, step="pre", color=colour, alpha=0.35, lw=0)
        ax.step(x, q, where="pre", color=colour, lw=0.8)
        ax.axvline(int(res.steps[r, 0]), color="tab:green", ls=":", lw=1.2)
        ax.set_title(
            f"{name}, run {r}: queue empty after {100 * np.mean(q == 0):.0f} % of {q.size} real steps",
            fontsize="medium",
        )
        ax.set_xlabel(f"real step (every episode of run {r} in turn; dotted: first goal visit)")
        ax.set_ylabel("pairs in the queue")
        ax.grid(True, alpha=0.3)
        top.append(ax)
    left = fig.add_subplot(grid[1, 0])
    right = fig.add_subplot(grid[1, 1])
    xe = np.arange(1, first.episodes + 1)
    for j, name in enumerate(planners):
        res = exp.comparison[name]
        _band(left, xe, 100 * empty_share(res), _agent_colour(name, j), name)
    left.set_ylim(0, 100)
    _episode_axis(left)
    left.set_ylabel("real steps ending with an empty queue [%]")
    left.set_title(f"empty queue (mean of {first.runs} runs, ±1 SE)", fontsize="medium")
    left.grid(True, alpha=0.3)
    left.legend(fontsize="small")
    for i, name in enumerate(exp.names()):
        res = exp.comparison[name]
        style = {"ls": "--"} if name == "Q-learning" else {}
        _band(right, xe, reflections_per_step(res), _agent_colour(name, i), name, **style)
    right.set_yscale("log")
    right.set_yticks([1, 2, 5, 10], ["1", "2", "5", "10"])
    _episode_axis(right)
    right.set_ylabel("value updates per real step (log scale)")
    right.set_title("how often each agent reflects", fontsize="medium")
    right.grid(True, alpha=0.3, which="both")
    right.legend(fontsize="x-small", ncol=2, loc="lower right")
    fig.suptitle(
        f"Fig 7.5: the PS queue on {exp.world.name} (binary reward, eta={exp.settings['eta']:g}): "
        "it often runs empty, and then PS learns like Q-learning",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Sutton & Barto's Dyna maze (their figs 8.2 and 8.3)
# =============================================================================================
@dataclass
class DynaMazeExperiment:
    """Dyna-Q with n planning steps on the Dyna maze; ``after`` holds each n's Q tables after its
    first ``after_episodes`` episodes (same seeds)."""

    world: object
    ns: tuple
    settings: dict
    comparison: object
    after_episodes: int = 2
    after: dict = field(default_factory=dict)

    def name(self, n) -> str:
        return f"n = {n}"

    def summary(self) -> dict:
        """Per n: mean steps of episode 1, of episodes 2-10 and of the last 10; the episode from
        which the mean stays within 20 % of the last 10 episodes' mean; and after the first
        ``after_episodes`` episodes, how many states have a value above 0 (run 0, and the mean
        over the runs)."""
        out = {}
        for n in self.ns:
            res = self.comparison[self.name(n)]
            mean = res.mean("steps")
            out[n] = dict(
                first=float(mean[0]),
                early=float(res.steps[:, 1:10].mean()),
                last=float(mean[-10:].mean()),
                settled=settled_episode(mean, last=10),
                valued=int(np.sum(self.after[n][0].max(axis=1) > 0)),
                valued_mean=float(np.mean(np.sum(self.after[n].max(axis=2) > 0, axis=1))),
            )
        return out


def dyna_maze_experiment(
    ns=DYNA_MAZE_SETTINGS["ns"],
    *,
    world=None,
    alpha=DYNA_MAZE_SETTINGS["alpha"],
    gamma=DYNA_MAZE_SETTINGS["gamma"],
    epsilon=DYNA_MAZE_SETTINGS["epsilon"],
    episodes=DYNA_MAZE_SETTINGS["episodes"],
    runs=DYNA_MAZE_SETTINGS["runs"],
    seed=0,
    n_jobs=-1,
    after_episodes=2,
) -> DynaMazeExperiment:
    """Sutton & Barto's fig 8.2: Dyna-Q with n planning steps per real step on their maze (n = 0 is
    Q-learning), the same seeds; plus each n's Q tables after ``after_episodes`` episodes (their
    fig 8.3 shows the policies halfway through the second)."""
    from ..agents.planning import DynaQ
    from ..explore import EpsilonGreedy
    from ..run import compare, run

    world = problems.load("sutton-dyna-maze") if world is None else world
    agents = {f"n = {n}": DynaQ(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon), n_planning=n) for n in ns}
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs)
    after = {
        n: run(world, agents[f"n = {n}"], episodes=after_episodes, runs=runs, seed=seed, n_jobs=n_jobs).Q for n in ns
    }
    settings = dict(alpha=alpha, gamma=gamma, epsilon=epsilon, episodes=episodes, runs=runs, seed=seed)
    return DynaMazeExperiment(world, tuple(ns), settings, cmp, after_episodes, after)


def fig_dyna_maze(experiment=None, **kwargs):
    """Sutton & Barto's fig 8.2: steps per episode of Dyna-Q with n = 0, 5 and 50 planning steps on
    their maze, from episode 2 (mean of the runs, bands ±1 standard error)."""
    exp = dyna_maze_experiment(**kwargs) if experiment is None else experiment
    fig, ax = new_figure(figsize=(7.5, 4.2))
    tint = dict(zip(exp.ns, colours(len(exp.ns))))
    res0 = exp.comparison[exp.name(exp.ns[0])]
    x = np.arange(2, res0.episodes + 1)
    for n in exp.ns:
        res = exp.comparison[exp.name(n)]
        _band(ax, x, res.steps[:, 1:], tint[n], f"{n} planning steps" + (" (Q-learning)" if n == 0 else ""))
    shortest = len(exp.world.shortest_path()) - 1
    ax.axhline(shortest, color="black", ls=":", lw=1, label=f"shortest path ({shortest} steps)")
    ax.set_ylim(0, 800)
    _episode_axis(ax)
    ax.set_ylabel("steps per episode")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    worst = float(res0.mean("steps")[1:].max())
    if worst > 800:
        ax.text(
            0.99,
            0.6,
            f"clipped at 800 (highest mean {worst:.0f})",
            transform=ax.transAxes,
            ha="right",
            fontsize="x-small",
            color="#444",
        )
    s = exp.settings
    ax.set_title(
        f"Dyna-Q on Sutton & Barto's maze (their fig 8.2): alpha={s['alpha']:g}, gamma={s['gamma']:g}, "
        f"epsilon={s['epsilon']:g}\nmean of {res0.runs} runs, bands ±1 standard error; episode 1 "
        f"(about {res0.mean('steps')[0]:.0f} steps) left out",
        fontsize="medium",
    )
    return fig


def fig_dyna_values(experiment=None, *, run=0, ns=None, **kwargs):
    """After the first two episodes (Sutton & Barto's fig 8.3 shows the same idea halfway through
    the second): run ``run``'s values and the greedy actions of its valued states, for each n.
    Without planning only the two states next to the goal have learned anything; with planning
    the goal's value has spread back across the maze."""
    from matplotlib.colors import LogNorm

    exp = dyna_maze_experiment(**kwargs) if experiment is None else experiment
    ns = exp.ns if ns is None else tuple(ns)
    fig, axes = new_figure(1, len(ns), figsize=(4.1 * len(ns), 3.3))
    axes = np.atleast_1d(axes)
    norm = LogNorm(vmin=1e-6, vmax=1.0)
    for ax, n in zip(axes, ns):
        Q = exp.after[n][run]
        V = Q.max(axis=1)
        valued = int(np.sum(V > 0))
        plot.maze(
            exp.world,
            ax=ax,
            values=V,
            legend=False,
            colorbar=ax is axes[-1],
            norm=norm,
            colorbar_label="V(s) = max_a Q(s, a)\n(log scale; blank: 0)",
            title=f"n = {n}: {valued} state{'s' if valued != 1 else ''} valued",
        )
        x, y, u, v = plot.greedy_arrows(exp.world, Q)
        known = {tuple(exp.world.coords[s]) for s in np.flatnonzero(V > 0)}
        keep = np.array([(int(r), int(c)) in known for r, c in zip(y, x)], dtype=bool)
        if keep.any():
            ax.quiver(
                x[keep],
                y[keep],
                u[keep],
                v[keep],
                angles="xy",
                scale_units="xy",
                scale=2.4,
                pivot="tail",
                width=0.006,
                headwidth=4,
                headlength=4,
                headaxislength=3.5,
                zorder=3,
            )
    fig.suptitle(
        f"Dyna-Q after {exp.after_episodes} episodes (run {run}): values, and greedy actions where a value is known",
        fontsize="medium",
    )
    return fig
