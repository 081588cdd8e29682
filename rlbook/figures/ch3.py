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
from ..worlds import graph, problems
from ..worlds.mdp import greedy_path, policy_path
from . import colours, new_figure, recipe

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
]


# =============================================================================================
# Shared drawing helper: a mean curve with a +-1 standard-error band
# =============================================================================================
def _mean_band(ax, data, *, color, label, smooth=1, x0=1, linestyle="-", band=True):
    """Draw the mean over runs of ``data`` (runs, episodes), trailing-averaged over ``smooth``
    episodes, with a band of +-1 standard error of the mean over runs. Returns the line."""
    data = np.asarray(data, dtype=np.float64)
    if smooth > 1:
        c = np.cumsum(data, axis=1)
        out = c.copy()
        out[:, smooth:] = c[:, smooth:] - c[:, :-smooth]
        data = out / np.minimum(np.arange(1, data.shape[1] + 1), smooth)
    x = np.arange(x0, x0 + data.shape[1])
    mean = data.mean(axis=0)
    (line,) = ax.plot(x, mean, color=color, linestyle=linestyle, linewidth=1.4, label=label)
    if band and data.shape[0] > 1:
        se = data.std(axis=0) / np.sqrt(data.shape[0])
        ax.fill_between(x, mean - se, mean + se, color=color, alpha=0.2, linewidth=0)
    return line


def _legend_title(smooth):
    """The legend title of a per-episode panel: the smoothing window and what the band is."""
    return f"trailing mean over {smooth} episodes, band +-1 SE" if smooth > 1 else "band: +-1 SE over runs"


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
    right.legend(fontsize="small", title=_legend_title(smooth), title_fontsize="small")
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
def fig_3_3(*, gammas=(0.9, 1.0)):
    """Fig 3.3: the two-path maze, its short and long way, and the optimal values and actions that
    gamma = 0.9 and gamma = 1 give with the binary reward (by value iteration)."""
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
    data = discount_experiment(**kwargs) if data is None else data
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
    axes[1].set_title("accumulated steps (band: +-1 SE)", fontsize="medium")
    axes[2].set_ylabel("runs preferring the short way [%]")
    axes[2].set_ylim(-3, 103)
    axes[2].set_title("greedy policy strictly prefers the 13-step way", fontsize="medium")
    for ax in axes:
        ax.set_xlabel("episode")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
    axes[0].legend(fontsize="small", title=_legend_title(smooth), title_fontsize="small")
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
    data = discount_experiment(**kwargs) if data is None else data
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
    axes[0].legend(fontsize="small", title=_legend_title(smooth), title_fontsize="small")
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


@recipe("3.7")
def fig_3_7(data=None, *, optima=None, smooth=20, **kwargs):
    """Fig 3.7: five Q-learning agents with different reward functions and discounts on the
    stochastic 15x15 maze: steps per episode, accumulated steps, and where each ends up against what
    its reward asks for."""
    data = reward_experiment(**kwargs) if data is None else data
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
    axes[0].legend(fontsize="x-small", title=_legend_title(smooth), title_fontsize="x-small")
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
    axes[1].set_title("accumulated steps (band: +-1 SE)", fontsize="medium")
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
