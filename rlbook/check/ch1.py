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
    rng = np.random.default_rng(11)

    def case(seed, done):
        g = np.random.default_rng(seed)
        Q = g.integers(-4, 5, size=(4, 3)).astype(float) / 2
        return (
            Q,
            int(g.integers(4)),
            int(g.integers(3)),
            float(g.integers(-2, 3)),
            int(g.integers(4)),
            done,
            float(g.choice([0.1, 0.5, 1.0])),
            float(g.choice([0.0, 0.9, 1.0])),
        )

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
    # action other than a, a terminal step with alpha < 1 and Q(s, a) != r. Hidden ones at random.
    Q = np.array([[0.0, 1.0, -1.0], [2.0, 0.5, 3.0], [-2.0, -1.0, 0.0], [1.5, 1.5, 0.0]])
    step = [(Q, 0, 1, -1.0, 1, False, 0.5, 0.9), (Q, 3, 0, 0.0, 2, False, 0.1, 1.0)]
    end = [(Q, 1, 2, 1.0, 3, True, 0.5, 0.9), (Q, 2, 0, -1.0, 3, True, 0.1, 1.0)]
    seeds = rng.integers(1 << 30, size=5).tolist()
    criterion(report, "a step into a non-terminal state", 1, (step, [case(x, False) for x in seeds[:3]]), run)
    criterion(report, "a step into a terminal state", 1, (end, [case(x, True) for x in seeds[3:]]), run)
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
    from ..explore import EpsilonGreedy, Greedy, Uniform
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
    cases_hidden = [("maze-15x15", 0.5, 0.95, EpsilonGreedy(0.2), 3, 2), ("random MDP", 1.0, 1.0, Greedy(), 5, 3)]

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
