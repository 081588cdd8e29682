r"""Chapter 8 (thesis pp.73-75): the closing comparison, the best agent of each family side by side.

The thesis's conclusions have no experiment of their own; the course closes with one. Four
families of learners, each with two members, run on four problems of the earlier chapters:

==========  ===============================================================================
one-step    Q-learning, SARSA (chapters 2 and 5)
trace       SARSA(0.9), Watkins Q(0.8), replacing traces (chapter 6)
sigmoidal   SARSA(-1, 4), Q(-1, 4): the thesis's TD(lambda, theta) (chapter 6)
planning    Dyna-Q(10), Prioritized Sweeping PS(10) with eta = 0 (chapter 7)
==========  ===============================================================================

on ``sutton-dyna-maze`` (chapters 1 and 7), ``maze-15x15`` (chapters 3, 4 and 7), ``thesis-cliff``
(chapter 5) and ``delayed-reward-hill`` (chapter 6), each with the learning settings the course
used for it (:data:`CLOSING_PROBLEMS`) and epsilon-greedy 0.1 for every agent.

"Best" is decided on other seeds than the ones shown (``tune_seed``): per problem and family,
the member with the most total reward, and among equal rewards the fewest real steps (on the
goal-only rewards every episode earns the same). The members are then run on the shown seeds.
``closing_run`` keeps every run it has made for the session, so the chapter's live panel never
recomputes a setting the chapter has already run.

``closing_findings`` (registered as "closing", no thesis figure) judges the comparison against the
conclusions the thesis drew in its chapters 5-7: the chapter's verdict table.

Everything these functions return is deterministic (seeded); CPU time is never used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.ticker import MaxNLocator

from .. import plot
from ..worlds import problems
from . import new_figure
from .replication import Finding, findings, judge, no, partly, yes

__all__ = [
    "FAMILIES",
    "FAMILY_COLOURS",
    "CLOSING_PROBLEMS",
    "closing_world",
    "closing_shortest",
    "closing_agent",
    "closing_run",
    "closing_score",
    "ClosingComparison",
    "closing_comparison",
    "fig_closing",
    "closing_findings",
]

#: Each family's members, the first one being the family's usual representative.
FAMILIES = {
    "one-step": ("Q-learning", "SARSA"),
    "trace": ("SARSA(0.9)", "Watkins Q(0.8)"),
    "sigmoidal": ("SARSA(-1, 4)", "Q(-1, 4)"),
    "planning": ("Dyna-Q(10)", "PS(10)"),
}
FAMILY_COLOURS = {"one-step": "#666666", "trace": "#7570b3", "sigmoidal": "#e7298a", "planning": "#d95f02"}

#: Per problem: the learning settings the course used for it and the episodes of the comparison.
CLOSING_PROBLEMS = {
    "sutton-dyna-maze": dict(alpha=0.1, gamma=0.95, episodes=50, chapter="1, 7"),
    "maze-15x15": dict(alpha=0.2, gamma=0.99, episodes=50, chapter="3, 4, 7"),
    "thesis-cliff": dict(alpha=0.2, gamma=0.99, episodes=100, chapter="5"),
    "delayed-reward-hill": dict(alpha=0.2, gamma=1.0, episodes=100, chapter="6"),
}
EPSILON = 0.1

_RUNS: dict = {}  # (problem, member, episodes, runs, seed) -> RunResult, kept for the session
_WORLDS: dict = {}


def closing_world(problem):
    """The problem as the library defines it (``problems.load``), loaded once per session."""
    if problem not in CLOSING_PROBLEMS:
        raise ValueError(f"problem must be one of {', '.join(map(repr, CLOSING_PROBLEMS))}, got {problem!r}")
    if problem not in _WORLDS:
        world = problems.load(problem)
        _WORLDS[problem] = (world, len(world.shortest_path()) - 1)
    return _WORLDS[problem][0]


def closing_shortest(problem) -> int:
    """Steps of a shortest path from the start to the goal of ``problem``."""
    closing_world(problem)
    return _WORLDS[problem][1]


def closing_agent(member, *, alpha, gamma, epsilon=EPSILON):
    """The learner called ``member`` (a name of :data:`FAMILIES`) with these settings."""
    from ..agents.onestep import QLearning, Sarsa
    from ..agents.planning import DynaQ, PrioritizedSweeping
    from ..agents.traces import QLambda, QLambdaTheta, SarsaLambda, SarsaLambdaTheta
    from ..explore import EpsilonGreedy

    base = dict(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    makers = {
        "Q-learning": lambda: QLearning(**base),
        "SARSA": lambda: Sarsa(**base),
        "SARSA(0.9)": lambda: SarsaLambda(**base, lam=0.9, trace="replacing"),
        "Watkins Q(0.8)": lambda: QLambda(**base, lam=0.8, trace="replacing"),
        "SARSA(-1, 4)": lambda: SarsaLambdaTheta(**base, lam=-1.0, theta=4.0),
        "Q(-1, 4)": lambda: QLambdaTheta(**base, lam=-1.0, theta=4.0),
        "Dyna-Q(10)": lambda: DynaQ(**base, n_planning=10),
        "PS(10)": lambda: PrioritizedSweeping(**base, n_planning=10, eta=0.0),
    }
    if member not in makers:
        raise ValueError(f"member must be one of {', '.join(map(repr, makers))}, got {member!r}")
    return makers[member]()


def closing_run(problem, member, *, episodes=None, runs=10, seed=0, n_jobs=-1):
    """``member`` on ``problem`` with the problem's settings, from seed ``seed``; every result is
    kept for the session, so asking again costs nothing."""
    settings = CLOSING_PROBLEMS[problem] if problem in CLOSING_PROBLEMS else None
    world = closing_world(problem)
    episodes = settings["episodes"] if episodes is None else int(episodes)
    key = (problem, member, episodes, int(runs), int(seed))
    if key not in _RUNS:
        from ..run import run

        agent = closing_agent(member, alpha=settings["alpha"], gamma=settings["gamma"])
        _RUNS[key] = run(world, agent, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs)
    return _RUNS[key]


def closing_score(res) -> tuple:
    """What "best" means: the most total reward per run, then the fewest real steps (a sort key:
    smaller is better)."""
    return (-round(float(res.reward.sum(axis=1).mean()), 9), float(res.steps.sum(axis=1).mean()))


@dataclass
class ClosingComparison:
    """Per problem: each family's best member (picked on the tuning seeds) and the results of every
    member on the shown seeds."""

    problems: tuple
    episodes: dict
    runs: int
    seed: int
    tune_seed: int
    best: dict  # problem -> family -> member
    results: dict  # problem -> member -> RunResult (shown seeds)
    tuning: dict  # problem -> member -> RunResult (tuning seeds)

    def result(self, problem, family=None, member=None):
        member = self.best[problem][family] if member is None else member
        return self.results[problem][member]

    def summary(self) -> dict:
        """Per problem and family: the best member and, on the shown seeds, its total reward and
        total real steps per run (means and standard errors), its value updates per run, and the
        family's rank on this problem (1 = the most reward, then the fewest steps)."""
        out = {}
        for problem in self.problems:
            rows = {}
            for family in FAMILIES:
                member = self.best[problem][family]
                res = self.results[problem][member]
                reward, steps = res.reward.sum(axis=1), res.steps.sum(axis=1)
                rows[family] = dict(
                    member=member,
                    total_reward=float(reward.mean()),
                    total_reward_se=float(reward.std() / np.sqrt(res.runs)),
                    total_steps=float(steps.mean()),
                    total_steps_se=float(steps.std() / np.sqrt(res.runs)),
                    total_updates=float(res.updates.sum(axis=1).mean()),
                    last_steps=float(res.steps[:, -10:].mean()),
                )
            order = sorted(FAMILIES, key=lambda f: closing_score(self.results[problem][self.best[problem][f]]))
            for rank, family in enumerate(order, start=1):
                rows[family]["rank"] = rank
            out[problem] = rows
        return out


def closing_comparison(
    names=tuple(CLOSING_PROBLEMS), *, runs=10, seed=0, tune_seed=100, tune_runs=None, episodes=None, n_jobs=-1
) -> ClosingComparison:
    """Pick each family's best member per problem on ``tune_seed`` (``tune_runs`` runs), then run
    every member on ``seed`` (``runs`` runs). ``episodes``: {problem: episodes} to override
    :data:`CLOSING_PROBLEMS`."""
    probs = tuple(names)
    tune_runs = runs if tune_runs is None else tune_runs
    eps = {p: (episodes or {}).get(p, CLOSING_PROBLEMS[p]["episodes"]) for p in probs}
    best, results, tuning = {}, {}, {}
    members = [m for family in FAMILIES.values() for m in family]
    for p in probs:
        tuning[p] = {
            m: closing_run(p, m, episodes=eps[p], runs=tune_runs, seed=tune_seed, n_jobs=n_jobs) for m in members
        }
        best[p] = {f: min(ms, key=lambda m: closing_score(tuning[p][m])) for f, ms in FAMILIES.items()}
        results[p] = {m: closing_run(p, m, episodes=eps[p], runs=runs, seed=seed, n_jobs=n_jobs) for m in members}
    return ClosingComparison(probs, eps, runs, seed, tune_seed, best, results, tuning)


SMOOTH = 5  # trailing mean of the per-episode panels


def fig_closing(comparison=None, *, members=None, **kwargs):
    """The closing comparison: for each problem (a row), each family's best member: steps per
    episode (trailing mean over 5 episodes, log scale), accumulated reward, and accumulated value
    updates (the cost, log scale). Mean of the runs, bands ±1 standard error. ``members``:
    {problem: {family: member}} to show other members than the best ones."""
    cmp = closing_comparison(**kwargs) if comparison is None else comparison
    rows = len(cmp.problems)
    fig, axes = new_figure(rows, 3, figsize=(14, 2.9 * rows + 0.8), squeeze=False)
    for i, problem in enumerate(cmp.problems):
        chosen = (members or {}).get(problem, cmp.best[problem])
        for family, colour in FAMILY_COLOURS.items():
            member = chosen[family]
            res = cmp.results[problem][member]
            x = np.arange(1, res.episodes + 1)
            label = f"{family}: {member}"
            for j, (data, smooth) in enumerate(
                (
                    (res.steps, SMOOTH),
                    (np.cumsum(res.reward, axis=1), 1),
                    (np.cumsum(res.updates, axis=1), 1),
                )
            ):
                d = plot._moving_average(np.asarray(data, dtype=float), smooth)
                mean, se = d.mean(axis=0), d.std(axis=0) / np.sqrt(res.runs)
                axes[i, j].plot(x, mean, color=colour, lw=1.5, label=label)
                axes[i, j].fill_between(x, mean - se, mean + se, color=colour, alpha=0.2, lw=0)
        shortest = closing_shortest(problem)
        axes[i, 0].axhline(shortest, color="black", ls=":", lw=1)
        low, high = axes[i, 0].get_ylim()
        if high > 10 * max(low, shortest):  # a log axis only where the steps span a decade
            axes[i, 0].set_yscale("log")
            axes[i, 0].set_ylabel("steps per episode\n(log scale)")
        else:
            axes[i, 0].set_ylabel("steps per episode")
        axes[i, 1].set_ylabel("accumulated reward")
        totals = {float(cmp.results[problem][chosen[f]].reward.sum(axis=1).mean()) for f in FAMILY_COLOURS}
        if len(totals) == 1:
            axes[i, 1].text(
                0.03,
                0.92,
                "every agent: the same reward in every episode",
                transform=axes[i, 1].transAxes,
                fontsize="x-small",
                va="top",
                color="#444444",
            )
        axes[i, 0].xaxis.set_major_locator(MaxNLocator(integer=True))
        axes[i, 2].set_yscale("log")
        axes[i, 2].set_ylabel("accumulated value\nupdates (log scale)")
        s = CLOSING_PROBLEMS[problem]
        axes[i, 0].set_title(
            f"{problem} (chapter {s['chapter']}; alpha={s['alpha']:g}, gamma={s['gamma']:g})",
            fontsize="medium",
            loc="left",
        )
        axes[i, 0].legend(
            fontsize="x-small",
            loc="upper right",
            title=f"trailing mean over {SMOOTH} episodes",
            title_fontsize="x-small",
        )
        for ax in axes[i]:
            ax.grid(True, alpha=0.3)
            ax.set_xlabel("episode")
    fig.suptitle(
        f"The best agent of each family on four problems (epsilon-greedy {EPSILON:g}; mean of {cmp.runs} runs, "
        f"bands ±1 standard error; dotted: the shortest path)",
        fontsize="medium",
    )
    return fig


def _closing_scale(cmp) -> str:
    episodes = ", ".join(f"{p} {e:,}" for p, e in cmp.episodes.items())
    return (
        f"{cmp.runs} runs per member and problem from seed {cmp.seed} (picked on seed {cmp.tune_seed}); "
        f"episodes: {episodes}"
    )


@findings(
    "closing",
    experiment=closing_comparison,
    scale=_closing_scale,
    reading=(
        "the course's own comparison (the thesis's conclusions have no experiment): each family's best member, "
        "epsilon-greedy 0.1, the settings the course used for each problem; registered under 'closing', "
        "no thesis figure"
    ),
)
def closing_findings(cmp) -> list:
    """The closing comparison against the conclusions the thesis drew in chapters 5-7."""
    s = cmp.summary()
    probs = list(cmp.problems)
    rows = []

    def rank_text(family):
        return ", ".join(f"{p} {s[p][family]['rank']}" for p in probs)

    first = [p for p in probs if s[p]["planning"]["rank"] == 1]
    rows.append(
        Finding(
            "model-based learning is more data-efficient than direct RL (chapter 7)",
            "fig. 7.4",
            f"planning's rank (1 = the most reward, then the fewest real steps): {rank_text('planning')}",
            yes("first on every problem")
            if len(first) == len(probs)
            else partly(f"first on {len(first)} of {len(probs)} problems")
            if first
            else no("never first"),
        )
    )

    def better(p, a, b):
        return closing_score(cmp.result(p, a)) < closing_score(cmp.result(p, b))

    wins = [p for p in probs if better(p, "trace", "one-step")]
    example = max(probs, key=lambda p: s[p]["one-step"]["total_steps"] - s[p]["trace"]["total_steps"])
    rows.append(
        Finding(
            "eligibility traces speed up learning over one-step methods (chapter 6)",
            "figs. 6.6, 7.4",
            f"the trace member beats the one-step member on {len(wins)} of {len(probs)} problems (on {example}: "
            f"{s[example]['trace']['total_steps']:,.0f} against {s[example]['one-step']['total_steps']:,.0f} "
            "real steps)",
            yes()
            if len(wins) == len(probs)
            else partly(f"not on {', '.join(p for p in probs if p not in wins)}")
            if wins
            else no(),
        )
    )

    hill = "delayed-reward-hill"
    sig = s[hill]["sigmoidal"]["rank"] if hill in s else None
    rows.append(
        Finding(
            "the sigmoidal credit assignment learns fastest when its lambda is steep enough (chapter 6)",
            "figs. 6.7-6.8, on the hill",
            f"the sigmoidal member's rank: {rank_text('sigmoidal')}",
            partly("the hill is not in this comparison")
            if sig is None
            else judge(sig == 1, otherwise=no("at this one setting (-1, 4); chapter 6 sweeps lambda and theta")),
        )
    )

    cliff = "thesis-cliff"
    if cliff in s:
        q, sarsa = (float(cmp.results[cliff][m].reward.sum(axis=1).mean()) for m in ("Q-learning", "SARSA"))
        episodes = cmp.episodes[cliff]
        rows.append(
            Finding(
                "SARSA earns more online reward than Q-learning on the cliff (chapter 5)",
                "fig. 5.2, 2,000 episodes",
                f"over the first {episodes:,} episodes: SARSA {sarsa:,.0f}, Q-learning {q:,.0f} total reward per run",
                judge(
                    sarsa > q,
                    otherwise=partly(
                        f"not at the thesis's scale: {episodes:,} episodes are too few (chapter 5 runs 2,000)"
                    )
                    if episodes < 2000
                    else no(),
                ),
            )
        )

    def per_step(p, family):
        return s[p][family]["total_updates"] / s[p][family]["total_steps"]

    above_one = all(per_step(p, "planning") > per_step(p, "one-step") for p in probs)
    above_trace = [p for p in probs if per_step(p, "planning") > per_step(p, "trace")]
    rows.append(
        Finding(
            "planning costs more computation per step (chapter 7)",
            "fig. 7.4, CPU time",
            "value updates per real step, planning against traces: "
            + ", ".join(f"{p} {per_step(p, 'planning'):.1f} against {per_step(p, 'trace'):.1f}" for p in probs),
            (
                yes()
                if len(above_trace) == len(probs)
                else partly("more than one-step learning; against traces, it depends on how long the traces grow")
            )
            if above_one
            else no("not even more than one-step learning"),
        )
    )
    return rows
