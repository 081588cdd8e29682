r"""Chapter 5 (thesis pp.44-46): off-policy against on-policy, SARSA against Q-learning on the cliff.

========  =========================================================================================
5.1       the thesis's cliff with the converged greedy paths of both learners (``fig_5_1``, from
          the experiment of fig 5.2)
5.2       SARSA against Q-learning with constant epsilon-greedy exploration, epsilon = 0.1
          (``cliff_experiment``, ``fig_5_2``)
5.3       the same with Max-Boltzmann exploration, epsilon = 0.6, T = 15 (``fig_5_3``)
========  =========================================================================================

and the chapter's other pieces: the hand-checkable toy (a cliff three cells wide, one episode of
each learner from a hand-set Q table: ``toy_cliff``, ``toy_episode``), the difference of the two
reference learners line by line (``onestep_difference``), the values each learner converges to
in expectation, by dynamic programming (``behaviour_values``, ``fig_fixed_point_paths``), the
falls read off the episode records (``falls``) and the robustness runs (``seed_batches``,
``sensitivity``).

Each figure's findings and verdicts (``cliff_path_findings``, ``cliff_reward_findings``,
``max_boltzmann_findings``) are registered with ``replication.findings``. Comparisons of the two
learners carry their evidence (``compared``: the 95 % Welch interval of a difference of per-run
values) and take their verdict from the rule (``by_rule``); the check of the course's own
addition (SARSA's dynamic-programming fixed point) is a finding of kind "course". The verdicts
are judged at the thesis's scale into the store (``rlbook figures --store``), which the chapter
shows with ``rl.figures.verdicts("5.2")``.

What the readings are and why (the extracted text lost digits; the notebook says the same):

* the abyss costs -100 and ends the episode ("-1" lost its zeros);
* the edge is 20 cells long ("2 discrete steps along the cliff edge"): ``thesis-cliff``;
* the moves slip backwards 2 % of the time (the slip vector was lost; the text says "close to
  deterministic", and any sideways slip would make the edge unsafe, against the finding);
* alpha = 0.2 and gamma = 0.99, the thesis's standard settings from section 3.2;
* fig 5.2 runs 2,000 episodes: its total-reward axis is scaled by 10^5 ("x 15"), which Q-learning
  reaches after about 1,500 episodes; fig 5.3 runs 400 episodes over 50 runs ("4 episodes",
  "5 times"; its total-reward axis is scaled by 10^4).

Everything these functions return is deterministic (seeded); CPU time is never used.
"""

from __future__ import annotations

import difflib
import inspect
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from matplotlib.ticker import FormatStrFormatter, LogLocator, MaxNLocator, NullFormatter

from .. import plot
from ..worlds import problems
from ..worlds.mdp import greedy_path
from . import new_figure, recipe
from .ch2 import cliff_comparison
from .replication import Exact, Finding, by_rule, compared, findings, no, partly, yes

__all__ = [
    "CLIFF_SETTINGS",
    "AGENT_COLOURS",
    "THESIS_EPSILON",
    "THESIS_MAX_BOLTZMANN",
    "EPISODES_5_2",
    "EPISODES_5_3",
    "RUNS_5",
    "cliff_world",
    "cliff_settings",
    "on_off_agents",
    "on_off_comparison",
    "falls",
    "path_steps",
    "path_counts",
    "path_label",
    "CliffExperiment",
    "cliff_experiment",
    "max_boltzmann_cliff",
    "fig_5_1",
    "fig_5_2",
    "fig_5_3",
    "TOY_CLIFF",
    "toy_cliff",
    "toy_q",
    "TOY_SEED",
    "toy_episode",
    "onestep_difference",
    "soft_policy",
    "behaviour_values",
    "fixed_point_paths",
    "fig_fixed_point_paths",
    "seed_batches",
    "sensitivity",
    "verdict_table",
    "lesson_epsilon_experiment",
    "lesson_boltzmann_experiment",
    "lesson_annealed_experiment",
]

#: The learning settings of each cliff: the thesis's standard settings (section 3.2: alpha = 0.2,
#: gamma = 0.99) on its own cliff, Sutton & Barto's (alpha = 0.5, gamma = 1) on theirs.
CLIFF_SETTINGS = {"thesis-cliff": dict(alpha=0.2, gamma=0.99), "sutton-cliff": dict(alpha=0.5, gamma=1.0)}

#: One colour per learner in every picture of the chapter. The thesis draws Q-learning red and
#: SARSA green, but here red is the abyss and green the goal, so: orange and purple.
AGENT_COLOURS = {"SARSA": "#5e3c99", "Q-learning": "#e66101"}

THESIS_EPSILON = 0.1  # figs 5.1-5.2: epsilon-greedy, constant
THESIS_MAX_BOLTZMANN = dict(epsilon=0.6, T=15.0)  # fig 5.3
EPISODES_5_2 = 2000  # the total-reward axis of fig 5.2 is scaled by 10^5
EPISODES_5_3 = 400  # "4 episodes"; the total-reward axis of fig 5.3 is scaled by 10^4
RUNS_5 = 50  # "5 times"


# =============================================================================================
# The worlds, the agents, the records
# =============================================================================================
def cliff_world(name="thesis-cliff", **overrides):
    """``problems.load(name, **overrides)`` for the chapter's two cliffs (e.g. ``slip=None``)."""
    return problems.load(name, **overrides)


def cliff_settings(world) -> dict:
    """alpha and gamma for ``world`` (by its problem name; the thesis's standard otherwise)."""
    name = getattr(world, "name", "")
    return dict(CLIFF_SETTINGS.get(name, CLIFF_SETTINGS["thesis-cliff"]))


def on_off_agents(explore, *, alpha, gamma) -> dict:
    """``{"SARSA": rl.Sarsa(...), "Q-learning": rl.QLearning(...)}`` with the same parameters."""
    from ..agents.onestep import QLearning, Sarsa

    return {
        "SARSA": Sarsa(alpha=alpha, gamma=gamma, explore=explore),
        "Q-learning": QLearning(alpha=alpha, gamma=gamma, explore=explore),
    }


def on_off_comparison(world=None, explore=None, *, alpha=None, gamma=None, episodes, runs, seed=0, n_jobs=1):
    """SARSA and Q-learning on ``world`` with the same strategy, parameters and per-run seeds.

    ``explore`` defaults to the thesis's epsilon-greedy (0.1); ``alpha`` and ``gamma`` to the
    world's settings (:data:`CLIFF_SETTINGS`). A constant epsilon-greedy strategy runs through
    chapter 2's ``cliff_comparison`` (the same experiment on another cliff); any other strategy
    through ``rl.compare`` directly. Returns a :class:`~rlbook.results.Comparison`.
    """
    from ..explore import EpsilonGreedy
    from ..run import compare

    world = cliff_world() if world is None else world
    explore = EpsilonGreedy(THESIS_EPSILON) if explore is None else explore
    settings = cliff_settings(world)
    alpha = settings["alpha"] if alpha is None else alpha
    gamma = settings["gamma"] if gamma is None else gamma
    if type(explore) is EpsilonGreedy and explore.decay == 1.0 and n_jobs == 1:
        return cliff_comparison(
            alpha=alpha, gamma=gamma, epsilon=explore.epsilon, episodes=episodes, runs=runs, seed=seed, world=world
        )
    agents = on_off_agents(explore, alpha=alpha, gamma=gamma)
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs)


def falls(world, res) -> np.ndarray:
    """How often the agent fell off the cliff in each episode: an array (runs, episodes).

    Read off the records, which hold every episode's steps and total reward. On the thesis's
    cliff (``A``: terminal abyss) an episode ends in the abyss or at the goal, so the reward of
    its last step says which (0 or 1 fall). On Sutton & Barto's (``C``: back to the start) every
    fall costs ``rewards.cliff`` instead of ``rewards.step``, so the total counts them. Needs a
    world whose ordinary moves and wall bumps cost the same (both cliffs do).
    """
    rw = world.rewards
    if rw.wall != rw.step:
        raise ValueError(f"falls() needs walls to cost what a step costs, got wall={rw.wall}, step={rw.step}")
    cells = set(world.text)
    steps = np.asarray(res.steps, dtype=np.float64)
    reward = np.asarray(res.reward, dtype=np.float64)
    truncated = np.asarray(res.truncated, dtype=bool)
    if "A" in cells and "C" not in cells:
        last = reward - (steps - 1) * rw.step  # the reward of the final step
        return (~truncated & np.isclose(last, rw.abyss)).astype(np.float64)
    if "C" in cells and "A" not in cells:
        rest = reward - np.where(truncated, steps * rw.step, (steps - 1) * rw.step + rw.goal)
        return np.round(rest / (rw.cliff - rw.step))
    raise ValueError(f"falls() needs a world with an abyss 'A' or a cliff 'C' (not both), got {world.name!r}")


def path_steps(world, Q) -> int:
    """Steps of the greedy path of ``Q`` from the start to the goal; -1 if it never gets there
    (it loops, or walks into the abyss)."""
    path = greedy_path(world, Q)
    return len(path) - 1 if world.kind_of(path[-1]) == "G" else -1


def path_counts(world, Qs) -> dict:
    """``{steps: runs}`` over a stack of Q tables (one per run), sorted; -1: no path to the goal."""
    return dict(sorted(Counter(path_steps(world, q) for q in Qs).items()))


def path_label(world, steps) -> str:
    """A greedy path length in words: which row of the map it walks along."""
    if steps < 0:
        return "no path to the goal"
    shortest = len(world.shortest_path()) - 1
    away = (steps - shortest) // 2
    if steps == shortest:
        return f"{steps} steps (the edge)"
    if (steps - shortest) % 2 == 0 and away == world.shape[0] - 2:
        return f"{steps} steps (the top row)"
    if (steps - shortest) % 2 == 0 and away < world.shape[0] - 2:
        return f"{steps} steps ({away} row{'s' if away > 1 else ''} up)"
    return f"{steps} steps (a detour)"


# =============================================================================================
# Figs 5.1-5.3: the experiment and its figures
# =============================================================================================
@dataclass
class CliffExperiment:
    """SARSA against Q-learning on one cliff with one strategy: the comparison, the falls per
    episode and (when asked for) the share of runs whose greedy path is a shortest path after
    each checkpoint episode."""

    world: object
    explore: object
    alpha: float
    gamma: float
    comparison: object
    falls: dict
    checkpoints: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    optimal: dict = field(default_factory=dict)  # name -> (runs, len(checkpoints)) bool

    @property
    def names(self) -> list:
        return list(self.comparison.names())

    @property
    def runs(self) -> int:
        return int(next(iter(self.comparison.items()))[1].runs)

    @property
    def episodes(self) -> int:
        return int(next(iter(self.comparison.items()))[1].episodes)

    @property
    def shortest(self) -> int:
        return len(self.world.shortest_path()) - 1

    def first_optimal(self, name) -> np.ndarray:
        """Per run, the first checkpoint from which on the greedy path stays a shortest path
        (NaN if it is not one at the last checkpoint)."""
        ok = self.optimal[name]
        out = np.full(ok.shape[0], np.nan)
        for r, row in enumerate(ok):
            if row[-1]:
                bad = np.flatnonzero(~row)
                out[r] = self.checkpoints[bad[-1] + 1] if bad.size else self.checkpoints[0]
        return out

    def summary(self) -> dict:
        """Per agent: total reward (mean and standard error over the runs), falls per episode
        (all, first 100, last 100 episodes), mean steps of the last 100 episodes, greedy paths."""
        out = {}
        for name, res in self.comparison.items():
            total = res.reward.sum(axis=1)
            f = self.falls[name]
            head = min(100, res.episodes)
            out[name] = dict(
                total_reward=float(total.mean()),
                total_reward_se=float(total.std() / np.sqrt(res.runs)),
                falls_per_episode=float(f.mean()),
                falls_first_100=float(f[:, :head].mean()),
                falls_last_100=float(f[:, -head:].mean()),
                steps_last_100=float(res.steps[:, -head:].mean()),
                paths=path_counts(self.world, res.Q),
            )
        return out


def cliff_experiment(
    world=None, explore=None, *, alpha=None, gamma=None, episodes=EPISODES_5_2, runs=RUNS_5, seed=0, every=0, n_jobs=1
) -> CliffExperiment:
    """Run SARSA and Q-learning (``on_off_comparison``) and read the falls off the records.

    ``every`` > 0 also reruns both learners for ``every``, ``2 * every``, ... episodes from the
    same seeds (run r's first k episodes do not depend on how many follow) and records, for every
    run, whether its greedy path is a shortest path at each of those checkpoints: how fast each
    learner's *policy* converges, which the behaviour (and so the records) does not show while it
    keeps exploring. That costs about ``episodes / (2 * every)`` times the run itself.
    """
    from ..explore import EpsilonGreedy
    from ..run import run

    world = cliff_world() if world is None else world
    explore = EpsilonGreedy(THESIS_EPSILON) if explore is None else explore
    settings = cliff_settings(world)
    alpha = settings["alpha"] if alpha is None else alpha
    gamma = settings["gamma"] if gamma is None else gamma
    cmp = on_off_comparison(
        world, explore, alpha=alpha, gamma=gamma, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs
    )
    exp = CliffExperiment(world, explore, alpha, gamma, cmp, {name: falls(world, res) for name, res in cmp.items()})
    if every:
        exp.checkpoints = np.arange(every, episodes + 1, every, dtype=np.int64)
        shortest = exp.shortest
        agents = on_off_agents(explore, alpha=alpha, gamma=gamma)
        for name, agent in agents.items():
            ok = np.zeros((runs, exp.checkpoints.size), dtype=bool)
            for j, k in enumerate(exp.checkpoints):
                Q = (
                    cmp[name].Q
                    if k == episodes
                    else run(world, agent, episodes=int(k), runs=runs, seed=seed, n_jobs=n_jobs).Q
                )
                ok[:, j] = [path_steps(world, q) == shortest for q in Q]
            exp.optimal[name] = ok
    return exp


def max_boltzmann_cliff(world=None, *, episodes=EPISODES_5_3, runs=RUNS_5, seed=0, every=None, n_jobs=1):
    """Fig 5.3's experiment: :func:`cliff_experiment` with Max-Boltzmann (epsilon = 0.6, T = 15) and
    greedy-path checkpoints every ``every`` episodes (default: a sixteenth of ``episodes``, 25 for
    the thesis's 400, so that a smaller scale keeps the same number of checkpoints)."""
    from ..explore import MaxBoltzmann

    every = max(1, episodes // 16) if every is None else every
    return cliff_experiment(
        world, MaxBoltzmann(**THESIS_MAX_BOLTZMANN), episodes=episodes, runs=runs, seed=seed, every=every, n_jobs=n_jobs
    )


def _strategy_text(explore) -> str:
    params = explore.get_params() if hasattr(explore, "get_params") else {}
    kind = type(explore).__name__
    if kind == "EpsilonGreedy":
        return f"epsilon-greedy, epsilon={params.get('epsilon', 0):g}" + (
            f" (decay {params['decay']:g})" if params.get("decay", 1.0) != 1.0 else ""
        )
    if kind == "MaxBoltzmann":
        return f"Max-Boltzmann, epsilon={params.get('epsilon', 0):g}, T={params.get('T', 0):g}"
    return repr(explore)


def _offset_line(ax, world, path, dy, colour, label):
    rc = world.coords[np.asarray(path, dtype=np.int64)].astype(float)
    ax.plot(rc[:, 1], rc[:, 0] + dy, "-", color=colour, lw=2.6, alpha=0.9, zorder=5, label=label)
    ax.plot(rc[[0, -1], 1], rc[[0, -1], 0] + dy, "o", color=colour, ms=5, zorder=5)


@recipe("5.1")
def fig_5_1(experiment=None, *, run=0, **kwargs):
    """Fig 5.1: the thesis's cliff and the greedy paths the two learners converge to (orange:
    Q-learning, purple: SARSA; the thesis's red and green), with how many runs end on each path."""
    exp = cliff_experiment(**kwargs) if experiment is None else experiment
    world = exp.world
    fig, (top, bottom) = new_figure(2, 1, figsize=(10, 5.6), height_ratios=(1.1, 1))
    plot.maze(world, ax=top, legend=True)
    for name, dy in (("Q-learning", 0.1), ("SARSA", -0.1)):
        path = greedy_path(world, exp.comparison[name].Q[run])
        steps = path_steps(world, exp.comparison[name].Q[run])
        what = f"{steps} steps" if steps > 0 else "never reaches the goal"
        _offset_line(top, world, path, dy, AGENT_COLOURS[name], f"{name}, run {run}: {what}")
    top.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2, frameon=False, fontsize="small")
    summary = exp.summary()
    kinds = sorted({k for s in summary.values() for k in s["paths"]}, key=lambda k: (k < 0, k))
    x = np.arange(len(kinds))
    width = 0.38
    for i, name in enumerate(("Q-learning", "SARSA")):
        counts = [summary[name]["paths"].get(k, 0) for k in kinds]
        bars = bottom.bar(x + (i - 0.5) * width, counts, width, color=AGENT_COLOURS[name], label=name)
        bottom.bar_label(bars, fontsize="small")
    bottom.set_xticks(x, [path_label(world, k).replace(" (", "\n(") for k in kinds], fontsize="small")
    runs = exp.comparison[exp.names[0]].runs
    bottom.set_ylabel(f"runs (of {runs})")
    bottom.set_xlabel("greedy path after the last episode")
    bottom.legend(fontsize="small")
    bottom.margins(y=0.18)
    episodes = exp.comparison[exp.names[0]].episodes
    fig.suptitle(
        f"Fig 5.1: the converged greedy paths on {world.name} after {episodes} episodes "
        f"({_strategy_text(exp.explore)}, alpha={exp.alpha:g}, gamma={exp.gamma:g})",
        fontsize="medium",
    )
    return fig


def _trailing_mean(data, window):
    """Per run (rows), the trailing mean over ``window`` episodes (fewer at the start)."""
    c = np.cumsum(data, axis=1)
    out = c.copy()
    out[:, window:] = c[:, window:] - c[:, :-window]
    return out / np.minimum(np.arange(1, data.shape[1] + 1), window)


def _band(ax, x, data, colour, *, step=None, alpha=0.2):
    """The mean of ``data`` (runs, points) over the runs as a line's band: its 95 % interval
    (``rl.stats.band``), drawn only from at least ``rl.stats.MIN_BAND_RUNS`` runs. Returns the mean."""
    from ..stats import MIN_BAND_RUNS, band

    data = np.asarray(data, dtype=np.float64)
    mean = data.mean(axis=0)
    if data.shape[0] >= MIN_BAND_RUNS:
        _, low, high = band(data)
        ax.fill_between(x, low, high, color=colour, alpha=alpha, lw=0, **({"step": step} if step else {}))
    return mean


def _curves_figure(exp, title, last, smooth):
    """Reward, accumulated reward, falls; steps, accumulated updates, and ``last`` ("run": one
    run's reward over the last 100 episodes; "policy": the share of runs on a shortest path)."""
    from ..stats import band_label

    fig, grid = new_figure(2, 3, figsize=(14, 7.2))
    axes = list(grid.ravel())
    names = ("Q-learning", "SARSA")
    curves = {name: exp.comparison[name].curves() for name in names}
    colours = [AGENT_COLOURS[n] for n in names]
    episodes = exp.comparison[names[0]].episodes
    runs = exp.comparison[names[0]].runs
    shortest = exp.shortest
    # The first episodes cost hundreds: clip the reward panel just below where the curves settle
    # (the panel says how much it clips).
    settled = min(
        float(_trailing_mean(exp.comparison[n].reward.astype(float), smooth).mean(axis=0)[episodes // 10 :].min())
        for n in names
    )
    floor = 10.0 * np.floor(min(-(shortest + 1) * 5.0, 1.1 * settled) / 10.0)
    plot.learning_curves(
        curves,
        axes=[axes[0], axes[1], axes[3], axes[4]],
        panels=("reward", "cum_reward", "steps", "cum_updates"),
        smooth=smooth,
        colors=colours,
        log=("steps",),
        ylim={"reward": (floor, 5)},
    )
    for legend in list(fig.legends):
        legend.remove()
    optimum = float(exp.world.rewards.goal + (shortest - 1) * exp.world.rewards.step)
    axes[0].axhline(optimum, color="black", ls=":", lw=1, label=f"shortest path ({shortest} steps): {optimum:g}")
    axes[0].legend(fontsize="x-small", loc="center right")
    axes[3].axhline(shortest, color="black", ls=":", lw=1)
    axes[3].annotate(
        f"shortest path, {shortest} steps",
        (episodes, shortest),
        xytext=(0, 3),
        textcoords="offset points",
        ha="right",
        va="bottom",
        fontsize="x-small",
    )
    axes[3].yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axes[3].yaxis.set_major_formatter(FormatStrFormatter("%g"))
    axes[3].yaxis.set_minor_formatter(NullFormatter())
    ax = axes[2]
    drawn = []
    for name in names:
        x = np.arange(1, episodes + 1)
        mean = _band(ax, x, _trailing_mean(exp.falls[name], smooth), AGENT_COLOURS[name])
        ax.plot(x, mean, color=AGENT_COLOURS[name], lw=1.4)
        drawn.append((x, mean, AGENT_COLOURS[name]))
    ax.set_title("Falls off the cliff per episode", fontsize="medium")
    ax.set_xlabel("episode")
    ax.set_ylabel("falls per episode (mean of runs)")
    # On Sutton & Barto's cliff a new agent falls a dozen times an episode: scale the panel to the
    # episodes after the first few windows, and say what that clips.
    skip = min(3 * smooth, episodes // 4)
    later = max(float(m[skip:].max()) for _, m, _ in drawn)
    highest = max(float(m.max()) for _, m, _ in drawn)
    if highest > 1.5 * max(later, 1.0):
        ax.set_ylim(0.0, 1.15 * later)
        ax.text(
            0.98,
            0.97,
            f"clipped at {1.15 * later:.2g}: the first episodes reach {highest:.3g}",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize="x-small",
            color="#444444",
        )
    else:
        ax.set_ylim(bottom=0)
    ax.grid(True, alpha=0.3)
    ax = axes[5]
    if last == "policy" and exp.optimal:
        for name in names:
            colour = AGENT_COLOURS[name]
            share = _band(ax, exp.checkpoints, exp.optimal[name], colour, step="post")  # 1 or 0 per run
            ax.step(exp.checkpoints, share, where="post", color=colour, lw=1.6)
        ax.set_title(f"Greedy path is a shortest path ({shortest} steps)", fontsize="medium")
        ax.set_xlabel(f"episode (checked every {exp.checkpoints[0]} episodes)")
        ax.set_ylabel(f"share of the {runs} runs")
        ax.set_ylim(-0.03, 1.03)
    else:
        tail = min(100, episodes)
        x = np.arange(episodes - tail + 1, episodes + 1)
        for name, marker in zip(names, ("o", "s")):
            ax.plot(x, exp.comparison[name].reward[0, -tail:], marker, ms=3, color=AGENT_COLOURS[name])
        ax.set_title(f"Run 0 alone, its last {tail} episodes", fontsize="medium")
        ax.set_xlabel("episode")
        ax.set_ylabel("reward per episode (one run)")
    ax.grid(True, alpha=0.3)
    handles = [axes[1].lines[i] for i in range(len(names))]
    fig.legend(
        handles,
        list(names),
        loc="outside lower center",
        ncol=2,
        frameon=False,
        title=f"per-episode panels: trailing mean over {smooth} episodes; {band_label(runs)}",
    )
    fig.suptitle(title, fontsize="medium")
    return fig


@recipe("5.2")
def fig_5_2(experiment=None, *, smooth=20, **kwargs):
    """Fig 5.2: SARSA against Q-learning on the thesis's cliff with constant epsilon-greedy
    exploration: reward, falls, steps and value updates per episode and accumulated."""
    exp = cliff_experiment(**kwargs) if experiment is None else experiment
    title = (
        f"Fig 5.2: SARSA against Q-learning on {exp.world.name}, {_strategy_text(exp.explore)} "
        f"(alpha={exp.alpha:g}, gamma={exp.gamma:g}); value updates stand in for the thesis's CPU time"
    )
    return _curves_figure(exp, title, "run", smooth)


@recipe("5.3")
def fig_5_3(experiment=None, *, smooth=20, **kwargs):
    """Fig 5.3: the same with Max-Boltzmann exploration (epsilon = 0.6, T = 15), 400 episodes,
    50 runs, and the share of runs whose greedy path is the shortest one, checkpoint by checkpoint."""
    if experiment is None:
        from ..explore import MaxBoltzmann

        options = dict(explore=MaxBoltzmann(**THESIS_MAX_BOLTZMANN), episodes=EPISODES_5_3, every=25) | kwargs
        experiment = cliff_experiment(**options)
    exp = experiment
    title = (
        f"Fig 5.3: SARSA against Q-learning on {exp.world.name}, {_strategy_text(exp.explore)} "
        f"(alpha={exp.alpha:g}, gamma={exp.gamma:g}); value updates stand in for the thesis's CPU time"
    )
    return _curves_figure(exp, title, "policy", smooth)


# =============================================================================================
# The hand-checkable toy: a cliff three cells wide
# =============================================================================================
#: Two rows, three columns: the start S, the abyss A (terminal, -100) and the goal G (terminal,
#: +1) along the bottom, three free cells above them. Deterministic moves, the standard reward.
TOY_CLIFF = """
...
SAG
"""

#: A seed whose first four draws make the toy's epsilon-greedy (0.2) agent go N, E (greedy) and
#: then explore S, into the abyss (see ``toy_episode``).
TOY_SEED = 20


def toy_cliff():
    """The toy cliff as a grid world (6 states: 0-2 the top row, 3 S, 4 A, 5 G)."""
    from ..worlds.grid import GridWorld
    from ..worlds.rewards import Rewards

    return GridWorld.from_text(TOY_CLIFF, actions=4, rewards=Rewards.standard(), name="toy-cliff")


def toy_q() -> np.ndarray:
    """The toy's hand-set action values, as if learnt for a while (rows: states, columns N E S W)."""
    return np.array(
        [
            [-4.0, -1.0, -3.0, -4.0],  # 0, above S: E is best
            [-2.0, 0.0, -20.0, -3.0],  # 1, above the abyss: E is best; S (into A) has cost before
            [-1.0, -2.0, 1.0, -2.0],  # 2, above G: S (into G, +1) is best
            [-3.0, -30.0, -4.0, -4.0],  # 3, S: N is best; E falls into A
            [0.0, 0.0, 0.0, 0.0],  # 4, A (terminal)
            [0.0, 0.0, 0.0, 0.0],  # 5, G (terminal)
        ]
    )


def toy_episode(agent, Q=None, *, seed=TOY_SEED, world=None) -> tuple:
    """One episode of ``agent``'s reference episode function (``rl.Sarsa``, ``rl.QLearning``) on
    the toy cliff, from the table ``Q`` (default :func:`toy_q`) and ``np.random.default_rng(seed)``.

    Returns ``(Q_after, changes)``: the table after the episode and the list of the entries the
    episode moved, ``(state, action, before, after)`` in state order. This is the library's own
    learner code (the function ``rl.run`` calls on the reference backend), not a copy of it.
    """
    from ..agents.loop import Context
    from ..parts import entry
    from ..workers import new_control

    world = toy_cliff() if world is None else world
    mdp = world.to_mdp()
    Q0 = toy_q() if Q is None else np.asarray(Q, dtype=np.float64)
    Q_run = Q0.tolist()
    ctx = Context(
        0,
        np.zeros(len(agent.EPISODE_RECORDS)),
        np.zeros((0, len(agent.STEP_RECORDS))),
        np.zeros(len(agent.STEP_RECORDS), dtype=np.int64),
        np.zeros(len(agent.STEP_RECORDS), dtype=bool),
        new_control(1),
    )
    episode = entry(agent).reference["episode"]
    episode(
        mdp.tables(as_lists=True),
        agent.workspace(mdp),
        agent.explore.workspace(mdp),
        Q_run,
        np.random.default_rng(seed),
        ctx,
    )
    Q1 = np.array(Q_run)
    changes = [(int(s), int(a), float(Q0[s, a]), float(Q1[s, a])) for s, a in np.argwhere(Q1 != Q0)]
    return Q1, changes


def onestep_difference() -> list:
    """Everything in which the reference SARSA and Q-learning differ: their targets and their
    ``TARGET_READS_NEXT_ACTION`` flags (a unified diff, as ``difflib`` writes it); both run
    ``one_step_episode``."""
    from ..agents import onestep

    def learner(target, cls):
        flag = f"{cls.__name__}.TARGET_READS_NEXT_ACTION = {cls.TARGET_READS_NEXT_ACTION}"
        return inspect.getsource(target).splitlines() + ["", flag]

    a = learner(onestep.sarsa_target, onestep.Sarsa)
    b = learner(onestep.qlearning_target, onestep.QLearning)
    return list(difflib.unified_diff(a, b, "SARSA", "Q-learning", n=1, lineterm=""))


# =============================================================================================
# What each learner converges to, in expectation (dynamic programming)
# =============================================================================================
def soft_policy(Q, explore=None) -> np.ndarray:
    """The probabilities (S, A) with which ``explore`` picks each action given ``Q``.

    ``None`` or ``rl.Greedy()``: greedy (ties shared evenly); ``rl.EpsilonGreedy(e)``:
    ``(1 - e)`` on the greedy actions plus ``e / A`` on every action; ``rl.MaxBoltzmann(e, T)``:
    ``(1 - e)`` greedy plus ``e`` times the Boltzmann distribution ``exp(Q / T)`` (thesis sec.
    4.3.3). Schedules (``decay``) are ignored: the strategy at its start value.
    """
    Q = np.asarray(Q, dtype=np.float64)
    best = Q.max(axis=1, keepdims=True)
    ties = Q == best
    greedy = ties / ties.sum(axis=1, keepdims=True)
    kind = type(explore).__name__
    if explore is None or kind == "Greedy":
        return greedy
    if kind == "EpsilonGreedy":
        return (1.0 - explore.epsilon) * greedy + explore.epsilon / Q.shape[1]
    if kind == "MaxBoltzmann":
        w = np.exp((Q - best) / explore.T)
        return (1.0 - explore.epsilon) * greedy + explore.epsilon * w / w.sum(axis=1, keepdims=True)
    if kind == "Uniform":
        return np.full_like(Q, 1.0 / Q.shape[1])
    raise ValueError(f"explore must be None, Greedy, Uniform, EpsilonGreedy or MaxBoltzmann, got {explore!r}")


def behaviour_values(world, explore=None, *, gamma, residual=1e-9, max_sweeps=20000) -> np.ndarray:
    """The action values SARSA converges to, in expectation, when it behaves with ``explore``.

    SARSA's target r + gamma Q(s', a') averages, over the next action, to
    r + gamma sum_a' pi(a'|s') Q(s', a') with pi the strategy's own distribution given Q
    (:func:`soft_policy`). The values that this leaves unchanged on average solve

        Q(s, a) = sum_s' P(s'|s, a) [R + gamma sum_a' pi_Q(a'|s') Q(s', a')]

    and are found here by sweeping that equation (with ``q_from_v``) until nothing moves by more
    than ``residual``. ``explore=None`` (greedy) gives the Bellman optimality equation: Q*, what
    Q-learning converges to whatever it follows. For epsilon-greedy the solution is the value of
    the best epsilon-greedy policy. Returns Q (S, A); terminal rows are 0.
    """
    from ..dp import as_mdp, q_from_v

    mdp = as_mdp(world)
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    for _ in range(max_sweeps):
        V = (soft_policy(Q, explore) * Q).sum(axis=1)
        V[mdp.terminal] = 0.0
        new = q_from_v(mdp, V, gamma)
        new[mdp.terminal] = 0.0
        change = float(np.abs(new - Q).max())
        Q = new
        if change < residual:
            return Q
    raise RuntimeError(f"behaviour_values did not converge within max_sweeps={max_sweeps} (last change {change:g})")


def fixed_point_paths(world, epsilons, *, gamma=None, T=None) -> dict:
    """For each epsilon, the greedy path length of the values SARSA converges to in expectation
    (:func:`behaviour_values`) with epsilon-greedy (``T=None``) or Max-Boltzmann(epsilon, T), and
    Q-learning's (epsilon does not matter: Q*). Returns ``{"epsilon": [...], "SARSA": [...],
    "Q-learning": steps}``."""
    from ..explore import EpsilonGreedy, MaxBoltzmann

    gamma = cliff_settings(world)["gamma"] if gamma is None else gamma
    steps = []
    for e in epsilons:
        explore = EpsilonGreedy(float(e)) if T is None else MaxBoltzmann(float(e), T)
        steps.append(path_steps(world, behaviour_values(world, explore, gamma=gamma)))
    q_star = path_steps(world, behaviour_values(world, None, gamma=gamma))
    return {"epsilon": [float(e) for e in epsilons], "SARSA": steps, "Q-learning": q_star}


def fig_fixed_point_paths(data, *, marks=(THESIS_EPSILON,)):
    """The greedy path length SARSA converges to against epsilon, one line per world (``data``:
    ``{world name: fixed_point_paths(...)}``), with Q-learning's for comparison."""
    fig, ax = new_figure(figsize=(7.5, 3.4))
    styles = iter(("-", "--", "-.", ":"))
    for name, d in data.items():
        style = next(styles)
        eps = np.asarray(d["epsilon"])
        ax.step(eps, d["SARSA"], where="post", color=AGENT_COLOURS["SARSA"], ls=style, lw=1.6, label=f"SARSA, {name}")
        ax.axhline(
            d["Q-learning"],
            color=AGENT_COLOURS["Q-learning"],
            ls=style,
            lw=1.2,
            label=f"Q-learning, {name} (any epsilon)",
        )
    for m in marks:
        ax.axvline(m, color="gray", lw=0.8, ls=":")
    ax.set_xscale("symlog", linthresh=0.01)
    ax.set_xlim(0.0, max(max(d["epsilon"]) for d in data.values()))
    ax.set_xlabel("epsilon of the epsilon-greedy behaviour (linear below 0.01, log above)")
    ax.set_ylabel("greedy path (steps)")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_title("The path each learner converges to in expectation (dynamic programming)", fontsize="medium")
    ax.legend(fontsize="x-small", ncol=2, loc="upper left")
    ax.grid(True, alpha=0.3)
    ax.margins(y=0.25)
    return fig


# =============================================================================================
# Robustness and sensitivity
# =============================================================================================
def seed_batches(world=None, explore=None, *, seeds=(1, 2, 3, 4, 5), runs=20, episodes=EPISODES_5_2, n_jobs=1):
    """The experiment again for several independent batches of runs (seeds): per seed, the
    :meth:`CliffExperiment.summary` of each learner. Returns ``{seed: summary}``."""
    return {
        seed: cliff_experiment(world, explore, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs).summary()
        for seed in seeds
    }


def sensitivity(readings: dict, *, explore=None, episodes=EPISODES_5_2, runs=20, seed=0, n_jobs=1) -> dict:
    """The experiment under other readings: ``readings`` maps a label to ``(world, overrides)``
    with overrides of alpha/gamma (a dict). Returns ``{label: summary}``."""
    out = {}
    for label, (world, overrides) in readings.items():
        exp = cliff_experiment(world, explore, episodes=episodes, runs=runs, seed=seed, n_jobs=n_jobs, **overrides)
        out[label] = exp.summary()
    return out


def verdict_table(rows) -> str:
    """A plain-text table of verdicts: rows of ``(finding, thesis, here, verdict)``, with the
    widths fitted to the text (long cells wrap at 46 characters)."""
    import textwrap

    header = ("finding", "thesis", "here", "reproduced")
    widths = (30, 30, 46, 46)
    lines = []
    for row in (header, *rows):
        cells = [textwrap.wrap(str(c), w) or [""] for c, w in zip(row, widths)]
        height = max(len(c) for c in cells)
        for i in range(height):
            lines.append(" | ".join((c[i] if i < len(c) else "").ljust(w) for c, w in zip(cells, widths)).rstrip())
        lines.append("-+-".join("-" * w for w in widths))
    return "\n".join(lines[:-1])


# =============================================================================================
# Findings and verdicts (figures/replication.py): the chapter's tables and the replication report
# =============================================================================================
_READING_5_2 = (
    "the abyss costs -100, the edge is 20 cells long, moves slip backwards 2 % of the time, alpha = 0.2, "
    "gamma = 0.99; 2,000 episodes (the total-reward axis is scaled by 10^5) and 50 runs (fig 5.3's count)"
)
_READING_5_3 = (
    "as for fig 5.2, with Max-Boltzmann (epsilon = 0.6, T = 15); '4 episodes' and '5 times' read as 400 "
    "episodes and 50 runs; the greedy path is checked at 16 checkpoints"
)


def _share(count, total) -> str:
    return f"{count} of {total} runs"


def _runs_text(exp) -> str:
    return f"after episode {exp.episodes:,}"


def _falls_why(first, later, head, tail) -> str:
    """What the two comparisons of the falls say, in words."""
    words = {"yes": "less often", "no": "more often", "not shown": "level within the interval"}
    return (f"Q-learning falls {words[first.level]} over the first {head} episodes and "
            f"{words[later.level]} over the last {tail}")  # fmt: skip


def _interval_verdict(iv, low, high, *, inside, below, above) -> object:
    """The rule for a claimed range of one learner's value: yes when the 95 % interval ``iv`` lies
    inside [low, high], no when it lies wholly outside, otherwise not shown at this scale."""
    from .replication import not_shown

    if low <= iv.low and iv.high <= high:
        return yes(inside)
    if iv.high < low:
        return no(below)
    if iv.low > high:
        return no(above)
    return not_shown(f"the interval [{iv.low:.3g}, {iv.high:.3g}] reaches past {low:g}-{high:g}")


@findings(
    "5.1", experiment=cliff_experiment, thesis_scale=dict(runs=RUNS_5, episodes=EPISODES_5_2), reading=_READING_5_2
)
def cliff_path_findings(exp) -> list:
    """Fig 5.1: the greedy paths both learners converge to under epsilon-greedy (each run's path
    after the last episode, 1 or 0 per run), and (the course's check) whether SARSA's is the path
    of its fixed point by dynamic programming."""
    runs, shortest = exp.runs, exp.shortest
    steps = {name: np.array([path_steps(exp.world, q) for q in exp.comparison[name].Q]) for name in exp.names}
    s_paths, q_paths = (
        path_counts(exp.world, exp.comparison["SARSA"].Q),
        path_counts(exp.world, exp.comparison["Q-learning"].Q),
    )
    on_edge = {name: (v == shortest).astype(float) for name, v in steps.items()}
    away = {name: (v > shortest).astype(float) for name, v in steps.items()}
    q_edge, s_away = int(on_edge["Q-learning"].sum()), int(away["SARSA"].sum())
    loops = int((steps["SARSA"] < 0).sum())
    fixed = path_steps(exp.world, behaviour_values(exp.world, exp.explore, gamma=exp.gamma))
    s_fixed = int((steps["SARSA"] == fixed).sum())
    when = _runs_text(exp)
    edge = compared("Q-learning", on_edge["Q-learning"], "SARSA", on_edge["SARSA"], expect="higher",
                    metric="share of runs whose greedy path is the edge", episodes=when)  # fmt: skip
    off = compared("SARSA", away["SARSA"], "Q-learning", away["Q-learning"], expect="higher",
                   metric="share of runs whose greedy path is longer than the edge", episodes=when)  # fmt: skip
    if s_fixed >= 0.9 * runs:
        dp = yes(f"in {s_fixed} of {runs} runs")
    elif s_fixed:
        dp = partly(f"in {s_fixed} of {runs} runs only")
    else:
        dp = no("SARSA ends on its fixed point's path in no run")
    return [
        Finding(
            "Q-learning converges to the path along the edge",
            "red path on the edge (fig 5.1)",
            f"the {shortest}-step edge path in {_share(q_edge, runs)} (SARSA: "
            f"{_share(int(on_edge['SARSA'].sum()), runs)})",
            by_rule(edge),
            evidence=edge,
        ),
        Finding(
            "SARSA converges to a path away from the edge",
            "green path further from the edge",
            f"a longer path in {_share(s_away, runs)}: {s_paths} (steps: runs; -1: no path to the goal); "
            f"Q-learning {q_paths}",
            by_rule(off, why=f"{loops} SARSA run(s) still loop" if loops else ""),
            evidence=off,
        ),
        Finding(
            "SARSA's path is its dynamic-programming fixed point",
            "-",
            f"eq. 5.1 at {_strategy_text(exp.explore)} gives {path_label(exp.world, fixed)}; "
            f"SARSA ends there in {_share(s_fixed, runs)}",
            dp,
            kind="course",
            evidence=Exact(
                {"fixed point's path (steps)": fixed, "SARSA runs ending on it": s_fixed, "runs": runs},
                against="eq. 5.1 solved by dynamic programming",
            ),  # fmt: skip
        ),
    ]


@findings(
    "5.2", experiment=cliff_experiment, thesis_scale=dict(runs=RUNS_5, episodes=EPISODES_5_2), reading=_READING_5_2
)
def cliff_reward_findings(exp) -> list:
    """Fig 5.2: what learning costs under epsilon-greedy: SARSA earns more online, Q-learning
    falls about every other episode, its reward swings, and it walks (and updates) less."""
    from ..stats import interval

    s_res, q_res = exp.comparison["SARSA"], exp.comparison["Q-learning"]
    episodes = exp.episodes
    every = f"episodes 1-{episodes:,}, total"
    tail = min(100, episodes)
    last = f"episodes {episodes - tail + 1:,}-{episodes:,}"
    epsilon = float(getattr(exp.explore, "epsilon", THESIS_EPSILON))
    edge = exp.shortest - 3  # abyss cells along the edge: the shortest path goes up, along and down
    edge_fall = 1 - (1 - epsilon / exp.world.n_actions) ** edge
    reward = compared("SARSA", s_res.reward.sum(axis=1), "Q-learning", q_res.reward.sum(axis=1), expect="higher",
                      metric="total reward", episodes=every)  # fmt: skip
    q_falls = exp.falls["Q-learning"][:, -tail:].mean(axis=1)  # one share per run
    s_falls = exp.falls["SARSA"][:, -tail:].mean(axis=1)
    iv = interval(q_falls)
    falls_verdict = _interval_verdict(iv, 0.3, 0.6, inside="about one episode in two or three",
                                      below="it falls less often", above="it falls more often")  # fmt: skip
    # a swing: within one run, some of the last episodes end in a fall and most of the others do not
    mixed = (q_falls > 0.2) & (q_falls < 0.8)
    n_mixed = int(mixed.sum())
    if n_mixed == exp.runs:
        swings = yes(f"in every one of the {exp.runs} runs")
    elif n_mixed >= 0.9 * exp.runs:
        swings = partly(f"in {n_mixed} of {exp.runs} runs")
    else:
        swings = no(f"in only {n_mixed} of {exp.runs} runs")
    r0 = np.asarray(q_res.reward[0, -tail:])
    fell = r0 <= exp.world.rewards.abyss / 2.5  # a fall costs the abyss's -100; a walk a few dozen steps

    def near(x):
        return f"{int(x.size)} near {np.median(x):.0f}" if x.size else "none"

    updates = compared("Q-learning", q_res.updates.sum(axis=1), "SARSA", s_res.updates.sum(axis=1), expect="lower",
                       metric="value updates (the stand-in for CPU time)", episodes=every)  # fmt: skip
    s_total, q_total = float(s_res.reward.sum(axis=1).mean()), float(q_res.reward.sum(axis=1).mean())
    return [
        Finding(
            "SARSA earns more reward online",
            "staying off the edge pays (caption of fig 5.2)",
            f"total reward per run {s_total:,.0f} against Q-learning's {q_total:,.0f}",
            by_rule(reward),
            evidence=reward,
        ),
        Finding(
            "Q-learning falls about every other episode",
            "p. 45",
            f"{iv.mean:.2f} falls per episode over the last {tail} [{iv.low:.2f}, {iv.high:.2f}] (an edge walker: "
            f"{edge_fall:.2f}); SARSA {s_falls.mean():.3f}",
            falls_verdict,
            reading="'about every other episode' read as 0.3 to 0.6 falls per episode",
            evidence=Exact(
                {
                    "falls per episode (mean of runs)": iv.mean,
                    "95 % interval, low": iv.low,
                    "95 % interval, high": iv.high,
                    "runs": iv.n,
                },
                against=f"0.3-0.6; an edge walker at epsilon {epsilon:g} falls {edge_fall:.2f}",
            ),  # fmt: skip
        ),
        Finding(
            "Q-learning's reward swings between the best path and a fall",
            "reward per episode, fig 5.2",
            f"runs whose last {tail} episodes mix walks and falls (20-80 % falls): {n_mixed} of {exp.runs}; "
            f"run 0: {near(r0[~fell])}, {near(r0[fell])}",
            swings,
            evidence=Exact({"runs that swing": n_mixed, "runs": exp.runs}, against=f"20-80 % falls in {last}"),
        ),
        Finding(
            "Q-learning always walks a shorter path",
            "total CPU time, fig 5.2",
            f"value updates per run {float(q_res.updates.sum(axis=1).mean()):,.0f} against "
            f"{float(s_res.updates.sum(axis=1).mean()):,.0f}; steps per episode, last {tail}: "
            f"{float(q_res.steps[:, -tail:].mean()):.1f} against {float(s_res.steps[:, -tail:].mean()):.1f}",
            by_rule(updates, why="as value updates, not CPU time"),
            evidence=updates,
        ),
    ]


@findings(
    "5.3",
    experiment=max_boltzmann_cliff,
    thesis_scale=dict(runs=RUNS_5, episodes=EPISODES_5_3),
    reading=_READING_5_3,
)
def max_boltzmann_findings(exp) -> list:
    """Fig 5.3: with Max-Boltzmann exploration Q-learning's policy converges first, it earns at
    least as much, and it falls no more often."""
    from ..stats import interval

    s_res, q_res = exp.comparison["SARSA"], exp.comparison["Q-learning"]
    runs, shortest, episodes = exp.runs, exp.shortest, exp.episodes
    never = int(exp.checkpoints[-1]) + int(exp.checkpoints[0])  # "never": one checkpoint past the last
    q_first, s_first = exp.first_optimal("Q-learning"), exp.first_optimal("SARSA")
    q_at = np.where(np.isfinite(q_first), q_first, never)
    s_at = np.where(np.isfinite(s_first), s_first, never)
    metric = f"episode from which the greedy path stays the edge path (never: {never})"
    checked = f"checkpoints every {int(exp.checkpoints[0])} episodes to {int(exp.checkpoints[-1]):,}"

    def reach(first):
        done = int(np.isfinite(first).sum())
        if not done:
            return f"in none of the {runs} runs"
        return f"from episode {np.nanmedian(first):.0f} (median) in {_share(done, runs)}"

    faster = compared("Q-learning", q_at, "SARSA", s_at, expect="lower", metric=metric, episodes=checked)
    every = f"episodes 1-{episodes:,}, total"
    reward = compared("Q-learning", q_res.reward.sum(axis=1), "SARSA", s_res.reward.sum(axis=1), expect="higher",
                      metric="total reward", episodes=every)  # fmt: skip
    head, tail = min(100, episodes), min(100, episodes)
    f_head = compared("Q-learning", exp.falls["Q-learning"][:, :head].mean(axis=1), "SARSA",
                      exp.falls["SARSA"][:, :head].mean(axis=1), expect="lower", metric="falls per episode",
                      episodes=f"episodes 1-{head}")  # fmt: skip
    f_tail = compared("Q-learning", exp.falls["Q-learning"][:, -tail:].mean(axis=1), "SARSA",
                      exp.falls["SARSA"][:, -tail:].mean(axis=1), expect="lower", metric="falls per episode",
                      episodes=f"episodes {episodes - tail + 1}-{episodes}")  # fmt: skip
    q_tail = interval(exp.falls["Q-learning"][:, -tail:].mean(axis=1))
    stop = 0.05
    if q_tail.high <= stop:
        stops = yes(f"at most {q_tail.high:.3f} falls per episode (95 % interval)")
    elif q_tail.low > stop:
        stops = no(f"it keeps falling: at least {q_tail.low:.3f} per episode (95 % interval)")
    else:
        from .replication import not_shown

        stops = not_shown(f"the interval [{q_tail.low:.3f}, {q_tail.high:.3f}] reaches past {stop:g}")
    slower = compared("SARSA", s_at, "Q-learning", q_at, expect="higher", metric=metric, episodes=checked)
    fixed = path_steps(exp.world, behaviour_values(exp.world, exp.explore, gamma=exp.gamma))
    s_total, q_total = float(s_res.reward.sum(axis=1).mean()), float(q_res.reward.sum(axis=1).mean())
    falls_q, falls_s = exp.falls["Q-learning"], exp.falls["SARSA"]
    return [
        Finding(
            "Q-learning converges faster to the optimal policy",
            "p. 45; fig 5.3",
            f"{shortest}-step edge path for good {reach(q_first)}; SARSA {reach(s_first)}",
            by_rule(faster),
            evidence=faster,
        ),
        Finding(
            "Q-learning earns at least as much: the picture turns",
            "fig 5.3, total reward",
            f"total reward per run {q_total:,.0f} against SARSA's {s_total:,.0f}",
            by_rule(reward, why="the sign of the gap of fig 5.2 flips" if reward.level == "yes" else ""),
            evidence=reward,
        ),
        Finding(
            "Q-learning falls no more often, not even at first",
            "p. 45",
            f"falls per episode, first {head}: {falls_q[:, :head].mean():.3f} against {falls_s[:, :head].mean():.3f}; "
            f"last {tail}: {falls_q[:, -tail:].mean():.3f} against {falls_s[:, -tail:].mean():.3f}",
            by_rule(f_head, f_tail, why=_falls_why(f_head, f_tail, head, tail)),
            reading="'no more often' judged as 'less often': an interval cannot show that two rates are equal",
            evidence=(f_head, f_tail),
        ),
        Finding(
            "After a while Q-learning stops falling",
            "caption of fig 5.3",
            f"{q_tail.mean:.3f} falls per episode over the last {tail} [{q_tail.low:.3f}, {q_tail.high:.3f}]",
            stops,
            reading=f"'stops falling' read as at most {stop:g} falls per episode over the last {tail}",
            evidence=Exact(
                {
                    "falls per episode (mean of runs)": q_tail.mean,
                    "95 % interval, low": q_tail.low,
                    "95 % interval, high": q_tail.high,
                    "runs": q_tail.n,
                },
                against=f"at most {stop:g}",
            ),  # fmt: skip
        ),
        Finding(
            "SARSA's values stay suboptimal longer (35 episodes)",
            "p. 46",
            f"SARSA reaches the edge path for good {reach(s_first)}; "
            f"its fixed point (eq. 5.1) under this strategy is {fixed} steps",
            by_rule(
                slower,
                why=f"on this cliff for ever: SARSA's fixed point is {fixed} steps"
                if fixed != shortest and slower.level == "yes"
                else "",
            ),  # fmt: skip
            evidence=slower,
        ),
    ]


# =============================================================================================
# The lesson's scale (chapters/05-on-off-policy.ipynb): the experiments above at the sizes the
# chapter runs, which are the library's business (``rlbook.scale.sized``: fewer where only the
# reference backend runs). At full size these are the thesis's scale, the verdicts' scale.
# =============================================================================================
def lesson_epsilon_experiment(world=None):
    """Figs 5.1-5.2: :func:`cliff_experiment` with epsilon-greedy 0.1, 50 runs of 2,000 episodes,
    seed 0 (5 runs of 300 episodes on the reference backend alone)."""
    from ..explore import EpsilonGreedy
    from ..scale import sized

    return cliff_experiment(
        world,
        EpsilonGreedy(THESIS_EPSILON),
        episodes=sized(EPISODES_5_2, light=300),
        runs=sized(RUNS_5, light=5),
        seed=0,
    )


def lesson_boltzmann_experiment(world=None):
    """Fig 5.3: :func:`cliff_experiment` with Max-Boltzmann (0.6, 15), 50 runs of 400 episodes, the
    greedy paths checked every 25 episodes, seed 0 (5 runs of 100 episodes, every 10, on the
    reference backend alone)."""
    from ..explore import MaxBoltzmann
    from ..scale import sized

    mb = MaxBoltzmann(THESIS_MAX_BOLTZMANN["epsilon"], THESIS_MAX_BOLTZMANN["T"])
    return cliff_experiment(
        world,
        mb,
        episodes=sized(EPISODES_5_3, light=100),
        runs=sized(RUNS_5, light=5),
        seed=0,
        every=sized(25, light=10),
        n_jobs=2,
    )


def lesson_annealed_experiment(world=None):
    """Section 6: :func:`cliff_experiment` with epsilon-greedy 0.1 decaying by 0.995 an episode,
    50 runs of 2,000 episodes, seed 0 (5 runs of 300 episodes on the reference backend alone)."""
    from ..explore import EpsilonGreedy
    from ..scale import sized

    return cliff_experiment(
        world,
        EpsilonGreedy(THESIS_EPSILON, decay=0.995),
        episodes=sized(EPISODES_5_2, light=300),
        runs=sized(RUNS_5, light=5),
        seed=0,
    )


# -- Sutton & Barto's figs 6.3 and 6.5 (kind "book"): Expected SARSA and the maximisation bias ------
EXPECTED_SARSA_SETTINGS = dict(alphas=(0.1, 0.5, 1.0), epsilon=0.1, episodes=100, runs=30)


@dataclass
class ExpectedSarsaExperiment:
    """Per alpha and learner, each run's mean reward per episode over the episodes run."""

    reward: dict
    alphas: tuple
    runs: int
    episodes: int


def expected_sarsa_experiment(runs=None, episodes=None, *, seed=0, **settings) -> ExpectedSarsaExperiment:
    """Sutton & Barto's fig 6.3 (interim performance): SARSA, Expected SARSA and Q-learning on
    their cliff walk, epsilon-greedy 0.1, the mean reward per episode of the first 100 episodes."""
    from ..agents.onestep import ExpectedSarsa, QLearning, Sarsa
    from ..explore import EpsilonGreedy
    from ..run import run

    s = {**EXPECTED_SARSA_SETTINGS, **settings}
    runs = s["runs"] if runs is None else runs
    episodes = s["episodes"] if episodes is None else episodes
    world = problems.load("sutton-cliff")
    reward = {}
    for alpha in s["alphas"]:
        for L in (Sarsa, ExpectedSarsa, QLearning):
            agent = L(alpha=alpha, gamma=1.0, explore=EpsilonGreedy(s["epsilon"]))
            res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
            reward[alpha, L.__name__] = res.reward.mean(axis=1)
    return ExpectedSarsaExperiment(reward, tuple(s["alphas"]), runs, episodes)


@findings(
    "S&B 6.3",
    experiment=expected_sarsa_experiment,
    thesis_scale=dict(runs=EXPECTED_SARSA_SETTINGS["runs"], episodes=EXPECTED_SARSA_SETTINGS["episodes"]),
    reading="the book's interim measure (the first 100 episodes) at three of its alphas; it averages 50,000 runs",
)
def expected_sarsa_findings(exp) -> list:
    """Fig 6.3's claim that Expected SARSA does better than SARSA, most of all at a large alpha."""
    evidence = tuple(
        compared(
            f"Expected SARSA, alpha {alpha:g}",
            exp.reward[alpha, "ExpectedSarsa"],
            f"SARSA, alpha {alpha:g}",
            exp.reward[alpha, "Sarsa"],
            expect="higher",
            metric="mean reward per episode",
            episodes=f"episodes 1-{exp.episodes}",
        )
        for alpha in exp.alphas
    )
    means = "; ".join(
        f"alpha {a:g}: {exp.reward[a, 'ExpectedSarsa'].mean():.1f} against {exp.reward[a, 'Sarsa'].mean():.1f}"
        for a in exp.alphas
    )
    return [
        Finding(
            "Expected SARSA collects more reward than SARSA on the cliff, for every alpha",
            "fig. 6.3",
            "mean reward per episode, Expected SARSA against SARSA: " + means,
            by_rule(*evidence),
            kind="book",
            evidence=evidence,
        )
    ]


MAX_BIAS_SETTINGS = dict(alpha=0.1, epsilon=0.1, episodes=300, runs=200)


@dataclass
class MaxBiasExperiment:
    """Per learner, each run's share of the first ``early`` episodes that went left from A, and
    the same per episode (means over runs)."""

    left: dict
    curve: dict
    runs: int
    episodes: int
    early: int


def max_bias_experiment(runs=None, episodes=None, *, seed=0, early=20, **settings) -> MaxBiasExperiment:
    """Sutton & Barto's fig 6.5 on their MDP (``sutton-max-bias``): how often Q-learning and Double
    Q-learning go left from A, epsilon-greedy 0.1, alpha 0.1."""
    from ..agents.onestep import DoubleQLearning, QLearning
    from ..explore import EpsilonGreedy
    from ..run import run

    s = {**MAX_BIAS_SETTINGS, **settings}
    runs = s["runs"] if runs is None else runs
    episodes = s["episodes"] if episodes is None else episodes
    world = problems.load("sutton-max-bias")
    left, curve = {}, {}
    for L in (QLearning, DoubleQLearning):
        res = run(
            world,
            L(alpha=s["alpha"], gamma=1.0, explore=EpsilonGreedy(s["epsilon"])),
            episodes=episodes,
            runs=runs,
            seed=seed,
        )
        went_left = res.steps == 2  # left takes two steps (A, then B), right one
        left[L.__name__] = went_left[:, :early].mean(axis=1)
        curve[L.__name__] = went_left.mean(axis=0)
    return MaxBiasExperiment(left, curve, runs, episodes, early)


@findings(
    "S&B 6.5",
    experiment=max_bias_experiment,
    thesis_scale=dict(runs=MAX_BIAS_SETTINGS["runs"], episodes=MAX_BIAS_SETTINGS["episodes"]),
    reading="every state has 10 actions here (one action count per MDP): in A, 9 of them go right, so "
    "exploration goes left with probability 0.01, not the book's 0.05",
)
def max_bias_findings(exp) -> list:
    """Fig 6.5's claim: Q-learning goes left far more often than Double Q-learning at first."""
    evidence = compared(
        "Q-learning",
        exp.left["QLearning"],
        "Double Q-learning",
        exp.left["DoubleQLearning"],
        expect="higher",
        metric="share of episodes that went left",
        episodes=f"episodes 1-{exp.early}",
    )
    return [
        Finding(
            "Q-learning goes left from A much more often than Double Q-learning in the early episodes",
            "fig. 6.5",
            f"left in the first {exp.early} episodes: Q-learning {exp.left['QLearning'].mean():.0%}, "
            f"Double Q-learning {exp.left['DoubleQLearning'].mean():.0%} ({exp.runs} runs); the optimum is 1 %",
            by_rule(evidence),
            kind="book",
            evidence=evidence,
        )
    ]
