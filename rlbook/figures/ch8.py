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
conclusions the thesis drew in its chapters 5-7: the chapter's verdict table. Its rows are course
checks (the course's own experiment; chapters 5-7 judge the claims on the thesis's figures), each
judged by the rule on one value per run: the total reward, or the total real steps on a problem
where every run earns the same reward.

Everything these functions return is deterministic (seeded); CPU time is never used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.ticker import MaxNLocator

from .. import plot
from ..scale import sized
from ..worlds import problems
from . import new_figure
from .ch7 import _and, _ruled
from .replication import Finding, _num, compared, findings, not_shown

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
    names=tuple(CLOSING_PROBLEMS), *, runs=None, seed=0, tune_seed=100, tune_runs=None, episodes=None, n_jobs=-1
) -> ClosingComparison:
    """Pick each family's best member per problem on ``tune_seed`` (``tune_runs`` runs), then run
    every member on ``seed`` (``runs`` runs; None: 10, or 2 where only the reference backend runs).
    ``episodes``: {problem: episodes} to override :data:`CLOSING_PROBLEMS`."""
    runs = sized(10, light=2) if runs is None else runs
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
    episode (trailing mean over 5 episodes, log scale), accumulated reward (accumulated real steps
    where every agent earns the same reward in every episode, as on the Dyna maze: there the reward
    lines would lie on top of each other), and accumulated value updates (the cost, log scale).
    Mean of the runs; bands: 95 % intervals of the mean (``rl.stats.band``), none from fewer than
    5 runs. ``members``: {problem: {family: member}} to show other members than the best ones."""
    from ..stats import MIN_BAND_RUNS, band, band_label

    cmp = closing_comparison(**kwargs) if comparison is None else comparison
    rows = len(cmp.problems)
    fig, axes = new_figure(rows, 3, figsize=(14, 2.9 * rows + 0.8), squeeze=False)
    for i, problem in enumerate(cmp.problems):
        chosen = (members or {}).get(problem, cmp.best[problem])
        rewards = np.concatenate([cmp.results[problem][chosen[f]].reward for f in FAMILY_COLOURS])
        same_reward = bool(np.all(rewards == rewards.flat[0]))
        for family, colour in FAMILY_COLOURS.items():
            member = chosen[family]
            res = cmp.results[problem][member]
            x = np.arange(1, res.episodes + 1)
            label = f"{family}: {member}"
            middle = res.steps if same_reward else res.reward
            for j, (data, smooth) in enumerate(
                (
                    (res.steps, SMOOTH),
                    (np.cumsum(middle, axis=1), 1),
                    (np.cumsum(res.updates, axis=1), 1),
                )
            ):
                d = plot._moving_average(np.asarray(data, dtype=float), smooth)
                if res.runs >= MIN_BAND_RUNS:
                    mean, low, high = band(d)
                    axes[i, j].fill_between(x, low, high, color=colour, alpha=0.2, lw=0)
                else:
                    mean = d.mean(axis=0)
                axes[i, j].plot(x, mean, color=colour, lw=1.5, label=label)
        shortest = closing_shortest(problem)
        axes[i, 0].axhline(shortest, color="black", ls=":", lw=1)
        low, high = axes[i, 0].get_ylim()
        if high > 10 * max(low, shortest):  # a log axis only where the steps span a decade
            axes[i, 0].set_yscale("log")
            axes[i, 0].set_ylabel("steps per episode\n(log scale)")
        else:
            axes[i, 0].set_ylabel("steps per episode")
        if same_reward:
            axes[i, 1].set_ylabel("accumulated real steps")
            axes[i, 1].text(
                0.03,
                0.92,
                f"every agent earns {float(rewards.flat[0]):g} per episode:\nreal steps instead of the reward",
                transform=axes[i, 1].transAxes,
                fontsize="x-small",
                va="top",
                color="#444444",
            )
        else:
            axes[i, 1].set_ylabel("accumulated reward")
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
        f"{band_label(cmp.runs)}; dotted: the shortest path)",
        fontsize="medium",
    )
    return fig


def _closing_scale(cmp) -> str:
    episodes = ", ".join(f"{p} {e:,}" for p, e in cmp.episodes.items())
    return (
        f"{cmp.runs} runs per member and problem from seed {cmp.seed} (picked on seed {cmp.tune_seed}); "
        f"episodes: {episodes}"
    )


def _closing_metric(cmp, problem):
    """What data efficiency is measured in on ``problem``: the total reward per run (higher is
    better), or the total real steps (lower) where every run of every family earns the same reward
    (the goal-only reward of the Dyna maze)."""
    totals = np.concatenate([cmp.result(problem, f).reward.sum(axis=1) for f in FAMILIES])
    if np.all(totals == totals[0]):
        return "total real steps", "lower", lambda res: res.steps.sum(axis=1)
    return "total reward", "higher", lambda res: res.reward.sum(axis=1)


def _against(cmp, problem, a, b):
    """The evidence that family ``a``'s best member learns more from its data than ``b``'s on
    ``problem`` (:func:`_closing_metric`)."""
    metric, expect, value = _closing_metric(cmp, problem)
    return compared(
        f"{a} ({cmp.best[problem][a]}), {problem}",
        value(cmp.result(problem, a)),
        f"{b} ({cmp.best[problem][b]})",
        value(cmp.result(problem, b)),
        expect=expect,
        metric=metric,
        episodes=f"episodes 1-{cmp.episodes[problem]:,}",
    )


def _decided(evidence, probs) -> str:
    """ "sutton-dyna-maze 1 of 3, maze-15x15 3 of 3": per problem, the comparisons decided the
    thesis's way."""
    out = []
    for p in probs:
        here = [e for e in evidence if e.a.endswith(f", {p}")]
        if here:
            out.append(f"{p} {sum(e.level == 'yes' for e in here)} of {len(here)}")
    return ", ".join(out)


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
    """The closing comparison against the conclusions the thesis drew in chapters 5-7. Each row is
    a course check (kind "course": the course's own experiment re-tests claims that chapters 5-7
    judge on the thesis's figures), judged by the rule (:func:`by_rule`) on one value per run:
    the total reward, or the total real steps where every run earns the same reward."""
    s = cmp.summary()
    probs = list(cmp.problems)
    rows = []

    def rank_text(family):
        return ", ".join(f"{p} {s[p][family]['rank']}" for p in probs)

    direct = [f for f in FAMILIES if f != "planning"]
    evidence = [_against(cmp, p, "planning", f) for p in probs for f in direct]
    rows.append(
        Finding(
            "model-based learning is more data-efficient than direct RL (chapter 7)",
            "fig. 7.4",
            f"planning against the {len(direct)} direct families, comparisons decided its way per problem: "
            f"{_decided(evidence, probs)} (its rank, 1 = the most reward, then the fewest real steps: "
            f"{rank_text('planning')})",
            _ruled(evidence, yes="ahead of every direct family on every problem"),
            kind="course",
            evidence=tuple(evidence),
        )
    )

    evidence = [_against(cmp, p, "trace", "one-step") for p in probs]
    rows.append(
        Finding(
            "eligibility traces speed up learning over one-step methods (chapter 6)",
            "figs. 6.6, 7.4",
            "the trace member against the one-step member: "
            + ", ".join(
                f"{p} {'+' if e.difference.mean > 0 else ''}{_num(e.difference.mean)} {e.metric.replace('total ', '')}"
                for p, e in zip(probs, evidence)
            ),
            _ruled(
                evidence,
                partly="ahead on "
                + _and(p for p, e in zip(probs, evidence) if e.level == "yes")
                + "; not told apart on "
                + _and(p for p, e in zip(probs, evidence) if e.level == "not shown")
                if all(e.level != "no" for e in evidence)
                else None,
            ),
            kind="course",
            evidence=tuple(evidence),
        )
    )

    hill = "delayed-reward-hill"
    if hill in s:
        evidence = [_against(cmp, hill, "sigmoidal", f) for f in FAMILIES if f != "sigmoidal"]
        verdict = _ruled(
            evidence,
            not_shown=f"on the hill no interval excludes 0 at {cmp.runs} runs, at this one setting (-1, 4); "
            "chapter 6 sweeps lambda and theta",
            no="at this one setting (-1, 4); chapter 6 sweeps lambda and theta",
        )
    else:
        evidence, verdict = [], not_shown("the hill is not in this comparison")
    rows.append(
        Finding(
            "the sigmoidal credit assignment learns fastest when its lambda is steep enough (chapter 6)",
            "figs. 6.7-6.8, on the hill",
            f"the sigmoidal member's rank: {rank_text('sigmoidal')}",
            verdict,
            kind="course",
            evidence=tuple(evidence),
        )
    )

    cliff = "thesis-cliff"
    if cliff in s:
        res = cmp.results[cliff]
        q, sarsa = (res[m].reward.sum(axis=1) for m in ("Q-learning", "SARSA"))
        episodes = cmp.episodes[cliff]
        e = compared("SARSA", sarsa, "Q-learning", q, expect="higher", metric="total reward",
                     episodes=f"episodes 1-{episodes:,}")  # fmt: skip
        rows.append(
            Finding(
                "SARSA earns more online reward than Q-learning on the cliff (chapter 5)",
                "fig. 5.2, 2,000 episodes",
                f"over the first {episodes:,} episodes: SARSA {sarsa.mean():,.0f}, Q-learning {q.mean():,.0f} "
                "total reward per run",
                _ruled(
                    (e,),
                    no=f"SARSA earns less over these {episodes:,} episodes (chapter 5 judges 2,000)",
                    not_shown=f"the interval includes 0 over these {episodes:,} episodes (chapter 5 judges 2,000)",
                ),
                kind="course",
                evidence=e,
            )
        )

    def per_step(res):
        return res.updates.sum(axis=1) / res.steps.sum(axis=1)

    evidence = [
        compared(
            f"planning ({cmp.best[p]['planning']}), {p}",
            per_step(cmp.result(p, "planning")),
            f"{f} ({cmp.best[p][f]})",
            per_step(cmp.result(p, f)),
            expect="higher",
            metric="value updates per real step",
            episodes=f"episodes 1-{cmp.episodes[p]:,}",
        )  # fmt: skip
        for p in probs
        for f in ("one-step", "trace")
    ]

    def mean_per_step(p, family):
        return s[p][family]["total_updates"] / s[p][family]["total_steps"]

    rows.append(
        Finding(
            "planning costs more computation per step (chapter 7)",
            "fig. 7.4, CPU time",
            "value updates per real step, planning against traces: "
            + ", ".join(
                f"{p} {mean_per_step(p, 'planning'):.1f} against {mean_per_step(p, 'trace'):.1f}" for p in probs
            )
            + " (counted in value updates; CPU time is not judged)",
            _ruled(
                evidence,
                partly="more than one-step learning everywhere; against traces, only on "
                + _and(p for p in probs if any(e.level == "yes" and e.a.endswith(p) for e in evidence[1::2]))
                + ": it depends on how long the traces grow"
                if all(e.level == "yes" for e in evidence[0::2])
                else None,
            ),
            kind="course",
            evidence=tuple(evidence),
        )
    )
    return rows
