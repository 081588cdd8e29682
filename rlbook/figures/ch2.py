r"""Chapter 2 (thesis pp.7-21): the recipes of its figures and the experiments behind them.

========  =========================================================================================
2.3       three optimality models on Kaelbling, Littman & Moore's MDP (``optimality_choices``)
2.5, 2.6  the Bellman-residual experiment: policy iteration on the 20x20 obstacle maze, one episode
          per evaluation-improvement iteration (``residual_experiment``)
2.7       value iteration against policy iteration on the same maze (``dp_comparison``)
2.8       batch TD(0) against batch Monte Carlo on four recorded episodes (``batch_td_mc``)
========  =========================================================================================

and the chapter's other pictures: the learning rate as a weighted average (eq. 2.9,
``fig_learning_rate_weights``), online TD(0) against Monte Carlo on a random walk
(``td_mc_online``, ``fig_td_mc_online``) and SARSA against Q-learning on Sutton & Barto's cliff
(``cliff_comparison``, ``fig_cliff_paths``).

Figs 2.5-2.7 run dynamic programming *as the thesis's experiment does*: after every DP iteration
the maze is solved once with the current greedy policy, one "episode" per iteration, and the
episodes are plotted like a learner's. That protocol (``PolicyRunner``, ``DPRun``,
``run_policy_iteration``, ``run_value_iteration``) is experiment machinery of these figures, so it
lives here; the algorithms it times are ``rlbook.dp``'s, the exact solve is ``dp.exact_values``
and the goal-first sweep order is ``rlbook.worlds.graph``'s.

CPU times are measured (``time.thread_time``) and only ever *plotted*: they differ from run to run.
Everything else these functions return is deterministic.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import dp, plot
from ..agents import prediction
from ..dp import exact_values
from ..worlds import problems
from ..worlds.examples import OPTIMALITY_BRANCHES, batch_example, optimality_example, random_walk
from ..worlds.graph import goal_first_order, reorder_states
from ..worlds.mdp import MDP, greedy_path, policy_path
from . import colours, new_figure, recipe

__all__ = [
    "BRANCH_LABELS",
    "optimality_choices",
    "fig_2_3",
    "PolicyRunner",
    "DPRun",
    "RESIDUALS",
    "residual_experiment",
    "dp_comparison",
    "fig_2_5",
    "fig_2_6",
    "fig_2_5_2_6",
    "fig_2_7",
    "evaluation_bound",
    "greedy_loss",
    "batch_td_mc",
    "fig_2_8",
    "learning_rate_weights",
    "fig_learning_rate_weights",
    "td_mc_online",
    "fig_td_mc_online",
    "cliff_comparison",
    "fig_cliff_paths",
    "describe_steps",
    "residual_label",
    "residual_robustness",
    "run_policy_iteration",
    "run_value_iteration",
]

BRANCH_LABELS = tuple(f"+{r:g} branch" for _, _, r in OPTIMALITY_BRANCHES)


# =============================================================================================
# Fig 2.3: three optimality models (thesis section 2.2, p.10)
# =============================================================================================
def optimality_choices(*, horizon=4, gamma=0.9, mdp=None) -> dict:
    """What each optimality model is worth and chooses in the start state of fig 2.3.

    Returns ``{model: (action, values)}`` for "finite horizon" (the undiscounted reward of the next
    ``horizon`` steps, by backward induction), "discounted" (Q with discount ``gamma``, by value
    iteration) and "average reward" (the long-run reward per step each first action leads to, by
    relative value iteration). ``values[a]`` is the worth of first action ``a`` under that model.
    """
    mdp = optimality_example() if mdp is None else mdp
    start = int(np.argmax(mdp.start))
    fh = dp.finite_horizon(mdp, horizon)
    disc = dp.value_iteration(mdp, gamma=gamma, residual=1e-10)
    avg = dp.average_reward(mdp)
    # The gain reached by each first action: the expected gain of its next states.
    gain_of_action = np.einsum("ak,ak->a", mdp.prob[start], avg.gain[mdp.next_state[start]])
    return {
        "finite horizon": (int(fh.policy[0, start]), fh.Q[start].copy()),
        "discounted": (int(disc.policy[start]), disc.Q[start].copy()),
        "average reward": (int(np.argmax(gain_of_action)), gain_of_action),
    }


def _draw_optimality_mdp(ax, choices):
    """The fig 2.3 MDP as three chains leaving the start, each ending in a rewarding loop."""
    from matplotlib.patches import Arc

    model_colour = {"finite horizon": "tab:blue", "discounted": "tab:orange", "average reward": "tab:green"}
    ax.plot(0, 1, "o", ms=22, color="#8fc1e8", mec="black", zorder=3)
    ax.text(0, 1, "start", ha="center", va="center", fontsize=7, fontweight="bold", zorder=4)
    for row, (prefix, length, loop) in enumerate(OPTIMALITY_BRANCHES):
        y = 2 - row
        xs = np.arange(1, length + 1)
        ax.annotate("", xy=(0.82, y), xytext=(0.18, 1), arrowprops=dict(arrowstyle="->", color="gray"))
        ax.text(0.45, (y + 1) / 2 + 0.12, f"a{row}", fontsize=8, color="gray", ha="center")
        for x in xs[:-1]:
            ax.annotate("", xy=(x + 0.8, y), xytext=(x + 0.2, y), arrowprops=dict(arrowstyle="->", color="gray"))
        ax.plot(xs, np.full(length, y), "o", ms=18, color="#f4f4f4", mec="black", zorder=3)
        for x in xs:
            ax.text(x, y, f"{prefix}{x}", ha="center", va="center", fontsize=7, zorder=4)
        # the self-loop that pays for ever
        ax.add_patch(Arc((length, y + 0.3), 0.5, 0.42, theta1=-50, theta2=230, color="black", lw=1.2))
        ax.text(length + 0.35, y + 0.35, f"+{loop:g} every step", va="center", fontsize=9, fontweight="bold")
        pickers = [m for m, (a, _) in choices.items() if a == row]
        if pickers:
            ax.text(
                length + 0.45,
                y - 0.1,
                "chosen by: " + ", ".join(pickers),
                va="center",
                fontsize=9,
                color=model_colour[pickers[0]],
            )
    ax.set_xlim(-0.5, 10.5)
    ax.set_ylim(-0.45, 2.75)
    ax.axis("off")
    ax.set_title("Fig 2.3: three first actions into three chains; unlabelled moves pay 0")


@recipe("2.3")
def fig_2_3(*, horizon=4, gamma=0.9, horizons=range(1, 31), gammas=None):
    """Fig 2.3: the MDP, what each model is worth for each first action, and how the choice moves
    with the horizon h and the discount gamma."""
    choices = optimality_choices(horizon=horizon, gamma=gamma)
    gammas = np.round(np.arange(0.5, 0.995, 0.01), 2) if gammas is None else np.asarray(gammas)
    fig = new_figure(figsize=(11, 7.2))[0]
    fig.clear()
    grid = fig.add_gridspec(3, 3, height_ratios=(1.25, 1, 0.9))
    _draw_optimality_mdp(fig.add_subplot(grid[0, :]), choices)
    titles = {
        "finite horizon": f"finite horizon h={horizon}\n(sum of the next h rewards)",
        "discounted": f"discounted, gamma={gamma:g}\n(Q of the first action)",
        "average reward": "average reward\n(reward per step in the long run)",
    }
    for col, (model, (choice, values)) in enumerate(choices.items()):
        ax = fig.add_subplot(grid[1, col])
        bar_colours = ["tab:green" if a == choice else "tab:gray" for a in range(len(values))]
        ax.bar(BRANCH_LABELS, values, color=bar_colours)
        for a, v in enumerate(values):
            ax.text(a, v, f"{v:.1f}", ha="center", va="bottom", fontsize=8)
        ax.set_title(titles[model], fontsize="medium")
        ax.margins(y=0.2)
        ax.tick_params(axis="x", labelsize=8)
    # The choice as h and gamma move.
    left = fig.add_subplot(grid[2, :2])
    right = fig.add_subplot(grid[2, 2])
    h_choice = [optimality_choices(horizon=h, gamma=gamma)["finite horizon"][0] for h in horizons]
    g_choice = [dp.value_iteration(optimality_example(), gamma=float(g), residual=1e-10).policy[0] for g in gammas]
    left.step(list(horizons), h_choice, where="mid", color="tab:blue")
    left.axvline(horizon, color="tab:blue", ls=":", lw=1)
    left.set_xlabel("horizon h")
    left.set_title("finite horizon: branch for each horizon h", fontsize="medium")
    right.step(gammas, g_choice, where="mid", color="tab:orange")
    right.axvline(gamma, color="tab:orange", ls=":", lw=1)
    right.set_xlabel("discount gamma")
    right.set_title("discounted: branch for each gamma", fontsize="medium")
    for ax in (left, right):
        ax.set_yticks(range(3), BRANCH_LABELS, fontsize=8)
        ax.set_ylim(-0.4, 2.4)
        ax.grid(True, alpha=0.3)
    return fig


# =============================================================================================
# Figs 2.5-2.7: policy iteration, value iteration and the Bellman residual (section 2.5, pp.13-17)
# =============================================================================================
class PolicyRunner:
    """Solve the maze with a fixed deterministic policy, as the thesis does after every DP iteration.

    Each step takes the policy's action and that action's *most likely* outcome (in a deterministic
    world, its only outcome), so a run is deterministic. A run stops at a terminal state or after
    ``max_steps`` steps; a policy that never reaches a terminal is then *truncated* and keeps the
    reward it collected on the way. ``runner(policy)`` returns ``(steps, reward, reached)``.
    The loop is plain Python over lists, like the reference learners.
    """

    def __init__(self, world, *, max_steps=None):
        mdp = self._mdp = world.to_mdp()
        k = np.argmax(mdp.prob, axis=2)  # the most likely outcome (first on ties)
        s_idx, a_idx = np.meshgrid(np.arange(mdp.n_states), np.arange(mdp.n_actions), indexing="ij")
        self.next = mdp.next_state[s_idx, a_idx, k].tolist()
        self.reward = mdp.reward[s_idx, a_idx, k].tolist()
        self.terminal = mdp.terminal.tolist()
        self.start = int(np.argmax(mdp.start))
        self.max_steps = mdp.max_steps if max_steps is None else int(max_steps)

    def __call__(self, policy):
        policy = np.asarray(policy).tolist()
        nxt, rew, terminal = self.next, self.reward, self.terminal
        s, total = self.start, 0.0
        for t in range(self.max_steps):
            if terminal[s]:
                return t, total, True
            a = policy[s]
            total += rew[s][a]
            s = nxt[s][a]
        return self.max_steps, total, bool(terminal[s])

    def path(self, policy):
        """The states the run visits (at most ``max_steps + 1``; stops when a state repeats)."""
        return policy_path(self._mdp, np.asarray(policy, dtype=np.int64), max_steps=self.max_steps)


@dataclass
class DPRun:
    """One DP agent of figs 2.5-2.7, iteration by iteration and episode by episode.

    An *iteration* is one policy evaluation plus one improvement (policy iteration) or one sweep
    (value iteration); *episode* ``e`` first runs iteration ``e`` (if the agent has not stopped) and
    then solves the maze with the resulting greedy policy. Per iteration: ``sweeps``, ``updates``
    (state values written), ``value_changes`` (updates that moved a value by more than
    ``change_threshold``), ``policy_changes``, ``policies``. Per episode: ``steps``, ``reward``,
    ``reached`` (the run ended in the goal), ``updates_per_episode`` and ``cpu_time`` (seconds:
    the DP iteration plus the maze run; not reproducible). ``optimal`` says whether the final
    policy has the optimal value in every state (checked by a linear solve).
    """

    label: str
    method: str
    residual: float
    order: str
    converged: bool
    sweeps: np.ndarray
    updates: np.ndarray
    value_changes: np.ndarray
    policy_changes: np.ndarray
    policies: np.ndarray
    steps: np.ndarray
    reward: np.ndarray
    reached: np.ndarray
    updates_per_episode: np.ndarray
    cpu_time: np.ndarray
    optimal: bool = False
    extra: dict = field(default_factory=dict)

    @property
    def iterations(self) -> int:
        return len(self.sweeps)

    @property
    def episodes(self) -> int:
        return len(self.steps)

    @property
    def first_success(self):
        """The first episode (1-based) whose run reaches the goal, or None."""
        hits = np.flatnonzero(self.reached)
        return int(hits[0]) + 1 if hits.size else None

    def curves(self) -> dict:
        """The per-episode records under the names ``rlbook.plot.learning_curves`` reads."""
        return {
            "reward": self.reward,
            "steps": self.steps,
            "cpu_time": self.cpu_time,
            "updates": self.updates_per_episode,
        }

    def summary(self) -> dict:
        """Deterministic totals (no CPU time): what the chapter prints."""
        return {
            "iterations": self.iterations,
            "sweeps": int(self.sweeps.sum()),
            "updates": int(self.updates.sum()),
            "policy_changes": int(self.policy_changes.sum()),
            "first_success": self.first_success,
            "failed_episodes": int((~self.reached).sum()),
            "total_reward": float(self.reward.sum()),
            "maze_steps": int(self.steps.sum()),
            "converged": self.converged,
            "optimal": self.optimal,
        }


def residual_label(residual) -> str:
    return "one sweep (res=inf)" if math.isinf(residual) else f"res={residual:g}"


def _warm_up():
    """Load the compiled DP kernels once, so their first call is not timed as CPU time of episode 1."""
    tiny = MDP(np.array([[[0.0, 1.0]], [[0.0, 1.0]]]), np.zeros((2, 1, 2)), terminal=np.array([False, True]))
    dp.policy_iteration(tiny, gamma=0.9, max_iterations=1)
    dp.value_iteration(tiny, gamma=0.9, max_sweeps=1, record_policies=True)


def _episodes(mdp, runner, label, method, residual, order, result, episodes, V_star, gamma, per_iteration):
    """Turn a DP result with per-iteration policies into the per-episode records of the thesis."""
    h = result.history
    policies = h["policy"]
    n_iter = len(policies)
    steps = np.zeros(episodes, dtype=np.int64)
    reward = np.zeros(episodes)
    reached = np.zeros(episodes, dtype=bool)
    cpu = np.zeros(episodes)
    upd = np.zeros(episodes, dtype=np.int64)
    for e in range(episodes):
        policy = policies[min(e, n_iter - 1)]
        t0 = time.thread_time()
        steps[e], reward[e], reached[e] = runner(policy)
        cpu[e] = time.thread_time() - t0
        if e < n_iter:  # the DP iteration of this episode (none once it stopped)
            cpu[e] += h["cpu_time"][e]
            upd[e] = per_iteration["updates"][e]
    final = policies[-1]
    optimal = bool(np.max(np.abs(exact_values(mdp, final, gamma) - V_star)) < 1e-8)
    return DPRun(
        label=label,
        method=method,
        residual=residual,
        order=order,
        converged=bool(result.converged),
        sweeps=np.asarray(per_iteration["sweeps"]),
        updates=np.asarray(per_iteration["updates"]),
        value_changes=np.asarray(h["value_changes"]),
        policy_changes=np.asarray(h["policy_changes"]),
        policies=np.asarray(policies),
        steps=steps,
        reward=reward,
        reached=reached,
        updates_per_episode=upd,
        cpu_time=cpu,
        optimal=optimal,
    )


def _prepare(world, order):
    mdp = world.to_mdp()
    if order == "goal-first":
        mdp = reorder_states(world, goal_first_order(world))
    elif order != "state":
        raise ValueError(f"order must be 'state' (the library's numbering) or 'goal-first', got {order!r}")
    return mdp


def run_policy_iteration(
    world, *, residual, gamma=0.99, episodes=100, max_steps=None, order="state", change_threshold=0.1, label=None
) -> DPRun:
    """Policy iteration episode by episode (figs 2.5-2.6): iteration e evaluates to ``residual``
    (``math.inf``: one sweep), improves, and the maze is solved with the new policy."""
    mdp = _prepare(world, order)
    _warm_up()
    runner = PolicyRunner(mdp, max_steps=max_steps)
    V_star = dp.value_iteration(mdp, gamma=gamma, residual=1e-12).V
    result = dp.policy_iteration(
        mdp, gamma=gamma, residual=residual, change_threshold=change_threshold, record_policies=True
    )
    h = result.history
    return _episodes(
        mdp,
        runner,
        label or residual_label(residual),
        "policy",
        residual,
        order,
        result,
        episodes,
        V_star,
        gamma,
        {"sweeps": h["sweeps"], "updates": h["updates"]},
    )


def run_value_iteration(
    world, *, residual=1e-6, gamma=0.99, episodes=100, max_steps=None, order="state", change_threshold=0.1, label=None
) -> DPRun:
    """Value iteration episode by episode (fig 2.7): one sweep (greedy actions found in place), then
    the maze is solved with the greedy policy of the sweep."""
    mdp = _prepare(world, order)
    _warm_up()
    runner = PolicyRunner(mdp, max_steps=max_steps)
    V_star = dp.value_iteration(mdp, gamma=gamma, residual=1e-12).V
    result = dp.value_iteration(
        mdp, gamma=gamma, residual=residual, change_threshold=change_threshold, record_policies=True
    )
    n = len(result.history["policy"])
    n_live = int((~mdp.terminal).sum())
    return _episodes(
        mdp,
        runner,
        label or "value iteration",
        "value",
        residual,
        order,
        result,
        episodes,
        V_star,
        gamma,
        {"sweeps": np.ones(n, dtype=np.int64), "updates": np.full(n, n_live)},
    )


RESIDUALS = (math.inf, 1.0, 0.1, 0.01, 0.001, 1e-6)


def residual_experiment(
    world=None, *, residuals=RESIDUALS, gamma=0.99, episodes=100, max_steps=None, order="state", change_threshold=0.1
) -> dict:
    """Figs 2.5-2.6: one policy-iteration agent per Bellman residual on the 20x20 obstacle maze.

    Returns ``{label: DPRun}``. ``max_steps`` bounds each maze run (default: the world's bound,
    10,000 steps for ``random-obstacles-20x20``).
    """
    world = problems.load("random-obstacles-20x20") if world is None else world
    return {
        residual_label(r): run_policy_iteration(
            world,
            residual=r,
            gamma=gamma,
            episodes=episodes,
            max_steps=max_steps,
            order=order,
            change_threshold=change_threshold,
        )
        for r in residuals
    }


def dp_comparison(
    world=None, *, residual=1e-6, gamma=0.99, episodes=100, max_steps=None, orders=("state", "goal-first")
) -> dict:
    """Fig 2.7: value iteration against policy iteration, both stopped by the same residual, for each
    sweep order (``"state"``: the library's row-major numbering, from the start corner to the goal;
    ``"goal-first"``: states sorted by distance to the goal). Returns ``{label: DPRun}``."""
    world = problems.load("random-obstacles-20x20") if world is None else world
    out = {}
    for order in orders:
        suffix = "" if order == "state" else ", goal-first sweep"
        out[f"value iteration{suffix}"] = run_value_iteration(
            world,
            residual=residual,
            gamma=gamma,
            episodes=episodes,
            max_steps=max_steps,
            order=order,
            label=f"value iteration{suffix}",
        )
        out[f"policy iteration{suffix}"] = run_policy_iteration(
            world,
            residual=residual,
            gamma=gamma,
            episodes=episodes,
            max_steps=max_steps,
            order=order,
            label=f"policy iteration{suffix}",
        )
    return out


def residual_robustness(seeds=range(1, 13), *, residuals=RESIDUALS, gamma=0.99) -> dict:
    """The residual experiment on other random 20x20 obstacle mazes (``seed=`` of the problem):
    for each seed the first episode whose policy reaches the goal, per residual, or None for a
    maze where the optimal policy does not go to the goal at all (from the start every route
    crosses an obstacle, and its -1 outweighs the discounted goal reward)."""
    out = {}
    for seed in seeds:
        world = problems.load("random-obstacles-20x20", seed=seed)
        mdp = world.to_mdp()
        runner = PolicyRunner(mdp, max_steps=mdp.n_states)  # a deterministic path to the goal is shorter
        if not runner(dp.value_iteration(mdp, gamma=gamma, residual=1e-10).policy)[2]:
            out[seed] = None
            continue
        row = {}
        for r in residuals:
            policies = dp.policy_iteration(mdp, gamma=gamma, residual=r, record_policies=True).history["policy"]
            row[residual_label(r)] = next(i + 1 for i, p in enumerate(policies) if runner(p)[2])
        out[seed] = row
    return out


def describe_steps(run: DPRun) -> str:
    """The steps of each iteration's maze run, run-length encoded: '1-22: truncated, 23-25: 38'."""
    values = [
        "truncated" if not ok else str(int(s))
        for s, ok in zip(run.steps[: run.iterations], run.reached[: run.iterations])
    ]
    parts, i = [], 0
    while i < len(values):
        j = i
        while j + 1 < len(values) and values[j + 1] == values[i]:
            j += 1
        parts.append(f"{i + 1}: {values[i]}" if i == j else f"{i + 1}-{j + 1}: {values[i]}")
        i = j + 1
    return ", ".join(parts)


@recipe("2.5")
def fig_2_5(experiment=None, **kwargs):
    """Fig 2.5: per policy-iteration iteration, the value updates, the updates that moved a value by
    more than 0.1, and the policy changes, one line per residual (a dot marks the last iteration)."""
    experiment = residual_experiment(**kwargs) if experiment is None else experiment
    fig, axes = new_figure(1, 3, figsize=(13, 3.8))
    palette = colours(len(experiment))
    panels = (
        ("updates", "value updates per iteration"),
        ("value_changes", "updates that moved a value by > 0.1"),
        ("policy_changes", "policy changes per iteration"),
    )
    for ax, (key, title) in zip(axes, panels):
        for colour, (label, run) in zip(palette, experiment.items()):
            y = getattr(run, key).astype(float)
            x = np.arange(1, len(y) + 1)
            ax.plot(x, y, "-", color=colour, lw=1.4, label=label)
            ax.plot(x[-1], max(y[-1], 0.5), "o", color=colour, ms=5)
        ax.set_yscale("symlog", linthresh=1)
        ax.set_xlabel("policy-iteration iteration (= episode)")
        ax.set_title(title, fontsize="medium")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("count (symlog scale)")
    axes[0].legend(fontsize="small", title="Bellman residual", title_fontsize="small")
    fig.suptitle("Fig 2.5: policy iteration on the 20x20 obstacle maze, gamma=0.99 (dot: last iteration)")
    return fig


# The six panels of figs 2.6 and 2.7, after the thesis's simulator (log scales where the counts
# span decades).
EPISODE_PANELS = ("reward", "cum_reward", "steps", "cpu_time", "cum_cpu_time", "cum_updates")
LOG_PANELS = ("steps", "cpu_time", "cum_updates")


def _episode_panels(runs, title, colors, styles=None):
    return plot.learning_curves(
        {label: run.curves() for label, run in runs.items()},
        panels=EPISODE_PANELS,
        spread=None,
        title=title,
        colors=colors,
        styles=styles,
        log=LOG_PANELS,
        ncols=3,
        figsize=(13, 6.4),
    )


@recipe("2.6")
def fig_2_6(experiment=None, **kwargs):
    """Fig 2.6: reward and CPU time per episode and accumulated, for each Bellman residual."""
    experiment = residual_experiment(**kwargs) if experiment is None else experiment
    return _episode_panels(
        experiment,
        "Fig 2.6: what the residual costs and earns, episode by episode "
        "(CPU times are measured: they vary from run to run)",
        colours(len(experiment)),
    )


def fig_2_5_2_6(experiment=None, **kwargs):
    """Both figures of the residual experiment from one computation: (fig 2.5, fig 2.6)."""
    experiment = residual_experiment(**kwargs) if experiment is None else experiment
    return fig_2_5(experiment), fig_2_6(experiment)


@recipe("2.7")
def fig_2_7(comparison=None, **kwargs):
    """Fig 2.7: value iteration against policy iteration (same residual), in both sweep orders."""
    comparison = dp_comparison(**kwargs) if comparison is None else comparison
    colors = ["tab:red" if label.startswith("value") else "tab:blue" for label in comparison]
    styles = {label: {"linestyle": "--"} for label in comparison if "goal-first" in label}
    residual = next(iter(comparison.values())).residual
    return _episode_panels(
        comparison,
        f"Fig 2.7: value iteration against policy iteration (both stopped at "
        f"residual {residual:g}); dashed: sweeps that start at the goal",
        colors,
        styles,
    )


# =============================================================================================
# The bound of eq. 2.6, numerically
# =============================================================================================
def evaluation_bound(world, policy, *, gamma, residuals=(1.0, 0.1, 0.01, 0.001, 1e-4)) -> list:
    """In-place policy evaluation stopped at each residual eps, against the linear solve.

    Returns rows ``(eps, sweeps, error, gamma*eps/(1-gamma), 2*gamma*eps/(1-gamma))`` with
    ``error = max_s |V(s) - V^pi(s)|``.
    """
    exact = exact_values(world.to_mdp(), policy, gamma)
    rows = []
    for eps in residuals:
        res = dp.policy_evaluation(world, policy, gamma=gamma, residual=eps)
        rows.append(
            (
                eps,
                res.sweeps,
                float(np.abs(res.V - exact).max()),
                gamma * eps / (1 - gamma),
                2 * gamma * eps / (1 - gamma),
            )
        )
    return rows


def greedy_loss(world, *, gamma, residuals=(1.0, 0.1, 0.01, 0.001, 1e-4)) -> list:
    """Value iteration stopped at each residual eps: how much worse is its greedy policy than optimal?

    Returns rows ``(eps, sweeps, loss, 2*gamma*eps/(1-gamma))`` with
    ``loss = max_s V*(s) - V^{greedy}(s)`` (both by linear solves).
    """
    mdp = world.to_mdp()
    V_star = exact_values(mdp, dp.value_iteration(mdp, gamma=gamma, residual=1e-12).policy, gamma)
    rows = []
    for eps in residuals:
        res = dp.value_iteration(mdp, gamma=gamma, residual=eps)
        loss = float(np.max(V_star - exact_values(mdp, res.policy, gamma)))
        rows.append((eps, res.sweeps, loss, 2 * gamma * eps / (1 - gamma)))
    return rows


# =============================================================================================
# Fig 2.8: batch TD(0) against batch Monte Carlo (section 2.6, pp.18-19)
# =============================================================================================
def batch_td_mc(*, gamma=1.0, alpha=0.01, residual=1e-12, example=None) -> dict:
    """Batch TD(0) and batch (first-visit) Monte Carlo on the four episodes of fig 2.8, plus the
    exact values of the maximum-likelihood Markov model of the data (what batch TD converges to).

    Returns ``{"TD(0)": PredictionResult, "Monte Carlo": PredictionResult, "model": V, "names": [...]}``.
    """
    example = batch_example() if example is None else example
    td = prediction.td0_batch(example.episodes, example.n_states, gamma=gamma, alpha=alpha, residual=residual)
    mc = prediction.mc_batch(example.episodes, example.n_states, gamma=gamma, alpha=alpha, residual=residual)
    model = example.to_mdp()
    # The data's chain is transient (every episode ends), so the solve works for gamma = 1 too.
    V_model = exact_values(model, np.zeros(model.n_states, dtype=np.int64), gamma)
    return {"TD(0)": td, "Monte Carlo": mc, "model": V_model, "names": list(example.state_names)}


def _draw_batch_episodes(ax):
    """The four recorded episodes of fig 2.8 as a little state graph."""
    pos = {"s1": (0, 1), "s2": (1, 1), "s5": (2, 1.6), "s3": (2, 0.4), "s4": (3, 0.4)}
    colour = {"s1": "#8fc1e8", "s2": "#8fc1e8", "s3": "#f4f4f4", "s4": "#f6e27a", "s5": "#f6e27a"}
    edges = (
        ("s1", "s2", "r=0  (1 episode)"),
        ("s2", "s5", "r=0  (1)"),
        ("s2", "s3", "r=1  (3)"),
        ("s3", "s4", "r=1  (3)"),
    )
    for a, b, text in edges:
        (x0, y0), (x1, y1) = pos[a], pos[b]
        ax.annotate(
            "",
            xy=(x1 - 0.12 * np.sign(x1 - x0), y1),
            xytext=(x0, y0),
            arrowprops=dict(arrowstyle="->", color="gray", shrinkA=12, shrinkB=4),
        )
        ax.text((x0 + x1) / 2, (y0 + y1) / 2 + 0.13, text, ha="center", fontsize=8)
    for name, (x, y) in pos.items():
        ax.plot(x, y, "o", ms=22, color=colour[name], mec="black")
        ax.text(x, y, name, ha="center", va="center", fontsize=9)
    ax.set_xlim(-0.4, 3.4)
    ax.set_ylim(0, 2)
    ax.axis("off")
    ax.set_title("4 recorded episodes (blue: start states, yellow: terminal)", fontsize="medium")


@recipe("2.8")
def fig_2_8(data=None, *, gamma=1.0):
    """Fig 2.8: the recorded episodes, the batch estimates of TD(0) and Monte Carlo, and how the
    estimate of V(s1) moves pass after pass."""
    data = batch_td_mc(gamma=gamma) if data is None else data
    names = data["names"]
    fig, (left, mid, right) = new_figure(1, 3, figsize=(13, 3.6), width_ratios=(1.2, 1, 1))
    _draw_batch_episodes(left)
    x = np.arange(len(names))
    for i, (label, colour) in enumerate((("TD(0)", "tab:blue"), ("Monte Carlo", "tab:orange"))):
        mid.bar(x + (i - 0.5) * 0.38, data[label].V, width=0.38, color=colour, label=label)
    mid.plot(x, data["model"], "k_", ms=18, mew=2, label="ML model (exact)")
    mid.set_xticks(x, names)
    mid.set_ylabel("batch estimate of V(s)")
    mid.set_title(f"batch estimates, gamma={gamma:g}", fontsize="medium")
    mid.legend(fontsize="small")
    for label, colour in (("TD(0)", "tab:blue"), ("Monte Carlo", "tab:orange")):
        hist = data[label].history
        right.plot(np.arange(len(hist)), hist[:, 0], color=colour, label=f"{label}: V(s1)")
        right.plot(np.arange(len(hist)), hist[:, 1], color=colour, ls=":", label=f"{label}: V(s2)")
    right.set_xscale("symlog", linthresh=10)
    right.set_xlabel("pass over the 4 episodes")
    right.set_title("batch updating, pass by pass", fontsize="medium")
    right.legend(fontsize="small")
    right.grid(True, alpha=0.3)
    fig.suptitle("Fig 2.8: batch TD(0) against batch Monte Carlo")
    return fig


# =============================================================================================
# The learning rate as a weighted average (eq. 2.9, p.18)
# =============================================================================================
def learning_rate_weights(alpha, n) -> np.ndarray:
    """The weight of each of n samples in V_n = (1-alpha)^n V_0 + sum_t alpha (1-alpha)^(n-t) R_t.

    Entry ``k`` (k = 0 the newest sample) is ``alpha * (1 - alpha)**k``; what is left,
    ``(1 - alpha)**n``, stays on the initial value V_0.
    """
    return alpha * (1 - alpha) ** np.arange(n)


def fig_learning_rate_weights(alphas=(0.1, 0.3, 0.5), n=20):
    """The weights alpha(1-alpha)^k of the samples k steps back, against the sample average's 1/n."""
    fig, ax = new_figure(figsize=(7, 3.4))
    k = np.arange(n)
    for alpha in alphas:
        ax.plot(k, learning_rate_weights(alpha, n), "o-", ms=3, label=f"alpha={alpha:g}")
    ax.plot(k, np.full(n, 1 / n), "k--", lw=1, label=f"sample average of {n} (1/n each)")
    ax.set_xlabel("k: how many samples back (0 = the newest)")
    ax.set_ylabel("weight of the sample")
    ax.set_title("A constant learning rate weighs samples by alpha(1-alpha)^k (eq. 2.9)", fontsize="medium")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


# =============================================================================================
# Online TD(0) against Monte Carlo (Sutton & Barto example 6.2)
# =============================================================================================
def td_mc_online(
    *, td_alphas=(0.05, 0.1, 0.15), mc_alphas=(0.01, 0.02, 0.04), episodes=100, runs=50, seed=0, n=5
) -> dict:
    """Online TD(0) and constant-alpha Monte Carlo on the random walk, V0 = 0.5: the root mean
    square error over the states after each episode, averaged over ``runs`` seeded runs (run r of
    every learner uses the same seed, so they see the same kind of luck). Returns
    ``{label: (episodes + 1,) errors}``."""
    mdp = random_walk(n)
    true = np.arange(1, n + 1) / (n + 1)
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    seeds = np.random.SeedSequence(seed).spawn(runs)
    V0 = np.full(mdp.n_states, 0.5)
    out = {}
    for kind, alphas in (("TD(0)", td_alphas), ("MC", mc_alphas)):
        for alpha in alphas:
            errors = np.zeros(episodes + 1)
            for child in seeds:
                rng = np.random.default_rng(child)
                if kind == "TD(0)":
                    res = prediction.td0(mdp, policy, alpha=alpha, gamma=1.0, episodes=episodes, seed=rng, V0=V0)
                else:
                    res = prediction.monte_carlo(
                        mdp, policy, gamma=1.0, episodes=episodes, seed=rng, alpha=alpha, V0=V0
                    )
                errors += np.sqrt(((res.history[:, 1 : n + 1] - true) ** 2).mean(axis=1))
            out[f"{kind} alpha={alpha:g}"] = errors / runs
    return out


def fig_td_mc_online(errors=None, **kwargs):
    """RMS error of online TD(0) and Monte Carlo on the random walk, episode by episode."""
    errors = td_mc_online(**kwargs) if errors is None else errors
    fig, ax = new_figure(figsize=(7, 3.6))
    blues, oranges = iter(["#9ecae1", "#4292c6", "#08519c"]), iter(["#fdae6b", "#f16913", "#a63603"])
    for label, err in errors.items():
        colour = next(blues if label.startswith("TD") else oranges, "gray")
        ax.plot(np.arange(len(err)), err, color=colour, label=label)
    ax.set_xlabel("episode")
    ax.set_ylabel("RMS error of V (mean of runs)")
    ax.set_title("Online TD(0) against Monte Carlo on the 5-state random walk", fontsize="medium")
    ax.legend(fontsize="small", ncol=2)
    ax.grid(True, alpha=0.3)
    return fig


# =============================================================================================
# SARSA against Q-learning on Sutton & Barto's cliff (sections 2.8-2.9)
# =============================================================================================
def cliff_comparison(*, alpha=0.5, gamma=1.0, epsilon=0.1, episodes=500, runs=20, seed=0, world=None):
    """SARSA and Q-learning with epsilon-greedy exploration on ``sutton-cliff`` (a Comparison)."""
    from ..agents.onestep import QLearning, Sarsa
    from ..explore import EpsilonGreedy
    from ..run import compare

    world = problems.load("sutton-cliff") if world is None else world
    agents = {
        "SARSA": Sarsa(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
        "Q-learning": QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
    }
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed)


def fig_cliff_paths(cmp=None, world=None, run=0):
    """The greedy actions (all tied best ones) and the greedy path of one run of each agent on the
    cliff. The cliff cells get no arrows: the agent never stays in one (it is sent back to S).
    ``cmp`` defaults to ``cliff_comparison()``."""
    world = problems.load("sutton-cliff") if world is None else world
    cmp = cliff_comparison(world=world) if cmp is None else cmp
    fig, axes = new_figure(len(cmp), 1, figsize=(8, 2.3 * len(cmp)), squeeze=False)
    rows, cols = world.shape
    for ax, (name, res) in zip(axes[:, 0], cmp.items()):
        path = greedy_path(world, res.Q[run])
        plot.maze(
            world, ax=ax, path=path, legend=False, title=f"{name}: greedy path of run {run}, {len(path) - 1} steps"
        )
        x, y, u, v = plot.greedy_arrows(world, res.Q[run])
        keep = world.cells[y.astype(int), x.astype(int)] != "C"
        ax.quiver(
            x[keep],
            y[keep],
            u[keep],
            v[keep],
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
    return fig
