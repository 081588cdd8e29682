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

The findings and verdicts (``replication.py``; the chapter's tables, the replication report and
the verdict store). A comparison is judged by the rule (``by_rule``) on one value per run (total
real steps, the share of real steps ending with an empty queue, value updates per real step;
``run_totals``, ``run_empty_share``, ``run_updates_per_step``); an exact claim carries its numbers
(``Exact``). ``planning_findings`` (fig 7.1, exact, on the chain: a course check), ``eta_findings`` (figs 7.2-7.3, from
``eta_study``: the main runs plus the sensitivity runs N = 50, capacity 500 and alpha = 0.5),
``model_findings`` (figs 7.4-7.5, from ``model_study``: the main runs plus PS(10) against
Dyna-Q(10) for each eta of ``SWEEP_ETAS``, with and without slip) and ``dyna_maze_findings``
(Sutton & Barto's figs 8.2-8.3, kind "book", registered as "S&B 8.2" and "S&B 8.3": not thesis
figures). The recipes of figs 7.2-7.5 draw a study's main runs.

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
from ..scale import sized
from ..worlds import problems
from . import colours, new_figure, recipe
from .replication import Exact, Finding, Verdict, _num, by_rule, compared, findings, no, not_shown, partly, yes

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
    "EtaStudy",
    "eta_study",
    "eta_findings",
    "run_totals",
    "run_empty_share",
    "run_updates_per_step",
    "fig_7_2",
    "fig_7_3",
    "ModelExperiment",
    "model_world",
    "model_agents",
    "model_experiment",
    "SWEEP_ETAS",
    "ModelStudy",
    "model_study",
    "model_findings",
    "fig_7_4",
    "fig_7_5",
    "DynaMazeExperiment",
    "dyna_maze_experiment",
    "dyna_maze_findings",
    "planning_findings",
    "fig_dyna_maze",
    "fig_dyna_values",
]

#: Figs 7.2-7.3, the thesis's order ("from the top").
ETA_VALUES = (0.3, 0.2, 0.1, 0.05, 0.0)
#: Figs 7.2-7.3: the readings (module docstring).
ETA_SETTINGS = dict(
    problem="random-10x10", alpha=0.2, gamma=0.99, epsilon=0.1, n_planning=5, capacity=50, episodes=30, runs=30
)
#: Figs 7.4-7.5: the readings (module docstring). ``runs``: the figures' and the chapter's default.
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


def _runs(runs, full, *, light):
    """``runs`` as given, or (None) ``full``, ``light`` where only the reference backend runs."""
    return sized(full, light=light) if runs is None else runs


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


def _chain():
    """The chapter's chain s3 -> s2 -> s1 -> goal: one action, reward 1 for entering the goal."""
    from ..worlds.mdp import MDP

    P = np.zeros((4, 1, 4))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 3] = P[3, 0, 3] = 1.0
    R = np.zeros((4, 1, 4))
    R[2, 0, 3] = 1.0
    return MDP(P, R, terminal=np.array([False, False, False, True]), name="chain")


@findings("7.1", reading="a chain of three states and a goal (the chapter's section 3), one episode; exact")
def planning_findings(_=None) -> list:
    """Fig 7.1 (a diagram, no experiment of the thesis's): the course's check of indirect
    learning, on a chain small enough to check by hand. Exact."""
    from ..agents.planning import DynaQ
    from ..explore import Greedy
    from ..run import run

    alpha, gamma = 0.5, 0.9
    values = {}
    for n in (0, 50):
        res = run(_chain(), DynaQ(alpha=alpha, gamma=gamma, explore=Greedy(), n_planning=n), episodes=1, seed=0)
        values[n] = res.Q[0, :3, 0]
    true = np.array([gamma**2, gamma, 1.0])
    error = float(np.max(np.abs(values[50] - true)))
    direct_only = values[0][2] > 0 and not np.any(values[0][:2])
    evidence = Exact(
        values={
            "N = 0: Q(s1)": float(values[0][2]),
            "N = 0: states valued": int(np.count_nonzero(values[0])),
            "N = 50: largest error": error,
        },
        against=f"the true values {', '.join(f'{v:g}' for v in true)}, to within 0.01",
    )
    return [
        Finding(
            "planning on the model spreads a reward back without new real steps",
            "p. 66 and fig. 7.1",
            f"after one episode (3 real steps, alpha = {alpha:g}, gamma = {gamma:g}): without planning only the state "
            f"next to the goal has a value ({values[0][2]:.2f}); Dyna-Q(50) is within {error:.4f} of the true values "
            f"{', '.join(f'{v:g}' for v in true)}",
            yes("the model's replays did the work of many episodes")
            if direct_only and error < 0.01
            else no("the replays did not reach the true values in one episode"),
            kind="course",
            evidence=evidence,
        )
    ]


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


def _band(ax, x, data, colour, label, smooth=1, **kw):
    """The mean over the runs and, from ``MIN_BAND_RUNS`` runs on, its 95 % interval as a band
    (``rl.stats.band``); fewer runs draw the mean alone (the titles say why, :func:`_band_text`)."""
    from ..stats import MIN_BAND_RUNS, band

    data = plot._moving_average(np.asarray(data, dtype=float), smooth)
    if data.shape[0] >= MIN_BAND_RUNS:
        mean, low, high = band(data)
        ax.fill_between(x, low, high, color=colour, alpha=0.2, lw=0)
    else:
        mean = data.mean(axis=0)
    (line,) = ax.plot(x, mean, color=colour, lw=1.5, label=label, **kw)
    return line


def _band_text(runs) -> str:
    """ "mean of 30 runs, band: 95 % interval of the mean over 30 runs", or why there is no band."""
    from ..stats import band_label

    return f"mean of {runs} run{'s' if runs != 1 else ''}; {band_label(runs)}"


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

    @property
    def runs(self) -> int:
        return self.comparison[self.names()[0]].runs

    @property
    def episodes(self) -> int:
        return self.comparison[self.names()[0]].episodes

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
    runs=None,
    seed=0,
    n_jobs=-1,
) -> EtaExperiment:
    """Figs 7.2-7.3: Prioritized Sweeping with each threshold eta (and Q-learning) on the same
    seeds, with the queue length recorded after every real step. ``runs=None``: the thesis's
    scale (30), fewer (4) where only the reference backend runs (``rlbook.scale.sized``)."""
    from ..run import compare

    runs = _runs(runs, ETA_SETTINGS["runs"], light=4)

    world = eta_world() if world is None else world
    agents = eta_agents(etas, n_planning=n_planning, capacity=capacity, alpha=alpha, gamma=gamma, epsilon=epsilon)
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, step_records=True)
    settings = dict(
        n_planning=n_planning, capacity=capacity, alpha=alpha, gamma=gamma, epsilon=epsilon, episodes=episodes
    )
    return EtaExperiment(world, tuple(etas), settings, cmp)


@dataclass
class EtaStudy:
    """Figs 7.2-7.3's runs (``main``) with the sensitivity runs their verdicts also rest on, all on
    the same seeds: N = 50 reflections and a queue of 500 pairs (the other readings of the two
    lost digits) and alpha = 0.5 (where the largest first error, gamma alpha, rises above 0.3)."""

    main: EtaExperiment
    reflections: EtaExperiment  # n_planning = 50
    capacity: EtaExperiment  # capacity = 500
    high_alpha: EtaExperiment  # alpha = 0.5

    @property
    def runs(self) -> int:
        return self.main.runs

    @property
    def episodes(self) -> int:
        return self.main.episodes


def eta_study(*, runs=None, episodes=ETA_SETTINGS["episodes"], seed=0, n_jobs=-1) -> EtaStudy:
    """Figs 7.2-7.3 and their sensitivity runs (:class:`EtaStudy`), ``runs`` x ``episodes`` each
    (``runs=None``: as :func:`eta_experiment`)."""
    runs = _runs(runs, ETA_SETTINGS["runs"], light=4)
    scale = dict(runs=runs, episodes=episodes, seed=seed, n_jobs=n_jobs)
    return EtaStudy(
        main=eta_experiment(**scale),
        reflections=eta_experiment(n_planning=50, **scale),
        capacity=eta_experiment(capacity=500, **scale),
        high_alpha=eta_experiment(alpha=0.5, **scale),
    )


def _main(experiment):
    """The main experiment of a study bundle (or the experiment itself)."""
    return getattr(experiment, "main", experiment)


def _and(items) -> str:
    """ "a", "a and b", "a, b and c"."""
    items = list(items)
    return ", ".join(items[:-1]) + " and " + items[-1] if len(items) > 1 else "".join(items)


def _steps_list(summary, etas) -> str:
    return ", ".join(f"{summary[eta]['total_steps']:,.0f}" for eta in etas)


def _falls(values) -> bool:
    """True when every value is below the one before it."""
    return all(b < a for a, b in zip(values, values[1:]))


def _q_total(exp) -> float:
    return float(exp.comparison["Q-learning"].steps.sum(axis=1).mean())


# -- per-run values: the evidence of the verdicts (one number per run, never pooled episodes) ---------
def run_totals(res) -> np.ndarray:
    """Per run: the total real steps over all its episodes."""
    return res.steps.sum(axis=1)


def run_empty_share(res) -> np.ndarray:
    """Per run: the share of its real steps (all episodes) after which the queue was empty."""
    return np.sum(empty_share(res) * res.steps, axis=1) / res.steps.sum(axis=1)


def run_updates_per_step(res) -> np.ndarray:
    """Per run: its value updates per real step, over all its episodes."""
    return res.updates.sum(axis=1) / res.steps.sum(axis=1)


def _span(exp) -> str:
    return f"episodes 1-{exp.episodes:,}"


def _ruled(evidence, **whys):
    """``by_rule(*evidence)`` with a written why for the level it gives (``yes=``, ``partly=``,
    ``no=``, ``not_shown=``); a level without one keeps the rule's own why."""
    verdict = by_rule(*evidence)
    why = whys.get(verdict.level.replace(" ", "_"))
    return verdict if why is None else Verdict(verdict.level, why)


def _undecided(evidence) -> list:
    """The names of the ``b`` sides whose comparison the interval does not decide."""
    return [e.b for e in evidence if e.level == "not shown"]


def _smallest_first(exp, etas, *, label=""):
    """The smallest threshold against each larger one, total real steps (the thesis: the smaller
    eta, the fewer real steps; best close to zero)."""
    low = etas[-1]
    a = f"eta = {low:g}" + (f" ({label})" if label else "")
    return [
        compared(
            a,
            run_totals(exp.comparison[f"eta = {low:g}"]),
            f"eta = {eta:g}",
            run_totals(exp.comparison[f"eta = {eta:g}"]),
            expect="lower",
            metric="total real steps",
            episodes=_span(exp),
        )
        for eta in etas[:-1]
    ]


@findings(
    "7.2",
    "7.3",
    experiment=eta_study,
    thesis_scale=dict(runs=ETA_SETTINGS["runs"], episodes=ETA_SETTINGS["episodes"]),
    reading=(
        "the 'small 1x1 maze' is random-10x10 with the binary reward; a queue of 50 pairs ('5 elements') "
        "and 5 reflections a step; eta in {0.3, 0.2, 0.1, 0.05, 0}; alpha = 0.2, gamma = 0.99, "
        "epsilon-greedy 0.1; the text states neither runs nor episodes: 30 runs x 30 episodes"
    ),
)
def eta_findings(study) -> list:
    """Figs 7.2-7.3: what the threshold eta does to the queue, the real steps and the cost. The
    comparisons are judged by the rule (:func:`by_rule`) on one value per run."""
    exp = _main(study)
    s, etas = exp.summary(), sorted(exp.etas, reverse=True)
    alpha, gamma = exp.settings["alpha"], exp.settings["gamma"]
    first = gamma * alpha  # the largest TD error of a predecessor after the first goal visit (reward 1)
    q_total, runs, span = _q_total(exp), exp.runs, _span(exp)
    res = {eta: exp.comparison[f"eta = {eta:g}"] for eta in etas}
    rows = []

    large = [eta for eta in etas if eta >= first]
    below = [eta for eta in etas if eta < first]
    if large and below:
        ref = below[0]  # the largest threshold below gamma alpha
        evidence = []
        for eta in large:
            evidence.append(
                compared(f"eta = {eta:g}", run_empty_share(res[eta]), f"eta = {ref:g}", run_empty_share(res[ref]),
                         expect="higher", metric="share of real steps ending with an empty queue", episodes=span)
            )  # fmt: skip
            evidence.append(
                compared(f"eta = {eta:g}", run_totals(res[eta]), f"eta = {ref:g}", run_totals(res[ref]),
                         expect="higher", metric="total real steps", episodes=span)
            )  # fmt: skip
        verdict = _ruled(
            evidence,
            yes=f"at or above gamma alpha = {first:.3f} the queue stays (nearly) shut and PS learns slower "
            "than just below it",
        )
        measured = (
            f"the largest first priority is gamma alpha = {first:.3f}; the queue is empty after "
            + _and(f"{100 * s[eta]['empty']:.0f} % (eta = {eta:g})" for eta in large)
            + f" of the real steps, against {100 * s[ref]['empty']:.0f} % for eta = {ref:g}; PS needs "
            + _and(f"{s[eta]['total_steps']:,.0f} (eta = {eta:g})" for eta in large)
            + f" real steps against {s[ref]['total_steps']:,.0f} (eta = {ref:g}) and Q-learning's {q_total:,.0f}"
        )
    else:
        evidence, measured = [], "no threshold on each side of gamma alpha was run"
        verdict = not_shown(f"the claim needs thresholds above and below gamma alpha = {first:.3f}")
    rows.append(
        Finding(
            "eta must be below alpha (binary reward) before anything enters the queue",
            "stated (sec. 7.3, p. 70)",
            measured,
            verdict,
            evidence=tuple(evidence),
        )
    )

    small = [eta for eta in etas if eta < first / 2]
    filled = {eta: s[eta]["filled_runs"] for eta in small}
    cap = exp.settings["capacity"]
    rows.append(
        Finding(
            "with a small eta the queue fills up after one goal visit",
            "fig. 7.2",
            "; ".join(
                f"eta = {eta:g}: the queue reaches its {cap} pairs in {filled[eta]} of {runs} runs"
                + (
                    f", a median {s[eta]['filled_after']:.0f} real steps after the first goal visit"
                    if filled[eta]
                    else ""
                )
                for eta in small
            )
            or "no small threshold was run",
            (
                yes("in every run, within a few hundred real steps of the first goal visit")
                if all(f == runs for f in filled.values())
                else partly("not in every run")
                if any(filled.values())
                else no("the queue never filled")
            )
            if small
            else not_shown("no threshold below gamma alpha / 2 was run"),
            evidence=Exact(
                values={
                    **{f"eta = {eta:g}: runs whose queue filled": filled[eta] for eta in small},
                    **{
                        f"eta = {eta:g}: median real steps after the first goal visit": float(s[eta]["filled_after"])
                        for eta in small
                        if filled[eta]
                    },
                },
                against=f"all {runs} runs, the queue's capacity {cap}",
            ),
        )
    )

    closest = _smallest_first(exp, etas)
    open_ = _undecided(closest)
    rows.append(
        Finding(
            "eta should be close to zero",
            "fig. 7.3, steps per episode",
            f"total real steps for eta = {', '.join(f'{eta:g}' for eta in etas)}: {_steps_list(s, etas)}",
            _ruled(
                closest,
                yes=f"eta = {etas[-1]:g} needs fewer real steps than every larger threshold",
                partly=f"eta = {etas[-1]:g} needs fewer real steps than "
                + _and(e.b for e in closest if e.level == "yes")
                + (f"; against {_and(open_)} the interval includes 0 at {runs} runs" if open_ else ""),
            ),
            evidence=tuple(closest),
        )
    )

    hi, lo = etas[-1], etas[0]
    cost = (
        compared(f"eta = {hi:g}", run_updates_per_step(res[hi]), f"eta = {lo:g}", run_updates_per_step(res[lo]),
                 expect="higher", metric="value updates per real step", episodes=span),
        compared(f"eta = {hi:g}", res[hi].updates.sum(axis=1), f"eta = {lo:g}", res[lo].updates.sum(axis=1),
                 expect="higher", metric="value updates per run", episodes=span),
    )  # fmt: skip
    rows.append(
        Finding(
            "the extra computation of a small eta still matters",
            "fig. 7.3, CPU time",
            f"value updates per real step: {s[lo]['updates_per_step']:.2f} (eta = {lo:g}) against "
            f"{s[hi]['updates_per_step']:.2f} (eta = {hi:g}); per run in total {s[lo]['total_updates']:,.0f} against "
            f"{s[hi]['total_updates']:,.0f}. Counted in value updates: the CPU time is plotted, never judged "
            "(a wall clock)",
            _ruled(
                cost,
                yes=f"eta = {hi:g} makes more value updates per real step and in total (CPU time is not judged)",
                partly=f"more value updates per real step, but not more in total: eta = {hi:g} needs fewer real steps "
                "(CPU time is not judged)",
            ),
            evidence=cost,
        )
    )

    same = all(
        np.array_equal(exp.comparison[n].steps[:, 0], exp.comparison["Q-learning"].steps[:, 0]) for n in exp.names()
    )
    identical = min(
        int(np.sum(exp.comparison[n].steps[:, 0] == exp.comparison["Q-learning"].steps[:, 0])) for n in exp.names()
    )
    rows.append(
        Finding(
            "differences in the first episode are random",
            "caption of fig. 7.2",
            "with the same seeds the first episode of every eta is Q-learning's, step for step "
            f"({s[etas[0]]['first_episode']:,.0f} steps on average)"
            if same
            else "the first episodes differ between the thresholds on the same seeds",
            yes(
                "eta cannot act before the goal is found (no error exists), so a difference there comes from "
                "the random numbers alone"
            )
            if same
            else no("eta changes the first episode"),
            evidence=Exact(
                values={"runs whose first episode is Q-learning's for every eta": identical},
                against=f"Q-learning on the same seeds, all {runs} runs",
            ),
        )
    )

    if isinstance(study, EtaStudy):
        readings = {"N = 50": study.reflections, "capacity 500": study.capacity}
        evidence = [e for label, reading in readings.items() for e in _smallest_first(reading, etas, label=label)]
        open_ = [f"{e.a.split('(')[1][:-1]}: against {e.b}" for e in evidence if e.level == "not shown"]
        rows.append(
            Finding(
                "(the readings) the order does not hang on the lost digits",
                "'5 reflection updates', 'a priority queue size of 5 elements'",
                "; ".join(f"{label}: {_steps_list(e.summary(), etas)} real steps" for label, e in readings.items()),
                _ruled(
                    evidence,
                    yes=f"under either reading eta = {etas[-1]:g} needs fewer real steps than every larger threshold",
                    partly=f"the order holds under either reading, except where the interval includes 0 "
                    f"({'; '.join(open_)})"
                    if open_ and not any(e.level == "no" for e in evidence)
                    else None,
                ),
                kind="course",
                evidence=tuple(evidence),
            )
        )
        high = study.high_alpha
        h, first_high = high.summary(), high.settings["gamma"] * high.settings["alpha"]
        middle = [eta for eta in etas if first <= eta < first_high]
        evidence = []
        for eta in middle:
            name = f"eta = {eta:g}"
            evidence.append(
                compared(f"{name}, alpha = {high.settings['alpha']:g}", run_totals(high.comparison[name]),
                         f"Q-learning, alpha = {high.settings['alpha']:g}", run_totals(high.comparison["Q-learning"]),
                         expect="lower", metric="total real steps", episodes=span)
            )  # fmt: skip
            evidence.append(
                compared(f"{name}, alpha = {high.settings['alpha']:g}", run_updates_per_step(high.comparison[name]),
                         f"{name}, alpha = {alpha:g}", run_updates_per_step(exp.comparison[name]),
                         expect="higher", metric="value updates per real step", episodes=span)
            )  # fmt: skip
        rows.append(
            Finding(
                "eta must be fitted to the reward function (the size of the errors)",
                "sec. 7.3, p. 71",
                f"with alpha = {high.settings['alpha']:g} (largest first priority {first_high:.3f}) "
                + ", ".join(
                    f"eta = {eta:g} makes {h[eta]['updates_per_step']:.2f} updates per step (against "
                    f"{s[eta]['updates_per_step']:.2f} at alpha = {alpha:g}) and needs "
                    f"{h[eta]['total_steps']:,.0f} real steps"
                    for eta in middle
                )
                + f", against Q-learning's {_q_total(high):,.0f}",
                _ruled(
                    evidence,
                    yes=f"thresholds that shut the queue at alpha = {alpha:g} let pairs in at "
                    f"{high.settings['alpha']:g} and beat Q-learning",
                )
                if middle
                else not_shown("no threshold between the two first priorities was run"),
                evidence=tuple(evidence),
            )
        )
    return rows


def _eta_colours(etas):
    return dict(zip(etas, colours(len(etas))))


@recipe("7.2")
def fig_7_2(experiment=None, *, run=-1, **kwargs):
    """Fig 7.2: the number of pairs in the Prioritized Sweeping queue after every real step of one
    run, for eta = 0.3, 0.2, 0.1, 0.05 and 0 from the top (the thesis plots its last run)."""
    exp = eta_experiment(**kwargs) if experiment is None else _main(experiment)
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

    Mean of the runs, bands 95 % intervals of the mean (none from fewer than 5 runs); the CPU
    time is pooled over every run. It is measured on this machine with a wall clock and moves by a
    factor of two or three from one run of the cell to the next on a busy machine: read its order
    of magnitude only."""
    exp = eta_experiment(**kwargs) if experiment is None else _main(experiment)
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
        f"{s['capacity']} ({_band_text(runs)})",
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

    @property
    def runs(self) -> int:
        return self.comparison[self.names()[0]].runs

    @property
    def episodes(self) -> int:
        return self.comparison[self.names()[0]].episodes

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
    runs=None,
    seed=0,
    n_jobs=-1,
    **agent_settings,
) -> ModelExperiment:
    """Figs 7.4-7.5: the agents of ``model_agents(**agent_settings)`` (or ``agents``) on the
    maze of ``model_world()`` (or ``world``), with PS's queue length recorded per real step.
    ``runs=None``: 50, fewer (2) where only the reference backend runs (``rlbook.scale.sized``)."""
    from ..run import compare

    runs = _runs(runs, MODEL_SETTINGS["runs"], light=2)

    world = model_world() if world is None else world
    agents = model_agents(**agent_settings) if agents is None else agents
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, step_records=True)
    settings = {k: v for k, v in MODEL_SETTINGS.items() if k not in ("problem", "runs", "episodes")}
    settings |= agent_settings | dict(episodes=episodes, runs=runs, seed=seed)
    return ModelExperiment(world, settings, cmp)


#: The thresholds of the sensitivity runs of figs 7.4-7.5 (PS(10) against Dyna-Q(10)).
SWEEP_ETAS = (0.1, 0.01, 0.0)


@dataclass
class ModelStudy:
    """Figs 7.4-7.5's runs (``main``) and their sensitivity runs on the same seeds: PS(10) and
    Dyna-Q(10) for each eta of :data:`SWEEP_ETAS`, on the slippery maze and on the same maze
    without slip (``sweeps[("slip" or "deterministic", eta)]``)."""

    main: ModelExperiment
    sweeps: dict

    @property
    def runs(self) -> int:
        return self.main.runs

    @property
    def episodes(self) -> int:
        return self.main.episodes


def model_study(*, runs=None, episodes=MODEL_SETTINGS["episodes"], seed=0, n_jobs=-1) -> ModelStudy:
    """Figs 7.4-7.5 and their sensitivity runs (:class:`ModelStudy`), ``runs`` x ``episodes`` each
    (``runs=None``: as :func:`model_experiment`)."""
    runs = _runs(runs, MODEL_SETTINGS["runs"], light=2)
    scale = dict(runs=runs, episodes=episodes, seed=seed, n_jobs=n_jobs)
    worlds = {
        "slip": model_world(),
        "deterministic": problems.load(MODEL_SETTINGS["problem"], rewards="binary", slip=None),
    }
    sweeps = {}
    for label, world in worlds.items():
        for eta in SWEEP_ETAS:
            agents = {k: v for k, v in model_agents(eta=eta).items() if k in ("PS(10)", "Dyna-Q(10)")}
            sweeps[label, eta] = model_experiment(world=world, agents=agents, **scale)
    return ModelStudy(model_experiment(**scale), sweeps)


_MODEL_BASED = ("PS(5)", "PS(10)", "Dyna-Q(10)")
_TRACE_LEARNERS = ("Watkins Q(0.8)", "SARSA(0.8)")


@findings(
    "7.4",
    "7.5",
    experiment=model_study,
    thesis_scale=dict(runs=MODEL_SETTINGS["runs"], episodes=MODEL_SETTINGS["episodes"]),
    reading=(
        "maze-15x15 with 8 actions and its slip, the binary reward; PS(5) and PS(10) with eta = 0.1 ('.1'), "
        "Dyna-Q(10) ('DynaQ(1)'), lambda = 0.8 with replacing traces; 20 episodes ('2 episodes'); "
        "the text states no runs: 50"
    ),
)
def model_findings(study) -> list:
    """Figs 7.4-7.5: model-based against model-free, and PS's empty queue. The comparisons are
    judged by the rule (:func:`by_rule`) on one value per run."""
    from ..stats import interval

    exp = _main(study)
    s = exp.summary()
    model = [n for n in _MODEL_BASED if n in s]
    direct = [n for n in _TRACE_LEARNERS if n in s]
    total = {n: s[n]["total_steps"] for n in s}
    steps = {n: run_totals(exp.comparison[n]) for n in s}
    span = _span(exp)
    rows = []

    def steps_against(a, b, label_a=None, label_b=None, *, expect="lower", values=steps, where=span):
        return compared(label_a or a, values[a], label_b or b, values[b], expect=expect, metric="total real steps",
                        episodes=where)  # fmt: skip

    if model and direct:
        evidence = [steps_against(m, d) for m in model for d in direct]
        won = [m for m in model if all(e.level == "yes" for e in evidence if e.a == m)]
        lost = [m for m in model if all(e.level == "no" for e in evidence if e.a == m)]
        undecided = [m for m in model if m not in won and m not in lost]
        q_part = f" and {total['Q-learning']:,.0f} (Q-learning)" if "Q-learning" in s else ""
        parts = (
            [f"{_and(won)} fewer real steps than both trace learners"] * bool(won)
            + [f"{_and(lost)} more real steps than both"] * bool(lost)
            + [f"{_and(undecided)}: not told apart from them at {exp.runs} runs (the intervals include 0)"]
            * bool(undecided)
        )
        rows.append(
            Finding(
                "model-based methods are more data-efficient than direct RL",
                "fig. 7.4",
                "total real steps: "
                + ", ".join(f"{m} {total[m]:,.0f}" for m in model)
                + " against "
                + ", ".join(f"{d} {total[d]:,.0f}" for d in direct)
                + q_part,
                _ruled(evidence, **{level: "; ".join(parts) for level in ("yes", "partly", "no", "not_shown")}),
                evidence=tuple(evidence),
            )
        )

    best_last = min(s[n]["last_steps"] for n in s)
    late = [m for m in model if s[m]["settled"] > 18 or s[m]["last_steps"] > 2 * best_last]
    rows.append(
        Finding(
            "the model-based agents converged around episode 15",
            "fig. 7.4",
            "; ".join(
                f"{m} settles from episode {s[m]['settled']}, {s[m]['last_steps']:,.0f} steps per episode at the end"
                for m in model
            ),
            yes("every one settled by about episode 15")
            if not late
            else partly(f"{_and(late)} late or still far from the best agent's {best_last:,.0f} steps per episode")
            if len(late) < len(model)
            else no(f"none settled by about episode 15 near the best agent's {best_last:,.0f} steps per episode"),
            evidence=Exact(
                values={
                    **{f"{m}: settled from episode": s[m]["settled"] for m in model},
                    **{f"{m}: steps per episode, last 5": s[m]["last_steps"] for m in model},
                },
                against="episode 15 (the mean curve within 20 % of its last 5 episodes' mean from then on, "
                "and at most twice the best agent's last 5 episodes)",
            ),
        )
    )

    ps = [m for m in model if m.startswith("PS")]
    dyna = "Dyna-Q(10)"
    if dyna in s and ps:
        evidence = [steps_against(dyna, m) for m in ps]
        rows.append(
            Finding(
                "Dyna-Q seemingly faster than PS",
                "fig. 7.4",
                f"{dyna} {total[dyna]:,.0f} real steps against " + ", ".join(f"{m} {total[m]:,.0f}" for m in ps),
                _ruled(evidence, yes=f"by a factor of {min(total[m] for m in ps) / total[dyna]:.1f} in real steps"),
                evidence=tuple(evidence),
            )
        )

    planners = [m for m in exp.planners() if m in s]
    if planners:
        share = {m: empty_share(exp.comparison[m]).mean(axis=0) for m in planners}
        n_of = {m: int(m[3:-1]) for m in planners}
        empty = {m: interval(run_empty_share(exp.comparison[m])) for m in planners}
        per_step = {m: interval(run_updates_per_step(exp.comparison[m])) for m in planners}
        fewer = all(per_step[m].high < n_of[m] for m in planners)
        mostly = all(empty[m].low > 0.5 for m in planners)
        never = {m: np.flatnonzero(share[m] > 0) for m in planners}
        busy_from = {m: int(never[m][-1] + 2) if never[m].size else 1 for m in planners}
        values = {}
        for m in planners:  # the means over the runs and their 95 % intervals
            values[f"{m} empty share"] = empty[m].mean
            values[f"{m} empty share low"] = empty[m].low
            values[f"{m} empty share high"] = empty[m].high
            values[f"{m} updates per step"] = per_step[m].mean
            values[f"{m} updates per step low"] = per_step[m].low
            values[f"{m} updates per step high"] = per_step[m].high
        rows.append(
            Finding(
                "PS's queue is mostly empty after its reflections, so it reflects fewer than N times",
                "fig. 7.5",
                "; ".join(
                    f"{m}: empty after {100 * s[m]['empty']:.0f} % of all real steps ({100 * share[m][0]:.0f} % in "
                    f"episode 1, {100 * share[m][min(4, share[m].size - 1)]:.0f} % in episode {min(5, share[m].size)}"
                    + (f", never from episode {busy_from[m]} on" if busy_from[m] <= share[m].size else "")
                    + f"), {s[m]['updates_per_step']:.1f} of {n_of[m]} updates per real step"
                    for m in planners
                ),
                yes("the queue is empty after more than half the real steps, and PS makes fewer than N updates a step")
                if mostly and fewer
                else partly(
                    "it reflects fewer than N times, but the queue is empty after fewer than half the real steps "
                    "(the intervals over the runs lie below 50 %), most of them early"
                    if all(empty[m].high < 0.5 for m in planners)
                    else "it reflects fewer than N times; whether the queue is empty after most steps is not decided"
                )
                if fewer
                else no("PS reflects nearly N times"),
                evidence=Exact(
                    values=values, against="a share of 0.5 and N updates per real step (95 % t intervals over the runs)"
                ),
            )
        )
        q = exp.comparison["Q-learning"] if "Q-learning" in exp.names() else None
        equal = (
            {m: int(np.sum(exp.comparison[m].steps[:, 0] == q.steps[:, 0])) for m in planners} if q is not None else {}
        )
        same = bool(equal) and all(v == exp.runs for v in equal.values())
        rows.append(
            Finding(
                "without reflections PS works like Q-learning",
                "caption of fig. 7.5",
                f"the first episode (before any error exists) equals Q-learning's, step for step, in "
                f"{'all' if same else 'not all'} of the {exp.runs} runs",
                yes("in the first episode, exactly") if same else no("the first episodes differ"),
                evidence=Exact(
                    values={f"{m}: runs whose first episode is Q-learning's": v for m, v in equal.items()},
                    against=f"Q-learning on the same seeds, all {exp.runs} runs",
                ),
            )
        )

    if isinstance(study, ModelStudy) and ("slip", 0.0) in study.sweeps:
        sweep = {key: e.summary() for key, e in study.sweeps.items()}
        run_steps = {key: {n: run_totals(e.comparison[n]) for n in e.names()} for key, e in study.sweeps.items()}
        top = SWEEP_ETAS[0]
        slow, busy = sweep["slip", top], sweep["slip", 0.0]
        evidence = (
            compared("PS(10), eta = 0", run_steps["slip", 0.0]["PS(10)"], f"PS(10), eta = {top:g}",
                     run_steps["slip", top]["PS(10)"], expect="lower", metric="total real steps", episodes=span),
            compared("PS(10), eta = 0", run_steps["slip", 0.0]["PS(10)"], "Dyna-Q(10)",
                     run_steps["slip", 0.0][dyna], expect="lower", metric="total real steps", episodes=span),
        )  # fmt: skip
        rows.append(
            Finding(
                "(sensitivity) the empty queue is why PS learns slower than Dyna-Q",
                "pp. 71-72",
                f"on the slippery maze, PS(10) with eta = {top:g}: {slow['PS(10)']['total_steps']:,.0f} real steps "
                f"(queue empty {100 * slow['PS(10)']['empty']:.0f} %); with eta = 0: "
                f"{busy['PS(10)']['total_steps']:,.0f} (empty {100 * busy['PS(10)']['empty']:.0f} %) against "
                f"Dyna-Q(10)'s {busy[dyna]['total_steps']:,.0f}",
                _ruled(
                    evidence,
                    yes="a busy queue lets PS catch Dyna-Q",
                    partly="a busier queue helps PS, but on the slippery maze it stays behind Dyna-Q: the empty "
                    "queue is one reason, not the whole",
                    no="a busier queue does not help PS",
                ),
                evidence=evidence,
            )
        )
        if ("deterministic", 0.0) in study.sweeps:
            flat = sweep["deterministic", 0.0]
            gap = {w: run_steps[w, 0.0]["PS(10)"] - run_steps[w, 0.0][dyna] for w in ("slip", "deterministic")}
            slip_gap = compared("with slip", gap["slip"], "without slip", gap["deterministic"], expect="higher",
                                metric="PS(10) minus Dyna-Q(10), total real steps, run for run (same seeds), eta = 0",
                                episodes=span)  # fmt: skip
            level = compared("PS(10), eta = 0, without slip", run_steps["deterministic", 0.0]["PS(10)"],
                             "Dyna-Q(10), without slip", run_steps["deterministic", 0.0][dyna], expect="lower",
                             metric="total real steps", episodes=span)  # fmt: skip
            rows.append(
                Finding(
                    "(the course's sensitivity run) slip slows PS down far more than Dyna-Q",
                    "the course's explanation: a sample model in a stochastic world (section 6.1)",
                    f"eta = 0: with slip PS(10) {busy['PS(10)']['total_steps']:,.0f} against Dyna-Q(10) "
                    f"{busy[dyna]['total_steps']:,.0f} real steps; without slip {flat['PS(10)']['total_steps']:,.0f} "
                    f"against {flat[dyna]['total_steps']:,.0f} (the difference {_num(level.difference.mean)}, 95 % "
                    f"interval [{_num(level.difference.low)}, {_num(level.difference.high)}])",
                    _ruled(
                        (slip_gap,),
                        yes="Dyna-Q's lead over PS is far larger with slip than without; "
                        + (
                            "without slip PS needs fewer real steps"
                            if level.level == "yes"
                            else "without slip the two are not told apart"
                            if level.level == "not shown"
                            else "without slip PS still needs more real steps"
                        )
                        + ". That the sample model is the cause is the course's explanation; these runs do not "
                        "isolate it",
                    ),
                    kind="course",
                    evidence=slip_gap,
                )
            )
    return rows


def _agent_colour(name, i):
    return PLANNING_COLOURS.get(name, colours(8)[i % 8])


@recipe("7.4")
def fig_7_4(experiment=None, **kwargs):
    """Fig 7.4: Prioritized Sweeping, Dyna-Q and two trace learners on the 15x15 maze with 8
    actions: steps per episode, accumulated steps and value updates per episode (in place of the
    thesis's CPU time; mean of the runs, bands 95 % intervals of the mean)."""
    exp = model_experiment(**kwargs) if experiment is None else _main(experiment)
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
        f"{s['eta']:g}; {_band_text(first.runs)})",
        fontsize="medium",
    )
    return fig


@recipe("7.5")
def fig_7_5(experiment=None, *, run=-1, **kwargs):
    """Fig 7.5: why PS looked slower. Top: the queue of PS(5) and PS(10) after every real step of
    one run (the thesis plots its last run). Bottom: over all runs, the share of real steps after
    which the queue was empty, and the value updates each agent made per real step."""
    exp = model_experiment(**kwargs) if experiment is None else _main(experiment)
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
    left.set_title(f"empty queue ({_band_text(first.runs)})", fontsize="small")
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

    @property
    def runs(self) -> int:
        return self.comparison[self.name(self.ns[0])].runs

    @property
    def episodes(self) -> int:
        return self.comparison[self.name(self.ns[0])].episodes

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
    runs=None,
    seed=0,
    n_jobs=-1,
    after_episodes=2,
) -> DynaMazeExperiment:
    """Sutton & Barto's fig 8.2: Dyna-Q with n planning steps per real step on their maze (n = 0 is
    Q-learning), the same seeds; plus each n's Q tables after ``after_episodes`` episodes (their
    fig 8.3 shows the policies halfway through the second). ``runs=None``: their 30, fewer (4)
    where only the reference backend runs (``rlbook.scale.sized``)."""
    runs = _runs(runs, DYNA_MAZE_SETTINGS["runs"], light=4)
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


@findings(
    "S&B 8.2",
    "S&B 8.3",
    experiment=dyna_maze_experiment,
    thesis_scale=dict(runs=DYNA_MAZE_SETTINGS["runs"], episodes=DYNA_MAZE_SETTINGS["episodes"]),
    reading="Sutton & Barto's own settings (their Example 8.1); nothing had to be read",
)
def dyna_maze_findings(exp) -> list:
    """Sutton & Barto's figs 8.2-8.3 (kind "book": their claims, not the thesis's): Dyna-Q with
    n = 0, 5 and 50 planning steps on their maze. Registered under "S&B 8.2" and "S&B 8.3",
    numbers that no thesis figure and no recipe uses."""
    from ..stats import difference

    s = exp.summary()
    ns = sorted(s)
    res = {n: exp.comparison[exp.name(n)] for n in ns}
    rows = []

    base = ns[0]
    margin = 0.3 * s[base]["first"]
    gaps = {n: difference(res[n].steps[:, 0], res[base].steps[:, 0]) for n in ns[1:]}
    inside = all(-margin < d.low and d.high < margin for d in gaps.values())
    outside = any(d.low > margin or d.high < -margin for d in gaps.values())
    rows.append(
        Finding(
            "the first episode is about equally long for every n",
            "fig. 8.2",
            ", ".join(f"{s[n]['first']:,.0f} (n = {n})" for n in ns) + " steps (planning draws random numbers too)",
            yes(f"every difference lies within 30 % of n = {base}'s first episode")
            if inside
            else no("a first episode differs by more than 30 %")
            if outside
            else not_shown(
                f"the 95 % intervals of the differences reach {max(max(-d.low, d.high) for d in gaps.values()):,.0f} "
                f"steps, wider than 30 % of the first episode ({margin:,.0f}): {exp.runs} runs cannot tell "
                "'about equal' from 'different'"
            ),
            kind="book",
            evidence=Exact(
                values={
                    **{f"n = {n} − n = {base}, low": d.low for n, d in gaps.items()},
                    **{f"n = {n} − n = {base}, high": d.high for n, d in gaps.items()},
                    "30 % of the first episode": margin,
                },
                against=f"±30 % of n = {base}'s first episode (95 % Welch intervals of the differences)",
            ),
        )
    )

    early = {n: res[n].steps[:, 1:10].mean(axis=1) for n in ns}
    evidence = [
        compared(
            f"n = {b}",
            early[b],
            f"n = {a}",
            early[a],
            expect="lower",
            metric="mean steps of episodes 2-10",
            episodes="episodes 2-10",
        )  # fmt: skip
        for a, b in zip(ns, ns[1:])
    ]
    if evidence:
        rows.append(
            Finding(
                "more planning steps, shorter episodes once the goal is known",
                "fig. 8.2",
                "mean steps of episodes 2-10: " + ", ".join(f"{s[n]['early']:,.1f} (n = {n})" for n in ns),
                _ruled(evidence, yes="each step up in n shortens the early episodes"),
                kind="book",
                evidence=tuple(evidence),
            )
        )

    claims = {0: 25, 5: 5, 50: 3}  # about how many episodes each n needs
    for group in ((0,), (5, 50)):
        here = [n for n in group if n in s]
        if not here:
            continue
        close = all(abs(s[n]["settled"] - claims[n]) <= max(2, 0.3 * claims[n]) for n in here)
        rows.append(
            Finding(
                " and ".join(f"n = {n} needs about {claims[n]} episodes" for n in here)
                + (" to reach epsilon-optimal performance" if group == (0,) else ""),
                "fig. 8.2",
                "; ".join(
                    f"n = {n}: within 20 % of its final {s[n]['last']:.1f} steps from episode {s[n]['settled']}"
                    for n in here
                ),
                yes("within 30 % (at least 2 episodes) of the book's counts")
                if close
                else partly("the order holds, the episode counts differ")
                if _falls([s[n]["settled"] for n in ns]) or len(ns) < 2
                else no("the episode counts do not fall with n"),
                kind="book",
                evidence=Exact(
                    values={f"n = {n}: settled from episode": s[n]["settled"] for n in here},
                    against=", ".join(f"about {claims[n]} (n = {n})" for n in here)
                    + ", within 30 % or 2 episodes; settled: the mean curve within 20 % of its last 10 episodes",
                ),
            )
        )

    valued = {n: np.sum(exp.after[n].max(axis=2) > 0, axis=1) for n in ns}
    evidence = [
        compared(
            f"n = {b}",
            valued[b],
            f"n = {a}",
            valued[a],
            expect="higher",
            metric="states valued",
            episodes=f"after episode {exp.after_episodes}",
        )  # fmt: skip
        for a, b in zip(ns, ns[1:])
    ]
    reach = exp.world.n_states - 1
    if evidence:
        rows.append(
            Finding(
                "the more planning, the more states know a value early",
                "fig. 8.3",
                f"after {exp.after_episodes} episodes: "
                + ", ".join(f"{s[n]['valued_mean']:.1f} (n = {n})" for n in ns)
                + f" of {reach} states valued, means of {exp.runs} runs",
                _ruled(evidence, yes="each step up in n values more states"),
                kind="book",
                evidence=tuple(evidence),
            )
        )
    start = int(exp.world.start_states[0])
    most = ns[-1]
    reached = int(np.sum(exp.after[most][:, start].max(axis=1) > 0))
    rows.append(
        Finding(
            f"with n = {most}, planning builds a policy that reaches back to the start during the second episode",
            "fig. 8.3",
            f"after {exp.after_episodes} episodes the start state has a value in {reached} of the {exp.runs} runs "
            f"with n = {most} ("
            + ", ".join(f"{int(np.sum(exp.after[n][:, start].max(axis=1) > 0))} with n = {n}" for n in ns[:-1])
            + ")",
            yes(f"in {reached} of the {exp.runs} runs")
            if reached >= 0.75 * exp.runs
            else partly(f"in {reached} of the {exp.runs} runs only")
            if reached
            else no("in no run"),
            kind="book",
            evidence=Exact(
                values={
                    f"n = {n}: runs whose start state is valued": int(np.sum(exp.after[n][:, start].max(axis=1) > 0))
                    for n in ns
                },
                against=f"all {exp.runs} runs (a value at the start after {exp.after_episodes} episodes); "
                "most of them (3 in 4) counts as reproduced",
            ),
        )
    )
    return rows


def fig_dyna_maze(experiment=None, **kwargs):
    """Sutton & Barto's fig 8.2: steps per episode of Dyna-Q with n = 0, 5 and 50 planning steps on
    their maze, from episode 2 (mean of the runs, bands 95 % intervals of the mean)."""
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
        f"epsilon={s['epsilon']:g}\n{_band_text(res0.runs)}; episode 1 "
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


# -- Sutton & Barto's figs 8.4-8.5 and Example 8.4 (kind "book"): the canon's planning claims ------
CHANGING_SETTINGS = dict(alpha=1.0, gamma=0.95, epsilon=0.1, n_planning=10, kappa=1e-3, runs=20)


@dataclass
class ChangingMazeExperiment:
    """Dyna-Q and Dyna-Q+ on the blocking and shortcut mazes: the goals each run reached by every
    real step (``goals[name][maze]``: runs x steps), the switch and horizon of each maze."""

    goals: dict
    switch: dict
    horizon: dict
    runs: int
    settings: dict


def _goals_by_step(res, horizon) -> np.ndarray:
    """Goals reached by each real step 1..horizon, per run (the reward is 1 at the goal only)."""
    ends = np.cumsum(res.steps, axis=1)
    out = np.zeros((res.steps.shape[0], horizon), dtype=np.int64)
    for r in range(res.steps.shape[0]):
        done = ends[r][(~res.truncated[r]) & (ends[r] <= horizon)]
        np.add.at(out[r], done - 1, 1)
    return np.cumsum(out, axis=1)


def changing_maze_experiment(runs=None, *, seed=0, **settings) -> ChangingMazeExperiment:
    """Sutton & Barto's figs 8.4-8.5: cumulative reward of Dyna-Q and Dyna-Q+ (n = 10 planning
    steps, kappa 1e-3) on the blocking maze (the way closes after 1000 real steps; 3000 shown)
    and the shortcut maze (a shorter way opens after 3000; 6000 shown). The mazes change during
    a run, which only the reference backend runs (rl.ChangingWorld)."""
    from ..agents.planning import DynaQ, DynaQPlus
    from ..explore import EpsilonGreedy
    from ..run import run

    s = {**CHANGING_SETTINGS, **settings}
    runs = s["runs"] if runs is None else runs
    explore = EpsilonGreedy(s["epsilon"])
    base = dict(alpha=s["alpha"], gamma=s["gamma"], explore=explore, n_planning=s["n_planning"])
    agents = {"Dyna-Q": DynaQ(**base), "Dyna-Q+": DynaQPlus(**base, kappa=s["kappa"])}
    mazes = {"blocking": ("sutton-blocking-maze", 1000, 3000), "shortcut": ("sutton-shortcut-maze", 3000, 6000)}
    goals = {name: {} for name in agents}
    for maze, (problem, _, horizon) in mazes.items():
        world = problems.load(problem)
        for name, agent in agents.items():
            # enough episodes to pass the horizon: no episode is shorter than the shortest path
            res = run(world, agent, episodes=horizon // 10, runs=runs, seed=seed)
            goals[name][maze] = _goals_by_step(res, horizon)
    return ChangingMazeExperiment(
        goals,
        {m: v[1] for m, v in mazes.items()},
        {m: v[2] for m, v in mazes.items()},
        runs,
        dict(s, runs=runs, seed=seed),
    )


@findings(
    "S&B 8.4",
    "S&B 8.5",
    experiment=changing_maze_experiment,
    thesis_scale=dict(runs=CHANGING_SETTINGS["runs"]),
    reading="the book's settings as far as it states them (n = 10, epsilon 0.1); alpha 1 and kappa 1e-3 are ours",
    scale=lambda exp: f"{exp.runs} runs of 3000 (blocking) and 6000 (shortcut) real steps",
)
def changing_maze_findings(exp) -> list:
    """Sutton & Barto's figs 8.4-8.5 (kind "book"): Dyna-Q+ recovers from a blocked way and finds a
    new shortcut; Dyna-Q finds the blocked way's replacement later and the shortcut not at all."""
    rows = []
    plus, plain = exp.goals["Dyna-Q+"], exp.goals["Dyna-Q"]
    h = exp.horizon["blocking"]
    evidence = compared(
        "Dyna-Q+",
        plus["blocking"][:, h - 1],
        "Dyna-Q",
        plain["blocking"][:, h - 1],
        expect="higher",
        metric="goals reached",
        episodes=f"real steps 1-{h:,}",
    )
    rows.append(
        Finding(
            "on the blocking maze, Dyna-Q+ collects more reward than Dyna-Q",
            "fig. 8.4",
            f"goals in {h:,} steps: Dyna-Q+ {plus['blocking'][:, h - 1].mean():.1f}, "
            f"Dyna-Q {plain['blocking'][:, h - 1].mean():.1f} (means of {exp.runs} runs)",
            by_rule(evidence, why="the interval of the difference lies above 0"),
            kind="book",
            evidence=evidence,
        )
    )
    switch, h = exp.switch["shortcut"], exp.horizon["shortcut"]
    after = {name: g["shortcut"][:, h - 1] - g["shortcut"][:, switch - 1] for name, g in exp.goals.items()}
    evidence = compared(
        "Dyna-Q+",
        after["Dyna-Q+"],
        "Dyna-Q",
        after["Dyna-Q"],
        expect="higher",
        metric="goals reached after the shortcut opened",
        episodes=f"real steps {switch + 1:,}-{h:,}",
    )
    rows.append(
        Finding(
            "on the shortcut maze, Dyna-Q+ finds the shortcut and Dyna-Q keeps to the long way",
            "fig. 8.5",
            f"goals in steps {switch + 1:,}-{h:,}: Dyna-Q+ {after['Dyna-Q+'].mean():.1f}, "
            f"Dyna-Q {after['Dyna-Q'].mean():.1f}",
            by_rule(evidence, why="the interval of the difference lies above 0"),
            kind="book",
            evidence=evidence,
        )
    )
    return rows


SWEEPING_SETTINGS = dict(alpha=0.5, gamma=0.95, epsilon=0.1, n_planning=5, eta=1e-4, runs=20, tolerance=1.2)


@dataclass
class SweepingRulesExperiment:
    """Per agent, the updates each run made until its greedy path was within ``tolerance`` times
    the shortest (inf: not within 80 episodes)."""

    updates: dict
    runs: int
    settings: dict


def sweeping_rules_experiment(runs=None, *, seed=1, **settings) -> SweepingRulesExperiment:
    """Sutton & Barto's Example 8.4 on their Dyna maze: the updates Dyna-Q and both Prioritized
    Sweeping rules need until their greedy path is near the shortest (14 steps). Each run is
    re-run with one episode more until it is (the same seed gives the same first episodes)."""
    from ..agents.planning import DynaQ, PrioritizedSweeping
    from ..explore import EpsilonGreedy
    from ..run import run

    s = {**SWEEPING_SETTINGS, **settings}
    runs = s["runs"] if runs is None else runs
    world = problems.load("sutton-dyna-maze")
    mdp = world.to_mdp()
    start = int(np.flatnonzero(mdp.start)[0])
    shortest = len(world.shortest_path()) - 1

    def path_length(Q):
        state, n = start, 0
        while not mdp.terminal[state] and n < 100:
            state, n = mdp.next_state[state, int(np.argmax(Q[state])), 0], n + 1
        return n

    base = dict(alpha=s["alpha"], gamma=s["gamma"], explore=EpsilonGreedy(s["epsilon"]), n_planning=s["n_planning"])
    agents = {
        "Dyna-Q": DynaQ(**base),
        "PS (the book's rule)": PrioritizedSweeping(**base, eta=s["eta"], rule="sutton-barto"),
        "PS (the thesis's rule)": PrioritizedSweeping(**base, eta=s["eta"]),
    }
    updates = {}
    for name, agent in agents.items():
        found = np.full(runs, np.inf)
        for episodes in range(1, 81):
            res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
            for r in np.flatnonzero(np.isinf(found)):
                if path_length(res.Q[r]) <= s["tolerance"] * shortest:
                    found[r] = res.updates[r].sum()
            if np.all(np.isfinite(found)):
                break
        updates[name] = found
    return SweepingRulesExperiment(updates, runs, dict(s, runs=runs, seed=seed, shortest=shortest))


@findings(
    "S&B Ex 8.4",
    experiment=sweeping_rules_experiment,
    thesis_scale=dict(runs=SWEEPING_SETTINGS["runs"]),
    reading="'until optimal' read as a greedy path within 1.2 times the shortest (ties in Q leave some "
    "runs short of the exact optimum for long)",
    scale=lambda exp: f"{exp.runs} runs, each until its greedy path is near the shortest",
)
def sweeping_rules_findings(exp) -> list:
    """Sutton & Barto's Example 8.4 (kind "book"): Prioritized Sweeping needs 5-10 times fewer
    updates than Dyna-Q on the Dyna maze; and the course's check that the thesis's variant saves
    less (its real pair first, its predecessors every pair ever seen)."""
    med = {name: float(np.median(u)) for name, u in exp.updates.items()}
    book = med["Dyna-Q"] / med["PS (the book's rule)"]
    thesis = med["Dyna-Q"] / med["PS (the thesis's rule)"]
    measured = ", ".join(f"{name} {m:,.0f}" for name, m in med.items()) + f" updates (medians of {exp.runs} runs)"
    return [
        Finding(
            "prioritized sweeping needs 5 to 10 times fewer updates than Dyna-Q to find the way",
            "Example 8.4",
            measured + f": {book:.1f}x fewer",
            yes(f"{book:.1f}x")
            if 5.0 <= book <= 10.0
            else partly(f"{book:.1f}x")
            if book > 1.0
            else no(f"{book:.1f}x"),
            kind="book",
            evidence=Exact(values={"Dyna-Q / PS (book), medians": book}, against="5 to 10 (the book's range)"),
        ),
        Finding(
            "the thesis's variant of prioritized sweeping saves fewer updates than the book's",
            "sec. 7.2 against S&B sec. 8.4",
            f"Dyna-Q / PS: {thesis:.1f}x with the thesis's rule, {book:.1f}x with the book's",
            yes() if thesis < book else no(),
            kind="course",
            evidence=Exact(
                values={"thesis's rule": thesis, "book's rule": book}, against="the thesis's ratio below the book's"
            ),
        ),
    ]
