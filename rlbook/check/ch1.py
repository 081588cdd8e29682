"""Checks of exercise 1: the Q-learning update and the agent-environment loop."""

from __future__ import annotations

import math

import numpy as np

from . import TIME_LIMIT, Fail, Report, call, criterion, num, show
from .cases import problem, random_mdp

__all__ = ["q_update", "q_learning_episode", "student_learner"]


# -- chapter 1: the Q-learning update and the agent-environment loop --------------------------------
def q_update(fn, *, quiet=False) -> Report:
    """Check ``fn(Q, s, a, r, s2, done, alpha, gamma)``, which must return the new value of Q[s][a]
    after one Q-learning step (eq. 2.14): Q + alpha * (r + gamma * max Q[s2] - Q), with the
    bracketed future left out when s2 is terminal (``done``)."""
    report = Report("Exercise 1.1 - the Q-learning update")

    def expect(Q, s, a, r, s2, done, alpha, gamma):
        target = r if done else r + gamma * max(Q[s2])
        return Q[s][a] + alpha * (target - Q[s][a])

    def run(i, args):
        Q = args[0]
        given = [list(row) for row in Q]
        got = call(fn, (given,) + args[1:], i)
        want = expect(Q.tolist(), *args[1:])
        if not isinstance(got, (int, float, np.floating)) or not math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-12):
            _, s, a, r, s2, done, alpha, gamma = args
            hint = ""
            if done and math.isclose(got, r, abs_tol=1e-12) and alpha != 1.0:
                hint = " (at a terminal step the target is r, but Q still moves only alpha of the way)"
            elif not done and math.isclose(got, Q[s, a] + alpha * (r + gamma * Q[s2, a] - Q[s, a]), abs_tol=1e-12):
                hint = " (the target uses max over the actions in s2, not the same action)"
            raise Fail(
                f"case {i}: Q={Q.tolist()}, s={s}, a={a}, r={r:g}, s2={s2}, done={done}, alpha={alpha:g}, "
                f"gamma={gamma:g}: you returned {got!r}, expected {num(want)}{hint}"
            )

    # Visible cases by hand, so that each plausible mistake shows: a discount below 1, a best next
    # action other than a, a terminal step with alpha < 1 and Q(s, a) != r. The hidden ones (3 and 2,
    # at random) are in the grader-only grading/hidden.py.
    Q = np.array([[0.0, 1.0, -1.0], [2.0, 0.5, 3.0], [-2.0, -1.0, 0.0], [1.5, 1.5, 0.0]])
    step = [(Q, 0, 1, -1.0, 1, False, 0.5, 0.9), (Q, 3, 0, 0.0, 2, False, 0.1, 1.0)]
    end = [(Q, 1, 2, 1.0, 3, True, 0.5, 0.9), (Q, 2, 0, -1.0, 3, True, 0.1, 1.0)]
    criterion(report, "a step into a non-terminal state", 1, (step, 3), run)
    criterion(report, "a step into a terminal state", 1, (end, 2), run)
    return show(report, quiet)


_STUDENT_LEARNER = None


def student_learner(episode):
    """A learner class, registered (reference only) with the student's episode function."""
    global _STUDENT_LEARNER
    from ..agents.base import Learner
    from ..parts import register

    if _STUDENT_LEARNER is None:
        _STUDENT_LEARNER = type("YourLearner", (Learner,), {"__doc__": "The learner the exercise checks."})
    return register(episode=episode, kernel=None)(_STUDENT_LEARNER)


def q_learning_episode(episode, *, quiet=False) -> Report:
    """Check an episode function ``episode(world, learner, explore, Q, rng, ctx)`` (the signature
    every registered learner has) against ``rl.QLearning``'s, from the same seeds: the same steps,
    rewards, updates and Q table after every run, to the last bit."""
    from ..agents.onestep import QLearning
    from ..explore import EpsilonGreedy, Uniform
    from ..run import run

    report = Report("Exercise 1.2 - a Q-learning episode")
    learner = student_learner(episode)
    # The third case cuts its episodes at 400 steps: some end at the goal, some are truncated, so the
    # fourth value returned (truncated) is compared too.
    cases_visible = [
        ("sutton-cliff", 0.5, 1.0, EpsilonGreedy(0.1), 3, 0),
        ("random MDP", 0.3, 0.9, Uniform(), 5, 1),
        ("sutton-dyna-maze", 0.5, 0.95, EpsilonGreedy(0.1), 8, 4),
    ]
    cases_hidden = 2  # in grading/hidden.py

    def world_of(name, seed):
        if name == "random MDP":
            return random_mdp(seed)
        return problem(name, max_steps=400 if name == "sutton-dyna-maze" else 500)

    def run_case(i, c):
        name, alpha, gamma, explore, episodes, seed = c
        world = world_of(name, seed)
        mine = call(
            lambda: run(
                world,
                learner(alpha=alpha, gamma=gamma, explore=explore),
                episodes=episodes,
                seed=seed,
                backend="reference",
                progress=False,
            ),
            (),
            i,
            limit=5 * TIME_LIMIT,
        )
        ref = run(
            world,
            QLearning(alpha=alpha, gamma=gamma, explore=explore),
            episodes=episodes,
            seed=seed,
            backend="reference",
            progress=False,
        )
        where = f"case {i} ({name}, alpha={alpha:g}, gamma={gamma:g}, {explore!r}, seed {seed})"
        for e in range(episodes):
            for field_name, unit in (("steps", "steps"), ("reward", "total reward"), ("updates", "updates")):
                got, want = getattr(mine, field_name)[0, e], getattr(ref, field_name)[0, e]
                if got != want:
                    hint = ""
                    if field_name == "steps" and got > want:
                        hint = " (does the episode stop when it enters a terminal state?)"
                    raise Fail(f"{where}: episode {e + 1} has {num(got)} {unit}, expected {num(want)}{hint}")
            got, want = bool(mine.truncated[0, e]), bool(ref.truncated[0, e])
            if got != want:
                said = "truncated" if got else "not truncated"
                raise Fail(
                    f"{where}: episode {e + 1} ({num(mine.steps[0, e])} steps) is {said} by your function's fourth "
                    f"value, expected {want}: True only when the episode stopped at world.max_steps "
                    f"({world.max_steps}) without entering a terminal state"
                )
        diff = np.argwhere(mine.Q[0] != ref.Q[0])
        if diff.size:
            s, a = diff[0]
            raise Fail(
                f"{where}: after {episodes} episodes Q[{s}, {a}] = {num(mine.Q[0, s, a])}, "
                f"expected {num(ref.Q[0, s, a])}"
            )

    criterion(
        report,
        "the same episodes and Q table as rl.QLearning, seed for seed",
        2,
        (cases_visible, cases_hidden),
        run_case,
    )
    return show(report, quiet)


# -- experiments (issue 20): the student runs an experiment and returns its numbers and verdicts -----------
def _experiment_answer(fn, keys, name, *, factor=60):
    """``fn()``'s answer, a dict with ``keys``: called once (within ``factor`` times the time per case,
    read at call time), or a Fail that says what is missing. Shared by every chapter's experiment."""
    from . import TIME_LIMIT as limit  # noqa: N811 - read at call time (tests shorten it)

    answer = call(fn, (), 1, limit=factor * limit)
    if not isinstance(answer, dict):
        raise Fail(f"{name} returned {type(answer).__name__}; return a dict with the keys {', '.join(keys)}")
    missing = [k for k in keys if k not in answer]
    if missing:
        raise Fail(f"the dict {name} returned has no {', '.join(missing)}")
    return answer


def _near(got, want, rel=1e-9, abs_tol=1e-12) -> bool:
    """Whether ``got`` is a number within ``rel`` (relative) of ``want``."""
    try:
        got = float(got)
    except (TypeError, ValueError):
        return False
    return math.isclose(got, float(want), rel_tol=rel, abs_tol=abs_tol)


#: Exercise 1.4's experiment, fixed so that the check can re-run it.
EXPERIMENT_1 = dict(world="sutton-cliff", alpha=0.5, gamma=1.0, epsilon=0.1, episodes=200, runs=10, seed=0, last=50)
_EXPERIMENT_1_KEYS = ("optimal_steps", "greedy_steps", "low", "high", "learned_optimal", "behaves_optimally")
_RERUNS: dict = {}  # the checks' own runs of a fixed experiment, made once per process


def _cliff_numbers():
    """The numbers of exercise 1.4 as the check computes them: the DP optimum, the greedy paths and
    the 95 % t interval of the per-run mean steps over the last episodes."""
    if "ch1" not in _RERUNS:
        from .. import dp, stats
        from ..agents.onestep import QLearning
        from ..explore import EpsilonGreedy
        from ..figures import path_counts, path_steps
        from ..run import run

        e = EXPERIMENT_1
        world = problem(e["world"])
        optimal = path_steps(world, dp.value_iteration(world, gamma=e["gamma"]).Q)
        agent = QLearning(alpha=e["alpha"], gamma=e["gamma"], explore=EpsilonGreedy(e["epsilon"]))
        res = run(world, agent, episodes=e["episodes"], runs=e["runs"], seed=e["seed"], progress=False)
        iv = stats.interval(res.steps[:, -e["last"] :].mean(axis=1))
        _RERUNS["ch1"] = (optimal, path_counts(world, res.Q), iv)
    return _RERUNS["ch1"]


def cliff_behaviour(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 1.4's experiment on Sutton & Barto's cliff: a dict with the optimal
    path length found by DP (``optimal_steps``), the greedy path lengths of the learned Q tables
    (``greedy_steps``, ``{steps: runs}`` as ``rl.figures.path_counts`` gives them), the 95 % t
    interval of the per-run mean steps over the last 50 episodes (``low``, ``high``) and two
    verdicts: ``learned_optimal`` (every run's greedy path is optimal) and ``behaves_optimally``
    (the interval contains the optimal length). The check re-runs the experiment itself."""
    report = Report("Exercise 1.4 - Experiment: does Q-learning behave as well as it has learned?")
    answer = _experiment_answer(fn, _EXPERIMENT_1_KEYS, "my_cliff_experiment")
    optimal, paths, iv = _cliff_numbers()
    one = ([None], [])

    def dp_optimum(i, _):
        if answer["optimal_steps"] != optimal:
            raise Fail(
                f"optimal_steps is {_shown(answer['optimal_steps'])}; the greedy path of value iteration's Q "
                f"(gamma = 1) takes {optimal} steps from the start to the goal"
            )

    def measured(i, _):
        got = answer["greedy_steps"]
        if not isinstance(got, dict) or {int(k): int(v) for k, v in got.items()} != paths:
            raise Fail(f"greedy_steps is {_shown(got)}; re-running the experiment the check finds {paths}")
        if not (_near(answer["low"], iv.low) and _near(answer["high"], iv.high)):
            raise Fail(
                f"your interval is [{_shown(answer['low'])}, {_shown(answer['high'])}]; re-running the experiment "
                f"the check finds [{num(iv.low)}, {num(iv.high)}] (rl.stats.interval of each run's mean steps over "
                f"its last {EXPERIMENT_1['last']} episodes)"
            )

    def verdicts(i, _):
        learned = set(paths) == {optimal}
        behaves = iv.low <= optimal <= iv.high
        if not _same_verdict(answer["learned_optimal"], learned):
            raise Fail(f"learned_optimal should be {learned}: the greedy paths are {paths}, the optimum {optimal}")
        if not _same_verdict(answer["behaves_optimally"], behaves):
            raise Fail(
                f"behaves_optimally should be {behaves}: the interval [{num(iv.low)}, {num(iv.high)}] "
                f"{'contains' if behaves else 'does not contain'} the optimal {optimal} steps"
            )

    criterion(report, "the optimal path length, by dynamic programming", 1, one, dp_optimum)
    criterion(report, "the greedy paths and the interval (re-run by the check)", 2, one, measured)
    criterion(report, "the two verdicts follow from the numbers", 2, one, verdicts)
    return show(report, quiet)


def _same_verdict(got, want) -> bool:
    """Whether ``got`` is the boolean ``want`` (a numpy bool counts; 0, 1 or "yes" do not)."""
    return isinstance(got, (bool, np.bool_)) and bool(got) == want


def _shown(value):
    from . import _shown as shown

    return shown(value)


__all__ += ["cliff_behaviour", "EXPERIMENT_1"]
