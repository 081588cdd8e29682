r"""Chapter 4 (thesis pp.30-43): exploration. The recipes of its figures and the experiments behind them.

========  =========================================================================================
4.1       the 15x15 maze of the exploration tests (``fig_4_1``)
4.2-4.4   the epsilon sweep: learning curves, totals against epsilon, the spread over the runs
          (``epsilon_sweep``)
4.5       exp(Q/T) across the Q range of the standard and the binary reward (``fig_4_5``)
4.6       the Boltzmann temperature sweep on the same maze (``temperature_sweep``)
4.7-4.8   the hidden-goal task and its temperature sweep (``hidden_goal_paths``, ``hidden_goal_sweep``)
4.9       Max-Boltzmann against Boltzmann and epsilon-greedy (``max_boltzmann_comparison``)
4.10      directed exploration on the tougher hidden-goal task (``directed_comparison``)
4.11      the random 100x100 maze (``large_maze_comparison``; thesis scale by default)
========  =========================================================================================

and the chapter's other pieces: Wiering's learning-rate annealing against a constant alpha
(``annealing_comparison``), the epsilon sweep on other mazes (``epsilon_robustness``), the
directed strategies' switch and discount (``switch_sensitivity``), expected steps by dynamic
programming (``expected_steps``) and the hidden-goal measures (``found_goal``, ``exploits_goal``).

Each figure's findings (the thesis's claims, what we measure, a verdict computed from the numbers)
are registered with ``replication.findings`` at the end of this module: ``exploration_maze_findings``
(4.1), ``epsilon_findings`` (4.2-4.4, from an ``EpsilonStudy``: the sweep and its goal-1 check),
``boltzmann_scale_findings`` (4.5), ``temperature_findings`` (4.6, from a ``TemperatureStudy``),
``hidden_goal_task_findings`` (4.7), ``hidden_goal_findings`` (4.8), ``max_boltzmann_findings`` (4.9),
``directed_findings`` (4.10) and ``large_maze_findings`` (4.11), plus ``annealing_findings`` (section
4.1, no figure). ``figures.verdicts("4.3", data)`` shows them as the chapter's table, and
``rlbook figures --all`` at the thesis's scale.

Readings of the extracted text (the notebook says the same, next to each figure):

* **the goal reward.** Chapter 4 runs "the standard reward function": a step costs -1, and the goal
  pays "1", a number that may have lost its zeros like the hidden goal's "1[00]". We read it as
  **100** (``CH4_GOAL``). With a goal worth 1 and Q starting at 0 every value stays below its
  start, so a greedy agent explores every untried pair by itself and no epsilon > 0 pays: none of
  figs 4.2-4.4's findings appear (``epsilon_sweep(goal=1)`` shows it). With 100 the found path's
  values rise above the untried pairs' 0, greedy agents stick to the first path they found, and
  both findings (an interior optimum, erratic runs at tiny epsilon) appear;
* the thesis's **standard settings**, alpha = 0.2 and gamma = 0.99, for every learner (``q_agent``);
* **1000 episodes, 100 runs** for the epsilon sweep (the text: "ran over 1[000] episodes 1[00]
  times for each parameter value"); the chapter runs fewer runs and says so;
* the **directed strategies** switch from exploring (greedy on Q_exp) to exploiting (greedy on Q)
  after ``explore_episodes`` episodes (the library's reading of a rule the text never states); the
  legends "Freq4 c", "Freq6 c5", "F5 c5" are read as 400, 600 and 500 exploring episodes with
  c = 5, and error-based exploration's reward as (Q_new - Q_old) / c.

Everything these functions return is deterministic (seeded). CPU time is never used: a one-step
learner makes one value update per step, so the update count (= the step count) is the cost.
Experiments are cached for the session (``functools.cache``): a chapter's panel or a second
figure asks for the same run and gets it at once. Call ``clear_cache()`` to drop them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

from .. import dp, plot
from ..agents.onestep import QLearning
from ..explore import Boltzmann, EpsilonGreedy, ErrorBased, FrequencyBased, Greedy, MaxBoltzmann, RecencyBased
from ..run import compare, run
from ..scale import sized
from ..worlds import problems
from ..worlds.mdp import greedy_path, policy_path
from ..worlds.rewards import Rewards
from . import colours, new_figure, recipe
from .replication import Exact, Finding, VerdictTable, by_rule, compared, findings, judge, no, not_shown, yes

__all__ = [
    "CH4_GOAL",
    "CH4_ALPHA",
    "CH4_GAMMA",
    "CH4_EPSILONS",
    "CH4_TEMPERATURES",
    "HIDDEN_TEMPERATURES",
    "ch4_world",
    "q_agent",
    "Sweep",
    "epsilon_sweep",
    "temperature_sweep",
    "hidden_goal_sweep",
    "epsilon_robustness",
    "LITERAL_EPSILONS",
    "REFERENCE_EPSILONS",
    "LITERAL_TEMPERATURES",
    "EpsilonStudy",
    "epsilon_study",
    "TemperatureStudy",
    "temperature_study",
    "expected_steps",
    "fastest_policy",
    "found_goal",
    "exploits_goal",
    "hidden_goal_paths",
    "path_reward",
    "boltzmann_probabilities",
    "MAX_BOLTZMANN_AGENTS",
    "max_boltzmann_comparison",
    "DIRECTED_AGENTS",
    "directed_comparison",
    "switch_sensitivity",
    "LARGE_MAZE_AGENTS",
    "large_maze_comparison",
    "annealing_comparison",
    "clear_cache",
    "fig_4_1",
    "fig_4_2",
    "fig_4_3",
    "fig_4_4",
    "fig_4_5",
    "fig_4_6",
    "fig_4_7",
    "fig_4_8",
    "fig_4_9",
    "fig_4_10",
    "fig_4_11",
    "fig_annealing",
    "fig_switch_sensitivity",
    "exploration_maze_findings",
    "epsilon_findings",
    "boltzmann_scale_findings",
    "temperature_findings",
    "hidden_goal_task_findings",
    "hidden_goal_findings",
    "max_boltzmann_findings",
    "directed_findings",
    "large_maze_findings",
    "annealing_findings",
    "annealing_verdicts",
    "hidden_goal_first_look",
]

CH4_GOAL = 100.0  # the goal reward of the standard reward, as chapter 4 reads it (see the docstring)
CH4_ALPHA, CH4_GAMMA = 0.2, 0.99  # the thesis's standard settings (section 3.3)
THESIS_EPSILONS = tuple(round(0.1 * k, 1) for k in range(11))  # "11 different sizes of epsilon"
CH4_EPSILONS = (0.0, 0.01, 0.02, 0.05) + THESIS_EPSILONS[1:]  # plus small values, where the optimum is
CH4_TEMPERATURES = (0.1, 0.3, 1.0, 3.0, 10.0, 30.0)
HIDDEN_TEMPERATURES = (0.1, 0.3, 1.0, 2.0, 3.0, 5.0, 10.0, 15.0, 20.0, 30.0, 100.0)

#: Every transition costs 1 step: value iteration on it gives minus the expected number of steps.
_STEP_COUNT = Rewards(
    goal=-1.0, subgoal=-1.0, step=-1.0, obstacle=-1.0, wall=-1.0, abyss=-1.0, cliff=-1.0, gradient=0.0
)


#: The sizes chapter 4's lesson runs its experiments at: (with numba, without it) per size argument.
#: The functions' own defaults stay the thesis's scale (the verdict store's).
LESSON_SIZES = {
    "hidden_goal_first_look": dict(episodes=(1000, 300), runs=(40, 10)),
    "annealing_comparison": dict(runs=(20, 5), episodes=(500, 200)),
    "epsilon_study": dict(runs=(30, 3), episodes=(1000, 200), literal_runs=(20, 3)),
    "hidden_goal_sweep": dict(runs=(40, 5), episodes=(1000, 300)),
    "max_boltzmann_comparison": dict(runs=(20, 3), episodes=(1000, 200)),
    "directed_comparison": dict(runs=(12, 3), episodes=(1500, 700)),
}


def lesson(function, **kwargs):
    """``function(**kwargs)`` at the lesson's sizes (:data:`LESSON_SIZES`, lighter where numba is
    missing; see :func:`rlbook.scale.sized`); a size given in ``kwargs`` wins."""
    sizes = {k: sized(full, light=light) for k, (full, light) in LESSON_SIZES[function.__name__].items()}
    return function(**{**sizes, **kwargs})


def clear_cache():
    """Forget every experiment run so far in this session."""
    for fn in (_sweep, _comparison, _switch, _robustness):
        fn.cache_clear()


# =============================================================================================
# Worlds, agents and measures
# =============================================================================================
def ch4_world(problem="maze-15x15", *, goal=CH4_GOAL, seed=None, **overrides):
    """A problem of the library with the goal reward read as ``goal`` (``None``: the library's own).

    ``ch4_world()`` is the maze of figs 4.1-4.6 and 4.9 with the standard reward and a goal of 100;
    ``ch4_world("hidden-goal")`` the task of figs 4.7-4.8 (its goal is 100 already)."""
    if goal is not None:
        overrides["rewards"] = {"goal": float(goal)}
    if seed is not None:
        overrides["seed"] = seed
    return problems.load(problem, **overrides)


def q_agent(explore, **params):
    """One-step Q-learning with the thesis's standard settings (alpha = 0.2, gamma = 0.99)."""
    return QLearning(**({"alpha": CH4_ALPHA, "gamma": CH4_GAMMA} | params), explore=explore)


def _reachable(world):
    """The world with every free cell the start cannot reach walled in (dynamic programming with
    gamma = 1 needs every state to reach a terminal), and per state of ``world`` its state in the
    new world (-1: walled in)."""
    mdp = world.to_mdp()
    seen = np.zeros(world.n_states, dtype=bool)
    todo = list(world.start_states)
    seen[todo] = True
    while todo:
        s = todo.pop()
        if mdp.terminal[s]:
            continue
        for a in range(mdp.n_actions):
            for k in range(mdp.n_outcomes[s, a]):
                s2 = int(mdp.next_state[s, a, k])
                if not seen[s2]:
                    seen[s2] = True
                    todo.append(s2)
    rows = [list(line) for line in world.text.splitlines()]
    for s in np.flatnonzero(~seen):
        r, c = world.coords[s]
        rows[r][c] = "#"
    inner = world.replace(text="\n".join("".join(r) for r in rows))
    index = np.full(world.n_states, -1, dtype=np.int64)
    for s in np.flatnonzero(seen):
        index[s] = inner.state_of(*world.coords[s])
    return inner, index


def expected_steps(world) -> dict:
    """Expected steps from the start, by dynamic programming: ``"fastest"`` (the policy that
    minimises them; with slip this is more than the shortest path) and ``"random"`` (the uniformly
    random policy, i.e. epsilon = 1), each by one linear solve. Cells the start cannot reach (the
    maze's closed pocket) are left out."""
    inner, _ = _reachable(world.replace(rewards=_STEP_COUNT))
    start = int(inner.start_states[0])
    policy = dp.value_iteration(inner, gamma=1.0, residual=1e-10).policy
    uniform = np.full((inner.n_states, inner.n_actions), 1.0 / inner.n_actions)
    return {
        "fastest": -float(dp.exact_values(inner, policy, 1.0)[start]),
        "random": -float(dp.exact_values(inner, uniform, 1.0)[start]),
    }


def fastest_policy(world):
    """Per state of ``world``, the expected steps to a terminal of the fastest policy and its action
    (NaN and 0 where the start cannot reach)."""
    inner, index = _reachable(world.replace(rewards=_STEP_COUNT))
    result = dp.value_iteration(inner, gamma=1.0, residual=1e-10)
    steps = np.full(world.n_states, np.nan)
    policy = np.zeros(world.n_states, dtype=np.int64)
    ok = index >= 0
    steps[ok] = -result.V[index[ok]]
    policy[ok] = result.policy[index[ok]]
    return steps, policy


def found_goal(result) -> np.ndarray:
    """Per run, whether the agent ever entered the hidden goal G.

    On the hidden-goal tasks only G pays a positive reward and Q starts at 0, so a run's final Q
    table holds a positive value exactly when G's reward has reached it at least once."""
    return result.Q.reshape(result.runs, -1).max(axis=1) > 0.0


def exploits_goal(result, world) -> np.ndarray:
    """Per run, whether the greedy path of the final Q table leads from the start into G."""
    goal_states = set(world.states_of("G").tolist())
    return np.array([greedy_path(world, result.Q[r])[-1] in goal_states for r in range(result.runs)])


def hidden_goal_first_look(strategies=None, *, episodes=1000, runs=40, seed=0) -> dict:
    """Section 1 of chapter 4: Q-learning (the standard settings) on the hidden-goal task with each
    strategy of ``strategies`` (name -> strategy; default greedy, epsilon-greedy 0.1 and 0.5,
    Boltzmann T = 10): name -> the runs' results."""
    if strategies is None:
        strategies = {
            "greedy": Greedy(),
            "ε-greedy ε=0.1": EpsilonGreedy(0.1),
            "ε-greedy ε=0.5": EpsilonGreedy(0.5),
            "Boltzmann T=10": Boltzmann(10.0),
        }
    world = problems.load("hidden-goal")
    return {
        name: run(world, q_agent(explore), episodes=episodes, runs=runs, seed=seed, n_jobs=-1)
        for name, explore in strategies.items()
    }


def hidden_goal_paths(world=None) -> dict:
    """Fig 4.7's two paths, by value iteration (gamma = 0.99): ``"optimal"``, into the hidden goal
    G, and ``"without G"``, the best path when G pays nothing (into a sub-optimal goal g)."""
    world = ch4_world("hidden-goal") if world is None else world
    paths = {}
    for label, w in (("optimal", world), ("without G", world.replace(rewards={"goal": 0.0}))):
        policy = dp.value_iteration(w, gamma=CH4_GAMMA, residual=1e-9).policy
        paths[label] = policy_path(w.to_mdp(), policy)
    return paths


def path_reward(world, path) -> float:
    """The reward collected along a path of states of a deterministic world (fig 4.7's legends)."""
    mdp = world.to_mdp()
    total = 0.0
    for s, s2 in zip(path[:-1], path[1:]):
        a = next(a for a in range(mdp.n_actions) if mdp.next_state[s, a, 0] == s2)
        total += float(mdp.reward[s, a, 0])
    return total


def boltzmann_probabilities(q_row, T) -> np.ndarray:
    """P(a) = exp(Q(a)/T) / sum_b exp(Q(b)/T) for one row, computed as the library does (with the
    largest value subtracted first, so nothing overflows)."""
    q = np.asarray(q_row, dtype=np.float64)
    w = np.array([math.exp((x - q.max()) / T) for x in q])
    return w / w.sum()


# =============================================================================================
# Sweeps over one parameter: epsilon (figs 4.2-4.4) and T (figs 4.6, 4.8)
# =============================================================================================
@dataclass(frozen=True, eq=False)
class Sweep:
    """One run of ``runs`` seeded runs for each value of one parameter (``"epsilon"`` or ``"T"``).

    ``results[i]`` is the RunResult of ``values[i]``; ``sweep[value]`` looks one up. The methods
    return per-value summaries over the runs as arrays (mean and standard error, or with
    ``interval`` the 95 % interval of the mean)."""

    parameter: str
    values: tuple
    results: tuple
    problem: str
    episodes: int
    runs: int
    seed: int
    goal: float | None

    def __getitem__(self, value):
        for v, res in zip(self.values, self.results):
            if math.isclose(v, value, rel_tol=1e-12, abs_tol=1e-12):
                return res
        raise KeyError(f"no {self.parameter} = {value!r} in this sweep; its values are {list(self.values)}")

    def per_run(self, record="steps", episodes=None) -> np.ndarray:
        """(values, runs): each run's total of ``record`` over all episodes, or over the last ``episodes``."""
        sl = slice(None) if episodes is None else slice(-episodes, None)
        return np.array([getattr(r, record)[:, sl].astype(np.float64).sum(axis=1) for r in self.results])

    def total(self, record="steps"):
        """Mean over the runs of each run's total, and its standard error."""
        x = self.per_run(record)
        return x.mean(axis=1), x.std(axis=1) / math.sqrt(self.runs)

    def final(self, record="steps", last=100):
        """Mean per episode over the last ``last`` episodes (all, if fewer), and its standard error over the runs."""
        last = min(last, self.episodes)
        x = self.per_run(record, last) / last
        return x.mean(axis=1), x.std(axis=1) / math.sqrt(self.runs)

    def interval(self, record="steps", last=None):
        """Per value: the mean over the runs of each run's total ``record`` (or, with ``last``, of its
        mean per episode over the last ``last`` episodes) and its 95 % t interval, as arrays
        ``(mean, low, high)`` (``rl.stats.band`` over the runs)."""
        from ..stats import band

        x = self.per_run(record, None if last is None else min(last, self.episodes))
        if last is not None:
            x = x / min(last, self.episodes)
        return band(x.T)

    def spread(self, record="steps") -> np.ndarray:
        """Standard deviation over the runs of each run's total."""
        return self.per_run(record).std(axis=1)

    def best(self, record="steps"):
        """The value with the lowest mean total ``record`` (steps), or the highest (reward)."""
        mean = self.total(record)[0]
        return self.values[int(np.argmax(mean) if record == "reward" else np.argmin(mean))]

    def table(self, record="steps", last=100) -> str:
        """A plain-text table of the totals with the half-width of their 95 % interval (over the runs),
        the spread of the runs and the last episodes (safe to print)."""
        mean, low, high = self.interval(record) if self.runs >= 2 else (self.total(record)[0],) * 3
        fin, fin_low, fin_high = self.interval(record, last) if self.runs >= 2 else (self.final(record, last)[0],) * 3
        sd = self.spread(record)
        head = (
            f"{self.parameter:>8} {'total ' + record:>16} {'± 95 %':>8} {'SD of runs':>11} "
            f"{f'last {min(last, self.episodes)}/episode ± 95 %':>26}"
        )
        lines = [head]
        for v, m, h, d, f, fh in zip(self.values, mean, high - mean, sd, fin, fin_high - fin):
            lines.append(f"{v:>8g} {m:>16,.0f} {h:>8,.0f} {d:>11,.0f} {f:>17.1f} ± {fh:6.1f}")
        return "\n".join(lines)


def _strategy(parameter, value):
    if parameter == "epsilon":
        return EpsilonGreedy(value)
    if parameter == "T":
        return Boltzmann(value)
    raise ValueError(f"parameter must be 'epsilon' or 'T', got {parameter!r}")


@cache
def _sweep(parameter, values, problem, goal, maze_seed, episodes, runs, seed, progress):
    world = ch4_world(problem, goal=goal, seed=maze_seed)
    agents = {f"{parameter}={v:g}": q_agent(_strategy(parameter, v)) for v in values}
    cmp = compare(world, agents, episodes=episodes, runs=runs, seed=seed, n_jobs=-1, progress=progress)
    return Sweep(parameter, values, tuple(cmp.results.values()), world.name, episodes, runs, seed, goal)


def _values(values):
    return tuple(float(v) for v in values)


def epsilon_sweep(
    epsilons=CH4_EPSILONS, *, episodes=1000, runs=100, seed=0, goal=CH4_GOAL, problem="maze-15x15", progress=None
) -> Sweep:
    """Figs 4.2-4.4: Q-learning with epsilon-greedy exploration on the 15x15 maze, one value of
    epsilon at a time, ``runs`` runs of ``episodes`` episodes each (the thesis: 1000 x 100)."""
    return _sweep("epsilon", _values(epsilons), problem, goal, None, episodes, runs, seed, progress)


def temperature_sweep(
    temperatures=CH4_TEMPERATURES, *, episodes=500, runs=20, seed=0, goal=CH4_GOAL, problem="maze-15x15", progress=None
) -> Sweep:
    """Fig 4.6: Q-learning with Boltzmann exploration on the 15x15 maze, one temperature at a time."""
    return _sweep("T", _values(temperatures), problem, goal, None, episodes, runs, seed, progress)


def hidden_goal_sweep(
    temperatures=HIDDEN_TEMPERATURES, *, episodes=1000, runs=40, seed=0, problem="hidden-goal", progress=None
) -> Sweep:
    """Fig 4.8: Q-learning with Boltzmann exploration on the hidden-goal task, one T at a time."""
    return _sweep("T", _values(temperatures), problem, None, None, episodes, runs, seed, progress)


@cache
def _robustness(maze_seeds, epsilons, episodes, runs, seed, goal):
    return {m: _sweep("epsilon", epsilons, "random-15x15", goal, m, episodes, runs, seed, None) for m in maze_seeds}


def epsilon_robustness(
    maze_seeds=(1, 2, 3, 4),
    epsilons=(0.0, 0.01, 0.02, 0.05, 0.1, 0.2),
    *,
    episodes=1000,
    runs=20,
    seed=0,
    goal=CH4_GOAL,
) -> dict:
    """The epsilon sweep on random 15x15 mazes (8 actions, the same slip and reward), one per
    maze seed: ``{maze_seed: Sweep}``. Is the optimum's place a property of one maze?"""
    return _robustness(tuple(maze_seeds), _values(epsilons), episodes, runs, seed, goal)


#: The goal-1 sensitivity sweep's epsilons (the literal reading of the goal reward).
LITERAL_EPSILONS = (0.0, 0.01, 0.05, 0.1, 0.2, 0.5)
#: The epsilon-greedy reference of fig 4.6: the small epsilons, where the best one lies on this maze.
REFERENCE_EPSILONS = (0.0, 0.01, 0.02, 0.05, 0.1, 0.2)
LITERAL_TEMPERATURES = (0.1, 1.0, 10.0)


@dataclass(frozen=True, eq=False)
class EpsilonStudy:
    """Figs 4.2-4.4's data: the epsilon sweep under the chapter's reading of the goal (100) and,
    as the check of that reading, a sweep under the literal one (goal 1; None: not run)."""

    sweep: Sweep
    literal: Sweep | None = None

    @property
    def runs(self) -> int:
        return self.sweep.runs

    @property
    def episodes(self) -> int:
        return self.sweep.episodes


def epsilon_study(*, runs=100, episodes=1000, literal_runs=None, seed=0, progress=None) -> EpsilonStudy:
    """Figs 4.2-4.4's experiment: ``epsilon_sweep(runs=runs, episodes=episodes)`` and the goal-1
    check over ``LITERAL_EPSILONS`` (``literal_runs`` runs; default ``runs``; 0: left out)."""
    sweep = epsilon_sweep(runs=runs, episodes=episodes, seed=seed, progress=progress)
    literal_runs = runs if literal_runs is None else literal_runs
    literal = None
    if literal_runs:
        literal = epsilon_sweep(LITERAL_EPSILONS, runs=literal_runs, episodes=episodes, seed=seed, goal=1.0)
    return EpsilonStudy(sweep, literal)


def _epsilon_parts(sweep, other):
    """(main sweep, other) from what fig 4.2-4.4's recipes were given: a Sweep, a study or None."""
    if sweep is None:
        sweep = epsilon_sweep()
    if isinstance(sweep, EpsilonStudy):
        return sweep.sweep, sweep.literal if other is None else other
    return sweep, other


@dataclass(frozen=True, eq=False)
class TemperatureStudy:
    """Fig 4.6's data: the temperature sweep (goal 100), its epsilon-greedy reference (a Sweep over
    epsilon; None: left out) and the goal-1 check (a temperature sweep; None: left out)."""

    sweep: Sweep
    reference: Sweep | None = None
    literal: Sweep | None = None

    @property
    def runs(self) -> int:
        return self.sweep.runs

    @property
    def episodes(self) -> int:
        return self.sweep.episodes


def temperature_study(*, runs=20, episodes=500, literal_runs=None, reference=None, seed=0) -> TemperatureStudy:
    """Fig 4.6's experiment: ``temperature_sweep(runs=runs, episodes=episodes)``, the epsilon-greedy
    reference (``reference``, or a sweep over ``REFERENCE_EPSILONS`` at the same scale) and the goal-1
    check over ``LITERAL_TEMPERATURES`` (``literal_runs`` runs; default ``runs``; 0: left out)."""
    sweep = temperature_sweep(runs=runs, episodes=episodes, seed=seed)
    if reference is None:
        reference = epsilon_sweep(REFERENCE_EPSILONS, runs=runs, episodes=episodes, seed=seed)
    literal_runs = runs if literal_runs is None else literal_runs
    literal = None
    if literal_runs:
        literal = temperature_sweep(LITERAL_TEMPERATURES, runs=literal_runs, episodes=episodes, seed=seed, goal=1.0)
    return TemperatureStudy(sweep, reference, literal)


# =============================================================================================
# Comparisons of named agents: figs 4.9, 4.10, 4.11 and the annealing experiment
# =============================================================================================
#: Fig 4.9's legend read as: epsilon-greedy with epsilon = .5; Boltzmann with T = 5, 8, 10;
#: Max-Boltzmann with epsilon = .6 and T = 5, 10, 15 (the thesis's best: epsilon = .6, T = 15).
MAX_BOLTZMANN_AGENTS = {
    "ε-greedy ε=0.5": EpsilonGreedy(0.5),
    "Boltzmann T=5": Boltzmann(5.0),
    "Boltzmann T=8": Boltzmann(8.0),
    "Boltzmann T=10": Boltzmann(10.0),
    "Max-Boltzmann ε=0.6 T=5": MaxBoltzmann(0.6, 5.0),
    "Max-Boltzmann ε=0.6 T=10": MaxBoltzmann(0.6, 10.0),
    "Max-Boltzmann ε=0.6 T=15": MaxBoltzmann(0.6, 15.0),
}

#: Fig 4.10's legend read as: frequency-based with 400, 500 and 600 exploring episodes (c = 5),
#: recency-based (400), error-based with c = 1 and 5 (400), Boltzmann T = 10, 20, 30 and
#: Max-Boltzmann ("eboltz") with epsilon = .8 and T = 30, 40. gamma_exp = 0.9 (the library's default).
DIRECTED_AGENTS = {
    "frequency K=400": FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=400),
    "frequency K=500": FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=500),
    "frequency K=600": FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=600),
    "recency K=400": RecencyBased(c=1.0, gamma_exp=0.9, explore_episodes=400),
    "error c=1 K=400": ErrorBased(c=1.0, gamma_exp=0.9, explore_episodes=400),
    "error c=5 K=400": ErrorBased(c=5.0, gamma_exp=0.9, explore_episodes=400),
    "Boltzmann T=10": Boltzmann(10.0),
    "Boltzmann T=20": Boltzmann(20.0),
    "Boltzmann T=30": Boltzmann(30.0),
    "Max-Boltzmann ε=0.8 T=30": MaxBoltzmann(0.8, 30.0),
    "Max-Boltzmann ε=0.8 T=40": MaxBoltzmann(0.8, 40.0),
}

#: Fig 4.11's legend read as: frequency-based (400 exploring episodes), Boltzmann T = 10 and 30,
#: Max-Boltzmann; epsilon-greedy with the chapter's best epsilon added (the thesis left it out).
LARGE_MAZE_AGENTS = {
    "frequency K=400": FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=400),
    "Boltzmann T=10": Boltzmann(10.0),
    "Boltzmann T=30": Boltzmann(30.0),
    "Max-Boltzmann ε=0.6 T=15": MaxBoltzmann(0.6, 15.0),
    "ε-greedy ε=0.01": EpsilonGreedy(0.01),
}


def _key(agents):
    return tuple(agents.items())


@cache
def _comparison(problem, goal, agents, episodes, runs, seed, progress, max_steps=None):
    world = ch4_world(problem, goal=goal)
    built = {name: (a if isinstance(a, QLearning) else q_agent(a)) for name, a in agents}
    return compare(
        world, built, episodes=episodes, runs=runs, seed=seed, n_jobs=-1, progress=progress, max_steps=max_steps
    )


def max_boltzmann_comparison(
    agents=None, *, episodes=1000, runs=30, seed=0, goal=CH4_GOAL, problem="maze-15x15", progress=None
):
    """Fig 4.9: the agents of ``MAX_BOLTZMANN_AGENTS`` (name -> strategy) on the 15x15 maze."""
    agents = MAX_BOLTZMANN_AGENTS if agents is None else agents
    return _comparison(problem, goal, _key(agents), episodes, runs, seed, progress)


def directed_comparison(agents=None, *, episodes=2000, runs=20, seed=0, problem="hidden-goal-hard", progress=None):
    """Fig 4.10: the agents of ``DIRECTED_AGENTS`` on the tougher hidden-goal task."""
    agents = DIRECTED_AGENTS if agents is None else agents
    return _comparison(problem, None, _key(agents), episodes, runs, seed, progress)


def large_maze_comparison(agents=None, *, episodes=1000, runs=10, seed=0, goal=CH4_GOAL, progress=True):
    """Fig 4.11: the agents of ``LARGE_MAZE_AGENTS`` on the random 100x100 maze (7,520 states,
    8 actions: 60,160 state-action pairs). The default is the thesis's scale (10 runs; 1000
    episodes, read off its total-reward axis, scaled by 10^7): minutes, with a progress bar."""
    agents = LARGE_MAZE_AGENTS if agents is None else agents
    return _comparison("random-100x100", goal, _key(agents), episodes, runs, seed, progress)


def annealing_comparison(betas=(0.6, 0.8, 1.0), *, episodes=500, runs=20, seed=0, goal=CH4_GOAL, epsilon=0.05):
    """Section 4.1: Wiering's annealed learning rate 1/n(s,a)^beta against the constant alpha = 0.2,
    all with epsilon-greedy exploration on the 15x15 maze."""
    agents = {"constant α=0.2": q_agent(EpsilonGreedy(epsilon))}
    for beta in betas:
        agents[f"α=1/n^{beta:g}"] = q_agent(EpsilonGreedy(epsilon), alpha=1.0, beta=beta)
    return _comparison("maze-15x15", goal, _key(agents), episodes, runs, seed, None)


@cache
def _switch(kind, Ks, gamma_exps, episodes, runs, seed):
    world = ch4_world("hidden-goal-hard", goal=None)
    cls = {"frequency": FrequencyBased, "recency": RecencyBased, "error": ErrorBased}[kind]
    out = {}
    for g in gamma_exps:
        agents = {(K, g): q_agent(cls(c=5.0, gamma_exp=g, explore_episodes=K)) for K in Ks}
        cmp = compare(
            world,
            {f"K={K} gamma_exp={g:g}": a for (K, g), a in agents.items()},
            episodes=episodes,
            runs=runs,
            seed=seed,
            n_jobs=-1,
        )
        for (K, _), res in zip(agents, cmp.results.values()):
            out[(K, g)] = {
                "found": float(found_goal(res).mean()),
                "exploits": float(exploits_goal(res, world).mean()),
                "total_reward": float(res.reward.sum(axis=1).mean()),
                "reward_se": float(res.reward.sum(axis=1).std() / math.sqrt(runs)),
            }
    return out


def switch_sensitivity(
    kind="frequency", Ks=(200, 300, 400, 500, 600, 800), gamma_exps=(0.5, 0.9, 0.99), *, episodes=1000, runs=20, seed=0
) -> dict:
    """The directed strategy ``kind`` on the tougher hidden-goal task for each number of exploring
    episodes K and exploration discount gamma_exp: ``{(K, gamma_exp): {"found", "exploits",
    "total_reward", "reward_se"}}`` (fractions of the runs; total reward over the episodes)."""
    return _switch(kind, tuple(int(k) for k in Ks), _values(gamma_exps), episodes, runs, seed)


# =============================================================================================
# Drawing helpers
# =============================================================================================
def _eps_axis(ax):
    ax.set_xscale("symlog", linthresh=0.01, linscale=0.6)
    ax.set_xlim(-0.002, 1.05)
    ax.set_xticks([0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0])
    ax.set_xticklabels(["0", ".01", ".02", ".05", ".1", ".2", ".5", "1"])
    ax.set_xlabel("ε (symmetric-log axis: linear below 0.01)")


def _sweep_colours(values):
    return colours(len(values))


def _bars(sweep, record="steps", last=None):
    """The points and error bars of a sweep's summary: the mean per value and the bars' lengths below
    and above it, the 95 % interval of the mean over the runs (None: fewer runs than an interval needs)."""
    from ..stats import MIN_BAND_RUNS

    mean, low, high = sweep.interval(record, last) if sweep.runs >= 2 else (None, None, None)
    if mean is None:
        x = sweep.per_run(record, last) / (1 if last is None else min(last, sweep.episodes))
        return x.mean(axis=1), None
    if sweep.runs < MIN_BAND_RUNS:
        return mean, None
    return mean, np.vstack([mean - low, high - mean])


def _bars_label(runs) -> str:
    """What a sweep figure's error bars are, or why there are none."""
    from ..stats import MIN_BAND_RUNS

    if runs < MIN_BAND_RUNS:
        return f"no bars: {runs} run{'s' if runs != 1 else ''} are too few for an interval (at least {MIN_BAND_RUNS})"
    return "bars: 95 % interval of the mean"


def _band_label(runs) -> str:
    from ..stats import band_label

    return band_label(runs)


def _curves(results_by_name):
    return {name: res.curves() for name, res in results_by_name.items()}


def _agent_colours(names):
    palette = {
        "frequency": "#1b9e77",
        "recency": "#66a61e",
        "error": "#e7298a",
        "Boltzmann": "#7570b3",
        "Max-Boltzmann": "#d95f02",
        "ε-greedy": "#444444",
        "constant": "#444444",
        "α=1/n": "#7570b3",
    }
    shades = {}
    out = []
    for name in names:
        family = next((k for k in sorted(palette, key=len, reverse=True) if name.startswith(k)), None)
        base = palette.get(family, "#1f77b4")
        k = shades.get(family, 0)
        shades[family] = k + 1
        import matplotlib.colors as mc

        rgb = np.array(mc.to_rgb(base))
        out.append(tuple(rgb + (1 - rgb) * min(0.6, 0.28 * k)))  # later agents of a family: lighter
    return out


# =============================================================================================
# Recipes
# =============================================================================================
@recipe("4.1")
def fig_4_1(world=None):
    """The 15x15 maze of the exploration tests: 8 actions, slip [2, 5, 86, 5, 2] %, the expected steps
    to the goal of the fastest policy (value iteration) and that policy's path without slips. The
    closed pocket at the bottom left cannot be reached from S (left blank)."""
    world = ch4_world() if world is None else world
    to_go, policy = fastest_policy(world)
    path = policy_path(world.to_mdp(), policy)
    steps = expected_steps(world)
    fig, ax = new_figure(figsize=(6.4, 6.2))
    plot.maze(
        world,
        ax=ax,
        values=to_go,
        path=path,
        colorbar_label="expected steps to the goal (fastest policy)",
        cmap="magma_r",
    )
    ax.set_title(
        f"Fig 4.1: the 15x15 maze, {world.n_states} states x {world.n_actions} actions\n"
        f"shortest path {len(world.shortest_path()) - 1} steps; with slip the fastest\n"
        f"policy expects {steps['fastest']:.1f} steps, a random walk {steps['random']:,.0f}",
        fontsize="medium",
    )
    return fig


@recipe("4.2")
def fig_4_2(sweep=None, *, window=10):
    """The epsilon sweep's learning curves: steps per episode and accumulated steps for each
    epsilon, mean of the runs with its 95 % interval (none from fewer than 5 runs; the thesis: 1000
    episodes, 100 runs)."""
    sweep, _ = _epsilon_parts(sweep, None)
    names = {f"ε={v:g}": r for v, r in zip(sweep.values, sweep.results)}
    fig = plot.learning_curves(
        _curves(names),
        panels=("steps", "cum_steps"),
        smooth=window,
        log=("steps", "cum_steps"),
        colors=_sweep_colours(sweep.values),
        figsize=(11.5, 4.6),
        title=(
            f"Fig 4.2: Q-learning with ε-greedy exploration on {sweep.problem} (goal reward {sweep.goal:g}): "
            f"mean of {sweep.runs} runs, {_band_label(sweep.runs)}"
        ),
    )
    return fig


@recipe("4.3")
def fig_4_3(sweep=None, other=None, *, last=100):
    """Totals against epsilon: the total steps (= value updates) of the run and the steps per
    episode of its last 100 episodes, mean with its 95 % interval; ``other``, a sweep under another
    reading (the goal worth 1), drawn dashed. ``sweep`` may be an :class:`EpsilonStudy` (its
    literal sweep is then ``other``)."""
    sweep, other = _epsilon_parts(sweep, other)
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.5, 4.2))
    for sw, style, colour in ((sweep, "o-", "tab:blue"), (other, "s--", "tab:gray")):
        if sw is None:
            continue
        label = f"goal reward {sw.goal:g}"
        mean, bars = _bars(sw, "steps")
        ax1.errorbar(sw.values, mean, yerr=bars, fmt=style, color=colour, ms=4, capsize=2, label=label)
        best = sw.best("steps")
        ax1.plot(
            [best],
            [mean[sw.values.index(best)]],
            "*",
            ms=14,
            color=colour,
            mec="black",
            label=f"lowest mean: ε={best:g}",
        )
        fin, fin_bars = _bars(sw, "steps", last)
        ax2.errorbar(sw.values, fin, yerr=fin_bars, fmt=style, color=colour, ms=4, capsize=2, label=label)
    steps = expected_steps(ch4_world(sweep.problem, goal=sweep.goal))
    ax2.axhline(steps["fastest"], color="tab:green", lw=1, ls=":", label=f"fastest policy: {steps['fastest']:.1f}")
    ax2.axhline(steps["random"], color="tab:red", lw=1, ls=":", label=f"random walk: {steps['random']:,.0f}")
    for ax in (ax1, ax2):
        _eps_axis(ax)
        ax.set_yscale("log")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize="small")
    ax1.set_ylabel(f"total steps = value updates\nin {sweep.episodes} episodes")
    ax1.set_title("cost of learning", fontsize="medium")
    ax2.set_ylabel(f"steps per episode, last {last} episodes")
    ax2.set_title("what the agent does at the end", fontsize="medium")
    fig.suptitle(
        f"Fig 4.3: the epsilon sweep on {sweep.problem}, mean of {sweep.runs} runs ({_bars_label(sweep.runs)})"
    )
    return fig


@recipe("4.4")
def fig_4_4(sweep=None, *, small=0.0, moderate=0.1, runs=10):
    """The spread over the runs: the accumulated steps of ``runs`` single runs at a tiny epsilon and
    at a moderate one, and every run's total steps for each epsilon up to 0.3."""
    sweep, _ = _epsilon_parts(sweep, None)
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.5, 4.2), width_ratios=(1.1, 1))
    for eps, colour in ((small, "tab:red"), (moderate, "tab:blue")):
        cum = np.cumsum(sweep[eps].steps[:runs], axis=1)
        x = np.arange(1, cum.shape[1] + 1)
        for r in range(cum.shape[0]):
            ax1.plot(x, cum[r], color=colour, lw=0.9, alpha=0.75, label=f"ε={eps:g}" if r == 0 else None)
    ax1.set_xlabel("episode")
    ax1.set_ylabel("accumulated steps")
    ax1.set_title(f"{runs} single runs each", fontsize="medium")
    ax1.legend()
    ax1.grid(True, alpha=0.3, which="both")
    shown = [v for v in sweep.values if v <= 0.3 + 1e-12]
    totals = sweep.per_run("steps")
    rng = np.random.default_rng(0)  # horizontal jitter of the dots only
    for i, v in enumerate(shown):
        y = totals[sweep.values.index(v)]
        ax2.plot(np.full(y.size, i) + rng.uniform(-0.18, 0.18, y.size), y, ".", color="tab:blue", alpha=0.5, ms=4)
        ax2.errorbar([i], [y.mean()], yerr=[y.std()], fmt="_", color="black", ms=18, capsize=4)
    ax2.set_xticks(range(len(shown)), [f"{v:g}" for v in shown])
    ax2.set_xlabel("ε")
    ax2.set_ylabel(f"total steps of one run ({sweep.episodes} episodes)")
    ax2.set_title(f"all {sweep.runs} runs (black: mean ±1 standard deviation)", fontsize="medium")
    ax2.grid(True, alpha=0.3)
    fig.suptitle(f"Fig 4.4: how much runs differ, {sweep.problem}, goal reward {sweep.goal:g}")
    return fig


@recipe("4.5")
def fig_4_5(temperatures=(0.1, 1.0, 10.0, 100.0), *, world=None):
    """exp(Q/T) across the Q range of the standard reward (goal 100) and of the binary reward, for
    several temperatures; and the probability of the better of two actions against their gap,
    which is all Boltzmann selection sees."""
    world = ch4_world() if world is None else world
    rewards = world.rewards
    # The standard reward's Q range: from step / (1 - gamma) (never reaching the goal: -100) up to
    # the goal reward itself (the step into the goal).
    lo, hi = rewards.step / (1.0 - CH4_GAMMA), rewards.goal
    fig, axes = new_figure(1, 3, figsize=(12.5, 3.9))
    cols = colours(len(temperatures))
    for ax, (q_lo, q_hi), name in (
        (axes[0], (lo, hi), "standard reward (goal 100)"),
        (axes[1], (0.0, 1.0), "binary reward"),
    ):
        q = np.linspace(q_lo, q_hi, 400)
        for T, c in zip(temperatures, cols):
            x = q / T
            y = np.where(np.abs(x) < 80.0, np.exp(np.clip(x, -80.0, 80.0)), np.nan)  # beyond 1e±34: off the axis
            ax.plot(q, y, color=c, label=f"T={T:g}")
        ax.set_yscale("log")
        if q_hi > 1:
            ax.set_ylim(1e-30, 1e30)
        ax.set_xlabel("Q(s, a)")
        ax.set_ylabel("exp(Q/T) (log axis" + (", clipped at 1e±30)" if q_hi > 1 else ")"))
        ax.set_title(f"{name}: Q in [{q_lo:.0f}, {q_hi:.0f}]", fontsize="medium")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize="small")
    gap = np.linspace(0, 30, 300)
    for T, c in zip(temperatures, cols):
        axes[2].plot(gap, 1.0 / (1.0 + np.exp(-gap / T)), color=c, label=f"T={T:g}")
    axes[2].set_xlabel("gap Q(s, a1) - Q(s, a2)")
    axes[2].set_ylabel("P(a1), two actions")
    axes[2].set_title("only the gap counts, not the sign of Q", fontsize="medium")
    axes[2].set_ylim(0.45, 1.02)
    axes[2].grid(True, alpha=0.3)
    axes[2].legend(fontsize="small")
    fig.suptitle("Fig 4.5: the temperature sets how uneven the Boltzmann distribution is")
    return fig


@recipe("4.6")
def fig_4_6(sweep=None, reference=None, other=None, *, last=100):
    """The Boltzmann temperature sweep on the 15x15 maze: total steps and the steps per episode at
    the end against T, mean with its 95 % interval; ``reference`` (an epsilon sweep) adds its best
    epsilon as a line, ``other`` (a sweep under the goal-1 reading) is drawn dashed. ``sweep`` may be
    a :class:`TemperatureStudy`, which brings both."""
    if isinstance(sweep, TemperatureStudy):
        sweep, reference, other = (
            sweep.sweep,
            sweep.reference if reference is None else reference,
            sweep.literal if other is None else other,
        )
    sweep = temperature_sweep() if sweep is None else sweep
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.5, 4.2))
    for sw, style, colour in ((sweep, "o-", "tab:purple"), (other, "s--", "tab:gray")):
        if sw is None:
            continue
        mean, bars = _bars(sw, "steps")
        ax1.errorbar(
            sw.values, mean, yerr=bars, fmt=style, color=colour, ms=4, capsize=2, label=f"goal reward {sw.goal:g}"
        )
        fin, fin_bars = _bars(sw, "steps", last)
        ax2.errorbar(
            sw.values, fin, yerr=fin_bars, fmt=style, color=colour, ms=4, capsize=2, label=f"goal reward {sw.goal:g}"
        )
    if reference is not None:
        best = reference.best("steps")
        res = reference[best]
        n = min(sweep.episodes, reference.episodes)  # the same episodes as the sweep (or as many as it ran)
        ax1.axhline(
            res.steps[:, :n].sum(axis=1).mean() * sweep.episodes / n,
            color="tab:blue",
            ls="--",
            lw=1,
            label=f"ε-greedy ε={best:g}, its first {n} episodes",
        )
        ax2.axhline(res.steps[:, -last:].mean(), color="tab:blue", ls="--", lw=1, label=f"ε-greedy ε={best:g}")
    steps = expected_steps(ch4_world(sweep.problem, goal=sweep.goal))
    ax2.axhline(steps["fastest"], color="tab:green", lw=1, ls=":", label=f"fastest policy: {steps['fastest']:.1f}")
    ax2.axhline(steps["random"], color="tab:red", lw=1, ls=":", label=f"random walk: {steps['random']:,.0f}")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("temperature T (log axis)")
        ax.grid(True, alpha=0.3, which="both")
        ax.legend(fontsize="small")
    ax1.set_ylabel(f"total steps = value updates\nin {sweep.episodes} episodes")
    ax2.set_ylabel(f"steps per episode, last {last} episodes")
    fig.suptitle(
        f"Fig 4.6: Boltzmann exploration on {sweep.problem}, mean of {sweep.runs} runs ({_bars_label(sweep.runs)})"
    )
    return fig


@recipe("4.7")
def fig_4_7(world=None):
    """The hidden-goal task: two easy sub-optimal goals g (reward 0), the high-reward goal G (100)
    behind painful penetrative obstacles (-10), -1 a step; the optimal path and the best path
    without G (value iteration, gamma = 0.99)."""
    world = ch4_world("hidden-goal") if world is None else world
    paths = hidden_goal_paths(world)
    fig, ax = new_figure(figsize=(6.2, 6.6))
    plot.maze(world, ax=ax, path=paths["optimal"], path_color="black", legend=False)
    rc = world.coords[paths["without G"]]
    ax.plot(rc[:, 1], rc[:, 0], "--", color="tab:blue", lw=2.0)
    texts = {k: f"{k}: {len(p) - 1} steps, reward {path_reward(world, p):+.0f}" for k, p in paths.items()}
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    rewards = world.rewards
    handles = [
        Patch(facecolor=plot.CELL_STYLE["G"][0], label=f"G: goal, {rewards.goal:+g}"),
        Patch(facecolor=plot.CELL_STYLE["g"][0], label=f"g: sub-goal, {rewards.subgoal:+g}"),
        Patch(facecolor=plot.CELL_STYLE["o"][0], label=f"obstacle, {rewards.obstacle:+g} to enter"),
        Patch(facecolor=plot.CELL_STYLE["S"][0], label=f"start; a step {rewards.step:+g}"),
        Line2D([], [], color="black", lw=2, label=texts["optimal"]),
        Line2D([], [], color="tab:blue", lw=2, ls="--", label=texts["without G"]),
    ]
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.01), ncol=2, fontsize="small", frameon=False)
    ax.set_title("Fig 4.7: the hidden-goal task", fontsize="medium")
    return fig


@recipe("4.8")
def fig_4_8(sweep=None):
    """The temperature sweep on the hidden-goal task: the total reward of the run, and the share of
    runs that ever found G and of runs whose final greedy path goes to G, against T."""
    sweep = hidden_goal_sweep() if sweep is None else sweep
    world = ch4_world(sweep.problem, goal=None)
    fig, (ax1, ax2) = new_figure(1, 2, figsize=(11.5, 4.2))
    mean, bars = _bars(sweep, "reward")
    ax1.errorbar(sweep.values, mean, yerr=bars, fmt="o-", color="tab:purple", ms=4, capsize=2)
    ax1.axhline(0, color="gray", lw=0.8)
    optimal = path_reward(world, hidden_goal_paths(world)["optimal"]) * sweep.episodes
    sub = path_reward(world, hidden_goal_paths(world)["without G"]) * sweep.episodes
    ax1.axhline(optimal, color="black", ls=":", lw=1, label=f"always the optimal path: {optimal:+,.0f}")
    ax1.axhline(sub, color="tab:blue", ls=":", lw=1, label=f"always the nearest g: {sub:+,.0f}")
    ax1.set_yscale("symlog", linthresh=1e4)
    ax1.set_ylabel(f"total reward in {sweep.episodes} episodes\n(symmetric-log axis, linear within ±10^4)")
    ax1.legend(fontsize="small")
    found = [found_goal(r).mean() for r in sweep.results]
    exploits = [exploits_goal(r, world).mean() for r in sweep.results]
    ax2.plot(sweep.values, np.array(found) * 100, "o-", color="tab:orange", label="found G at least once")
    ax2.plot(sweep.values, np.array(exploits) * 100, "s-", color="tab:green", label="final greedy path goes to G")
    ax2.set_ylabel(f"share of the {sweep.runs} runs [%]")
    ax2.set_ylim(-3, 103)
    ax2.legend(fontsize="small")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel("temperature T (log axis)")
        ax.grid(True, alpha=0.3, which="both")
    fig.suptitle(
        f"Fig 4.8: Boltzmann exploration on the hidden-goal task, {sweep.runs} runs of {sweep.episodes} episodes "
        f"({_bars_label(sweep.runs)})"
    )
    return fig


def _comparison_figure(cmp, title, *, window, panels=("reward", "cum_reward"), log=(), ylim=None, switch=None):
    fig = plot.learning_curves(
        _curves(cmp.results),
        panels=panels,
        smooth=window,
        log=log,
        ylim=ylim,
        colors=_agent_colours(cmp.names()),
        figsize=(12.5, 4.8),
        title=title,
    )
    if switch is not None:
        for ax in fig.axes[: len(panels)]:
            ax.axvline(switch, color="gray", lw=0.8, ls=":")
    return fig


@recipe("4.9")
def fig_4_9(cmp=None, *, window=20):
    """Max-Boltzmann against Boltzmann and epsilon-greedy on the 15x15 maze (goal 100): reward per
    episode and accumulated reward, mean of the runs with its 95 % interval (none from fewer than 5 runs)."""
    cmp = max_boltzmann_comparison() if cmp is None else cmp
    first = next(iter(cmp.results.values()))
    return _comparison_figure(
        cmp,
        f"Fig 4.9: combination strategies on the 15x15 maze, mean of {first.runs} runs ({_band_label(first.runs)})",
        window=window,
        ylim={"reward": (-400, 100)},
    )


@recipe("4.10")
def fig_4_10(cmp=None, *, window=20):
    """Directed exploration (frequency, recency, error) against Boltzmann and Max-Boltzmann on the
    tougher hidden-goal task: reward per episode and accumulated reward, 95 % interval; the
    dotted line is the switch of the K=400 agents from exploring to exploiting."""
    cmp = directed_comparison() if cmp is None else cmp
    first = next(iter(cmp.results.values()))
    return _comparison_figure(
        cmp,
        f"Fig 4.10: directed and undirected exploration on the tougher hidden-goal task, mean of {first.runs} runs "
        f"({_band_label(first.runs)})",
        window=window,
        log=("cum_reward",),
        ylim={"reward": (-300, 70)},
        switch=400,
    )


@recipe("4.11")
def fig_4_11(cmp=None, *, window=10):
    """The random 100x100 maze (8 actions, slip, goal 100): steps per episode and accumulated steps,
    95 % interval over the runs (none from fewer than 5). Default: the thesis's scale, 10 runs of
    1000 episodes (minutes)."""
    cmp = large_maze_comparison() if cmp is None else cmp
    first = next(iter(cmp.results.values()))
    return _comparison_figure(
        cmp,
        f"Fig 4.11: the random 100x100 maze, mean of {first.runs} runs of {first.episodes} episodes "
        f"({_band_label(first.runs)})",
        window=window,
        panels=("steps", "cum_steps"),
        log=("steps", "cum_steps"),
    )


def fig_annealing(cmp=None, *, window=10):
    """Section 4.1: Wiering's annealed learning rate against a constant one on the 15x15 maze."""
    cmp = annealing_comparison() if cmp is None else cmp
    first = next(iter(cmp.results.values()))
    return _comparison_figure(
        cmp,
        f"Learning-rate annealing on the 15x15 maze, ε-greedy ε=0.05, mean of {first.runs} runs "
        f"({_band_label(first.runs)})",
        window=window,
        panels=("steps", "cum_steps"),
        log=("steps", "cum_steps"),
    )


def fig_switch_sensitivity(data=None, *, kind="frequency"):
    """The directed strategy's switch: the share of runs whose final greedy path goes to G, for
    each number K of exploring episodes and exploration discount gamma_exp."""
    data = switch_sensitivity(kind) if data is None else data
    Ks = sorted({k for k, _ in data})
    gs = sorted({g for _, g in data})
    grid = np.array([[data[(k, g)]["exploits"] * 100 for k in Ks] for g in gs])
    fig, ax = new_figure(figsize=(6.4, 3.2))
    im = ax.imshow(grid, cmap="viridis", vmin=0, vmax=100, aspect="auto")
    for i in range(len(gs)):
        for j in range(len(Ks)):
            ax.text(j, i, f"{grid[i, j]:.0f}", ha="center", va="center", color="white" if grid[i, j] < 60 else "black")
    ax.set_xticks(range(len(Ks)), [str(k) for k in Ks])
    ax.set_yticks(range(len(gs)), [f"{g:g}" for g in gs])
    ax.set_xlabel("K, episodes of exploring by Q_exp")
    ax.set_ylabel("gamma_exp")
    fig.colorbar(im, ax=ax, label="runs whose final greedy path\ngoes to G [%]")
    ax.set_title(f"{kind}-based exploration on the tougher hidden-goal task", fontsize="medium")
    return fig


# =============================================================================================
# Findings: what the thesis reports for each figure, what we measure, and the verdict
# =============================================================================================
# Each function below turns a study's data into Finding rows; the chapter's verdict tables and the
# replication report both call it (through ``figures.verdicts``), so the verdict logic lives here only.
# A finding that compares settings is judged by the rule of ``replication.RULE``: the 95 % Welch
# interval of the difference of one value per run (``compared``), never pooled episodes.
def _comparison_scale(cmp) -> str:
    first = next(iter(cmp.results.values()))
    return f"{first.runs:,} run{'s' if first.runs != 1 else ''} x {first.episodes:,} episodes"


def _index(sweep, value):
    for i, v in enumerate(sweep.values):
        if math.isclose(v, value, abs_tol=1e-12):
            return i
    raise ValueError(f"the {sweep.parameter} sweep must include {value:g}; its values are {list(sweep.values)}")


def _episodes(first, last) -> str:
    """ "episodes 401-1,000": which episodes each run's value covers."""
    return f"episodes {first:,}-{last:,}" if last > first else f"episode {first:,}"


def _spread_values(x) -> np.ndarray:
    """Each run's distance from the median of its setting: a larger mean distance is a larger spread
    (comparing these with Welch's interval is the Brown-Forsythe test of equal spread)."""
    x = np.asarray(x, dtype=np.float64)
    return np.abs(x - np.median(x))


def _rule(*evidence, yes_why="", partly_why="", no_why="", unclear_why=""):
    """``by_rule(*evidence)`` with a reason written for the level it reaches (empty: which comparisons
    went which way)."""
    level = by_rule(*evidence).level
    why = {"yes": yes_why, "partly": partly_why, "no": no_why, "not shown": unclear_why}[level]
    return by_rule(*evidence, why=why or _which_way(evidence))


def _which_way(evidence) -> str:
    """Which comparisons were decided the thesis's way, which the other way, which not at all."""
    if len(evidence) == 1:
        return {"yes": "", "no": "the interval excludes 0 the other way",
                "not shown": "the interval includes 0"}[evidence[0].level]  # fmt: skip
    same_a = len({e.a for e in evidence}) == 1
    name = (lambda e: e.b) if same_a else (lambda e: f"{e.a} against {e.b}")
    parts = []
    for level, text in (("yes", "the thesis's way against"), ("no", "the other way against"),
                        ("not shown", "not shown at this scale against")):  # fmt: skip
        names = [name(e) for e in evidence if e.level == level]
        if names:
            parts.append(f"{text} {', '.join(names)}" if same_a else f"{text.rsplit(' against', 1)[0]}: "
                         + ", ".join(names))  # fmt: skip
    return "; ".join(parts)


def _count(flags) -> str:
    """ "3 of 40" runs for a 0/1 array of runs."""
    flags = np.asarray(flags)
    return f"{int(flags.sum())} of {flags.size}"


def _settles_per_run(result, level, window=20) -> np.ndarray:
    """Per run, the episode (1-based) from which its reward, averaged over the trailing ``window``
    episodes, stays at or above ``level``; a run that never settles counts as settling after its last
    episode (episodes + 1), a censored value."""
    reward = np.asarray(result.reward, dtype=np.float64)
    episodes = reward.shape[1]
    out = np.full(reward.shape[0], float(episodes + 1))
    if episodes < window:
        return out
    kernel = np.ones(window) / window
    for r in range(reward.shape[0]):
        smooth = np.convolve(reward[r], kernel, mode="valid")  # smooth[i]: episodes i+1 .. i+window
        below = np.flatnonzero(smooth < level)
        start = 0 if below.size == 0 else int(below[-1]) + 1
        if start < smooth.size:
            out[r] = float(start + window)
    return out


@findings("4.1", reading="the thesis's drawing of the maze was lost: maze-15x15 is ours")
def exploration_maze_findings(data=None) -> list[Finding]:
    """Fig 4.1: the maze of the exploration tests (exact: dynamic programming, no sampling). The map
    is the course's drawing, so this is a check of the course's set-up."""
    world = ch4_world()
    steps = expected_steps(world)
    settings = world.n_actions == 8 and np.allclose(world.slip, [0.02, 0.05, 0.86, 0.05, 0.02])
    settings = bool(settings and world.rewards.step == -1.0 and world.shape == (15, 15))
    return [
        Finding(
            "our maze has the thesis's settings: 15×15, 8 actions, slip [2, 5, 86, 5, 2] %, the standard reward",
            thesis="fig 4.1 (lost), §4.2",
            measured=f"our drawing: {world.n_states} states, shortest path {len(world.shortest_path()) - 1} steps, "
            f"the fastest policy expects {steps['fastest']:.1f}, a random walk {steps['random']:,.0f}",
            verdict=yes("the settings are the thesis's; the map is ours (the thesis's drawing was lost)")
            if settings
            else no("the maze's settings differ from the thesis's"),
            kind="course",
            evidence=Exact(
                {
                    "shape": f"{world.shape[0]}×{world.shape[1]}",
                    "actions": int(world.n_actions),
                    "slip": [float(p) for p in world.slip],
                    "step reward": float(world.rewards.step),
                    "states": int(world.n_states),
                    "fastest policy, expected steps": steps["fastest"],
                    "random walk, expected steps": steps["random"],
                },
                against="the settings of §4.2; the steps by dynamic programming",
            ),
        )
    ]


def _study_scale(d) -> str:
    """A sweep study's scale, with its goal-1 check's run count where that differs."""
    extra = f" (goal-1 check: {d.literal.runs:,} runs)" if d.literal is not None and d.literal.runs != d.runs else ""
    return f"{d.runs:,} runs x {d.episodes:,} episodes" + extra


def _eps_name(v) -> str:
    return "greedy (ε = 0)" if v == 0 else f"ε = {v:g}"


@findings(
    "4.2",
    "4.3",
    "4.4",
    experiment=epsilon_study,
    thesis_scale=dict(runs=100, episodes=1000),
    reading="the goal reward read as 100 (the text's '1' lost its zeros; the literal 1 is judged too); "
    "'1[000] episodes, 1[00] times' per ε; the step count (= value updates) stands in for CPU time; "
    "the best ε is picked from the same runs it is judged on",
    scale=_study_scale,
)
def epsilon_findings(data) -> list[Finding]:
    """Figs 4.2-4.4 from an :class:`EpsilonStudy` (or a bare epsilon Sweep: no goal-1 check)."""
    sweep, literal = _epsilon_parts(data, None)
    episodes, last = sweep.episodes, min(100, sweep.episodes)
    whole, end = _episodes(1, episodes), _episodes(episodes - last + 1, episodes)
    tot = sweep.per_run("steps")  # (values, runs): each run's total steps
    fin = sweep.per_run("steps", last) / last  # each run's steps per episode at the end
    mean, sd = tot.mean(axis=1), tot.std(axis=1)
    i0, i01, i1, i5 = (_index(sweep, v) for v in (0.0, 0.01, 0.1, 0.5))
    ihi = int(np.argmax(sweep.values))
    interior = [i for i, v in enumerate(sweep.values) if 0.0 < v < sweep.values[ihi]]
    ib = min(interior, key=lambda i: mean[i])
    best, top = sweep.values[ib], sweep.values[ihi]
    fastest = expected_steps(ch4_world(sweep.problem, goal=sweep.goal))["fastest"]
    rows = []

    # 1. an interior optimum: exploration must be balanced against exploitation
    e_greedy = compared(_eps_name(best), tot[ib], _eps_name(0.0), tot[i0], expect="lower", metric="total steps",
                        episodes=whole)  # fmt: skip
    e_random = compared(_eps_name(best), tot[ib], _eps_name(top), tot[ihi], expect="lower", metric="total steps",
                        episodes=whole)  # fmt: skip
    rows.append(
        Finding(
            "an interior optimum: some 0 < ε < 1 costs fewer steps than both greedy and ε = 1 "
            "(exploration must be balanced against exploitation)",
            thesis="fig 4.3",
            measured=f"mean total steps: lowest at ε = {best:g}, {mean[ib]:,.0f}; greedy {mean[i0]:,.0f}; "
            f"ε = {top:g} {mean[ihi]:,.0f}",
            verdict=_rule(
                e_greedy,
                e_random,
                yes_why=f"ε = {best:g} costs fewer steps than either end",
                partly_why=f"ε = {best:g} is cheaper than ε = {top:g}, but its edge over greedy is "
                + (
                    "not shown at this scale (the interval includes 0)"
                    if e_greedy.level == "not shown"
                    else "reversed: greedy is cheaper"
                )
                if e_random.level == "yes"
                else f"ε = {best:g} is cheaper than greedy, not than ε = {top:g}",
            ),  # fmt: skip
            evidence=(e_greedy, e_random),
        )
    )

    # 2. where the optimum lies: the thesis's ε = 0.5
    others = [i for i in range(len(sweep.values)) if i != i5]
    io = min(others, key=lambda i: mean[i])
    e_half = compared("ε = 0.5", tot[i5], _eps_name(sweep.values[io]), tot[io], expect="lower",
                      metric="total steps", episodes=whole)  # fmt: skip
    rows.append(
        Finding(
            "ε = 0.5 costs the fewest steps",
            thesis="fig 4.3, p. 32",
            measured=f"mean total steps: ε = 0.5 {mean[i5]:,.0f}; the cheapest other, "
            f"{_eps_name(sweep.values[io])}, {mean[io]:,.0f}",
            verdict=_rule(e_half, no_why=f"on our drawing of the maze ε = 0.5 costs {mean[i5] / mean[io]:.1f}× the "
                          f"steps of {_eps_name(sweep.values[io])}; the optimum's place belongs to the lost maze"),
            evidence=e_half,
        )
    )  # fmt: skip

    # 3. tiny epsilon is erratic: the runs' totals spread more
    e_spread = compared(_eps_name(0.0), _spread_values(tot[i0]), "ε = 0.1", _spread_values(tot[i1]),
                        expect="higher", metric="a run's distance from the median total steps",
                        episodes=whole)  # fmt: skip
    rows.append(
        Finding(
            "tiny ε is erratic: its runs differ much more",
            thesis="fig 4.4, p. 32",
            measured=f"SD of the runs' total steps: greedy {sd[i0]:,.0f}, ε = 0.01 {sd[i01]:,.0f}, "
            f"ε = 0.1 {sd[i1]:,.0f}",
            verdict=_rule(e_spread, yes_why=f"greedy runs spread {sd[i0] / sd[i1]:.1f}× as much as ε = 0.1's"),
            evidence=e_spread,
        )
    )

    # 4. tiny epsilon keeps sub-optimal routes
    e_route = compared(_eps_name(0.0), fin[i0], "ε = 0.01", fin[i01], expect="higher", metric="steps per episode",
                       episodes=end)  # fmt: skip
    rows.append(
        Finding(
            "tiny ε sticks to sub-optimal routes",
            thesis="p. 32",
            measured=f"steps per episode, last {last} episodes: greedy {fin[i0].mean():.1f}, ε = 0.01 "
            f"{fin[i01].mean():.1f} (fastest policy {fastest:.1f})",
            verdict=_rule(e_route, yes_why="greedy ends on longer routes than a slightly exploring agent"),
            evidence=e_route,
        )
    )

    # 5. the literal reading (goal 1): the thesis's claim judged under it, and the check of our reading
    if literal is not None:
        lit = literal.per_run("steps")
        lit_mean = lit.mean(axis=1)
        l0 = _index(literal, 0.0)
        l_int = [i for i, v in enumerate(literal.values) if 0.0 < v < 1.0]
        lb = min(l_int, key=lambda i: lit_mean[i])
        e_lit = compared(_eps_name(literal.values[lb]), lit[lb], _eps_name(0.0), lit[l0], expect="lower",
                         metric="total steps", episodes=whole)  # fmt: skip
        rows.append(
            Finding(
                "an interior optimum, under the literal reading of the goal reward (1)",
                thesis="fig 4.3, the standard reward as printed",
                measured=f"goal 1, mean total steps: greedy {lit_mean[l0]:,.0f}; the cheapest ε > 0, "
                f"ε = {literal.values[lb]:g}, {lit_mean[lb]:,.0f}",
                verdict=_rule(e_lit, no_why="with the goal worth 1, greedy costs fewer steps than every ε > 0"),
                reading="the goal reward read literally as 1",
                evidence=e_lit,
            )
        )
        e_check = tuple(
            compared(
                _eps_name(0.0), lit[l0], _eps_name(v), lit[i], expect="lower", metric="total steps", episodes=whole
            )  # fmt: skip
            for i, v in enumerate(literal.values)
            if v > 0.0
        )
        rows.append(
            Finding(
                "(check of the reading) the goal read as 100 is what makes ε pay: with the goal worth 1, greedy "
                "costs fewer steps than every ε > 0",
                thesis="— (the course's reading)",
                measured=f"goal 1, mean total steps: greedy {lit_mean[l0]:,.0f}; "
                + ", ".join(f"ε = {v:g} {lit_mean[i]:,.0f}" for i, v in enumerate(literal.values) if v > 0.0),
                verdict=_rule(
                    *e_check,
                    yes_why="greedy is optimistic enough by itself: the thesis's findings need the goal-100 reading",
                ),  # fmt: skip
                kind="course",
                evidence=e_check,
            )
        )
    return rows


@findings("4.5", reading="the standard reward's Q range read as [-100, 100] (a goal worth 100, gamma = 0.99)")
def boltzmann_scale_findings(data=None) -> list[Finding]:
    """Fig 4.5: what exp(Q/T) does to a choice (exact)."""
    p_gap5 = float(boltzmann_probabilities([5.0, 0.0], 1.0)[0])
    p_shift = float(boltzmann_probabilities([-95.0, -100.0], 1.0)[0])
    p_cold = float(boltzmann_probabilities([1.0, 0.0], 1.0)[0])
    against = "the Boltzmann formula P(a) = exp(Q(a)/T) / Σ exp(Q(b)/T), two actions"
    return [
        Finding(
            "with T = 1 exploration practically stops outside [−1, 1]",
            thesis="fig 4.5, p. 34",
            measured=f"two actions 5 apart: the better one is taken with P = {p_gap5:.4f} at T = 1 "
            f"(1 apart: {p_cold:.3f})",
            verdict=judge(p_gap5 > 0.99, otherwise=no("the choice stays soft"), why="a gap of 5 makes it greedy"),
            evidence=Exact({"P(better), Q = (5, 0), T = 1": p_gap5, "P(better), Q = (1, 0), T = 1": p_cold}, against),
        ),
        Finding(
            "negative Q-values keep Boltzmann exploring whatever T is",
            thesis="p. 34",
            measured=f"the same gap at −95 and −100: P = {p_shift:.4f}; only gap / T counts",
            verdict=no("it is the gaps' scale, not the sign")
            if math.isclose(p_shift, p_gap5, rel_tol=1e-9)
            else yes("negative values change the choice"),
            evidence=Exact(
                {"P(better), Q = (5, 0), T = 1": p_gap5, "P(better), Q = (−95, −100), T = 1": p_shift}, against
            ),  # fmt: skip
        ),
    ]


@findings(
    "4.6",
    experiment=temperature_study,
    thesis_scale=dict(runs=20, episodes=500),
    reading="the goal read as 100; T from 0.1 to 30 (the printed axis lost its digits); the run count is not "
    "printed: 20 runs of 500 episodes, the chapter's choice; the thesis's '1%' read as '1[00]%'",
    scale=_study_scale,
)
def temperature_findings(data) -> list[Finding]:
    """Fig 4.6 from a :class:`TemperatureStudy`."""
    from ..stats import interval

    sweep, reference, literal = data.sweep, data.reference, data.literal
    episodes, last = sweep.episodes, min(100, sweep.episodes)
    fin = sweep.per_run("steps", last) / last
    steps = expected_steps(ch4_world(sweep.problem, goal=sweep.goal))
    values = np.array(sweep.values)
    rows = []

    # 1. "almost 1[00]% uniform exploration independent of T": at every T of the thesis's range the
    #    end episodes would be as long as a random walk's
    thesis_T = [i for i, v in enumerate(values) if v >= 1.0 - 1e-9]
    if not thesis_T:
        raise ValueError("the temperature sweep must include temperatures of 1 or more")
    ends = {i: interval(fin[i]) for i in thesis_T}
    half = 0.5 * steps["random"]
    far = [i for i in thesis_T if ends[i].high < half]
    near = [i for i in thesis_T if ends[i].low >= half]
    lit = ""
    if literal is not None:
        lit = f"; with the goal worth 1, T = {max(literal.values):g} ends at {literal.final('steps')[0][-1]:,.0f}"
    if far:
        lo, hi = min(thesis_T, key=lambda i: ends[i].mean), max(thesis_T, key=lambda i: ends[i].mean)
        v1 = no(f"how much the agent explores depends on T: its end episodes take {ends[lo].mean:,.1f} steps at "
                f"T = {values[lo]:g} (the fastest policy {steps['fastest']:.1f}) and {ends[hi].mean:,.0f} at "
                f"T = {values[hi]:g}; at T = {', '.join(f'{values[i]:g}' for i in far)} clearly fewer than half a "
                "random walk's")  # fmt: skip
    elif len(near) == len(thesis_T):
        v1 = yes("every T of 1 or more ends near a random walk's steps")
    else:
        v1 = not_shown("the intervals of the end episodes straddle half a random walk's steps")
    rows.append(
        Finding(
            "almost uniform exploration whatever T, with the standard reward's large negative values",
            thesis="p. 35",
            measured=f"steps per episode, last {last} episodes: "
            + ", ".join(f"T = {values[i]:g} {ends[i].mean:,.1f}" for i in thesis_T)
            + f" (a random walk {steps['random']:,.0f}, the fastest policy {steps['fastest']:.1f}){lit}",
            verdict=v1,
            evidence=Exact(
                {
                    **{
                        f"T = {values[i]:g}, end steps an episode, 95 % interval": f"[{ends[i].low:,.1f}, "
                        f"{ends[i].high:,.1f}]"
                        for i in thesis_T
                    },  # fmt: skip
                    "random walk, expected steps": steps["random"],
                },
                against="the random walk's expected steps by dynamic programming: 'uniform' when a T's whole "
                "interval lies above half of them, not when it lies below",
            ),
        )
    )

    # 2. small T is erratic: sub-optimal loops (at T = 3), against the best ε-greedy agent
    if reference is not None and any(math.isclose(v, 3.0) for v in values):
        i3 = _index(sweep, 3.0)
        eps = reference.best("steps")
        n = min(episodes, reference.episodes)
        ref_tot = reference[eps].steps[:, :n].sum(axis=1).astype(np.float64)
        ref_fin = reference[eps].steps[:, n - min(100, n) : n].mean(axis=1).astype(np.float64)
        t3_tot = sweep.results[i3].steps[:, :n].sum(axis=1).astype(np.float64)
        t3_fin = sweep.results[i3].steps[:, n - min(100, n) : n].mean(axis=1).astype(np.float64)
        e_spread = compared("T = 3", _spread_values(t3_tot), f"ε = {eps:g}", _spread_values(ref_tot),
                            expect="higher", metric="a run's distance from the median total steps",
                            episodes=_episodes(1, n))  # fmt: skip
        e_loops = compared("T = 3", t3_fin, f"ε = {eps:g}", ref_fin, expect="higher", metric="steps per episode",
                           episodes=_episodes(n - min(100, n) + 1, n))  # fmt: skip
        rows.append(
            Finding(
                "small T is erratic: sub-optimal loops (T < 5; at T = 3)",
                thesis="fig 4.6, p. 35",
                measured=f"SD of the runs' total steps: T = 3 {t3_tot.std():,.0f}, the best ε (= {eps:g}) "
                f"{ref_tot.std():,.0f}; steps per episode at the end: T = 3 {t3_fin.mean():.1f}, "
                f"ε = {eps:g} {ref_fin.mean():.1f}",
                verdict=_rule(
                    e_spread,
                    e_loops,
                    yes_why="more spread, and longer routes at the end",
                    partly_why="T = 3's runs spread more, but they do not end in loops"
                    if e_spread.level == "yes"
                    else "longer routes at the end, but no more spread",
                    no_why=f"T = 3's runs end on near-fastest routes ({t3_fin.mean():.1f} steps an episode, the "
                    f"fastest policy {steps['fastest']:.1f}), shorter than ε = {eps:g}'s; "
                    + (
                        "their larger spread is not shown at this scale"
                        if e_spread.level == "not shown"
                        else "and they spread no more"
                    ),
                    unclear_why="neither a larger spread nor longer routes at the end are shown at this scale",
                ),  # fmt: skip
                evidence=(e_spread, e_loops),
            )
        )

    # 3. Boltzmann is worse than epsilon-greedy with the standard reward
    if reference is not None:
        n = min(episodes, reference.episodes)
        eps = reference.best("steps")
        eps_tot = reference[eps].steps[:, :n].sum(axis=1).astype(np.float64)
        t_first = [r.steps[:, :n].sum(axis=1).astype(np.float64) for r in sweep.results]
        bt = int(np.argmin([t.mean() for t in t_first]))
        e_worse = compared(f"T = {values[bt]:g}", t_first[bt], f"ε = {eps:g}", eps_tot, expect="higher",
                           metric="total steps", episodes=_episodes(1, n))  # fmt: skip
        usual = [i for i in thesis_T if i != bt]
        rows.append(
            Finding(
                "Boltzmann is worse than ε-greedy with the standard reward",
                thesis="pp. 35, 38",
                measured=f"mean total steps, first {n} episodes: the best ε (= {eps:g}) {eps_tot.mean():,.0f}; "
                f"the best T (= {values[bt]:g}) {t_first[bt].mean():,.0f}"
                + (f"; T = {values[usual[0]]:g} {t_first[usual[0]].mean():,.0f}" if usual else ""),
                verdict=_rule(
                    e_worse,
                    yes_why=f"even the best T costs {t_first[bt].mean() / eps_tot.mean() - 1:.0%} "
                    "more steps than the best ε",
                ),  # fmt: skip
                evidence=e_worse,
            )
        )
    return rows


@findings("4.7", reading="the layout is our drawing of the lost figure; the goal '1[00]', the obstacle '-1[0]'")
def hidden_goal_task_findings(data=None) -> list[Finding]:
    """Fig 4.7: the hidden-goal task's two paths (exact: value iteration). The layout is the
    course's drawing, so this is a check of the course's set-up."""
    world = ch4_world("hidden-goal")
    paths = hidden_goal_paths(world)
    best, sub = (path_reward(world, paths[k]) for k in ("optimal", "without G"))
    through = sum(world.kind_of(s) == "o" for s in paths["optimal"])
    ok = world.kind_of(paths["optimal"][-1]) == "G" and world.kind_of(paths["without G"][-1]) == "g"
    return [
        Finding(
            "our task is the thesis's: two easy sub-optimal goals, one high-reward goal behind painful but "
            "penetrative obstacles",
            thesis="fig 4.7 (lost), pp. 35-36",
            measured=f"our drawing: optimal {len(paths['optimal']) - 1} steps through {through} obstacles, "
            f"{best:+.0f}; best without G {len(paths['without G']) - 1} steps, {sub:+.0f}",
            verdict=yes("the optimal path leads through the obstacles to G; the layout is ours")
            if ok and through > 0 and best > sub
            else no("the optimal path does not lead through the obstacles to G"),
            kind="course",
            evidence=Exact(
                {
                    "optimal path, steps": len(paths["optimal"]) - 1,
                    "obstacles on it": int(through),
                    "optimal path, reward": best,
                    "best path without G, steps": len(paths["without G"]) - 1,
                    "best path without G, reward": sub,
                },
                against="value iteration, gamma = 0.99",
            ),
        )
    ]


@findings(
    "4.8",
    experiment=hidden_goal_sweep,
    thesis_scale=dict(runs=40, episodes=1000),
    reading="the thesis's run and episode counts are not printed: 40 runs of 1000 episodes per T, the chapter's "
    "choice; a run 'learns G' when the greedy path of its final Q table leads to G",
)
def hidden_goal_findings(sweep) -> list[Finding]:
    """Fig 4.8 from the hidden-goal temperature sweep."""
    world = ch4_world(sweep.problem, goal=None)
    optimal = path_reward(world, hidden_goal_paths(world)["optimal"])
    values = np.array(sweep.values)
    episodes, last = sweep.episodes, min(100, sweep.episodes)
    end = _episodes(episodes - last + 1, episodes)
    learned = [exploits_goal(r, world).astype(np.float64) for r in sweep.results]  # 1 or 0 per run
    found = [found_goal(r).astype(np.float64) for r in sweep.results]
    final = sweep.per_run("reward", last) / last  # each run's reward per episode at the end
    cold = [i for i, v in enumerate(values) if v <= 2.0 + 1e-9]
    mid = [i for i, v in enumerate(values) if 5.0 - 1e-9 <= v <= 15.0 + 1e-9]
    hot = [i for i, v in enumerate(values) if v >= 20.0 - 1e-9]
    if not (cold and mid and hot):
        raise ValueError("the hidden-goal sweep must include temperatures up to 2, from 5 to 15 and from 20")
    name = lambda i: f"T = {values[i]:g}"  # noqa: E731
    learn_metric = "runs whose greedy path goes to G (1 or 0 a run)"
    rows = []

    # 1. greedier agents never find it: against the balanced agent that learns it most often
    bm = max(mid, key=lambda i: learned[i].mean())
    e_cold = tuple(compared(name(i), learned[i], name(bm), learned[bm], expect="lower", metric=learn_metric,
                            episodes=f"after {episodes:,} episodes") for i in cold)  # fmt: skip
    rows.append(
        Finding(
            "greedier agents never find the high-reward goal",
            thesis="fig 4.8",
            measured="runs that learn G: "
            + ", ".join(f"{name(i)} {_count(learned[i])}" for i in cold)
            + f" ({name(bm)}: {_count(learned[bm])}); that enter G at least once: "
            + ", ".join(f"{name(i)} {_count(found[i])}" for i in cold),
            verdict=_rule(*e_cold, yes_why=f"they settle for g: {int(sum(learned[i].sum() for i in cold))} of "
                          f"{sum(learned[i].size for i in cold)} runs at T ≤ 2 learn to go to G, though "
                          f"{int(sum(found[i].sum() for i in cold))} enter it at least once by chance"),
            evidence=e_cold,
        )
    )  # fmt: skip

    # 2. balanced agents find it and use it: they earn more at the end than any greedier or wilder agent
    outside = [i for i in cold + hot]
    bo = max(outside, key=lambda i: final[i].mean())
    e_mid = tuple(compared(name(i), final[i], name(bo), final[bo], expect="higher", metric="reward per episode",
                           episodes=end) for i in mid)  # fmt: skip
    rows.append(
        Finding(
            "balanced agents find it and use it",
            thesis="fig 4.8",
            measured="runs that learn G: " + ", ".join(f"{name(i)} {_count(learned[i])}" for i in mid)
            + f"; reward per episode, last {last} episodes: "
            + ", ".join(f"{name(i)} {final[i].mean():+.1f}" for i in mid)
            + f" (the best other, {name(bo)}, {final[bo].mean():+.1f}; optimal {optimal:+.0f})",
            verdict=_rule(*e_mid, yes_why="every T from 5 to 15 ends with more reward than any greedier or "
                          "more explorative T"),
            evidence=e_mid,
        )
    )  # fmt: skip

    # 3. very explorative agents find it but do not exploit it
    greediest = min(cold, key=lambda i: values[i])
    best_mid = max(mid, key=lambda i: final[i].mean())
    e_hot = []
    for i in hot:
        e_hot.append(compared(name(i), learned[i], name(greediest), learned[greediest], expect="higher",
                              metric=learn_metric, episodes=f"after {episodes:,} episodes"))  # fmt: skip
        e_hot.append(compared(name(i), final[i], name(best_mid), final[best_mid], expect="lower",
                              metric="reward per episode", episodes=end))  # fmt: skip
    rows.append(
        Finding(
            "very explorative agents find it but do not exploit it",
            thesis="fig 4.8",
            measured="runs that learn G: " + ", ".join(f"{name(i)} {_count(learned[i])}" for i in hot)
            + f"; reward per episode, last {last} episodes: "
            + ", ".join(f"{name(i)} {final[i].mean():+.1f}" for i in hot)
            + f" ({name(best_mid)}: {final[best_mid].mean():+.1f})",
            verdict=_rule(*e_hot, yes_why="their greedy paths know the way to G, but they keep acting nearly "
                          "at random"),
            evidence=tuple(e_hot),
        )
    )  # fmt: skip
    return rows


@findings(
    "4.9",
    experiment=max_boltzmann_comparison,
    thesis_scale=dict(runs=30, episodes=1000),
    reading="the legend read as ε-greedy ε = .5, Boltzmann T = 5, 8, 1[0], Max-Boltzmann ε = .6 with T = 5, 1[0], "
    "15; the 15x15 maze with the goal read as 100; the run count is not printed: 30 runs",
    scale=_comparison_scale,
)
def max_boltzmann_findings(cmp) -> list[Finding]:
    """Fig 4.9 from the comparison of ``MAX_BOLTZMANN_AGENTS``."""
    thesis_mb = "Max-Boltzmann ε=0.6 T=15"
    results = dict(cmp.items())
    total = {n: r.reward.sum(axis=1).astype(np.float64) for n, r in results.items()}
    mbs = [n for n in total if n.startswith("Max-Boltzmann")]
    others = [n for n in total if n not in mbs]
    boltz = [n for n in others if n.startswith("Boltzmann")]
    if thesis_mb not in total or not others or not boltz:
        raise ValueError(f"cmp must hold {thesis_mb!r}, Boltzmann and ε-greedy agents; it holds {list(total)}")
    episodes = next(iter(results.values())).episodes
    whole = _episodes(1, episodes)
    n = min(100, episodes)
    first = {k: r.steps[:, :n].sum(axis=1).astype(np.float64) for k, r in results.items()}
    mean = {k: v.mean() for k, v in total.items()}

    e_beats = tuple(compared(thesis_mb, total[thesis_mb], k, total[k], expect="higher", metric="total reward",
                             episodes=whole) for k in others)  # fmt: skip
    e_start = tuple(compared(thesis_mb, first[thesis_mb], k, first[k], expect="lower", metric="total steps",
                             episodes=_episodes(1, n)) for k in boltz)  # fmt: skip
    rivals = [k for k in mbs if k != thesis_mb]
    e_best = tuple(compared(thesis_mb, total[thesis_mb], k, total[k], expect="higher", metric="total reward",
                            episodes=whole) for k in rivals)  # fmt: skip
    rows = [
        Finding(
            "Max-Boltzmann beats Boltzmann and ε-greedy (at the thesis's settings)",
            thesis="fig 4.9",
            measured=f"mean total reward: {thesis_mb} {mean[thesis_mb]:+,.0f}; "
            + ", ".join(f"{k} {mean[k]:+,.0f}" for k in others),
            verdict=_rule(*e_beats, yes_why="more reward than every Boltzmann and ε-greedy agent compared"),
            evidence=e_beats,
        ),
        Finding(
            "no high initial cost (unlike Boltzmann)",
            thesis="p. 38",
            measured=f"mean steps in the first {n} episodes: {thesis_mb} {first[thesis_mb].mean():,.0f}; "
            + ", ".join(f"{k} {first[k].mean():,.0f}" for k in boltz),
            verdict=_rule(*e_start, yes_why="it starts cheaper than every Boltzmann agent"),
            evidence=e_start,
        ),
    ]
    if rivals:
        best = max(mbs, key=mean.get)
        rows.append(
            Finding(
                "ε = 0.6, T = 15 is the best combination",
                thesis="p. 38",
                measured=f"mean total reward: {thesis_mb} {mean[thesis_mb]:+,.0f}; "
                + ", ".join(f"{k} {mean[k]:+,.0f}" for k in rivals),
                verdict=_rule(*e_best, no_why=f"on this maze {best} earns more"),
                evidence=e_best,
            )
        )
    return rows


@findings(
    "4.10",
    experiment=directed_comparison,
    thesis_scale=dict(runs=20, episodes=2000),
    reading="the legend read as frequency-based K = 400, 500, 600 exploring episodes with c = 5, error-based c = 1, 5, "
    "Boltzmann T = 10, 20, 30, Max-Boltzmann ε = .8 with T = 30, 40; a directed agent explores by Q_exp for K "
    "episodes, then acts greedily on Q; gamma_exp = 0.9; the map is ours; 'converged' = a run's reward, averaged "
    "over 20 episodes, stays at 90 % of the optimum or above",
    scale=_comparison_scale,
)
def directed_findings(cmp) -> list[Finding]:
    """Fig 4.10 from the comparison of ``DIRECTED_AGENTS`` on the tougher hidden-goal task."""
    hard = ch4_world("hidden-goal-hard", goal=None)
    optimal = path_reward(hard, hidden_goal_paths(hard)["optimal"])
    results = dict(cmp.items())
    episodes = next(iter(results.values())).episodes
    learned = {k: exploits_goal(r, hard).astype(np.float64) for k, r in results.items()}
    found = {k: found_goal(r).astype(np.float64) for k, r in results.items()}
    freq = {int(k.split("K=")[1]): k for k in results if k.startswith("frequency")}
    errors = [k for k in results if k.startswith("error")]
    undirected = [k for k in results if k.startswith(("Boltzmann", "Max-Boltzmann"))]
    if 400 not in freq or not errors or not undirected:
        raise ValueError(
            f"cmp must hold 'frequency K=400', error-based and undirected agents; it holds {list(results)}"
        )
    rows = []

    # 1. low initial costs: reward while the K = 400 agent explores
    n = min(400, episodes)
    first = {k: r.reward[:, :n].sum(axis=1).astype(np.float64) for k, r in results.items()}
    f400 = freq[400]
    e_first = tuple(compared(f400, first[f400], k, first[k], expect="higher", metric="total reward",
                             episodes=_episodes(1, n)) for k in undirected)  # fmt: skip
    best_und = max(undirected, key=lambda k: first[k].mean())
    rows.append(
        Finding(
            "frequency-based exploration has low initial costs",
            thesis="fig 4.10",
            measured=f"mean reward in the first {n} episodes: {f400} {first[f400].mean():+,.0f}; "
            f"the best undirected, {best_und}, {first[best_und].mean():+,.0f}",
            verdict=_rule(*e_first, yes_why="it loses less reward than every undirected agent while it explores"),
            evidence=e_first,
        )
    )

    # 2. sudden convergence when exploring stops; too early a switch and it does not converge
    ok = sorted(K for K, k in freq.items() if learned[k].mean() >= 0.9 and K + 15 < episodes)
    shares = ", ".join(f"K = {K}: {_count(learned[freq[K]])}" for K in sorted(freq))
    if not ok:
        rows.append(
            Finding(
                "it converges suddenly, when exploring stops; too early and it does not converge",
                "fig 4.10, p. 41",
                f"runs that learn G: {shares}",
                no(f"no frequency agent learns G in {episodes} episodes"),
            )
        )
        K = max(freq)
    else:
        K = ok[0]
        reward = results[freq[K]].reward.astype(np.float64)
        before, after = reward[:, max(0, K - 10) : K].mean(axis=1), reward[:, K + 5 : K + 15].mean(axis=1)
        e_jump = compared(f"{freq[K]}, after", after, f"{freq[K]}, before", before, expect="higher",
                          metric="reward per episode", episodes=f"episodes {K + 6:,}-{K + 15:,} against "
                          f"{max(0, K - 10) + 1:,}-{K:,}")  # fmt: skip
        evidence = [e_jump]
        early = [k for k in sorted(freq) if k < K]
        for k in early:
            evidence.append(compared(freq[k], learned[freq[k]], freq[K], learned[freq[K]], expect="lower",
                                     metric="runs whose greedy path goes to G (1 or 0 a run)",
                                     episodes=f"after {episodes:,} episodes"))  # fmt: skip
        note = "" if K <= 400 else f"; our minimum K is {K}, not the thesis's 400"
        rows.append(
            Finding(
                "it converges suddenly, when exploring stops; too early and it does not converge",
                thesis="fig 4.10, p. 41",
                measured=f"{freq[K]}: mean reward {before.mean():+.0f} an episode just before episode {K}, "
                f"{after.mean():+.0f} just after (optimal {optimal:+.0f}); runs that learn G: {shares}",
                verdict=_rule(
                    *evidence,
                    yes_why="the reward jumps at the switch, and every earlier switch fails" + note,
                    partly_why=(
                        "the reward jumps at the switch, but not every earlier switch fails"
                        if e_jump.level == "yes"
                        else "earlier switches fail, but the reward does not jump at the switch"
                    )
                    + note,
                ),  # fmt: skip
                evidence=tuple(evidence),
            )
        )

    # 3. error-based exploration struggles when the way to the reward hurts (against frequency-based)
    e_err = tuple(compared(k, found[k], f400, found[f400], expect="lower",
                           metric="runs that enter G at least once (1 or 0 a run)",
                           episodes=f"episodes 1-{episodes:,}") for k in errors)  # fmt: skip
    rows.append(
        Finding(
            "error-based exploration struggles when the way to the reward hurts",
            thesis="p. 40",
            measured="runs that enter G at least once: "
            + ", ".join(f"{k} {_count(found[k])}" for k in [*errors, f400]),
            verdict=_rule(
                *e_err, yes_why="the error-based agents avoid the painful door; frequency-based walks through it"
            ),  # fmt: skip
            evidence=e_err,
        )
    )

    # 4. the undirected agents converge faster than frequency-based (K: the first switch that learns G)
    level = 0.9 * optimal
    settle = {k: _settles_per_run(results[k], level) for k in [*undirected, freq[K]]}
    e_fast = tuple(compared(k, settle[k], freq[K], settle[freq[K]], expect="lower",
                            metric="episode of convergence (never: after the last)",
                            episodes=f"episodes 1-{episodes:,}") for k in undirected)  # fmt: skip
    never = {k: int((settle[k] > episodes).sum()) for k in settle}
    rows.append(
        Finding(
            "Boltzmann and Max-Boltzmann converge faster than frequency-based",
            thesis="p. 40",
            measured=f"runs that converge (reward ≥ {level:+.0f} an episode, over 20 episodes, from then on): "
            + ", ".join(f"{k} {settle[k].size - never[k]} of {settle[k].size}" for k in settle)
            + f"; {freq[K]}'s converge from episode {np.median(settle[freq[K]]):,.0f} (median)",
            verdict=_rule(
                *e_fast,
                no_why=f"on our map {freq[K]} converges first: the undirected agents keep "
                "exploring, and few of their runs settle near the optimum",
            ),  # fmt: skip
            evidence=e_fast,
        )
    )

    # 5. the course's reading of the switch: c cannot matter
    if len(errors) >= 2:
        same = bool(np.array_equal(results[errors[0]].steps, results[errors[1]].steps))
        rows.append(
            Finding(
                "(check of the switch reading) under the library's switch the scaling constant c cannot matter",
                thesis="— (the legends vary c)",
                measured=f"{errors[0]} and {errors[1]} identical to the last step: {same}",
                verdict=yes("c scales Q_exp, and the argmax ignores a scale (chapter section 2.4)")
                if same
                else no("c changes the runs"),
                kind="course",
                evidence=Exact({"identical steps in every run": same}, against=f"{errors[0]} and {errors[1]}"),
            )
        )
    return rows


@findings(
    "4.11",
    experiment=large_maze_comparison,
    thesis_scale=dict(runs=10, episodes=1000, progress=None),
    reading="the maze '1x1' read as 100x100 with '8.' = 80,000 pairs; 1[0] runs, 1000 episodes read off the "
    "total-reward axis; the legend read as frequency K = 400, Boltzmann T = 10, 30, Max-Boltzmann; ε-greedy ε = 0.01 "
    "added (the thesis left it out)",
    scale=_comparison_scale,
)
def large_maze_findings(cmp) -> list[Finding]:
    """Fig 4.11 from the comparison of ``LARGE_MAZE_AGENTS`` on the random 100x100 maze."""
    results = dict(cmp.items())
    freq = next((k for k in results if k.startswith("frequency")), None)
    eps = [k for k in results if k.startswith("ε-greedy")]
    thesis_agents = [k for k in results if k.startswith(("Boltzmann", "Max-Boltzmann"))]
    if freq is None or not thesis_agents:
        raise ValueError(f"cmp must hold a frequency agent and undirected ones; it holds {list(results)}")
    episodes = results[freq].episodes
    whole = _episodes(1, episodes)
    total = {k: r.steps.sum(axis=1).astype(np.float64) for k, r in results.items()}
    K = int(freq.split("K=")[1]) if "K=" in freq else 400
    start = K + 50  # a few episodes after the switch, once the exploring episode has ended
    after = None
    if episodes > start:
        after = {k: r.steps[:, start:].mean(axis=1).astype(np.float64) for k, r in results.items()}
    rows = []

    e_total = tuple(compared(freq, total[freq], k, total[k], expect="lower", metric="total steps", episodes=whole)
                    for k in thesis_agents)  # fmt: skip
    rows.append(
        Finding(
            "frequency-based exploration beats the undirected strategies at scale",
            thesis="fig 4.11, p. 42",
            measured=f"mean total steps in {episodes:,} episodes: "
            + "; ".join(f"{k} {total[k].mean():,.0f}" for k in [freq, *thesis_agents]),
            verdict=_rule(*e_total, yes_why="it needs fewer steps than every strategy the thesis compared"),
            evidence=e_total,
        )
    )

    if after is None:
        rows.append(
            Finding(
                "frequency-based converges faster than anyone else",
                thesis="fig 4.11",
                measured=f"the runs end at episode {episodes}, before its switch at {K}",
                verdict=not_shown(f"the runs end before the switch: it needs more than {start} episodes"),
            )
        )
    else:
        late = _episodes(start + 1, episodes)
        e_after = tuple(compared(freq, after[freq], k, after[k], expect="lower", metric="steps per episode",
                                 episodes=late) for k in thesis_agents)  # fmt: skip
        rows.append(
            Finding(
                "frequency-based converges faster than anyone else (once it stops exploring)",
                thesis="fig 4.11",
                measured=f"mean steps per episode from episode {start + 1}: "
                + "; ".join(f"{k} {after[k].mean():,.0f}" for k in [freq, *thesis_agents]),
                verdict=_rule(*e_after, yes_why=f"after its switch at episode {K} its episodes are the shortest"),
                evidence=e_after,
            )
        )

    if eps:
        e = eps[0]
        e_eps = [compared(freq, total[freq], e, total[e], expect="lower", metric="total steps", episodes=whole)]
        if after is not None:
            e_eps.append(compared(freq, after[freq], e, after[e], expect="lower", metric="steps per episode",
                                  episodes=_episodes(start + 1, episodes)))  # fmt: skip
        rows.append(
            Finding(
                f"(the course's addition) frequency-based beats {e} too, which the thesis left out",
                thesis="— (p. 42 calls directed exploration superior in general)",
                measured=f"mean total steps: {freq} {total[freq].mean():,.0f}, {e} {total[e].mean():,.0f}"
                + (f"; per episode from episode {start + 1}: {after[freq].mean():,.0f} against "
                   f"{after[e].mean():,.0f}" if after is not None else ""),
                verdict=_rule(*e_eps, partly_why=f"{e} is cheaper in total (its greedy part explores untried "
                              "pairs by itself), but slower once the frequency agent stops exploring",
                              no_why=f"{e} costs fewer steps"),
                kind="course",
                evidence=tuple(e_eps),
            )
        )  # fmt: skip
    return rows


def annealing_findings(cmp) -> list[Finding]:
    """Section 4.1 (no figure in the thesis, so no store entry): Wiering's annealed learning rate
    against a constant one, from ``annealing_comparison()``; :func:`annealing_verdicts` shows them
    as a preview at the chapter's scale."""
    results = dict(cmp.items())
    total = {n: r.steps.sum(axis=1).astype(np.float64) for n, r in results.items()}
    base = "constant α=0.2"
    annealed = [n for n in total if n != base]
    if base not in total or not annealed:
        raise ValueError(f"cmp must hold {base!r} and annealed agents; it holds {list(total)}")
    whole = _episodes(1, next(iter(results.values())).episodes)
    beta = {n: float(n.split("^")[1]) for n in annealed}
    strong = max(annealed, key=beta.get)
    mean = {n: v.mean() for n, v in total.items()}
    e_strong = compared(strong, total[strong], base, total[base], expect="higher", metric="total steps",
                        episodes=whole)  # fmt: skip
    e_all = tuple(compared(n, total[n], base, total[base], expect="higher", metric="total steps", episodes=whole)
                  for n in sorted(annealed, key=beta.get))  # fmt: skip
    return [
        Finding(
            "annealing with β near 1 is slow: early pairs stop learning before the goal's value arrives",
            thesis="argued (p. 31), no figure",
            measured=f"mean total steps: {strong} {mean[strong]:,.0f}, {mean[strong] / mean[base]:.1f}× the "
            f"constant α's {mean[base]:,.0f}",
            verdict=_rule(e_strong, yes_why=f"{strong} needs more steps than the constant α"),
            evidence=e_strong,
        ),
        Finding(
            "there is no reason to anneal α: every annealed rate costs more than the constant one",
            thesis="argued (p. 31)",
            measured="mean total steps against the constant α's: "
            + ", ".join(f"{n} {mean[n] / mean[base]:.2f}×" for n in sorted(annealed, key=beta.get)),
            verdict=_rule(
                *e_all,
                yes_why="every annealed rate tried is slower",
                partly_why="it depends on β: "
                + ", ".join(
                    f"{e.a} is {'cheaper' if e.level == 'no' else 'not shown slower'}"
                    for e in e_all
                    if e.level != "yes"
                ),
            ),  # fmt: skip
            evidence=e_all,
        ),
    ]


def annealing_verdicts(cmp) -> VerdictTable:
    """The findings of :func:`annealing_findings` as a table. Section 4.1 has no thesis figure, so
    they have no entry in the verdict store: the table is a preview at ``cmp``'s scale."""
    return VerdictTable(annealing_findings(cmp), _comparison_scale(cmp), judged="preview")
