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

The findings of each figure (``replication.findings``) close the module: ``optimality_findings``
(2.3), ``residual_findings`` (2.5-2.6, from a ``ResidualStudy``: the experiment, the readings'
sensitivity run and other mazes), ``dp_comparison_findings`` (2.7) and ``batch_findings`` (2.8).
The chapter's verdict tables and the replication report are both drawn from them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import dp, plot
from .._validate import check_choice
from ..agents import prediction
from ..dp import exact_values
from ..greedy import TIE_TOL, tied_best
from ..worlds import problems
from ..worlds.examples import OPTIMALITY_BRANCHES, batch_example, optimality_example, random_walk
from ..worlds.graph import goal_first_order, reorder_states
from ..worlds.mdp import MDP, greedy_path, policy_path
from . import colours, new_figure, recipe
from .replication import Exact, Finding, findings, judge, no, partly, yes

__all__ = [
    "BRANCH_LABELS",
    "optimality_choices",
    "fig_2_3",
    "SUTTON_4X4",
    "sutton_grid",
    "sweep_values",
    "sweep_limit",
    "greedy_is_optimal",
    "draw_sweep",
    "fig_sweeps",
    "SWEEP_METHODS",
    "GOAL_REWARD",
    "START",
    "SKIP",
    "GOALS",
    "STARTS",
    "THESIS_RESIDUAL",
    "residual_world",
    "thesis_policy_iteration",
    "residual_readings",
    "reading_matches",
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
    "ResidualStudy",
    "residual_study",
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
# Sweep by sweep (section 2.5): Sutton & Barto's 4x4 grid (Example 4.1, Fig 4.1)
# =============================================================================================
#: Sutton & Barto's Example 4.1: 14 states between two terminal corners, every move costs 1
#: (also the move into a corner and a bump into the edge), gamma = 1. The start cell S is only
#: there because a grid world needs one; dynamic programming ignores it.
SUTTON_4X4 = """
G...
....
....
S..G
"""


def sutton_grid():
    """Sutton & Barto's 4x4 grid (Example 4.1) as a grid world: reward -1 for every move."""
    from ..worlds.grid import GridWorld
    from ..worlds.rewards import Rewards

    return GridWorld.from_text(SUTTON_4X4, actions=4, rewards=Rewards.sutton(), name="sutton-4x4")


SWEEP_METHODS = ("evaluation", "value")


def sweep_values(world, sweeps, *, method="evaluation", policy=None, gamma=1.0, in_place=False) -> np.ndarray:
    """The values after k = 0, 1, ..., ``sweeps`` sweeps from V = 0: an array (sweeps + 1, S).

    ``method="evaluation"``: policy evaluation (eq. 2.5) of ``policy`` ((S,) actions or (S, A)
    probabilities; default the equiprobable random policy); ``"value"``: value iteration
    (eq. 2.7). Each sweep is the library's reference sweep (``dp.evaluation_sweep``,
    ``dp.optimal_sweep``), in place (``in_place=True``, the thesis's way) or from a copy of the
    previous sweep's values (two arrays, Sutton & Barto's Fig 4.1).
    """
    check_choice("method", method, SWEEP_METHODS)
    mdp = world.to_mdp()
    pi = _policy_or_random(mdp, policy)
    tables = (mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal)
    V = np.zeros(mdp.n_states)
    greedy = np.zeros(mdp.n_states, dtype=np.int64)
    q = np.zeros(mdp.n_actions)
    out = [V.copy()]
    for _ in range(int(sweeps)):
        V_read = V if in_place else V.copy()
        if method == "evaluation":
            dp.evaluation_sweep(*tables, pi, gamma, V, V_read, 0.0)
        else:
            dp.optimal_sweep(*tables, gamma, V, V_read, greedy, 0.0, TIE_TOL, q)
        out.append(V.copy())
    return np.array(out)


def sweep_limit(world, *, method="evaluation", policy=None, gamma=1.0) -> np.ndarray:
    """V^pi (``method="evaluation"``) or V* (``"value"``): what the sweeps converge to (k = inf)."""
    check_choice("method", method, SWEEP_METHODS)
    mdp = world.to_mdp()
    if method == "evaluation":
        return dp.policy_evaluation(mdp, _policy_or_random(mdp, policy), gamma=gamma, residual=1e-12).V
    return dp.value_iteration(mdp, gamma=gamma, residual=1e-12).V


def _policy_or_random(mdp, policy):
    if policy is None:
        return np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)
    return dp.policy_matrix(policy, mdp.n_states, mdp.n_actions)


def greedy_is_optimal(world, V, *, gamma=1.0, V_star=None) -> bool:
    """Is every greedy action of ``V`` (all ties included) an optimal action? ``V_star`` (the
    optimal values) is computed when not given."""
    mdp = world.to_mdp()
    V_star = sweep_limit(world, method="value", gamma=gamma) if V_star is None else V_star
    optimal = tied_best(dp.q_from_v(mdp, V_star, gamma))
    mine = tied_best(dp.q_from_v(mdp, V, gamma))
    live = ~mdp.terminal
    return bool(np.all(~mine[live] | optimal[live]))


def _number(v):
    return f"{v:.2f}" if abs(v) < 10 else f"{v:.1f}"


def _greedy_quiver(ax, world, Q):
    """Every greedy action of the Q table as an arrow from the cell's centre (one Quiver)."""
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
        color="black",
        width=0.004 * 10 / max(10, min(rows, cols)) ** 0.5,
        headwidth=4,
        headlength=4,
        headaxislength=3.5,
        zorder=3,
    )


def draw_sweep(
    ax, world, V, *, gamma=1.0, vmin=None, vmax=None, numbers=None, colorbar=False, title=None, drawn=None
) -> dict:
    """One small multiple of Fig 4.1: the values (colour, and numbers on a small grid) and every
    greedy action of them (arrows; ties all drawn).

    Returns the artists ``{"heat", "arrows", "numbers", "states"}``; pass them back as ``drawn``
    to show other values in the same axes (the heatmap and numbers are updated in place, the
    arrows redrawn: their number changes with the ties)."""
    Q = dp.q_from_v(world.to_mdp(), V, gamma)
    if drawn is not None:
        drawn["heat"].set_data(plot.state_grid(world, V))
        for text, s in zip(drawn["numbers"], drawn["states"]):
            text.set_text(_number(V[s]))
        drawn["arrows"].remove()
        drawn["arrows"] = _greedy_quiver(ax, world, Q)
        return drawn
    plot.maze(world, ax=ax, values=V, legend=False, colorbar=False, vmin=vmin, vmax=vmax, title=title)
    heat = ax.images[1]
    if colorbar:
        ax.figure.colorbar(heat, ax=ax, fraction=0.046, pad=0.03, label="V_k(s)")
    arrows = _greedy_quiver(ax, world, Q)
    numbers = world.n_states <= 36 if numbers is None else numbers
    if numbers:  # a small grid: the numbers say it all; the start letter would only clutter it
        for text in ax.texts:
            text.set_visible(False)
    states = np.flatnonzero(~np.asarray(world.terminal)) if numbers else np.zeros(0, dtype=np.int64)
    texts = []
    for s in states:
        r, c = world.coords[s]
        texts.append(
            ax.text(  # in the cell's top-left corner, where no arrow reaches
                c - 0.46,
                r - 0.44,
                _number(V[s]),
                ha="left",
                va="top",
                fontsize=7,
                zorder=6,
                bbox=dict(facecolor="white", alpha=0.7, edgecolor="none", pad=0.5),
            )
        )
    return {"heat": heat, "arrows": arrows, "numbers": texts, "states": states}


def fig_sweeps(world=None, *, ks=(0, 1, 2, 3, 10, math.inf), gamma=1.0, in_place=False, methods=SWEEP_METHODS):
    """Sutton & Barto's Fig 4.1 for policy evaluation of the random policy and for value
    iteration: the values after k sweeps and their greedy actions, k = 0, 1, 2, 3, 10 and the limit.
    ``world`` defaults to Sutton & Barto's 4x4 grid."""
    world = sutton_grid() if world is None else world
    finite = [k for k in ks if not math.isinf(k)]
    fig, axes = new_figure(len(methods), len(ks), figsize=(2.05 * len(ks) + 1.2, 2.25 * len(methods) + 0.5))
    axes = np.atleast_2d(axes)
    names = {"evaluation": "policy evaluation,\nrandom policy", "value": "value iteration"}
    for row, method in zip(axes, methods):
        history = sweep_values(world, max(finite, default=0), method=method, gamma=gamma, in_place=in_place)
        limit = sweep_limit(world, method=method, gamma=gamma)
        live = ~np.asarray(world.terminal)
        vmin = float(min(limit[live].min(), history[:, live].min()))
        vmax = float(max(limit[live].max(), history[:, live].max(), 0.0))
        for ax, k in zip(row, ks):
            V = limit if math.isinf(k) else history[int(k)]
            heat = draw_sweep(
                ax, world, V, gamma=gamma, vmin=vmin, vmax=vmax, title="k = inf" if math.isinf(k) else f"k = {k}"
            )["heat"]
        row[0].set_ylabel(names[method], fontsize="medium")
        fig.colorbar(heat, ax=list(row), fraction=0.025, pad=0.02, label="V_k(s)")
    order = "in place (the thesis's way)" if in_place else "two arrays (as in Sutton & Barto's Fig 4.1)"
    fig.suptitle(
        f"Sweep by sweep on {world.name}, gamma={gamma:g}, sweeps {order}: values (colour, numbers) "
        "and every greedy action of them (arrows)",
        fontsize="medium",
    )
    return fig


# =============================================================================================
# Figs 2.5-2.7: policy iteration, value iteration and the Bellman residual (section 2.5, pp.13-17)
# =============================================================================================
#: The readings of the residual experiment that the chapter tests and keeps (thesis pp.14-16; the
#: text lost its zeros). The goal pays 100 ("goal = 1"); policy iteration starts from the
#: equiprobable random policy (not stated; Sutton & Barto's starting point) and carries its
#: values from iteration to iteration; the maze is not run in the first SKIP episodes, as the
#: thesis says. ``residual_readings`` runs the alternatives.
GOAL_REWARD = 100.0
START = "random"
SKIP = 2
GOALS = (1.0, 10.0, 100.0, 1000.0)
STARTS = ("random", "north")

#: What the thesis reports for figs 2.5-2.6 (p.15 and the labels of fig 2.5), to compare with.
THESIS_RESIDUAL = {
    "res 0.1: last iteration": 7,  # fig 2.5: "res:.1 Episode 7"
    "largest residual: near-optimal from": 23,  # p.15: "near-optimality around the 23th episode"
    "largest residual: optimal from": 32,  # p.15: "does not converge ... before episode 32"
    "largest residual: last iteration": 42,  # fig 2.5: "res:1 Episode 42"; "detected 1[0] episodes later"
    "maze runs skipped": 2,  # p.15: "does not try to solve the maze in the two initial episodes"
}


def residual_world(*, goal=GOAL_REWARD, seed=None):
    """The maze of figs 2.5-2.7: ``random-obstacles-20x20`` (obstacles -1, every other move 0),
    its goal paying ``goal`` (default: the chapter's reading, 100). ``seed`` draws another maze."""
    return problems.load("random-obstacles-20x20", seed=seed, rewards={"goal": float(goal)})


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


def _start_policy(mdp, start):
    """(pi as an (S, A) matrix, the deterministic policy or None) to start policy iteration from."""
    check_choice("start", start, STARTS)
    if start == "random":  # the equiprobable random policy
        return np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions), None
    policy = np.zeros(mdp.n_states, dtype=np.int64)  # action 0 (north) everywhere: rl.policy_iteration's
    return policy, policy


def thesis_policy_iteration(
    mdp, *, residual, gamma=0.99, start=START, change_threshold=0.1, patience=2, max_iterations=1000
) -> dict:
    """Policy iteration as the thesis's residual experiment runs it (pp.14-15), iteration by iteration.

    Starts from V = 0 and the policy ``start`` ("random": equiprobable; "north": action 0
    everywhere, ``rl.policy_iteration``'s default). Each iteration evaluates the policy in place
    from the previous iteration's values until a sweep changes no value by ``residual`` or more
    (``math.inf``: one sweep), then improves it greedily (ties: keep the current action, else the
    lowest index). It stops when an improvement changes no action and, for a residual above
    ``change_threshold`` (0.1, the thesis's), no update moved a value by more than 0.1 in the last
    ``patience`` (2) iterations either ("we also need to see no changes > .1 in values for 2
    iterations"). With a residual at or below 0.1 this is ``rl.policy_iteration``'s own rule,
    and from ``start="north"`` the two give the same iterations.

    Returns a dict of per-iteration arrays (``policy`` (iterations, S), ``sweeps``, ``updates``,
    ``value_changes``, ``policy_changes``, ``cpu_time``) plus the final ``V`` and ``converged``.
    The first improvement of the random policy counts every non-terminal state as changed.
    """
    pi, policy = _start_policy(mdp, start)
    n_live = int((~mdp.terminal).sum())
    V = np.zeros(mdp.n_states)
    log = {key: [] for key in ("policy", "sweeps", "updates", "value_changes", "policy_changes", "cpu_time")}
    converged = False
    for _ in range(int(max_iterations)):
        t0 = time.thread_time()
        ev = dp.policy_evaluation(mdp, pi, gamma=gamma, residual=residual, V0=V, change_threshold=change_threshold)
        V = ev.V
        new = dp.policy_improvement(mdp, V, gamma=gamma, policy=policy)
        changes = n_live if policy is None else int(np.count_nonzero(new != policy))
        for key, value in (
            ("policy", new),
            ("sweeps", ev.sweeps),
            ("updates", ev.updates),
            ("value_changes", int(ev.history["value_changes"][0])),
            ("policy_changes", changes),
            ("cpu_time", time.thread_time() - t0),
        ):
            log[key].append(value)
        policy = pi = new
        recent = log["value_changes"][-patience:]
        quiet = len(recent) == patience and not any(recent)
        if changes == 0 and (residual <= change_threshold or quiet):
            converged = True
            break
    out = {key: np.array(values) for key, values in log.items()}
    out.update(V=V, converged=converged)
    return out


def _value_iteration_log(mdp, *, residual, gamma, change_threshold):
    """Value iteration sweep by sweep, in the shape of ``thesis_policy_iteration``'s result."""
    result = dp.value_iteration(
        mdp, gamma=gamma, residual=residual, change_threshold=change_threshold, record_policies=True
    )
    h = result.history
    n = len(h["policy"])
    return {
        "policy": h["policy"],
        "sweeps": np.ones(n, dtype=np.int64),
        "updates": np.full(n, int((~mdp.terminal).sum())),
        "value_changes": h["value_changes"],
        "policy_changes": h["policy_changes"],
        "cpu_time": h["cpu_time"],
        "V": result.V,
        "converged": bool(result.converged),
    }


@dataclass
class DPRun:
    """One DP agent of figs 2.5-2.7, iteration by iteration and episode by episode.

    An *iteration* is one policy evaluation plus one improvement (policy iteration) or one sweep
    (value iteration); *episode* ``e`` first runs iteration ``e`` (if the agent has not stopped) and
    then solves the maze with the resulting greedy policy, except in the first ``skip`` episodes,
    where the thesis did not run the maze. Per iteration: ``sweeps``, ``updates`` (state values
    written), ``value_changes`` (updates that moved a value by more than ``change_threshold``),
    ``policy_changes``, ``policies``. Per episode: ``steps``, ``reward`` (0 where the maze was not
    run), ``updates_per_episode``, ``cpu_time`` (seconds: the DP iteration plus the maze run; not
    reproducible), ``attempted`` (the maze was run), and what the episode's policy does in the
    maze whether or not it was run: ``run_steps``, ``run_reward``, ``reached`` (ends in the goal).
    ``best_reward`` is what an optimal policy's run earns; ``optimal`` says whether the final
    policy has the optimal value in every state (checked by a linear solve); ``V`` the final values
    (in the numbering of the MDP that was swept).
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
    start: str = START
    skip: int = 0
    attempted: np.ndarray | None = None
    run_steps: np.ndarray | None = None
    run_reward: np.ndarray | None = None
    best_reward: float = math.nan
    V: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def iterations(self) -> int:
        return len(self.sweeps)

    @property
    def episodes(self) -> int:
        return len(self.steps)

    @property
    def first_success(self):
        """The first episode (1-based) whose policy reaches the goal, or None."""
        hits = np.flatnonzero(self.reached)
        return int(hits[0]) + 1 if hits.size else None

    @property
    def first_optimal(self):
        """The first episode (1-based) whose policy's run earns what an optimal run earns, or None."""
        if self.run_reward is None:
            return None
        hits = np.flatnonzero(self.reached & np.isclose(self.run_reward, self.best_reward))
        return int(hits[0]) + 1 if hits.size else None

    @property
    def failed_episodes(self) -> int:
        """Episodes whose maze run was made and ended without the goal (truncated)."""
        attempted = np.ones(self.episodes, dtype=bool) if self.attempted is None else self.attempted
        return int((attempted & ~self.reached).sum())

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
            "first_optimal": self.first_optimal,
            "failed_episodes": self.failed_episodes,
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


def _episodes(mdp, runner, it, *, label, method, residual, order, start, episodes, skip, gamma, check_optimal=True):
    """Turn a DP log (``thesis_policy_iteration``'s shape) into the per-episode records of the thesis."""
    policies = it["policy"]
    n_iter = len(policies)
    episodes = n_iter if episodes is None else int(episodes)
    V_star = dp.value_iteration(mdp, gamma=gamma, residual=1e-12).V
    best = runner(dp.policy_improvement(mdp, V_star, gamma=gamma))
    steps = np.zeros(episodes, dtype=np.int64)
    reward = np.zeros(episodes)
    reached = np.zeros(episodes, dtype=bool)
    attempted = np.arange(episodes) >= skip
    run_steps = np.zeros(episodes, dtype=np.int64)
    run_reward = np.zeros(episodes)
    cpu = np.zeros(episodes)
    upd = np.zeros(episodes, dtype=np.int64)
    for e in range(episodes):
        policy = policies[min(e, n_iter - 1)]
        t0 = time.thread_time()
        run_steps[e], run_reward[e], reached[e] = runner(policy)
        if attempted[e]:
            cpu[e] = time.thread_time() - t0
            steps[e], reward[e] = run_steps[e], run_reward[e]
        if e < n_iter:  # the DP iteration of this episode (none once it stopped)
            cpu[e] += it["cpu_time"][e]
            upd[e] = it["updates"][e]
    final = policies[-1]
    optimal = check_optimal and bool(np.max(np.abs(exact_values(mdp, final, gamma) - V_star)) < 1e-8)
    return DPRun(
        label=label,
        method=method,
        residual=residual,
        order=order,
        converged=bool(it["converged"]),
        sweeps=np.asarray(it["sweeps"]),
        updates=np.asarray(it["updates"]),
        value_changes=np.asarray(it["value_changes"]),
        policy_changes=np.asarray(it["policy_changes"]),
        policies=np.asarray(policies),
        steps=steps,
        reward=reward,
        reached=reached,
        updates_per_episode=upd,
        cpu_time=cpu,
        optimal=optimal,
        start=start,
        skip=int(skip),
        attempted=attempted,
        run_steps=run_steps,
        run_reward=run_reward,
        best_reward=float(best[1]),
        V=np.asarray(it["V"]),
    )


def _prepare(world, order):
    mdp = world.to_mdp()
    if order == "goal-first":
        mdp = reorder_states(world, goal_first_order(world))
    elif order != "state":
        raise ValueError(f"order must be 'state' (the library's numbering) or 'goal-first', got {order!r}")
    return mdp


def run_policy_iteration(
    world,
    *,
    residual,
    gamma=0.99,
    episodes=100,
    max_steps=None,
    order="state",
    change_threshold=0.1,
    start=START,
    skip=SKIP,
    label=None,
    check_optimal=True,
) -> DPRun:
    """Policy iteration episode by episode (figs 2.5-2.6): iteration e evaluates to ``residual``
    (``math.inf``: one sweep), improves, and the maze is solved with the new policy
    (``thesis_policy_iteration``). ``episodes=None``: one episode per iteration.
    ``check_optimal=False`` skips the linear solve behind ``DPRun.optimal`` (then False)."""
    mdp = _prepare(world, order)
    _warm_up()
    runner = PolicyRunner(mdp, max_steps=max_steps)
    it = thesis_policy_iteration(mdp, residual=residual, gamma=gamma, start=start, change_threshold=change_threshold)
    return _episodes(
        mdp,
        runner,
        it,
        label=label or residual_label(residual),
        method="policy",
        residual=residual,
        order=order,
        start=start,
        episodes=episodes,
        skip=skip,
        gamma=gamma,
        check_optimal=check_optimal,
    )


def run_value_iteration(
    world,
    *,
    residual=1e-6,
    gamma=0.99,
    episodes=100,
    max_steps=None,
    order="state",
    change_threshold=0.1,
    skip=SKIP,
    label=None,
) -> DPRun:
    """Value iteration episode by episode (fig 2.7): one sweep from V = 0 (greedy actions found in
    place), then the maze is solved with the greedy policy of the sweep."""
    mdp = _prepare(world, order)
    _warm_up()
    runner = PolicyRunner(mdp, max_steps=max_steps)
    it = _value_iteration_log(mdp, residual=residual, gamma=gamma, change_threshold=change_threshold)
    return _episodes(
        mdp,
        runner,
        it,
        label=label or "value iteration",
        method="value",
        residual=residual,
        order=order,
        start="zero values",
        episodes=episodes,
        skip=skip,
        gamma=gamma,
    )


RESIDUALS = (math.inf, 1.0, 0.1, 0.01, 0.001, 1e-6)


def residual_experiment(
    world=None,
    *,
    residuals=RESIDUALS,
    gamma=0.99,
    episodes=100,
    max_steps=None,
    order="state",
    change_threshold=0.1,
    start=START,
    skip=SKIP,
) -> dict:
    """Figs 2.5-2.6: one policy-iteration agent per Bellman residual on the 20x20 obstacle maze.

    Returns ``{label: DPRun}``. ``world`` defaults to ``residual_world()`` (the goal pays 100);
    ``max_steps`` bounds each maze run (default: the world's bound, 10,000 steps).
    """
    world = residual_world() if world is None else world
    return {
        residual_label(r): run_policy_iteration(
            world,
            residual=r,
            gamma=gamma,
            episodes=episodes,
            max_steps=max_steps,
            order=order,
            change_threshold=change_threshold,
            start=start,
            skip=skip,
        )
        for r in residuals
    }


def residual_readings(
    *, goals=GOALS, starts=STARTS, residuals=(0.1, math.inf), gamma=0.99, seed=None, world=None
) -> list:
    """The sensitivity run behind the chapter's readings of figs 2.5-2.6: the residual experiment
    for each goal reward and each initial policy, on the chapter's maze (or ``seed``'s).

    Returns one dict per (goal, start): ``goal``, ``start`` and, per residual label, the DPRun's
    ``iterations``, ``first_success``, ``first_optimal`` and ``optimal`` under keys such as
    ``"res=0.1 iterations"``; plus ``matches``, the thesis findings it reproduces
    (``reading_matches``). Maze runs are bounded by the number of states (a deterministic
    policy that reaches the goal at all does so in fewer steps).
    """
    rows = []
    for goal in goals:
        if world is None:
            maze = residual_world(goal=goal, seed=seed)
        else:
            maze = world.replace(rewards={"goal": float(goal)})
        for start in starts:
            row = {"goal": float(goal), "start": start}
            for r in residuals:
                run = run_policy_iteration(
                    maze, residual=r, gamma=gamma, episodes=None, max_steps=maze.n_states, start=start
                )
                label = residual_label(r)
                row[f"{label} iterations"] = run.iterations
                row[f"{label} first_success"] = run.first_success
                row[f"{label} first_optimal"] = run.first_optimal
                row[f"{label} optimal"] = run.optimal
            row["matches"] = reading_matches(row)
            rows.append(row)
    return rows


def reading_matches(row) -> dict:
    """Which of the thesis's findings for figs 2.5-2.6 a row of ``residual_readings`` reproduces:

    * ``"res 0.1 stops near 7"``: the residual 0.1 stops within 2 iterations of episode 7;
    * ``"runs reach the goal from episode 3"``: with the residual 0.1 the first policy that
      reaches the goal comes by episode 3 (the thesis skipped only two maze runs);
    * ``"one sweep optimal near 32"``: one sweep first earns the optimal reward within 5 episodes
      of episode 32;
    * ``"one sweep stops near 42"``: one sweep stops within 3 iterations of episode 42.
    """
    t = THESIS_RESIDUAL
    near = lambda value, target, tol: value is not None and abs(value - target) <= tol  # noqa: E731
    first = row.get("res=0.1 first_success")
    return {
        "res 0.1 stops near 7": near(row.get("res=0.1 iterations"), t["res 0.1: last iteration"], 2),
        "runs reach the goal from episode 3": first is not None and first <= t["maze runs skipped"] + 1,
        "one sweep optimal near 32": near(
            row.get("one sweep (res=inf) first_optimal"), t["largest residual: optimal from"], 5
        ),
        "one sweep stops near 42": near(
            row.get("one sweep (res=inf) iterations"), t["largest residual: last iteration"], 3
        ),
    }


def dp_comparison(
    world=None,
    *,
    residual=1e-6,
    gamma=0.99,
    episodes=100,
    max_steps=None,
    orders=("state", "goal-first"),
    start=START,
    skip=SKIP,
) -> dict:
    """Fig 2.7: value iteration against policy iteration, both stopped by the same residual, for each
    sweep order (``"state"``: the library's row-major numbering, from the start corner to the goal;
    ``"goal-first"``: states sorted by distance to the goal). Returns ``{label: DPRun}``."""
    world = residual_world() if world is None else world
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
            skip=skip,
            label=f"value iteration{suffix}",
        )
        out[f"policy iteration{suffix}"] = run_policy_iteration(
            world,
            residual=residual,
            gamma=gamma,
            episodes=episodes,
            max_steps=max_steps,
            order=order,
            start=start,
            skip=skip,
            label=f"policy iteration{suffix}",
        )
    return out


def residual_robustness(seeds=range(1, 13), *, residuals=RESIDUALS, gamma=0.99, goal=GOAL_REWARD, start=START) -> dict:
    """The residual experiment on other random 20x20 obstacle mazes (``seed=`` of the problem).

    Returns ``{seed: {label: (iterations, first_success, optimal)}}``, or ``{seed: None}`` for a
    maze where the optimal policy does not go to the goal at all (from the start every route
    crosses obstacles whose cost outweighs the discounted goal reward).
    """
    out = {}
    for seed in seeds:
        world = residual_world(goal=goal, seed=seed)
        mdp = world.to_mdp()
        runner = PolicyRunner(mdp, max_steps=mdp.n_states)
        if not runner(dp.value_iteration(mdp, gamma=gamma, residual=1e-10).policy)[2]:
            out[seed] = None
            continue
        row = {}
        for r in residuals:
            run = run_policy_iteration(
                world, residual=r, gamma=gamma, episodes=None, max_steps=mdp.n_states, start=start
            )
            row[residual_label(r)] = (run.iterations, run.first_success, run.optimal)
        out[seed] = row
    return out


def describe_steps(run: DPRun) -> str:
    """The length of each iteration's maze run, run-length encoded: '1-22: truncated, 23-25: 38'.
    Episodes whose run was skipped are described by what their policy would do."""
    steps = run.steps if run.run_steps is None else run.run_steps
    values = [
        "truncated" if not ok else str(int(s)) for s, ok in zip(steps[: run.iterations], run.reached[: run.iterations])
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
def fig_2_5(experiment=None, *, thesis=True, **kwargs):
    """Fig 2.5: per policy-iteration iteration, the value updates, the updates that moved a value by
    more than 0.1, and the policy changes, one line per residual (a dot marks the last iteration)."""
    experiment = _agents(residual_experiment(**kwargs) if experiment is None else experiment)
    fig, axes = new_figure(1, 3, figsize=(13, 4.0))
    palette = colours(len(experiment))
    panels = (
        ("updates", "value updates per iteration", "state values written"),
        ("value_changes", "updates that moved a value by > 0.1", "updates moving a value > 0.1"),
        ("policy_changes", "policy changes per iteration", "actions changed"),
    )
    for ax, (key, title, ylabel) in zip(axes, panels):
        for colour, (label, run) in zip(palette, experiment.items()):
            y = getattr(run, key).astype(float)
            x = np.arange(1, len(y) + 1)
            ax.plot(x, y, "-", color=colour, lw=1.4, label=label)
            ax.plot(x[-1], max(y[-1], 0.5), "o", color=colour, ms=5)
        ax.set_yscale("symlog", linthresh=1)
        ax.set_xlabel("policy-iteration iteration (= episode)")
        ax.set_ylabel(f"{ylabel} (symlog scale)")
        ax.set_title(title, fontsize="medium")
        ax.grid(True, alpha=0.3)
        if thesis:
            for x, text in (
                (THESIS_RESIDUAL["res 0.1: last iteration"], "thesis: res .1 stops"),
                (THESIS_RESIDUAL["largest residual: last iteration"], "thesis: largest res. stops"),
            ):
                ax.axvline(x, color="gray", ls=":", lw=1)
                ax.text(
                    x,
                    0.98,
                    f" {text} ({x})",
                    transform=ax.get_xaxis_transform(),
                    fontsize=7,
                    color="gray",
                    va="top",
                    rotation=90,
                    ha="right",
                )
    axes[0].legend(fontsize="small", title="Bellman residual", title_fontsize="small")
    run = next(iter(experiment.values()))
    fig.suptitle(
        f"Fig 2.5: policy iteration on the 20x20 obstacle maze, gamma=0.99, start: the {run.start} policy "
        "(dot: last iteration)"
    )
    return fig


# The panels of figs 2.6 and 2.7. The thesis plots CPU time; here a compiled sweep over 400
# states takes microseconds, so CPU time per episode is mostly timer noise, and the value-update
# count (deterministic) shows the cost instead. ``cpu=True`` draws the thesis's CPU panels.
EPISODE_PANELS = ("reward", "cum_reward", "steps", "updates", "cum_updates", "cum_steps")
LOG_PANELS = ("steps", "updates", "cum_updates", "cum_steps")
CPU_PANELS = ("reward", "cum_reward", "cpu_time", "cum_cpu_time")


def _episode_panels(runs, title, colors, styles=None, cpu=False):
    panels, log = (CPU_PANELS, ("cpu_time", "cum_cpu_time")) if cpu else (EPISODE_PANELS, LOG_PANELS)
    fig = plot.learning_curves(
        {label: run.curves() for label, run in runs.items()},
        panels=panels,
        spread=None,
        title=title,
        colors=colors,
        styles=styles,
        log=log,
        ncols=len(panels) // 2 if cpu else 3,
        figsize=(11, 6.0) if cpu else (13, 6.6),
        cpu_noise=None,
    )
    if not cpu:
        # Mark the last DP iteration on the accumulated updates: after it the policy is only run.
        ax = fig.axes[panels.index("cum_updates")]
        for colour, run in zip(colors, runs.values()):
            ax.scatter([run.iterations], [run.updates.sum()], s=22, color=colour, edgecolor="black", zorder=4)
    return fig


@recipe("2.6")
def fig_2_6(experiment=None, *, cpu=False, **kwargs):
    """Fig 2.6: reward and cost per episode and accumulated, for each Bellman residual (the cost as
    value updates and maze steps; ``cpu=True``: as measured CPU time, like the thesis)."""
    experiment = _agents(residual_experiment(**kwargs) if experiment is None else experiment)
    run = next(iter(experiment.values()))
    what = "measured CPU time (varies from run to run)" if cpu else "dot: the last policy-iteration iteration"
    return _episode_panels(
        experiment,
        f"Fig 2.6: what the residual costs and earns, episode by episode (goal pays {run.best_reward:g}; "
        f"maze not run in the first {run.skip} episodes; {what})",
        colours(len(experiment)),
        cpu=cpu,
    )


def fig_2_5_2_6(experiment=None, **kwargs):
    """Both figures of the residual experiment from one computation: (fig 2.5, fig 2.6)."""
    experiment = _agents(residual_experiment(**kwargs) if experiment is None else experiment)
    return fig_2_5(experiment), fig_2_6(experiment)


@recipe("2.7")
def fig_2_7(comparison=None, *, cpu=False, **kwargs):
    """Fig 2.7: value iteration against policy iteration (same residual), in both sweep orders."""
    comparison = dp_comparison(**kwargs) if comparison is None else comparison
    colors = ["tab:red" if label.startswith("value") else "tab:blue" for label in comparison]
    styles = {label: {"linestyle": "--"} for label in comparison if "goal-first" in label}
    residual = next(iter(comparison.values())).residual
    return _episode_panels(
        comparison,
        f"Fig 2.7: value iteration against policy iteration (both stopped at residual {residual:g}); "
        "dashed: sweeps that start at the goal; dot: the last DP iteration",
        colors,
        styles,
        cpu=cpu,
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


# =============================================================================================
# Findings and verdicts (replication.py): what the chapter's verdict tables and REPORT.md say
# =============================================================================================
@dataclass
class ResidualStudy:
    """The data behind the findings of figs 2.5-2.6: the residual experiment (``agents``,
    ``{label: DPRun}``, what the recipes draw), the sensitivity run of the readings (``readings``,
    ``residual_readings``'s rows) and the same experiment on other mazes (``robustness``,
    ``residual_robustness``'s result); either of the last two may be None."""

    agents: dict
    readings: list | None = None
    robustness: dict | None = None

    @property
    def episodes(self) -> int:
        return next(iter(self.agents.values())).episodes


def residual_study(*, episodes=100, mazes=12) -> ResidualStudy:
    """Figs 2.5-2.6 with everything their findings use: the residual experiment on the chapter's
    maze (``episodes`` episodes), the readings' sensitivity run and ``mazes`` other mazes."""
    return ResidualStudy(
        agents=residual_experiment(episodes=episodes),
        readings=residual_readings(),
        robustness=residual_robustness(seeds=range(1, int(mazes) + 1), residuals=(math.inf, 1.0, 0.1, 1e-3)),
    )


def _agents(experiment):
    """The ``{label: DPRun}`` of a residual experiment or of a :class:`ResidualStudy`."""
    return experiment.agents if isinstance(experiment, ResidualStudy) else experiment


def _describe_dp(data) -> str:
    """ "E episodes": each DP agent makes one deterministic run (other mazes, if any, are named in the rows)."""
    return f"{next(iter(_agents(data).values())).episodes:,} episodes"


def _range(values) -> str:
    lo, hi = min(values), max(values)
    return f"{lo}" if lo == hi else f"{lo}-{hi}"


def _discount_switches(mdp, lo=0.5, hi=0.99, step=0.01) -> list:
    """The discounts in [lo, hi] where the discounted model's first action changes (bisected to 1e-6)."""

    def pick(g):
        return optimality_choices(gamma=float(g), mdp=mdp)["discounted"][0]

    grid = np.arange(lo, hi + step / 2, step)
    out = []
    for a, b in zip(grid[:-1], grid[1:]):
        if pick(a) != pick(b):
            left = pick(a)
            while b - a > 1e-6:
                mid = (a + b) / 2
                a, b = (mid, b) if pick(mid) == left else (a, mid)
            out.append((a + b) / 2)
    return out


@findings(
    "2.3",
    experiment=None,
    reading="the MDP as drawn in Kaelbling, Littman & Moore's fig 2 (the thesis's copy lost its labels)",
)
def optimality_findings(data=None) -> list:
    """Fig 2.3: which loop each optimality model picks, and where the discounted choice switches."""
    mdp = optimality_example()
    choices = optimality_choices(horizon=4, gamma=0.9, mdp=mdp)
    picked = {model: BRANCH_LABELS[a].split()[0] for model, (a, _) in choices.items()}
    expected = {"finite horizon": "+2", "discounted": "+10", "average reward": "+11"}
    switches = _discount_switches(mdp)
    return [
        Finding(
            "the three models pick three different loops",
            thesis="h = 4: +2, gamma = 0.9: +10, average reward: +11 (p. 10)",
            measured=", ".join(f"{model}: {picked[model]}" for model in expected),
            verdict=judge(picked == expected, otherwise=no("another choice"), why="exactly"),
            evidence=Exact(
                values={f"{model}: picks": picked[model] for model in expected},
                against="the thesis's +2, +10, +11 (backward induction, value iteration, relative value iteration)",
            ),
        ),
        Finding(
            'where the discounted choice switches (the course\'s addition to "the discount factor must suit the task")',
            thesis="stated in words (p. 10); the switch points are ours",
            measured="the discounted choice switches at gamma = "
            + ", ".join(f"{g:.3f}" for g in switches)
            + "; gamma = 0.9 sits just below the second",
            verdict=judge(len(switches) >= 2, otherwise=partly("the choice hardly moves"), why="two switches"),
            kind="course",
            evidence=Exact(
                values={f"switch {i + 1}": round(g, 6) for i, g in enumerate(switches)},
                against="the algebra: 0.2^(1/3) = 0.5848 and 10/11 = 0.9091",
            ),
        ),
    ]


@findings(
    "2.5",
    "2.6",
    experiment=residual_study,
    thesis_scale=dict(episodes=100, mazes=12),
    scale=_describe_dp,
    reading="the 20x20 maze with 20 % obstacles, goal 100 (the text lost its zeros), start from the random "
    "policy, 100 episodes; the 12 other mazes are our robustness check",
)
def residual_findings(data) -> list:
    """Figs 2.5-2.6: what the Bellman residual does to policy iteration, against the thesis's numbers.
    Dynamic programming is deterministic (one run per agent, no seeds), so every row is an exact
    check with the numbers it compares (``Exact``)."""
    agents = _agents(data)
    t = THESIS_RESIDUAL
    one, small = agents.get("one sweep (res=inf)"), agents.get("res=0.1")
    big = agents.get("res=1")
    rows = []
    every_optimal = all(run.optimal and run.converged for run in agents.values())
    rows.append(
        Finding(
            "even one sweep per evaluation converges to an optimal policy",
            thesis="yes (p. 15)",
            measured=f"one sweep stops after {one.iterations} iterations; every residual ends optimal: "
            f"{all(run.optimal for run in agents.values())}",
            verdict=judge(
                one.converged and every_optimal,
                otherwise=no("not every residual converged to an optimal policy within the episodes"),
            ),
            evidence=Exact(
                values={
                    **{f"{label}: iterations": run.iterations for label, run in agents.items()},
                    "every final policy optimal": all(run.optimal for run in agents.values()),
                },
                against="V* by value iteration to 1e-12, every state",
            ),
        )
    )
    rows.append(
        Finding(
            "a fairly small residual converges in few episodes",
            thesis=f"res .1 stops at episode {t['res 0.1: last iteration']} (fig 2.5)",
            measured=f"res 0.1 stops at {small.iterations}",
            verdict=judge(
                small.converged and abs(small.iterations - t["res 0.1: last iteration"]) <= 2,
                otherwise=partly("more than 2 iterations off"),
                why="within 2 iterations",
            ),
            evidence=Exact(
                values={"res 0.1: last iteration": small.iterations},
                against=f"the thesis's {t['res 0.1: last iteration']}, within 2",
            ),
        )
    )
    near_optimal = one.first_optimal is not None and abs(one.first_optimal - t["largest residual: optimal from"]) <= 5
    near_stop = one.converged and abs(one.iterations - t["largest residual: last iteration"]) <= 3
    others = ""
    robust = [row for row in (getattr(data, "robustness", None) or {}).values() if row is not None]
    late = 0
    if robust:
        late = sum(row["one sweep (res=inf)"][1] >= t["largest residual: optimal from"] for row in robust)
        others = f"; on {late} of {len(robust)} other mazes one sweep first reaches the goal at episode 32 or later"
    rows.append(
        Finding(
            "the largest residual: near-optimal around 23, optimal from 32, stops around 42",
            thesis="23 / 32 / 42 (p. 15, fig 2.5)",
            measured=f"one sweep: first success {one.first_success}, optimal from {one.first_optimal}, "
            f"stops at {one.iterations}{others}",
            verdict=judge(
                near_optimal and near_stop,
                otherwise=partly(
                    "within 5 of 32 and 3 of 42: " + ("only one of the two" if near_optimal or near_stop else "neither")
                ),
                why="within 5 episodes of 32 and 3 of 42"
                + ("; on this maze, not on most others" if robust and late > len(robust) // 2 else ""),
            ),
            evidence=Exact(
                values={
                    "one sweep: first success": one.first_success,
                    "one sweep: optimal from": one.first_optimal,
                    "one sweep: last iteration": one.iterations,
                },
                against="the thesis's 23 / 32 / 42, within 5 of 32 and 3 of 42",
            ),
        )
    )
    skip = t["maze runs skipped"]
    early = {label: run.first_success for label, run in agents.items()}
    fine = [label for label, run in agents.items() if run.residual <= 0.1]
    all_early = all(s is not None and s <= skip + 1 for s in early.values())
    fine_early = all(early[label] is not None and early[label] <= skip + 1 for label in fine)
    rows.append(
        Finding(
            "the policies reach the goal after the two skipped episodes",
            thesis="implied (p. 15)",
            measured=", ".join(f"{label}: from {s}" for label, s in early.items()),
            verdict=judge(
                all_early,
                otherwise=partly("for the residuals of 0.1 and below, not the larger ones")
                if fine_early
                else no("even the small residuals reach it later"),
                why="every residual",
            ),
            evidence=Exact(
                values={f"{label}: first success": s for label, s in early.items()},
                against=f"episode {skip + 1}, the first after the {skip} skipped",
            ),
        )
    )
    reward = {label: float(run.reward.sum()) for label, run in agents.items()}
    ranked = small is not None and big is not None and reward["res=0.1"] > reward["res=1"] > reward[one.label]
    rows.append(
        Finding(
            "a small residual earns more reward",
            thesis="yes (fig 2.6)",
            measured=f"{reward['res=0.1']:,.0f} (res 0.1) against {reward['res=1']:,.0f} (res 1) and "
            f"{reward[one.label]:,.0f} (one sweep)",
            verdict=judge(ranked, otherwise=no("not in that order"), why="res 0.1 > res 1 > one sweep"),
            evidence=Exact(
                values={f"{label}: total reward": reward[label] for label in ("res=0.1", "res=1", one.label)},
                against="the order res 0.1 > res 1 > one sweep (deterministic: one run each)",
            ),
        )
    )
    fewer_updates = int(small.updates.sum()) < int(one.updates.sum())
    fewer_steps = int(small.steps.sum()) < int(one.steps.sum())
    rows.append(
        Finding(
            "a small residual costs less CPU time overall",
            thesis="yes (fig 2.6)",
            measured=f"value updates {int(small.updates.sum()):,} (res 0.1) against {int(one.updates.sum()):,} "
            f"(one sweep); maze steps {int(small.steps.sum()):,} against {int(one.steps.sum()):,}",
            verdict=yes("in both costs")
            if fewer_updates and fewer_steps
            else partly(
                "in " + ("updates" if fewer_updates else "maze steps") + " only: which wins depends on their prices"
            )
            if fewer_updates or fewer_steps
            else no("in neither cost"),
            evidence=Exact(
                values={
                    "res 0.1: value updates": int(small.updates.sum()),
                    "one sweep: value updates": int(one.updates.sum()),
                    "res 0.1: maze steps": int(small.steps.sum()),
                    "one sweep: maze steps": int(one.steps.sum()),
                },
                against="the two deterministic costs (CPU time itself is timer noise here)",
            ),
        )
    )
    stopped = [run for run in agents.values() if run.iterations < run.episodes]
    drops = bool(stopped) and all(not run.updates_per_episode[run.iterations :].any() for run in stopped)
    rows.append(
        Finding(
            "the cost per episode drops where policy iteration stops",
            thesis="yes, CPU time marked with an arrow (fig 2.6)",
            measured=f"{len(stopped)} of {len(agents)} agents stop within the episodes; after the last iteration "
            "they make no value updates (fig 2.6: dots)",
            verdict=judge(drops, otherwise=partly("not every agent stops within the episodes"), why="in updates"),
            evidence=Exact(
                values={
                    "agents that stop": len(stopped),
                    "agents": len(agents),
                    "value updates after the last iteration": int(
                        sum(run.updates_per_episode[run.iterations :].sum() for run in stopped)
                    ),
                },
                against="no updates once an agent has stopped",
            ),
        )
    )
    tiny = [run for run in agents.values() if run.residual < 0.1]
    extra = [run.updates.sum() / small.updates.sum() for run in tiny]
    no_gain = all(run.reward.sum() <= reward["res=0.1"] for run in tiny)
    rows.append(
        Finding(
            "very small residuals only add work",
            thesis='"fairly small" is best (p. 16)',
            measured=f"residuals below 0.1 make {min(extra):.1f}-{max(extra):.1f} times the updates of 0.1 "
            f"and earn up to {reward['res=0.1'] - min(run.reward.sum() for run in tiny):,.0f} less"
            if tiny and no_gain
            else f"residuals below 0.1 make {min(extra):.1f}-{max(extra):.1f} times the updates of 0.1, "
            f"and one earns more: {max(run.reward.sum() for run in tiny):,.0f} against {reward['res=0.1']:,.0f}"
            if tiny
            else "no residual below 0.1 was run",
            verdict=judge(
                bool(tiny) and min(extra) > 1 and no_gain,
                otherwise=partly("not on every count"),
                why="more updates, no more reward",
            ),
            evidence=Exact(
                values={
                    **{f"{run.label}: updates / res 0.1's": round(float(e), 6) for run, e in zip(tiny, extra)},
                    **{f"{run.label}: total reward": float(run.reward.sum()) for run in tiny},
                    "res=0.1: total reward": reward["res=0.1"],
                },
                against="res 0.1's updates and reward",
            ),
        )
    )
    readings = getattr(data, "readings", None)
    if readings:
        chosen = next((r for r in readings if r["goal"] == GOAL_REWARD and r["start"] == START), None)
        literal = [r for r in readings if r["goal"] == 1.0]
        if chosen is not None:
            hits = sum(chosen["matches"].values())
            rows.append(
                Finding(
                    "the course's reading reproduces the thesis's four numbers",
                    thesis="res .1 stops at 7; one sweep optimal from 32, stops at 42; runs from episode 3",
                    measured=f"goal {GOAL_REWARD:g}, {START} start: {hits} of 4; goal 1 as printed: "
                    + ", ".join(f"{r['start']} start {sum(r['matches'].values())} of 4" for r in literal),
                    verdict=judge(hits == 4, otherwise=partly(f"{hits} of 4"), why="all four"),
                    reading="goal 100, random start",
                    kind="course",
                    evidence=Exact(
                        values={
                            f"goal {r['goal']:g}, {r['start']} start: numbers matched": sum(r["matches"].values())
                            for r in readings
                        },
                        against="the thesis's four numbers",
                    ),
                )
            )
    if robust:
        ok = sum(row["res=0.1"][1] is not None and row["res=0.1"][1] <= skip + 1 for row in robust)
        later = sum(
            row["res=1"][1] is not None and row["res=0.1"][1] is not None and row["res=1"][1] > row["res=0.1"][1]
            for row in robust
        )
        rows.append(
            Finding(
                "the residual ranking holds on other mazes (the course's addition)",
                thesis="one maze",
                measured=f"res 0.1 reaches the goal by episode {skip + 1} on {ok} of {len(robust)} mazes, stopping "
                f"after {_range([row['res=0.1'][0] for row in robust])} iterations; res 1 finds it later on "
                f"{later} of {len(robust)}",
                verdict=judge(ok == later == len(robust), otherwise=partly("not on every maze"), why="on every maze"),
                kind="course",
                evidence=Exact(
                    values={
                        "mazes": len(robust),
                        f"res 0.1 reaches the goal by episode {skip + 1}": ok,
                        "res 1 reaches it later than res 0.1": later,
                    },
                    against="every maze",
                ),
            )
        )
    return rows


@findings(
    "2.7",
    experiment=dp_comparison,
    thesis_scale=dict(episodes=100),
    scale=_describe_dp,
    reading="the maze and protocol of figs 2.5-2.6; both stop at the residual 1e-6; the goal-first sweep "
    "order is our addition",
)
def dp_comparison_findings(data) -> list:
    """Fig 2.7: value iteration against policy iteration, in the library's sweep order and goal-first."""
    pairs = []
    for suffix in ("", ", goal-first sweep"):
        vi, pi = data.get(f"value iteration{suffix}"), data.get(f"policy iteration{suffix}")
        if vi is not None and pi is not None:
            pairs.append(("goal-first" if suffix else "library order", vi, pi))
    less_work = [name for name, vi, pi in pairs if vi.updates.sum() < pi.updates.sum()]
    more_reward = [name for name, vi, pi in pairs if vi.reward.sum() > pi.reward.sum()]

    def level(names, what):
        if len(names) == len(pairs):
            return yes(f"in {'both orders' if len(pairs) > 1 else 'its order'}")
        if names:
            return partly(f"only in {' and '.join(names)} order".replace("order order", "order"))
        return no(f"in no order {what}")

    return [
        Finding(
            "value iteration needs less work",
            thesis="faster, in CPU time (pp. 16-17)",
            measured="; ".join(
                f"{name}: {int(vi.updates.sum()):,} value updates against {int(pi.updates.sum()):,}"
                for name, vi, pi in pairs
            ),
            verdict=level(less_work, "is it cheaper"),
            evidence=Exact(
                values={
                    f"{name}: {who} value updates": int(run.updates.sum())
                    for name, vi, pi in pairs
                    for who, run in (("value iteration", vi), ("policy iteration", pi))
                },
                against="policy iteration's updates, in each sweep order (deterministic: one run each)",
            ),
        ),
        Finding(
            "value iteration also earns more reward",
            thesis="yes, in its one run (p. 17)",
            measured="; ".join(
                f"{name}: {vi.reward.sum():,.0f} against {pi.reward.sum():,.0f}" for name, vi, pi in pairs
            ),
            verdict=level(more_reward, "does it earn more"),
            evidence=Exact(
                values={
                    f"{name}: {who} total reward": float(run.reward.sum())
                    for name, vi, pi in pairs
                    for who, run in (("value iteration", vi), ("policy iteration", pi))
                },
                against="policy iteration's reward, in each sweep order (deterministic: one run each)",
            ),
        ),
    ]


@findings(
    "2.8",
    experiment=None,
    reading='the three episodes end "with" a total reward of 2 (the text says "without"); s1 -> s2 has '
    "probability 100 %; gamma 1, 0.9 and 0.5 (none is given)",
)
def batch_findings(data=None, *, gammas=(1.0, 0.9, 0.5)) -> list:
    """Fig 2.8: batch Monte Carlo and batch TD(0) on the four episodes, against the thesis's answers."""
    runs = {g: batch_td_mc(gamma=g) for g in gammas}
    mc = {g: float(d["Monte Carlo"].V[0]) for g, d in runs.items()}
    td = {g: float(d["TD(0)"].V[0]) for g, d in runs.items()}
    want = {g: 0.75 * (g + g * g) for g in gammas}
    td_error = max(abs(td[g] - want[g]) for g in gammas)
    model_error = max(float(np.max(np.abs(d["TD(0)"].V - d["model"]))) for d in runs.values())
    return [
        Finding(
            "Monte Carlo gives V(s1) = 0",
            thesis="yes (p. 19)",
            measured=", ".join(f"{mc[g]:.6f} (gamma {g:g})" for g in gammas),
            verdict=judge(max(abs(v) for v in mc.values()) < 1e-9, otherwise=no("not 0"), why="exactly"),
            evidence=Exact(values={f"V(s1), gamma {g:g}": mc[g] for g in gammas}, against="0, to 1e-9"),
        ),
        Finding(
            "TD(0) gives V(s1) = 0.75 (gamma + gamma^2)",
            thesis="yes (p. 19)",
            measured=", ".join(f"{td[g]:.6f} (gamma {g:g})" for g in gammas) + f"; largest error {td_error:.1e}",
            verdict=judge(td_error < 1e-6, otherwise=no("another value"), why="to six decimals"),
            evidence=Exact(
                values={f"V(s1), gamma {g:g}": round(td[g], 9) for g in gammas},
                against="0.75 (gamma + gamma^2): " + ", ".join(f"{want[g]:g}" for g in gammas) + ", to 1e-6",
            ),
        ),
        Finding(
            "batch TD(0) finds the values of the data's maximum-likelihood Markov model",
            thesis="Sutton & Barto's explanation, quoted (p. 19)",
            measured=f"largest difference from the model's exact values {model_error:.1e}",
            verdict=judge(model_error < 1e-6, otherwise=no("it does not"), why="to 1e-6"),
            kind="book",
            evidence=Exact(
                values={"largest difference": float(f"{model_error:.3e}")},
                against="the exact values of the maximum-likelihood model, to 1e-6",
            ),
        ),
    ]
