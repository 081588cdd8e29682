r"""Chapter 3 (thesis pp.22-29): the simulator, the reward function and the discount.

========  =========================================================================================
3.1       the greedy policies of three DP agents on the 20x20 obstacle maze (``dp_policies``)
3.2       SARSA and Q-learning with the topology dimension on (``topology_experiment``)
3.3       the two-path maze: the short and the long way, and what gamma = 0.9 and 1 make of them
3.4       Q-learning with gamma = 1 against gamma = 0.9 on it, the first episodes
          (``discount_experiment``)
3.5       the learning rate as a discount on a three-state chain (``chain_table``,
          ``chain_closed_form``, ``thesis_chain_table``, ``chain_polynomials``)
3.6       the same two agents over 10,000 episodes: the gamma = 1 agent loses its preference
3.7       five reward/discount configurations on the stochastic 15x15 maze (``reward_experiment``)
========  =========================================================================================

The experiments behind figs 3.2, 3.4/3.6 and 3.7 are cached for the session
(``functools.lru_cache``): a chapter, a panel and ``rlbook figure 3.6`` that ask for the same
settings get the same object back, computed once. Treat what they return as read-only.

Readings of the extracted text (it lost zeros and digits) are the recipes' defaults and are
argued in chapter 3's notebook: 20 runs for every learning experiment, 10,000 episodes for
fig 3.6, 2,000 episodes and alpha = 0.2 for fig 3.7, wall and obstacle penalties of -10 for its
"punished harder" configurations (``Rewards.walls_harder``).

The findings of each figure (``replication.findings``) close the module. Figs 3.3-3.4 and 3.6 share
the data of ``discount_study`` (a ``DiscountStudy``: the main run and its sensitivity runs), fig 3.7
that of ``reward_study`` (a ``RewardStudy``); figs 3.1 and 3.5 are exact and compute their own.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import dp, plot
from ..agents.onestep import QLearning, Sarsa
from ..dp import exact_values
from ..explore import EpsilonGreedy
from ..results import Comparison
from ..run import run
from ..scale import sized
from ..worlds import graph, problems
from ..worlds.mdp import greedy_path, policy_path
from . import colours, new_figure, recipe
from .replication import Exact, Finding, Verdict, by_rule, compared, findings, judge, no, partly, yes

__all__ = [
    "DP_AGENTS",
    "DPPolicy",
    "dp_policies",
    "fig_3_1",
    "TopologyRun",
    "topology_experiment",
    "fig_3_2",
    "SHORT_WAY",
    "LONG_WAY",
    "two_ways",
    "strict_greedy_path",
    "prefers_short_way",
    "no_preference_share",
    "DISCOUNT_CHECKPOINTS",
    "DiscountRun",
    "discount_experiment",
    "first_difference",
    "fig_3_3",
    "fig_3_4",
    "chain_table",
    "chain_closed_form",
    "thesis_chain_table",
    "chain_polynomials",
    "binomial_tail_polynomial",
    "format_polynomial",
    "first_exact_one",
    "fig_3_5",
    "fig_3_6",
    "REWARD_CONFIGS",
    "REWARD_COLOURS",
    "reward_experiment",
    "steps_to_goal",
    "greedy_policy_steps",
    "walled_unreachable",
    "reward_optima",
    "fig_3_7",
    "DiscountStudy",
    "discount_study",
    "RewardStudy",
    "reward_study",
]


# =============================================================================================
# Shared drawing helper: a mean curve with a 95 % interval band over the runs
# =============================================================================================
def _mean_band(ax, data, *, color, label, smooth=1, x0=1, linestyle="-", band=True):
    """Draw the mean over runs of ``data`` (runs, episodes), trailing-averaged over ``smooth``
    episodes, with the 95 % t interval of that mean over the runs (``rl.stats.band``). No band is
    drawn from fewer than ``rl.stats.MIN_BAND_RUNS`` runs (:func:`_legend_title` says why); the band's
    lower edge is clipped at the lowest run.
    Returns the line."""
    from .. import stats

    data = np.asarray(data, dtype=np.float64)
    if smooth > 1:
        c = np.cumsum(data, axis=1)
        out = c.copy()
        out[:, smooth:] = c[:, smooth:] - c[:, :-smooth]
        data = out / np.minimum(np.arange(1, data.shape[1] + 1), smooth)
    x = np.arange(x0, x0 + data.shape[1])
    mean = data.mean(axis=0)
    (line,) = ax.plot(x, mean, color=color, linestyle=linestyle, linewidth=1.4, label=label)
    if band and data.shape[0] >= stats.MIN_BAND_RUNS:
        _, low, high = stats.band(data)
        # A t interval of skewed counts can reach below every run (below 0 on a log axis): clip it there.
        ax.fill_between(x, np.maximum(low, data.min(axis=0)), high, color=color, alpha=0.2, linewidth=0)
    return line


def _band_words(runs):
    """ "band: 95 % interval of the mean over 20 runs", or why there is no band, for a panel's title."""
    from ..stats import band_label

    return band_label(runs)


def _legend_title(smooth, runs):
    """The legend title of a per-episode panel: the smoothing window and what the band is (or why
    there is none)."""
    from ..stats import band_label

    what = band_label(runs)
    return f"trailing mean over {smooth} episodes\n{what}" if smooth > 1 else what


# =============================================================================================
# Fig 3.1: the DP agents' greedy policies as arrows (thesis section 3.1, p.22)
# =============================================================================================
#: The three DP agents of fig 3.1, taken from the Bellman-residual experiment of figs 2.5-2.7:
#: (label, method, residual).
DP_AGENTS = (
    ("policy iteration, one sweep per evaluation", "policy", math.inf),
    ("policy iteration, residual 0.01", "policy", 0.01),
    ("value iteration, residual 1e-6", "value", 1e-6),
)


@dataclass
class DPPolicy:
    """One DP agent's answer: its greedy ``policy`` and ``V``, the ``path`` it walks from the start,
    ``iterations`` and ``sweeps`` it took, and whether the policy is ``optimal`` in every state
    (its exact value, by a linear solve, equals V* to 1e-9)."""

    label: str
    policy: np.ndarray
    V: np.ndarray
    path: list
    iterations: int
    sweeps: int
    optimal: bool

    @property
    def steps(self) -> int:
        return len(self.path) - 1


def dp_policies(world=None, *, gamma=0.99, agents=DP_AGENTS) -> dict:
    """Solve ``world`` (default: ``random-obstacles-20x20``) with each DP agent: ``{label: DPPolicy}``."""
    world = problems.load("random-obstacles-20x20") if world is None else world
    mdp = world.to_mdp()
    v_star = dp.value_iteration(mdp, gamma=gamma, residual=1e-12).V
    live = ~mdp.terminal
    out = {}
    for label, method, residual in agents:
        if method == "policy":
            res = dp.policy_iteration(mdp, gamma=gamma, residual=residual)
        else:
            res = dp.value_iteration(mdp, gamma=gamma, residual=residual)
        exact = exact_values(mdp, res.policy, gamma)
        out[label] = DPPolicy(
            label=label,
            policy=res.policy,
            V=res.V,
            path=policy_path(mdp, res.policy),
            iterations=res.iterations,
            sweeps=res.sweeps,
            optimal=bool(np.max(np.abs(exact[live] - v_star[live])) < 1e-9),
        )
    return out


@recipe("3.1")
def fig_3_1(data=None, *, world=None, gamma=0.99):
    """Fig 3.1: three DP agents' greedy policies as arrows on the 20x20 obstacle maze, with the path
    each walks from the start."""
    world = problems.load("random-obstacles-20x20") if world is None else world
    data = dp_policies(world, gamma=gamma) if data is None else data
    shortest = len(world.shortest_path()) - 1
    fig, axes = new_figure(1, len(data), figsize=(4.6 * len(data), 5.7))
    for ax, agent in zip(np.atleast_1d(axes), data.values()):
        plot.maze(world, ax=ax, policy=agent.policy, path=agent.path, legend=ax is np.atleast_1d(axes)[0])
        verdict = "optimal in every state" if agent.optimal else "NOT optimal everywhere"
        ax.set_title(
            f"{agent.label}\n{agent.iterations} iterations, {agent.sweeps} sweeps; path {agent.steps} steps, {verdict}",
            fontsize="small",
        )
    fig.suptitle(
        f"Fig 3.1: what three DP agents think is best (gamma={gamma:g}; arrows: greedy action; red: the walk "
        f"from S; a shortest path has {shortest} steps)"
    )
    return fig


# =============================================================================================
# Fig 3.2: SARSA and Q-learning with the topology dimension on (section 3.1, p.23)
# =============================================================================================
@dataclass
class TopologyRun:
    """Fig 3.2's data: the ``comparison`` of SARSA and Q-learning; the DP-optimal path with the
    landscape (``dp_path``) and the shortest path without it (``flat_path``); each agent's greedy
    path per run (``paths``)."""

    comparison: Comparison
    dp_path: list
    flat_path: list
    paths: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return next(iter(self.comparison.results.values())).runs

    @property
    def episodes(self) -> int:
        return int(next(iter(self.comparison.results.values())).steps.shape[1])

    def optimal_runs(self, name) -> int:
        """Runs of agent ``name`` whose greedy path is as short as the DP-optimal one and ends in the goal
        (on this deterministic map, the optimal path itself or an equally good one)."""
        return sum(len(p) == len(self.dp_path) and p[-1] == self.dp_path[-1] for p in self.paths[name])


@functools.lru_cache(maxsize=8)
def topology_experiment(*, alpha=0.2, gamma=0.99, epsilon=0.1, episodes=2000, runs=20, seed=0) -> TopologyRun:
    """SARSA and Q-learning (epsilon-greedy) on ``topology-12x12``; cached for the session."""
    world = problems.load("topology-12x12")
    agents = {
        "SARSA": Sarsa(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
        "Q-learning": QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
    }
    cmp = Comparison({name: run(world, a, episodes=episodes, runs=runs, seed=seed) for name, a in agents.items()})
    best = dp.value_iteration(world, gamma=gamma, residual=1e-12)
    flat = world.replace(topology=None, actions=8)
    return TopologyRun(
        comparison=cmp,
        dp_path=greedy_path(world, best.Q),
        flat_path=flat.shortest_path(),
        paths={name: [greedy_path(world, q) for q in res.Q] for name, res in cmp.items()},
    )


def _draw_path(ax, world, path, offset=0.0, **style):
    rc = world.coords[np.asarray(path, dtype=np.int64)] + offset
    return ax.plot(rc[:, 1], rc[:, 0], **style)[0]


@recipe("3.2")
def fig_3_2(data=None, *, smooth=20, **kwargs):
    """Fig 3.2: SARSA and Q-learning on a landscape (the topology dimension): their greedy paths on
    the height map, and their steps per episode."""
    data = topology_experiment(**kwargs) if data is None else data
    world = problems.load("topology-12x12")
    fig, (left, right) = new_figure(1, 2, figsize=(12.5, 5.0), width_ratios=(1, 1.15))
    heights = world.heights[world.coords[:, 0], world.coords[:, 1]]
    plot.maze(world, ax=left, values=heights, cmap="YlOrBr", colorbar_label="height z (levels)", legend=False)
    colours = {"SARSA": "tab:red", "Q-learning": "tab:blue"}
    # Paths that share cells are drawn side by side (a small offset each), so that all stay visible.
    lines = [
        (
            data.flat_path,
            dict(color="tab:purple", lw=2.0, ls=":"),
            f"shortest, landscape off ({len(data.flat_path) - 1} steps)",
        ),
        (data.dp_path, dict(color="black", lw=2.2), f"DP optimum, landscape on ({len(data.dp_path) - 1} steps)"),
    ]
    lines += [
        (paths[0], dict(color=colours[name], lw=1.6), f"{name}, greedy path of run 0 ({len(paths[0]) - 1} steps)")
        for name, paths in data.paths.items()
    ]
    handles = []
    for i, (path, style, label) in enumerate(lines):
        offset = 0.12 * (i - (len(lines) - 1) / 2)
        handles.append(_draw_path(left, world, path, offset=offset, label=label, **style))
    left.legend(
        handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.01), fontsize="small", ncol=2, frameon=False
    )
    left.set_title("the landscape and the paths after the last episode", fontsize="medium")
    runs = next(iter(data.comparison.results.values())).runs
    for name, res in data.comparison.items():
        _mean_band(
            right,
            res.steps,
            color=colours[name],
            label=f"{name}: {data.optimal_runs(name)}/{runs} runs end on an optimal path",
            smooth=smooth,
        )
    right.axhline(len(data.dp_path) - 1, color="black", ls="--", lw=1, label="DP-optimal path")
    right.set_yscale("log")
    right.set_xlabel("episode")
    right.set_ylabel("steps per episode")
    right.set_title(f"steps per episode, mean of {runs} runs", fontsize="medium")
    right.legend(fontsize="small", title=_legend_title(smooth, runs), title_fontsize="small")
    right.grid(True, alpha=0.3)
    fig.suptitle(
        "Fig 3.2: SARSA and Q-learning with the topology dimension on (8 actions; uphill punished, "
        "downhill rewarded by arctan of the height step)"
    )
    return fig


# =============================================================================================
# Figs 3.3, 3.4, 3.6: gamma = 1 against gamma = 0.9 on the two-path maze (pp.25-27)
# =============================================================================================
SHORT_WAY = 13  # steps of the way over the top of two-path-10x10
LONG_WAY = 23  # steps of the way along the bottom


def two_ways(world=None) -> tuple:
    """The short and the long way from S to G on ``two-path-10x10``, as lists of states.

    The long one is the shortest path once the short way's first cell, above S, is walled up."""
    world = problems.load("two-path-10x10") if world is None else world
    short = world.shortest_path()
    r, c = world.cell_of(short[1])
    rows = [list(line) for line in world.text.splitlines()]
    rows[r][c] = "#"
    blocked = world.replace(text="\n".join("".join(row) for row in rows))
    long_cells = [blocked.cell_of(s) for s in blocked.shortest_path()]
    return short, [world.state_of(*rc) for rc in long_cells]


def strict_greedy_path(world, Q) -> list:
    """Follow the *unique* best action of ``Q`` from the start; ``[]`` as soon as a state on the way
    has two or more tied best actions (no preference there) or the walk loops. A path that
    reaches a terminal state is returned whole."""
    mdp = world.to_mdp()
    Q = np.asarray(Q, dtype=np.float64)
    s = int(np.argmax(mdp.start))
    path, seen = [s], {s}
    for _ in range(mdp.max_steps):
        if mdp.terminal[s]:
            return path
        row = Q[s]
        best = row.max()
        if np.count_nonzero(row == best) > 1:
            return []
        a = int(np.argmax(row))
        s = int(mdp.next_state[s, a, int(np.argmax(mdp.prob[s, a]))])
        if s in seen:
            return []
        path.append(s)
        seen.add(s)
    return []


def prefers_short_way(world, Q) -> bool:
    """Whether the greedy policy of ``Q`` strictly prefers the 13-step way: its unique best actions
    lead from S to G in ``SHORT_WAY`` steps."""
    return len(strict_greedy_path(world, Q)) - 1 == SHORT_WAY


def no_preference_share(world, Q) -> float:
    """The share of non-terminal states where every action has the same value, and that value is
    above 0 (the agent has heard of the goal there but prefers nothing)."""
    Q = np.asarray(Q, dtype=np.float64)[~np.asarray(world.terminal)]
    flat = (Q.max(axis=1) == Q.min(axis=1)) & (Q.max(axis=1) > 0)
    return float(flat.mean())


#: Episodes after which fig 3.6 looks into the Q tables (the runs are repeated up to each one:
#: run r's first e episodes do not depend on how many follow).
DISCOUNT_CHECKPOINTS = (
    10,
    20,
    30,
    50,
    75,
    100,
    150,
    200,
    300,
    500,
    750,
    1000,
    1250,
    1500,
    1750,
    2000,
    2500,
    3000,
    5000,
)


@dataclass
class DiscountRun:
    """Figs 3.4 and 3.6: Q-learning with each gamma on the two-path maze.

    ``comparison``: the full runs (``"gamma=1"``, ``"gamma=0.9"``); per label and checkpoint
    episode (``checkpoints``, the last one being ``episodes``): ``short`` (share of runs whose
    greedy policy strictly prefers the 13-step way), ``flat`` (mean share of states without any
    preference, ``no_preference_share``) and ``gap`` (per run, Q(S, N) - Q(S, S) at the start:
    north is the first step of the short way, south of the long one).
    """

    comparison: Comparison
    checkpoints: np.ndarray
    short: dict
    flat: dict
    gap: dict
    alpha: float
    epsilon: float
    slip: tuple | None = None


def _snapshot(world, Q_runs):
    s0 = int(world.start_states[0])
    north, south = world.action_names.index("N"), world.action_names.index("S")
    return (
        float(np.mean([prefers_short_way(world, q) for q in Q_runs])),
        float(np.mean([no_preference_share(world, q) for q in Q_runs])),
        Q_runs[:, s0, north] - Q_runs[:, s0, south],
    )


@functools.lru_cache(maxsize=8)
def discount_experiment(
    *,
    gammas=(1.0, 0.9),
    alpha=0.5,
    epsilon=0.1,
    episodes=10_000,
    runs=20,
    seed=0,
    checkpoints=DISCOUNT_CHECKPOINTS,
    slip=None,
) -> DiscountRun:
    """Q-learning (epsilon-greedy) with each discount on ``two-path-10x10``, ``runs`` runs of
    ``episodes`` episodes, looked into at ``checkpoints``; cached for the session. ``slip``: a
    transition distribution (thesis section 3.1) instead of the deterministic maze."""
    world = problems.load("two-path-10x10", slip=slip)
    marks = np.array(sorted({c for c in checkpoints if c < episodes} | {episodes}), dtype=np.int64)
    results, short, flat, gap = {}, {}, {}, {}
    for g in gammas:
        label = f"gamma={g:g}"
        agent = QLearning(alpha=alpha, gamma=g, explore=EpsilonGreedy(epsilon))
        snaps = []
        for e in marks[:-1]:
            snaps.append(_snapshot(world, run(world, agent, episodes=int(e), runs=runs, seed=seed).Q))
        results[label] = run(world, agent, episodes=int(marks[-1]), runs=runs, seed=seed)
        snaps.append(_snapshot(world, results[label].Q))
        short[label] = np.array([s[0] for s in snaps])
        flat[label] = np.array([s[1] for s in snaps])
        gap[label] = np.array([s[2] for s in snaps])
    return DiscountRun(Comparison(results), marks, short, flat, gap, alpha, epsilon, slip)


def first_difference(a, b) -> np.ndarray:
    """Per run, the first episode (1-based) whose step count differs between two (runs, episodes)
    records, or 0 where they never differ."""
    diff = np.asarray(a) != np.asarray(b)
    return np.where(diff.any(axis=1), np.argmax(diff, axis=1) + 1, 0)


@recipe("3.3")
def fig_3_3(data=None, *, gammas=(0.9, 1.0)):
    """Fig 3.3: the two-path maze, its short and long way, and the optimal values and actions that
    gamma = 0.9 and gamma = 1 give with the binary reward (by value iteration). ``data`` (the
    learners' runs, which the replication report passes to every figure of the study) is not used:
    the figure is exact."""
    world = problems.load("two-path-10x10")
    short, long_ = two_ways(world)
    fig, axes = new_figure(1, len(gammas), figsize=(5.6 * len(gammas), 5.4))
    for ax, g in zip(np.atleast_1d(axes), gammas):
        res = dp.value_iteration(world, gamma=g, residual=1e-12)
        plot.maze(
            world,
            ax=ax,
            values=res.V,
            policy=res.Q,
            vmin=0,
            vmax=1,
            legend=False,
            colorbar_label="V*(s): return of the goal reward 1",
        )
        _draw_path(ax, world, short, color="tab:red", lw=2.2, label=f"short way ({len(short) - 1} steps)")
        _draw_path(ax, world, long_, color="tab:orange", lw=2.2, ls="--", label=f"long way ({len(long_) - 1} steps)")
        tied = int(plot.greedy_arrows(world, res.Q)[0].size)
        ax.set_title(
            f"gamma={g:g}: V*(S)={res.V[world.start_states[0]]:.3f}; {tied} optimal arrows in "
            f"{int((~world.terminal).sum())} states",
            fontsize="medium",
        )
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, frameon=False, fontsize="small")
    fig.suptitle("Fig 3.3: a short and a long way to G; binary reward (1 for entering G, 0 otherwise)")
    return fig


GAMMA_STYLES = {"gamma=1": dict(color="tab:blue", linestyle="-"), "gamma=0.9": dict(color="tab:orange", linestyle="--")}


def _gamma_style(label, i):
    return GAMMA_STYLES.get(label, dict(color=f"C{i + 2}", linestyle="-"))


@recipe("3.4")
def fig_3_4(data=None, *, first=300, smooth=10, **kwargs):
    """Fig 3.4: Q-learning with gamma = 1 and gamma = 0.9 on the two-path maze (alpha = 0.5,
    epsilon-greedy 0.1), the first ``first`` episodes: steps, accumulated steps, and how many runs
    strictly prefer the short way."""
    data = _discount_run(discount_experiment(**kwargs) if data is None else data)
    fig, axes = new_figure(1, 3, figsize=(14, 4.2))
    runs = next(iter(data.comparison.results.values())).runs
    for i, (label, res) in enumerate(data.comparison.items()):
        style = _gamma_style(label, i)
        _mean_band(axes[0], res.steps[:, :first], label=label, smooth=smooth, **style)
        _mean_band(axes[1], np.cumsum(res.steps[:, :first], axis=1), label=label, **style)
        keep = data.checkpoints <= first
        axes[2].plot(data.checkpoints[keep], 100 * data.short[label][keep], marker="o", ms=4, label=label, **style)
    axes[0].axhline(SHORT_WAY, color="black", lw=1, ls=":", label=f"short way ({SHORT_WAY} steps)")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("steps per episode")
    axes[0].set_title("steps per episode", fontsize="medium")
    axes[1].set_ylabel("total steps so far")
    axes[1].set_title(f"accumulated steps ({_band_words(runs)})", fontsize="medium")
    axes[2].set_ylabel("runs preferring the short way [%]")
    axes[2].set_ylim(-3, 103)
    axes[2].set_title("greedy policy strictly prefers the 13-step way", fontsize="medium")
    for ax in axes:
        ax.set_xlabel("episode")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].legend(fontsize="small", title=_legend_title(smooth, runs), title_fontsize="small")
    fig.suptitle(
        f"Fig 3.4: Q-learning, alpha={data.alpha:g}, epsilon-greedy {data.epsilon:g}, mean of {runs} runs "
        "(the two agents' curves lie on top of each other)"
    )
    return fig


# =============================================================================================
# Fig 3.5: the learning rate as a discount (p.26 and its table; EQUATIONS.md section 5)
# =============================================================================================
def chain_table(alpha, episodes, k=3, r=1.0) -> np.ndarray:
    """The values of fig 3.5's chain S_k -> ... -> S_1 -> GOAL after each of ``episodes`` episodes.

    Each episode walks S_k, ..., S_1 in that order and updates every state once with TD(0)
    (gamma = 1, V_0 = 0, the goal transition pays ``r``, the goal's value is 0)::

        V(S_j) <- V(S_j) + alpha * (target - V(S_j)),  target = r for S_1, V(S_(j-1)) otherwise

    S_j is updated before its successor S_(j-1) in the same episode, so it reads the successor's
    value of the *previous* episode. Row ``n - 1`` of the returned (episodes, k) array holds
    ``V_n(S_1), ..., V_n(S_k)``: the table of fig 3.5 for k = 3.
    """
    V = [0.0] * k  # V[j] is V(S_(j+1))
    table = np.zeros((episodes, k))
    for n in range(episodes):
        for j in reversed(range(k)):  # S_k first, S_1 last: the order the episode visits them
            target = r if j == 0 else V[j - 1]
            V[j] += alpha * (target - V[j])
        table[n] = V
    return table


def chain_closed_form(alpha, episodes, k=3, r=1.0) -> np.ndarray:
    """``V_n(S_j) = r * P[Binomial(n, alpha) >= j]`` for n = 1..episodes, j = 1..k, as an
    (episodes, k) array: what ``chain_table`` computes, in closed form."""
    out = np.zeros((episodes, k))
    for n in range(1, episodes + 1):
        pmf = [math.comb(n, i) * alpha**i * (1 - alpha) ** (n - i) for i in range(n + 1)]
        for j in range(1, k + 1):
            out[n - 1, j - 1] = r * math.fsum(pmf[j:])
    return out


def thesis_chain_table(alpha, episodes, r=1.0) -> np.ndarray:
    """The general rows of the thesis's table (fig 3.5) for S_1, S_2, S_3, as printed there::

        V_n(S_1) = alpha r     sum_{m=1}^{n}   (1-alpha)^(m-1)
        V_n(S_2) = alpha^2 r   sum_{m=1}^{n-1} m (1-alpha)^(m-1)
        V_n(S_3) = alpha^3 r   sum_{m=1}^{n-2} m(m+1)/2 (1-alpha)^(m-1)

    (the general form: alpha^k r sum_{m=1}^{n-k+1} C(m+k-2, k-1) (1-alpha)^(m-1)). Returns an
    (episodes, 3) array."""
    out = np.zeros((episodes, 3))
    x = 1 - alpha
    for n in range(1, episodes + 1):
        for k in (1, 2, 3):
            total = math.fsum(math.comb(m + k - 2, k - 1) * x ** (m - 1) for m in range(1, n - k + 2))
            out[n - 1, k - 1] = alpha**k * r * total
    return out


def chain_polynomials(episodes, k=3) -> list:
    """The chain's values as exact polynomials in alpha (r = 1): ``p[n-1][j-1]`` is the list of
    integer coefficients c_0, c_1, ... with V_n(S_j) = sum_i c_i alpha^i, built by running the
    update of ``chain_table`` on polynomials (integer arithmetic, no rounding)."""
    zero = [0] * (episodes + 1)
    V = [list(zero) for _ in range(k)]
    one = [1] + [0] * episodes
    out = []
    for _ in range(episodes):
        for j in reversed(range(k)):
            target = one if j == 0 else V[j - 1]
            # (1 - alpha) V + alpha target
            V[j] = [V[j][i] - (V[j][i - 1] if i else 0) + (target[i - 1] if i else 0) for i in range(episodes + 1)]
        out.append([list(v) for v in V])
    return out


def binomial_tail_polynomial(n, k) -> list:
    """P[Binomial(n, alpha) >= k] as integer polynomial coefficients in alpha (length n + 1)."""
    coef = [0] * (n + 1)
    for j in range(k, n + 1):
        for m in range(n - j + 1):  # C(n, j) alpha^j (1 - alpha)^(n-j), expanded
            coef[j + m] += math.comb(n, j) * math.comb(n - j, m) * (-1) ** m
    return coef


def format_polynomial(coef, var="a") -> str:
    """Integer coefficients c_0, c_1, ... as text, e.g. ``[0, 2, -1]`` -> ``"2a - a^2"``."""
    terms = []
    for i, c in enumerate(coef):
        if c == 0:
            continue
        mag = abs(c)
        body = ("" if mag == 1 and i else str(mag)) + (var if i else "") + (f"^{i}" if i > 1 else "")
        terms.append(("-" if c < 0 else "+", body))
    if not terms:
        return "0"
    first = ("-" if terms[0][0] == "-" else "") + terms[0][1]
    return " ".join([first] + [f"{sign} {body}" for sign, body in terms[1:]])


def first_exact_one(alpha, k, r=1.0, max_episodes=100_000):
    """The first episode after which, in 64-bit floating point, ``chain_table``'s V(S_k) equals
    ``r`` exactly (the update rounds the last gap away), or None within ``max_episodes``."""
    V = [0.0] * k
    for n in range(1, max_episodes + 1):
        for j in reversed(range(k)):
            target = r if j == 0 else V[j - 1]
            V[j] += alpha * (target - V[j])
        if V[-1] == r:
            return n
    return None


def _draw_chain(ax, k=3):
    xs = np.arange(k + 1)
    names = [f"S{k - i}" for i in range(k)] + ["GOAL"]
    for x, name in zip(xs, names):
        ax.plot(x, 0, "o", ms=30, color="#2ca02c" if name == "GOAL" else "#f4f4f4", mec="black")
        ax.text(x, 0, name, ha="center", va="center", fontsize=9)
    for x in xs[:-1]:
        ax.annotate("", xy=(x + 0.72, 0), xytext=(x + 0.28, 0), arrowprops=dict(arrowstyle="->"))
        ax.text(x + 0.5, 0.18, "r" if x == k - 1 else "0", ha="center", fontsize=10)
    ax.set_xlim(-0.6, k + 0.6)
    ax.set_ylim(-0.6, 0.6)
    ax.axis("off")


@recipe("3.5")
def fig_3_5(*, alpha=0.5, episodes=30, lengths=25, shown=(1, 3, 10, 30), gamma=0.9):
    """Fig 3.5: the chain S3 -> S2 -> S1 -> GOAL, its values episode by episode (the thesis's table,
    repeated updates against the closed form r P[Binomial(n, alpha) >= k]), and the values along a
    longer chain after n episodes against a true discount gamma^(k-1)."""
    fig = new_figure(figsize=(14, 4.6))[0]
    fig.clear()
    grid = fig.add_gridspec(2, 3, height_ratios=(1, 3.2))
    _draw_chain(fig.add_subplot(grid[0, 0]))
    table = chain_table(alpha, episodes)
    closed = chain_closed_form(alpha, episodes)
    ax = fig.add_subplot(grid[1, 0])
    n = np.arange(1, episodes + 1)
    for j, colour in zip(range(3), ("tab:green", "tab:blue", "tab:purple")):
        ax.plot(n, closed[:, j], color=colour, lw=1.2, label=f"V(S{j + 1}): r P[Bin(n, alpha) >= {j + 1}]")
        ax.plot(n, table[:, j], "o", ms=3.5, color=colour, mfc="none")
    ax.set_xlabel("episode n")
    ax.set_ylabel("V_n(S_k) [units of r]")
    ax.set_title(f"alpha={alpha:g}: circles repeated updates, lines closed form", fontsize="medium")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    # The table itself, alpha given.
    tab = fig.add_subplot(grid[:, 1])
    tab.axis("off")
    rows = [[str(i + 1)] + [f"{v:.4f}" for v in table[i]] for i in range(min(6, episodes))]
    rows.append(["inf", "1.0000", "1.0000", "1.0000"])
    t = tab.table(cellText=rows, colLabels=["n", "V(S1)", "V(S2)", "V(S3)"], loc="center", cellLoc="center")
    t.scale(1, 1.5)
    tab.set_title(f"the table of fig 3.5 for alpha={alpha:g}, r=1", fontsize="medium")
    # Along a long chain: a transient discount.
    right = fig.add_subplot(grid[:, 2])
    long_ = chain_closed_form(alpha, max(shown), k=lengths)
    ks = np.arange(1, lengths + 1)
    for colour, m in zip(colours(len(shown)), shown):
        right.plot(ks, long_[m - 1], "o-", ms=3, color=colour, label=f"after n={m} episodes")
    right.plot(ks, gamma ** (ks - 1), "k--", lw=1, label=f"gamma^(k-1), gamma={gamma:g} (a true discount)")
    right.set_xlabel("k: steps from the goal")
    right.set_ylabel("V_n(S_k) [units of r]")
    right.set_title(f"a chain of {lengths}, alpha={alpha:g}: the discount fades", fontsize="medium")
    right.legend(fontsize="small")
    right.grid(True, alpha=0.3)
    fig.suptitle("Fig 3.5: only the step into the goal pays r; with gamma = 1 the learning rate still discounts")
    return fig


@recipe("3.6")
def fig_3_6(data=None, *, smooth=100, **kwargs):
    """Fig 3.6: the agents of fig 3.4 over 10,000 episodes: once its values even out, the gamma = 1
    agent no longer prefers the short way."""
    data = _discount_run(discount_experiment(**kwargs) if data is None else data)
    fig, axes = new_figure(1, 3, figsize=(14.5, 4.3))
    runs = next(iter(data.comparison.results.values())).runs
    for i, (label, res) in enumerate(data.comparison.items()):
        style = _gamma_style(label, i)
        _mean_band(axes[0], res.steps, label=label, smooth=smooth, **style)
        axes[1].plot(data.checkpoints, 100 * data.short[label], marker="o", ms=3.5, label=label, **style)
        axes[2].plot(data.checkpoints, 100 * data.flat[label], marker="o", ms=3.5, label=label, **style)
    axes[0].axhline(SHORT_WAY, color="black", lw=1, ls=":", label=f"short way ({SHORT_WAY} steps)")
    axes[0].set_yscale("log")
    axes[0].set_ylabel("steps per episode")
    axes[0].set_title("steps per episode", fontsize="medium")
    axes[1].set_ylabel("runs preferring the short way [%]")
    axes[1].set_ylim(-3, 103)
    axes[1].set_title("greedy policy strictly prefers the 13-step way", fontsize="medium")
    axes[2].set_ylabel("states with all actions tied [%]")
    axes[2].set_title("states without any preference (mean of runs)", fontsize="medium")
    for ax in axes:
        ax.set_xlabel("episode")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].legend(fontsize="small", title=_legend_title(smooth, runs), title_fontsize="small")
    fig.suptitle(
        f"Fig 3.6: the long run, {data.checkpoints[-1]:,} episodes (alpha={data.alpha:g}, epsilon={data.epsilon:g}, "
        f"mean of {runs} runs; right panels at the checkpoint episodes)"
    )
    return fig


# =============================================================================================
# Fig 3.7: five reward functions and discounts on the stochastic 15x15 maze (pp.28-29)
# =============================================================================================
#: The thesis's five configurations by their colour in fig 3.7: (reward preset, gamma).
REWARD_CONFIGS = {
    "red: binary, gamma=0.95": ("binary", 0.95),
    "green: step -1, gamma=0.95": ("standard", 0.95),
    "blue: step -1, gamma=1": ("standard", 1.0),
    "cyan: walls -10, gamma=0.95": ("walls-harder", 0.95),
    "magenta: walls -10, gamma=1": ("walls-harder", 1.0),
}
REWARD_COLOURS = ("tab:red", "tab:green", "tab:blue", "darkturquoise", "magenta")


@functools.lru_cache(maxsize=8)
def reward_experiment(*, alpha=0.2, epsilon=0.1, episodes=2000, runs=20, seed=0, configs=None) -> Comparison:
    """Q-learning (epsilon-greedy) on ``maze-15x15`` (8 actions, slip [2, 5, 86, 5, 2] %) with each
    reward/discount configuration (default ``REWARD_CONFIGS``; pass a tuple of (label, preset,
    gamma) to change them); cached for the session."""
    configs = tuple((k, *v) for k, v in REWARD_CONFIGS.items()) if configs is None else configs
    base = problems.load("maze-15x15")
    results = {}
    for label, rewards, gamma in configs:
        world = base.replace(rewards=rewards)
        agent = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
        results[label] = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    return Comparison(results)


def walled_unreachable(world):
    """``world`` with every cell the start cannot reach walled up (``maze-15x15`` has a closed room
    in its lower left; with gamma = 1 dynamic programming would never converge there)."""
    dist, _ = graph.bfs(*world._successors(), world.start_states)
    rows = [list(line) for line in world.text.splitlines()]
    for s in np.flatnonzero(dist < 0):
        r, c = world.cell_of(s)
        rows[r][c] = "#"
    return world.replace(text="\n".join("".join(row) for row in rows))


def steps_to_goal(world, policy) -> float:
    """The expected number of steps from the start to a terminal state when following ``policy``
    ((S,) actions): a linear solve over the states the policy can reach from the start. ``inf`` if
    from one of them the policy can never arrive (it loops: a "hole")."""
    mdp = world.to_mdp()
    S = mdp.n_states
    policy = np.asarray(policy, dtype=np.int64)
    rows = np.arange(S)
    P = np.zeros((S, S))
    for k in range(mdp.next_state.shape[2]):
        live = (k < mdp.n_outcomes[rows, policy]) & ~mdp.terminal
        np.add.at(P, (rows[live], mdp.next_state[rows[live], policy[live], k]), mdp.prob[rows[live], policy[live], k])
    edges = P > 0
    reach = _closure(edges, mdp.start > 0)  # where the policy can take the agent
    arrives = _closure(edges.T, mdp.terminal)  # from where it can reach a terminal state
    if np.any(reach & ~arrives):
        return math.inf
    idx = np.flatnonzero(reach & ~mdp.terminal)
    T = np.linalg.solve(np.eye(idx.size) - P[np.ix_(idx, idx)], np.ones(idx.size))
    return float(mdp.start[idx] @ T)


def _closure(edges, sources):
    """Every node reachable from ``sources`` along the boolean adjacency matrix ``edges``."""
    seen = np.asarray(sources, dtype=bool).copy()
    frontier = seen.copy()
    while frontier.any():
        frontier = edges[frontier].any(axis=0) & ~seen
        seen |= frontier
    return seen


def greedy_policy_steps(data, configs=None) -> dict:
    """For each agent of a fig 3.7 comparison, run by run: the expected steps from S of the greedy
    policy of its final Q (lowest index among tied actions), ``inf`` where it has a hole.
    ``{label: (runs,) array}``."""
    from ..greedy import first_best

    configs = REWARD_CONFIGS if configs is None else {k: (p, g) for k, p, g in configs}
    base = problems.load("maze-15x15")
    out = {}
    for label, res in data.items():
        world = base.replace(rewards=configs[label][0])
        out[label] = np.array([steps_to_goal(world, first_best(q)) for q in res.Q])
    return out


def reward_optima(configs=None) -> dict:
    """For each configuration of fig 3.7, the expected steps from S of the policy that is optimal
    for that reward and discount (value iteration on the part of ``maze-15x15`` the start can
    reach): what the reward function asks the agent to do. ``{label: steps}``."""
    configs = tuple((k, *v) for k, v in REWARD_CONFIGS.items()) if configs is None else configs
    base = walled_unreachable(problems.load("maze-15x15"))
    out = {}
    for label, rewards, gamma in configs:
        world = base.replace(rewards=rewards)
        best = dp.value_iteration(world, gamma=gamma, residual=1e-10, max_sweeps=100_000)
        out[label] = steps_to_goal(world, best.policy)
    return out


#: The sizes chapter 3's lesson runs its learning experiments at: (with numba, without it) per size
#: argument. The functions' own defaults stay the thesis's scale (the verdict store's).
LESSON_SIZES = {
    "topology_experiment": dict(episodes=(2000, 500), runs=(20, 4)),
    "discount_experiment": dict(episodes=(10_000, 2500), runs=(20, 4)),
    "reward_experiment": dict(episodes=(2000, 300), runs=(20, 3)),
}


def lesson(function, **kwargs):
    """``function(**kwargs)`` at the lesson's sizes (:data:`LESSON_SIZES`, lighter where numba is
    missing; see :func:`rlbook.scale.sized`); a size given in ``kwargs`` wins."""
    sizes = {k: sized(full, light=light) for k, (full, light) in LESSON_SIZES[function.__name__].items()}
    return function(**{**sizes, **kwargs})


@recipe("3.7")
def fig_3_7(data=None, *, optima=None, smooth=20, **kwargs):
    """Fig 3.7: five Q-learning agents with different reward functions and discounts on the
    stochastic 15x15 maze: steps per episode, accumulated steps, and where each ends up against what
    its reward asks for."""
    data = reward_experiment(**kwargs) if data is None else data
    if isinstance(data, RewardStudy):
        optima = data.optima if optima is None else optima
        data = data.main
    optima = reward_optima() if optima is None else optima
    learned = greedy_policy_steps(data)
    fig, axes = new_figure(1, 3, figsize=(15.5, 4.8), width_ratios=(1.1, 1.1, 0.95))
    runs = next(iter(data.results.values())).runs
    labels = list(data.names())
    for colour, (label, res) in zip(REWARD_COLOURS, data.items()):
        _mean_band(axes[0], res.steps, color=colour, label=label, smooth=smooth)
        _mean_band(axes[1], np.cumsum(res.steps, axis=1), color=colour, label=label)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("steps per episode")
    axes[0].set_title("steps per episode (with exploration)", fontsize="medium")
    axes[0].legend(fontsize="x-small", title=_legend_title(smooth, runs), title_fontsize="x-small")
    # Linear, clipped above the four close agents: a log axis would hide their differences.
    totals = {label: res.steps.sum(axis=1).mean() for label, res in data.items()}
    top = 1.3 * sorted(totals.values())[-2] if len(totals) > 1 else None
    axes[1].set_ylim(0, top)
    clipped = [f"{label.split(':')[0]} ends at {total:,.0f}" for label, total in totals.items() if top and total > top]
    if clipped:
        axes[1].text(
            0.98,
            0.03,
            "clipped: " + "; ".join(clipped),
            transform=axes[1].transAxes,
            ha="right",
            fontsize="x-small",
            color="#444444",
        )
    axes[1].set_ylabel("total steps so far")
    axes[1].set_title(f"accumulated steps ({_band_words(runs)})", fontsize="medium")
    for ax in axes[:2]:
        ax.set_xlabel("episode")
        ax.grid(True, alpha=0.3)
    # Right: each run's final greedy policy, its expected steps from S; holes at the right edge.
    ax = axes[2]
    hole_x = 3e5
    jitter = np.random.default_rng(0).uniform(-0.25, 0.25, size=runs)
    for yi, (colour, label) in enumerate(zip(REWARD_COLOURS, labels)):
        steps = learned[label]
        finite = np.isfinite(steps)
        ax.scatter(
            np.where(finite, steps, hole_x),
            yi + jitter[: steps.size],
            s=14,
            color=colour,
            alpha=0.8,
            marker="o",
            edgecolors="none",
        )
        ax.text(hole_x * 1.6, yi, f"{int((~finite).sum())}", va="center", fontsize="small")
    ax.scatter(
        [optima.get(label, np.nan) for label in labels],
        np.arange(len(labels)),
        marker="|",
        s=500,
        color="black",
        zorder=3,
        label="the reward's DP-optimal policy",
    )
    ax.axvline(hole_x / 3, color="gray", lw=0.8)
    ax.set_yticks(np.arange(len(labels)), [label.split(":")[0] for label in labels])
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlim(10, hole_x * 4)
    ax.set_xticks([10, 100, 1000, 1e4, hole_x], ["10", "100", "1000", "10^4", "hole"])
    ax.set_xlabel("expected steps from S of the greedy policy")
    ax.set_title("each run's final greedy policy (right: with a hole)", fontsize="medium")
    ax.legend(fontsize="x-small", loc="upper center", bbox_to_anchor=(0.5, -0.13), frameon=False)
    ax.grid(True, alpha=0.3, axis="x")
    fig.suptitle(
        f"Fig 3.7: five reward/discount configurations, Q-learning on the stochastic 15x15 maze (mean of {runs} runs)"
    )
    return fig


# =============================================================================================
# Findings and verdicts (replication.py): what the chapter's verdict tables and REPORT.md say
# =============================================================================================
@findings(
    "3.1",
    experiment=None,
    scale=lambda data: "exact (no sampling)",
    reading="the three agents shown are lost with the figure: policy iteration with one sweep per evaluation, "
    "with residual 0.01, and value iteration; the maze of figs 2.5-2.7 (goal 1), gamma = 0.99",
)
def dp_policy_findings(data=None, *, seeds=(1, 2, 3, 4, 5)) -> list:
    """Fig 3.1: whether every DP agent's greedy policy is optimal in every state, here and on other
    mazes. ``data``: ``dp_policies()``'s result (computed when None)."""
    agents = dp_policies() if data is None else data
    robust = {
        seed: all(a.optimal for a in dp_policies(problems.load("random-obstacles-20x20", seed=seed)).values())
        for seed in seeds
    }
    n_ok = sum(a.optimal for a in agents.values())
    steps = sorted({a.steps for a in agents.values()})
    others = sum(robust.values())
    return [
        Finding(
            "all three DP agents reach an optimal solution",
            thesis="yes (fig 3.1)",
            measured=f"{n_ok}/{len(agents)} optimal in every state, paths of {', '.join(map(str, steps))} steps; "
            f"all three optimal on {others} of {len(robust)} other mazes",
            verdict=judge(
                n_ok == len(agents),
                otherwise=no("an agent is not optimal everywhere"),
                why="also on every other maze" if others == len(robust) else "on this maze",
            ),
            evidence=Exact(
                values={
                    **{f"{a.label}: optimal in every state": a.optimal for a in agents.values()},
                    **{f"{a.label}: path steps": a.steps for a in agents.values()},
                    "other mazes with all three optimal": others,
                    "other mazes": len(robust),
                },
                against="V* by value iteration to 1e-12: each policy's exact value (a linear solve) within 1e-9",
            ),
        )
    ]


@findings(
    "3.2",
    experiment=topology_experiment,
    thesis_scale=dict(runs=20, episodes=2000),
    reading="the figure and its parameters are lost: the library's topology-12x12, alpha = 0.2, gamma = 0.99, "
    "epsilon-greedy 0.1 (the thesis's later standard settings), 20 runs of 2,000 episodes",
)
def topology_findings(data) -> list:
    """Fig 3.2: both learners solve the maze with the landscape on (the thesis's claim); the
    landscape moves the optimum of the course's map (a check of the course's set-up)."""
    optimum = len(data.dp_path) - 1
    tail = max(1, min(100, data.episodes // 5))
    end = {name: float(res.steps[:, -tail:].mean()) for name, res in data.comparison.items()}
    reach = {name: sum(p[-1] == data.dp_path[-1] for p in paths) for name, paths in data.paths.items()}
    solved = all(reach[name] == data.runs and end[name] < 2 * optimum for name in end)
    return [
        Finding(
            "SARSA and Q-learning solve the maze with the landscape on",
            thesis="yes (fig 3.2)",
            measured="; ".join(
                f"{name}: {end[name]:.1f} steps per episode in the last {tail} (exploring), greedy path to the goal "
                f"in {reach[name]}/{data.runs} runs, optimal in {data.optimal_runs(name)}"
                for name in end
            )
            + f"; optimum {optimum} steps",
            verdict=judge(
                solved,
                otherwise=partly("not every run ends near the optimum"),
                why="in every run, both learners",
            ),
            evidence=Exact(
                values={
                    **{f"{name}: runs whose greedy path reaches the goal": reach[name] for name in end},
                    **{f"{name}: steps per episode, last {tail}": round(end[name], 6) for name in end},
                    "runs": data.runs,
                    "optimal path": optimum,
                },
                against=f"every run reaching the goal and under {2 * optimum} steps per episode (twice the optimum)",
            ),
        ),
        Finding(
            "the course's landscape changes which path is best",
            thesis="implied (p. 23); the map is the course's (the thesis's is lost)",
            measured=f"{optimum} steps instead of {len(data.flat_path) - 1}: a steep step blocks the diagonal",
            verdict=judge(
                optimum != len(data.flat_path) - 1,
                otherwise=partly("the shortest path stays optimal here"),
                why="a property of the course's topology-12x12",
            ),
            kind="course",
            evidence=Exact(
                values={
                    "DP-optimal path, landscape on": optimum,
                    "shortest path, landscape off": len(data.flat_path) - 1,
                },
                against="the shortest path without the landscape",
            ),
        ),
    ]


@dataclass
class DiscountStudy:
    """The data behind the findings of figs 3.3, 3.4 and 3.6: the ``main`` run (a ``DiscountRun``, what the
    recipes draw) and its sensitivity runs, each None when not computed: other ``seeds``
    (``{seed: DiscountRun}``), the ``slippery`` maze and other learning rates (``by_alpha``,
    ``{alpha: DiscountRun}``)."""

    main: DiscountRun
    slippery: DiscountRun | None = None
    seeds: dict | None = None
    by_alpha: dict | None = None

    @property
    def runs(self) -> int:
        return next(iter(self.main.comparison.results.values())).runs

    @property
    def episodes(self) -> int:
        return int(self.main.checkpoints[-1])


SLIP_4 = (2, 10, 76, 10, 2)


def discount_study(*, runs=20, episodes=10_000, alphas=(0.1, 0.3, 0.5, 0.7, 0.9)) -> DiscountStudy:
    """Figs 3.3-3.6 with their sensitivity runs, as chapter 3 runs them: the main run (``runs`` x
    ``episodes``), seeds 1 and 2 and each of ``alphas`` over at most 2,000 episodes, and the slippery
    maze over at most 3,000 (half the runs)."""
    short = min(2000, episodes)
    half = max(1, runs // 2)
    return DiscountStudy(
        main=discount_experiment(episodes=episodes, runs=runs),
        slippery=discount_experiment(episodes=min(3000, episodes), runs=half, checkpoints=(), slip=SLIP_4),
        seeds={s: discount_experiment(episodes=short, runs=runs, seed=s, checkpoints=()) for s in (1, 2)},
        by_alpha={a: discount_experiment(alpha=a, episodes=short, runs=half, checkpoints=()) for a in alphas},
    )


def _discount_run(data):
    """The ``DiscountRun`` of a ``DiscountRun`` or a :class:`DiscountStudy`."""
    return data.main if isinstance(data, DiscountStudy) else data


_DISCOUNT_READING = (
    'the "1x1 maze" is the 10x10 two-path maze (13- and 23-step ways), binary reward, deterministic moves; '
    "alpha = 0.5, epsilon-greedy 0.1 (fig 3.4's caption); the number of runs is lost: 20; "
    'fig 3.6\'s "1." is 10,000 episodes'
)


@findings(
    "3.3", "3.4", experiment=discount_study, thesis_scale=dict(runs=20, episodes=10_000), reading=_DISCOUNT_READING
)
def discount_findings(data) -> list:
    """Figs 3.3-3.4: what gamma = 1 asks for with the binary reward, and how it learns at first."""
    study = data if isinstance(data, DiscountStudy) else DiscountStudy(data)
    main = study.main
    one, nine = main.comparison["gamma=1"], main.comparison["gamma=0.9"]
    world = problems.load("two-path-10x10")
    best = dp.value_iteration(world, gamma=1.0, residual=1e-12)
    live = ~np.asarray(world.terminal)
    tied = int(plot.greedy_arrows(world, best.Q)[0].size)
    n_optimal = world.n_actions * int(live.sum())
    all_equal = bool(np.all(np.abs(best.V[live] - 1.0) < 1e-9)) and tied == n_optimal
    # "At first": the checkpoint nearest episode 30 for the preference, episodes 101-300 for the steps.
    marks = main.checkpoints
    at = int(np.flatnonzero(marks <= 30)[-1]) if np.any(marks <= 30) else 0
    share = {label: float(main.short[label][at]) for label in ("gamma=1", "gamma=0.9")}
    E = one.steps.shape[1]
    lo, hi = (100, 300) if E >= 300 else (E // 3, E)
    window = {label: float(res.steps[:, lo:hi].mean()) for label, res in main.comparison.items()}
    settled = share["gamma=1"] == 1.0 and abs(window["gamma=1"] - window["gamma=0.9"]) <= 0.1 * window["gamma=0.9"]
    # "Even faster": each run's total steps over the first (up to) 300 episodes.
    W = min(300, E)
    first = first_difference(one.steps, nine.steps)
    never = int(np.sum(first == 0))
    differs = int(first[first > 0].min()) if never < first.size else E
    same = f"identical step records until episode {differs:,} or later"
    same += f" ({never} of {first.size} runs never differ)" if never else " in every run"
    faster = compared(
        "gamma=1",
        one.steps[:, :W].sum(axis=1),
        "gamma=0.9",
        nine.steps[:, :W].sum(axis=1),
        expect="lower",
        metric="total steps",
        episodes=f"episodes 1-{W:,}",
    )
    identical = bool(np.array_equal(one.steps[:, :W], nine.steps[:, :W]))
    rows = [
        Finding(
            "with the binary reward and gamma = 1 every way is as good as the shortest",
            thesis="yes (p. 26)",
            measured=f"V* = {best.V[live].min():.3f} to {best.V[live].max():.3f}; {tied} of {n_optimal} actions "
            "optimal",
            verdict=judge(all_equal, otherwise=no("some ways are worth less"), why="fig 3.3"),
            evidence=Exact(
                values={
                    "smallest V*": round(float(best.V[live].min()), 9),
                    "largest V*": round(float(best.V[live].max()), 9),
                    "optimal actions": tied,
                    "actions": n_optimal,
                },
                against="V* = 1 in every state, every action optimal (value iteration to 1e-12)",
            ),
        ),
        Finding(
            "gamma = 1 is no problem at first",
            thesis="converges (fig 3.4)",
            measured=f"{share['gamma=1']:.0%} of the runs prefer the 13-step way by episode {int(marks[at])}; "
            f"{window['gamma=1']:.1f} steps per episode in episodes {lo + 1}-{hi}, against {window['gamma=0.9']:.1f} "
            "with gamma = 0.9",
            verdict=judge(
                settled,
                otherwise=partly("not every run has settled on the short way yet"),
                why=f"every run prefers the short way by episode {int(marks[at])}",
            ),
            evidence=Exact(
                values={
                    f"gamma=1: share of runs preferring the short way at episode {int(marks[at])}": share["gamma=1"],
                    f"gamma=1: steps per episode, episodes {lo + 1}-{hi}": round(window["gamma=1"], 6),
                    f"gamma=0.9: steps per episode, episodes {lo + 1}-{hi}": round(window["gamma=0.9"], 6),
                },
                against="every run on the short way, steps within 10 % of gamma = 0.9's",
            ),
        ),
        Finding(
            "... even faster than gamma = 0.9",
            thesis="faster (p. 26)",
            measured=f"{same}; "
            + (
                f"the same steps in the first {W:,} episodes"
                if identical
                else f"gamma = 1 takes {-faster.difference.mean:,.0f} fewer steps per run in the first {W:,} episodes"
            ),
            verdict=by_rule(
                faster,
                why=f"as fast, not faster: the two agents take the same steps in every run until episode "
                f"{differs:,}, so more runs would not separate them"
                if identical
                else "",
            ),
            evidence=faster,
        ),
    ]
    if study.slippery is not None and study.slippery.comparison["gamma=1"].runs >= 2:  # an interval needs 2 runs
        s1, s9 = study.slippery.comparison["gamma=1"], study.slippery.comparison["gamma=0.9"]
        n = min(200, s1.steps.shape[1])
        slip = compared(
            "gamma=1",
            s1.steps[:, :n].sum(axis=1),
            "gamma=0.9",
            s9.steps[:, :n].sum(axis=1),
            expect="lower",
            metric="total steps",
            episodes=f"episodes 1-{n:,}, slippery maze",
        )
        rows.append(
            Finding(
                "on a slippery maze (the course's addition), gamma = 1 is faster at first",
                thesis="the thesis's maze is deterministic",
                measured=f"slip {list(SLIP_4)} %: gamma = 1 takes {s1.steps[:, :n].sum(axis=1).mean():,.0f} steps "
                f"in the first {n:,} episodes, gamma = 0.9 {s9.steps[:, :n].sum(axis=1).mean():,.0f}",
                verdict=by_rule(slip),
                kind="course",
                evidence=slip,
            )
        )
    return rows


@findings("3.6", experiment=discount_study, thesis_scale=dict(runs=20, episodes=10_000), reading=_DISCOUNT_READING)
def long_run_findings(data) -> list:
    """Fig 3.6: the gamma = 1 agent loses the short way once its values even out, and when."""
    study = data if isinstance(data, DiscountStudy) else DiscountStudy(data)
    main = study.main
    world = problems.load("two-path-10x10")
    one, nine = main.comparison["gamma=1"], main.comparison["gamma=0.9"]
    marks = main.checkpoints
    short1, short9 = main.short["gamma=1"], main.short["gamma=0.9"]
    still = np.flatnonzero(short1 > 0)
    gone_from = int(marks[still[-1] + 1]) if still.size and still[-1] + 1 < marks.size else int(marks[0])
    E = one.steps.shape[1]
    tail = max(1, E // 10)

    def prefer(res):  # 1 for each run whose final greedy policy strictly prefers the short way, else 0
        return np.array([float(prefers_short_way(world, q)) for q in res.Q])

    def lost_evidence(run, where):
        r1, r9 = run.comparison["gamma=1"], run.comparison["gamma=0.9"]
        last = int(run.checkpoints[-1])
        return compared(
            f"gamma=1{where}",
            prefer(r1),
            f"gamma=0.9{where}",
            prefer(r9),
            expect="lower",
            metric="prefers the short way (1 or 0 per run)",
            episodes=f"after episode {last:,}",
        )

    steps = compared(
        "gamma=1",
        one.steps[:, -tail:].mean(axis=1),
        "gamma=0.9",
        nine.steps[:, -tail:].mean(axis=1),
        expect="higher",
        metric="steps per episode",
        episodes=f"episodes {E - tail + 1:,}-{E:,}",
    )
    evidence = [lost_evidence(main, ""), steps]
    evidence += [
        lost_evidence(d, f" (seed {s})") for s, d in (study.seeds or {}).items() if d.comparison["gamma=1"].runs >= 2
    ]
    seed_text = (
        "; at episode "
        + ", ".join(
            f"{int(d.checkpoints[-1]):,} of seed {s}: {d.short['gamma=1'][-1]:.0%} prefer it"
            for s, d in study.seeds.items()
        )
        if study.seeds
        else ""
    )
    gap_end = float(np.median(main.gap["gamma=1"][-1]))
    flat_end = float(main.flat["gamma=1"][-1])
    if gap_end == 0 and flat_end > 0:
        even = yes("with a correction: the values meet by rounding, which exact arithmetic would never do")
    elif flat_end > 0 or gap_end < float(np.median(main.gap["gamma=1"][0])):
        even = partly("the values approach each other but are not yet tied")
    else:
        even = no("the values stay ordered")
    rows = [
        Finding(
            "run long enough, the gamma = 1 agent loses the short way",
            thesis="yes, in 10,000 episodes (fig 3.6)",
            measured=(
                f"no run prefers it from episode {gone_from:,} on"
                if short1[-1] == 0
                else f"{short1[-1]:.0%} still prefer it at episode {int(marks[-1]):,}"
            )
            + f" (gamma = 0.9: {short9[-1]:.0%}); {one.steps[:, -tail:].mean():.0f} steps per episode in the last "
            f"{tail:,}, against {nine.steps[:, -tail:].mean():.1f} for gamma = 0.9{seed_text}",
            verdict=by_rule(*evidence),
            evidence=tuple(evidence),
        ),
        Finding(
            "because the values even out (the alpha-discount converges away)",
            thesis="the explanation of p. 27",
            measured=f"at episode {int(marks[-1]):,}: median gap Q(S,N) - Q(S,S) = {gap_end:.1e}, "
            f"{flat_end:.0%} of the states without any preference; in exact arithmetic they would stay ordered",
            verdict=even,
            evidence=Exact(
                values={
                    f"median gap Q(S,N) - Q(S,S), episode {int(marks[-1]):,}": gap_end,
                    "share of states without any preference": round(flat_end, 9),
                },
                against="a gap of exactly 0 (the values tied)",
            ),
        ),
    ]
    # When: the thesis's episode number is lost; the course measures how it moves with alpha.
    by_alpha = {a: d for a, d in (study.by_alpha or {}).items() if d.comparison["gamma=1"].runs >= 2}
    firsts = {a: first_difference(*_gamma_steps(d)) for a, d in sorted(by_alpha.items())}
    horizon = int(next(iter(by_alpha.values())).checkpoints[-1]) if by_alpha else E
    never = [a for a, f in firsts.items() if not f.any()]
    every = [a for a, f in firsts.items() if f.all()]
    sooner = [
        compared(
            f"alpha {hi:g}",
            firsts[hi],
            f"alpha {lo:g}",
            firsts[lo],
            expect="lower",
            metric="first episode where gamma = 1 and 0.9 differ",
            episodes=f"episodes 1-{horizon:,}",
        )
        for lo, hi in zip(every[:-1], every[1:])
    ]
    first = first_difference(one.steps, nine.steps)
    when = f"first differences at episodes {_span(first[first > 0])} (alpha {main.alpha:g})" if first.any() else ""
    alpha_text = ", ".join(f"alpha {a:g}: {_span(firsts[a])}" for a in every)
    if never:
        alpha_text += f"; none within {horizon:,} episodes for alpha " + ", ".join(f"{a:g}" for a in never)
    if sooner:
        rows.append(
            Finding(
                "when it happens: sooner for a larger learning rate (the course's measurement)",
                thesis='lost ("around episode x 10^4")',
                measured="; ".join(t for t in (when, alpha_text) if t),
                verdict=by_rule(*sooner),
                kind="course",
                evidence=tuple(sooner),
            )
        )
    return rows


def _gamma_steps(d):
    return d.comparison["gamma=1"].steps, d.comparison["gamma=0.9"].steps


def _span(values) -> str:
    values = np.asarray(values)
    return f"{int(values.min()):,}-{int(values.max()):,}" if values.size else "none"


@findings("3.5", experiment=None, reading="the table as EQUATIONS.md section 5 restores it (its symbols were lost)")
def chain_findings(data=None) -> list:
    """Fig 3.5: the learning rate as a discount on the chain, checked three ways and symbolically."""
    exact = chain_table(0.5, 6)
    equal = np.array_equal(exact, thesis_chain_table(0.5, 6)) and np.array_equal(exact, chain_closed_form(0.5, 6))
    error = 0.0
    for alpha in (0.1, 0.37, 0.9):
        t = chain_table(alpha, 40)
        error = max(error, float(np.abs(t - thesis_chain_table(alpha, 40)).max()))
        error = max(error, float(np.abs(t - chain_closed_form(alpha, 40)).max()))
    polys = chain_polynomials(4)
    polys_ok = all(
        polys[n - 1][k - 1][: n + 1] == binomial_tail_polynomial(n, k) for n in range(1, 5) for k in (1, 2, 3)
    )
    limit = chain_table(0.5, 30)[-1]
    return [
        Finding(
            "the learning rate acts as a discount: V_n(S_k) carries alpha^k",
            thesis="the table of fig 3.5",
            measured=f"updates = thesis rows = r P[Binomial(n, alpha) >= k]: exactly for alpha = 0.5 ({equal}), "
            f"to {error:.0e} for alpha 0.1, 0.37, 0.9; as polynomials identical: {polys_ok}",
            verdict=judge(
                equal and error < 1e-12 and polys_ok,
                otherwise=no("the computations disagree"),
                why="and the closed form (3.3) is new",
            ),
            evidence=Exact(
                values={
                    "alpha 0.5, 6 episodes: updates = thesis rows = closed form": equal,
                    "largest difference, alpha 0.1, 0.37, 0.9, 40 episodes": float(f"{error:.3e}"),
                    "polynomials in alpha identical (n <= 4)": polys_ok,
                    **{f"V_6(S_{k + 1}), alpha 0.5": float(v) for k, v in enumerate(exact[-1])},
                },
                against="the thesis's general rows and r P[Binomial(n, alpha) >= k], to 1e-12",
            ),
        ),
        Finding(
            "the discount fades: all values reach r",
            thesis="limits alpha^k r / alpha^k = r",
            measured=f"after 30 episodes with alpha = 0.5: {', '.join(f'{v:.4f}' for v in limit)}",
            verdict=judge(
                bool(np.all(np.abs(limit - 1.0) < 1e-3)), otherwise=partly("not yet within 0.001 of r"), why="to 0.001"
            ),
            evidence=Exact(
                values={f"V_30(S_{k + 1}), alpha 0.5": float(v) for k, v in enumerate(limit)},
                against="r = 1, to 0.001",
            ),
        ),
    ]


@dataclass
class RewardStudy:
    """The data behind the findings of fig 3.7: the ``main`` comparison (what the recipe draws), each
    configuration's DP ``optima`` and the expected steps of each run's final greedy policy
    (``learned``), and sensitivity comparisons by name (``others``: ``"seed 1"``, ``"alpha 0.5"``, ...)."""

    main: Comparison
    optima: dict | None = None
    learned: dict | None = None
    others: dict = field(default_factory=dict)

    @property
    def runs(self) -> int:
        return next(iter(self.main.results.values())).runs

    @property
    def episodes(self) -> int:
        return int(next(iter(self.main.results.values())).steps.shape[1])


def reward_study(*, runs=20, episodes=2000) -> RewardStudy:
    """Fig 3.7 as chapter 3 runs it: the five configurations (``runs`` x ``episodes``, alpha = 0.2), the
    DP optima, and seeds 1 and 2, alpha = 0.5 and a tenth of the episodes (the other reading)."""
    main = reward_experiment(episodes=episodes, runs=runs)
    tenth = max(1, episodes // 10)
    return RewardStudy(
        main=main,
        optima=reward_optima(),
        learned=greedy_policy_steps(main),
        others={
            "seed 1": reward_experiment(episodes=episodes, runs=runs, seed=1),
            "seed 2": reward_experiment(episodes=episodes, runs=runs, seed=2),
            "alpha 0.5": reward_experiment(episodes=episodes, runs=runs, alpha=0.5),
            f"{tenth} episodes": reward_experiment(episodes=tenth, runs=runs),
        },
    )


def _by_colour(cmp, what):
    """``{colour: what(result)}`` for a fig 3.7 comparison (labels such as "red: binary, gamma=0.95")."""
    return {label.split(":")[0]: what(res) for label, res in cmp.items()}


@findings(
    "3.7",
    experiment=reward_study,
    thesis_scale=dict(runs=20, episodes=2000),
    reading='"averaged over 2 runs, each run 2 episodes" read as 20 runs of 2,000; goal 1; walls and obstacles '
    '"punished harder" at -10; alpha = 0.2 (not stated; the standard settings that follow)',
)
def reward_findings(data) -> list:
    """Fig 3.7: what the five reward/discount configurations do to Q-learning on the stochastic maze.
    Every row compares configurations by one value per run (``compared``) and is judged by the rule at
    the thesis's scale (the main runs); the sensitivity runs (other seeds, alpha = 0.5, a tenth of the
    episodes) are named in the why."""
    study = data if isinstance(data, RewardStudy) else RewardStudy(data)
    main = study.main
    learned = greedy_policy_steps(main) if study.learned is None else study.learned
    n10 = min(10, study.episodes)

    def totals(cmp):
        return _by_colour(cmp, lambda r: r.steps.sum(axis=1))

    def early(cmp):
        return _by_colour(cmp, lambda r: r.steps[:, :n10].sum(axis=1))

    def episodes(cmp):
        return f"episodes 1-{int(next(iter(cmp.results.values())).steps.shape[1]):,}"

    def harder(cmp):
        t = totals(cmp)
        return [
            compared("cyan", t["cyan"], "green", t["green"], expect="higher", metric="total steps",
                     episodes=episodes(cmp)),
            compared("magenta", t["magenta"], "blue", t["blue"], expect="higher", metric="total steps",
                     episodes=episodes(cmp)),
        ]  # fmt: skip

    def slower(cmp):
        t = totals(cmp)
        return [compared("green", t["green"], "blue", t["blue"], expect="higher", metric="total steps",
                         episodes=episodes(cmp))]  # fmt: skip

    def sooner(cmp):
        t = early(cmp)
        return [
            compared(c, t[c], "red", t["red"], expect="lower", metric="total steps", episodes=f"episodes 1-{n10}")
            for c in ("green", "blue")
        ]

    def catches(cmp):
        t = totals(cmp)
        return [compared("red", t["red"], "green", t["green"], expect="lower", metric="total steps",
                         episodes=episodes(cmp))]  # fmt: skip

    def elsewhere(test):
        """The rule on each sensitivity run, e.g. "seed 1 reproduced, alpha 0.5 not shown"."""
        words = {"yes": "reproduced", "partly": "partly", "no": "the other way", "not shown": "not shown"}
        return ", ".join(f"{name} {words[by_rule(*test(cmp)).level]}" for name, cmp in study.others.items())

    def row(claim, thesis, test, measured, *, why_yes=""):
        evidence = tuple(test(main))
        judged = by_rule(*evidence)
        others = elsewhere(test)
        why = [why_yes if judged.level == "yes" else judged.why]
        if others:
            why.append("the same rule on the sensitivity runs: " + others)
        verdict = Verdict(judged.level, "; ".join(w for w in why if w))
        return Finding(claim, thesis=thesis, measured=measured, verdict=verdict, evidence=evidence)

    tot = {c: float(v.mean()) for c, v in totals(main).items()}
    ten = {c: float(v.mean()) for c, v in early(main).items()}
    holes = {label.split(":")[0]: (~np.isfinite(s)).astype(np.float64) for label, s in learned.items()}
    hole_evidence = tuple(
        compared(c, holes[c], "red", holes["red"], expect="higher", metric="greedy policy with a hole (1 or 0 per run)",
                 episodes=f"after episode {study.episodes:,}")
        for c in ("green", "blue")
    )  # fmt: skip
    n = study.runs
    return [
        row(
            "punishing walls and obstacles harder than steps does not help",
            "it misleads more than it helps (p. 29)",
            harder,
            f"cyan {tot['cyan'] / tot['green']:.1f} x green's total steps; "
            f"magenta {tot['magenta'] / tot['blue']:.2f} x blue's",
        ),
        row(
            "discounting slows convergence a bit",
            "green slower than blue",
            slower,
            f"green {tot['green']:,.0f} against blue {tot['blue']:,.0f} total steps "
            f"({100 * (tot['green'] / tot['blue'] - 1):+.1f} %)",
        ),
        row(
            "step punishment speeds up the first episodes",
            "green and blue ahead of red early",
            sooner,
            f"first {n10} episodes: red {ten['red']:,.0f}, green {ten['green']:,.0f}, blue {ten['blue']:,.0f} steps",
        ),
        Finding(
            "... but leaves suboptimal holes in the greedy policy",
            thesis="green and blue end with holes, red does not (p. 29)",
            measured=f"holes in {int(holes['green'].sum())}/{n} green and {int(holes['blue'].sum())}/{n} blue runs, "
            f"{int(holes['red'].sum())}/{n} red",
            verdict=by_rule(*hole_evidence),
            evidence=hole_evidence,
        ),
        row(
            "... and the binary reward catches up",
            "binary ends level in CPU time (p. 29)",
            catches,
            f"red {tot['red']:,.0f} total steps against green's {tot['green']:,.0f}",
            why_yes="more than level: the binary reward ends ahead in total steps",
        ),
    ]
