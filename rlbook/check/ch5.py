"""Checks of exercise 5: the SARSA and Q-learning updates on the cliff, alone and inside a run.

The student writes two functions with the same signature,

    sarsa_update(Q, s, a, r, s2, a2, done, alpha, gamma)       -> the new Q[s][a]
    q_learning_update(Q, s, a, r, s2, a2, done, alpha, gamma)  -> the new Q[s][a]

where ``a2`` is the action the agent will take next in ``s2`` (``None`` after a terminal step,
``done``: there is no next action). The cases are real transitions of the two cliffs, with Q
tables learnt for a few episodes: steps whose next action is greedy, steps after which the agent
explores, steps into the terminal abyss or the goal, and falls off Sutton & Barto's cliff (back to
the start: not terminal). ``on_off_episodes`` then runs both inside the learners' episode loop and
compares them with ``rl.Sarsa`` and ``rl.QLearning`` seed for seed.
"""

from __future__ import annotations

import copy
import math

import numpy as np

from . import TIME_LIMIT, Fail, Report, call, criterion, num, show
from .cases import problem

__all__ = ["sarsa_update", "q_learning_update", "on_off_episodes", "student_learners"]

MAX_STEPS = 1000  # the episode bound of the worlds the checks use

_TABLES: dict = {}


def _learnt(name, seed, episodes=8):
    """A Q table learnt on ``name`` by a few episodes of SARSA (reference backend: no compiling)."""
    key = (name, seed, episodes)
    if key not in _TABLES:
        from ..agents.onestep import Sarsa
        from ..explore import EpsilonGreedy
        from ..run import run

        world = problem(name, max_steps=MAX_STEPS)
        agent = Sarsa(alpha=0.5, gamma=0.99, explore=EpsilonGreedy(0.2))
        Q = run(world, agent, episodes=episodes, seed=seed, backend="reference", progress=False).Q[0]
        _TABLES[key] = (world, Q)
    return _TABLES[key]


def _transitions(world, Q, kind, rng, n):
    """``n`` cases ``(name, Q, s, a, r, s2, a2, done, alpha, gamma)`` of one kind, from the world's
    tables: "greedy" (s2 not terminal, a2 its unique best action), "explore" (a2 worse than the
    best), "terminal" (s2 the abyss or the goal, a2 None, Q[s][a] != r), "fall" (Sutton & Barto's
    cliff: reward of the cliff, s2 the start, not terminal)."""
    mdp = world.to_mdp()
    out = []
    alive = np.flatnonzero(~mdp.terminal & ~np.isin(world.kinds, list("C")))
    tries = 0
    while len(out) < n and tries < 100000:
        tries += 1
        s = int(rng.choice(alive))
        a = int(rng.integers(mdp.n_actions))
        k = int(rng.integers(mdp.n_outcomes[s, a]))
        s2, r = int(mdp.next_state[s, a, k]), float(mdp.reward[s, a, k])
        done = bool(mdp.terminal[s2])
        fall = not done and world.kind_of(s2) in "S." and r == world.rewards.cliff and "C" in world.text
        row = Q[s2]
        best = np.flatnonzero(row == row.max())
        if kind == "terminal":
            if not done or math.isclose(Q[s, a], r):
                continue
            a2 = None
        elif done or (kind == "fall") != fall:
            continue
        elif kind == "greedy" or (kind == "fall" and rng.random() < 0.5):
            if best.size != 1:
                continue
            a2 = int(best[0])
        else:  # explore: an action worse than the best
            worse = np.flatnonzero(row < row.max())
            if worse.size == 0:
                continue
            a2 = int(rng.choice(worse))
        alpha = float(rng.choice([0.1, 0.2, 0.5]))
        gamma = float(rng.choice([0.9, 0.99, 1.0] if kind != "greedy" else [0.9, 0.99]))
        out.append((world.name, Q, s, a, r, s2, a2, done, alpha, gamma))
    return out


def _case_sets(kind, seed):
    rng = np.random.default_rng(seed)
    if kind == "fall":
        tables = [_learnt("sutton-cliff", 1), _learnt("sutton-cliff", 2)]
    else:
        tables = [_learnt("thesis-cliff", 1), _learnt("sutton-cliff", 1)]
    # Two visible cases from each table; the hidden ones (4, or 8 with a third table besides the
    # fall's) are in the grader-only grading/hidden.py.
    visible = []
    for world, Q in tables:
        visible += _transitions(world, Q, kind, rng, 2)
    return visible, 4 if kind == "fall" else 8


def _new_value(Q, s, a, r, s2, a2, done, alpha, gamma, rule):
    """The reference: Q[s][a] + alpha * (target - Q[s][a]) with SARSA's or Q-learning's target."""
    if done:
        target = r
    elif rule == "sarsa":
        target = r + gamma * Q[s2][a2]
    else:
        target = r + gamma * max(Q[s2])
    return Q[s][a] + alpha * (target - Q[s][a])


def _close(x, y):
    return math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-12)


def _update_check(fn, rule, title, quiet):
    report = Report(title)
    other = "q" if rule == "sarsa" else "sarsa"

    def run_case(i, c):
        name, Q, s, a, r, s2, a2, done, alpha, gamma = c
        given = [list(map(float, row)) for row in Q]
        got = call(fn, (given, s, a, r, s2, a2, done, alpha, gamma), i)
        want = _new_value(Q, s, a, r, s2, a2, done, alpha, gamma, rule)
        if isinstance(got, (np.ndarray, list, tuple)) or not isinstance(got, (int, float, np.floating, np.integer)):
            raise Fail(f"case {i}: you returned {got!r}; return the new value of Q[s][a], one number")
        got = float(got)
        if _close(got, want):
            return
        hint = ""
        q = Q[s][a]
        if done and _close(got, r) and alpha != 1.0:
            hint = " (at a terminal step the target is r, but Q still moves only alpha of the way)"
        elif not done and _close(got, _new_value(Q, s, a, r, s2, a2, done, alpha, gamma, other)):
            hint = (
                " (SARSA's target uses Q(s2, a2), the value of the action it will take next, not the "
                "max over s2: that is Q-learning's target)"
                if rule == "sarsa"
                else " (Q-learning's target uses max_b Q(s2, b), whatever the agent does next; the "
                "next action a2 is SARSA's target)"
            )
        elif not done and _close(got, q + alpha * (r - q)):
            hint = (
                " (falling off Sutton & Barto's cliff does not end the episode: the agent is back at "
                "the start, so the target still adds gamma times the value of s2)"
                if r == -100.0
                else " (s2 is not terminal: the target adds gamma times the value of s2)"
            )
        elif not done and _close(got, _new_value(Q, s, a, r, s2, a2, done, alpha, 1.0, rule)):
            hint = " (the value of s2 must be discounted by gamma)"
        elif not done and _close(got, r + gamma * (Q[s2][a2] if rule == "sarsa" else max(Q[s2]))):
            hint = " (that is the target itself; Q moves only alpha of the way towards it)"
        row = "[" + ", ".join(num(x) for x in Q[s2]) + "]"
        raise Fail(
            f"case {i} ({name}): Q[s][a]={num(q)}, r={r:g}, s2={s2} with Q[s2]={row}, a2={a2}, "
            f"done={done}, alpha={alpha:g}, gamma={gamma:g}: you returned {num(got)}, expected {num(want)}{hint}"
        )

    criterion(report, "a step whose next action is the greedy one", 1, _case_sets("greedy", 51), run_case)
    criterion(report, "a step after which the agent explores", 2, _case_sets("explore", 52), run_case)
    criterion(report, "a step into the abyss or the goal (terminal)", 1, _case_sets("terminal", 53), run_case)
    criterion(report, "a fall off Sutton & Barto's cliff (back to the start)", 1, _case_sets("fall", 54), run_case)
    return show(report, quiet)


def sarsa_update(fn, *, quiet=False) -> Report:
    """Check ``fn(Q, s, a, r, s2, a2, done, alpha, gamma)``: the new Q[s][a] after one SARSA step,
    Q + alpha * (r + gamma * Q[s2][a2] - Q), the bracketed future left out when ``done``."""
    return _update_check(fn, "sarsa", "Exercise 5.1 - the SARSA update", quiet)


def q_learning_update(fn, *, quiet=False) -> Report:
    """Check ``fn(Q, s, a, r, s2, a2, done, alpha, gamma)``: the new Q[s][a] after one Q-learning
    step, Q + alpha * (r + gamma * max_b Q[s2][b] - Q), whatever ``a2`` is; only r when ``done``."""
    return _update_check(fn, "q", "Exercise 5.2 - the Q-learning update", quiet)


# -- both inside the learners' episode loop --------------------------------------------------------
_CLASSES: dict = {}


def _student_update(update, peek):
    """The library's one-step ``update`` piece (``rlbook.agents.onestep.target_update``) made of the
    student's ``update(Q, s, a, r, s2, a2, done, alpha, gamma)``, which returns the new Q[s][a].

    ``peek``: Q-learning chooses its next action after the update, from the updated table, so at
    the update it has none yet. The student's function still sees one (a correct Q-learning update
    ignores it): the choice the strategy would make now, drawn from a copy of the random stream, so
    that the run's own draws stay where the library makes them."""
    from ..agents.onestep import NO_ACTION
    from ..explore import select

    def piece(learner, explore, Q, s, a, r, s2, a2, done, alpha, rng, ctx):
        if done:
            shown = None
        elif peek:
            shown = select(explore, Q, s2, copy.deepcopy(rng), ctx)
        else:
            shown = None if a2 == NO_ACTION else a2
        old = Q[s][a]
        Q[s][a] = float(update(Q, s, a, r, s2, shown, done, alpha, learner.gamma))
        return Q[s][a] - old

    return piece


def student_learners(sarsa_update, q_learning_update):
    """Two learner classes, ``YourSarsa`` and ``YourQLearning`` (reference backend only): the
    library's one-step episode (``rlbook.agents.onestep.one_step_episode``, the same one rl.Sarsa
    and rl.QLearning run) with the student's update functions plugged in as its update."""
    from ..agents.onestep import OneStepLearner, one_step_episode
    from ..parts import register

    if not _CLASSES:
        doc = "{} with your update: the library's one-step episode around it."
        _CLASSES["sarsa"] = type("YourSarsa", (OneStepLearner,), {"__doc__": doc.format("SARSA")})
        _CLASSES["sarsa"].TARGET_READS_NEXT_ACTION = True
        _CLASSES["q"] = type("YourQLearning", (OneStepLearner,), {"__doc__": doc.format("Q-learning")})
    pieces = {"sarsa": _student_update(sarsa_update, False), "q": _student_update(q_learning_update, True)}
    return tuple(
        register(episode=one_step_episode, update=pieces[kind], kernel=None)(_CLASSES[kind]) for kind in ("sarsa", "q")
    )


def on_off_episodes(sarsa_update, q_learning_update, *, quiet=False) -> Report:
    """Check both updates inside the learners' episode loop: SARSA built on ``sarsa_update`` and
    Q-learning built on ``q_learning_update`` must give the same episodes (steps, rewards, updates)
    as ``rl.Sarsa`` and ``rl.QLearning`` from the same seeds, and the same Q tables."""
    from ..agents.onestep import QLearning, Sarsa
    from ..explore import EpsilonGreedy
    from ..run import run

    report = Report("Exercise 5.3 - both updates inside a run, seed for seed")
    yours = dict(zip(("sarsa", "q"), student_learners(sarsa_update, q_learning_update)))
    library = {"sarsa": Sarsa, "q": QLearning}
    visible = [
        ("thesis-cliff", 0.2, 0.99, EpsilonGreedy(0.1), 4, 0),
        ("sutton-cliff", 0.5, 1.0, EpsilonGreedy(0.1), 6, 1),
    ]
    hidden = 2  # in grading/hidden.py

    def run_case(rule):
        label = "SARSA" if rule == "sarsa" else "Q-learning"

        def case(i, c):
            name, alpha, gamma, explore, episodes, seed = c
            world = problem(name, max_steps=MAX_STEPS)
            options = dict(episodes=episodes, seed=seed, backend="reference", progress=False)
            mine = call(
                lambda: run(world, yours[rule](alpha=alpha, gamma=gamma, explore=explore), **options),
                (),
                i,
                limit=5 * TIME_LIMIT,
            )
            ref = run(world, library[rule](alpha=alpha, gamma=gamma, explore=explore), **options)
            where = f"case {i} ({label}, {name}, alpha={alpha:g}, gamma={gamma:g}, {explore!r}, seed {seed})"
            for e in range(episodes):
                for field, unit in (("steps", "steps"), ("reward", "total reward")):
                    got, want = getattr(mine, field)[0, e], getattr(ref, field)[0, e]
                    if got != want:
                        raise Fail(
                            f"{where}: episode {e + 1} has {num(got)} {unit}, expected {num(want)} "
                            "(run the update checks above first)"
                        )
            bad = np.argwhere(~np.isclose(mine.Q[0], ref.Q[0], rtol=1e-9, atol=1e-9))
            if bad.size:
                s, a = bad[0]
                raise Fail(
                    f"{where}: after {episodes} episodes Q[{s}, {a}] = {num(mine.Q[0, s, a])}, "
                    f"expected {num(ref.Q[0, s, a])} (run the update checks above first)"
                )

        return case

    criterion(report, "SARSA with your update, seed for seed with rl.Sarsa", 1, (visible, hidden), run_case("sarsa"))
    criterion(
        report, "Q-learning with your update, seed for seed with rl.QLearning", 1, (visible, hidden), run_case("q")
    )
    return show(report, quiet)


# -- 5.5 an experiment: the epsilon at which SARSA leaves the edge (issue 20) -----------------------------
#: Exercise 5.5's experiment: the thesis's cliff, gamma 0.99; the answers within this tolerance.
EXPERIMENT_5 = dict(world="thesis-cliff", gamma=0.99, tolerance=1e-4)
_EXPERIMENT_5_KEYS = ("leave_edge", "top_row")
_THRESHOLDS: list = []


def _sarsa_path(world, epsilon, gamma):
    """The greedy path length of the values SARSA converges to in expectation under epsilon-greedy."""
    from ..explore import EpsilonGreedy
    from ..figures import path_steps
    from ..figures.ch5 import behaviour_values

    return path_steps(world, behaviour_values(world, EpsilonGreedy(float(epsilon)), gamma=gamma))


def _edge_thresholds():
    """The smallest epsilon (to 1e-7) at which SARSA's expected greedy path is longer than the edge
    path (23 steps) and the smallest at which it walks the top row (27 steps), by bisection."""
    if not _THRESHOLDS:
        e = EXPERIMENT_5
        world = problem(e["world"])
        edge = _sarsa_path(world, 0.0, e["gamma"])
        top = edge + 2 * (world.shape[0] - 2)  # the edge row is next to the start's; each row further: 2 steps

        def first(test):
            low, high = 0.0, 1.0  # test(low) is False, test(high) True
            while high - low > 1e-7:
                mid = (low + high) / 2
                low, high = (low, mid) if test(_sarsa_path(world, mid, e["gamma"])) else (mid, high)
            return high

        _THRESHOLDS.extend([first(lambda p: p > edge), first(lambda p: p >= top), edge, top])
    return tuple(_THRESHOLDS)


def cliff_edge_epsilon(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 5.5's experiment: on the thesis's cliff (gamma 0.99), the smallest
    epsilon at which the greedy path of the values SARSA converges to under epsilon-greedy leaves the
    edge row (``leave_edge``) and the smallest at which it walks the top row (``top_row``), each
    within 0.0001. Found by dynamic programming on the MDP: the check bisects to 1e-7."""
    from .ch1 import _experiment_answer

    report = Report("Exercise 5.5 - Experiment: the epsilon at which SARSA leaves the edge")
    answer = _experiment_answer(fn, _EXPERIMENT_5_KEYS, "my_edge_experiment")
    leave, top, edge, top_steps = _edge_thresholds()
    tol = EXPERIMENT_5["tolerance"]

    def near(key, want, what):
        def run_case(i, _):
            got = answer[key]
            try:
                ok = abs(float(got) - want) <= tol
            except (TypeError, ValueError):
                ok = False
            if not ok:
                hint = ""
                if isinstance(got, (int, float)) and float(got) > want:
                    hint = f" (at your epsilon the path has left already: look below {float(got):g})"
                elif isinstance(got, (int, float)):
                    hint = f" (at your epsilon the path has not yet changed: look above {float(got):g})"
                raise Fail(f"{key} = {_shown(got)} is not within {tol:g} of the epsilon at which {what}{hint}")

        return run_case

    one = ([None], [])
    criterion(report, f"the epsilon at which the path leaves the edge ({edge} steps)", 2, one,
              near("leave_edge", leave, f"the greedy path becomes longer than {edge} steps"))  # fmt: skip
    criterion(report, f"the epsilon at which it walks the top row ({top_steps} steps)", 1, one,
              near("top_row", top, f"the greedy path takes {top_steps} steps"))  # fmt: skip
    return show(report, quiet)


# -- 5.6 a derivation: the value of a path ----------------------------------------------------------------
def edge_value(fn, *, quiet=False) -> Report:
    """Check ``fn(n, gamma, step, goal)``: the discounted return from the start of a path of ``n``
    steps whose first n - 1 steps each pay ``step`` and whose last step (into the goal) pays ``goal``,
    in closed form: step (1 - gamma^(n-1)) / (1 - gamma) + gamma^(n-1) goal, and step (n - 1) + goal
    at gamma = 1. The last criterion compares it with DP's V*(start) on the two cliffs, without slip."""
    from .. import dp
    from .ch1 import _near

    report = Report("Exercise 5.6 - Derivation: the value of the edge path")

    def want(n, gamma, step, goal):
        if gamma == 1.0:
            return step * (n - 1) + goal
        return step * (1 - gamma ** (n - 1)) / (1 - gamma) + gamma ** (n - 1) * goal

    def run_case(i, args):
        got = call(fn, args, i)
        if not _near(got, want(*args), rel=1e-9, abs_tol=1e-9):
            n, gamma, step, goal = args
            hint = ""
            if _near(got, want(n + 1, gamma, step, goal), rel=1e-9, abs_tol=1e-9):
                hint = " (n steps: n - 1 of them pay step, the last one pays goal)"
            raise Fail(
                f"case {i}: n={n}, gamma={gamma:g}, step={step:g}, goal={goal:g}: you returned {_shown(got)}, "
                f"expected {num(want(*args))}{hint}"
            )

    # Every case is visible: a derivation's answer is a formula, and the grader may add cases in grading/.
    discounted = [(23, 0.99, -1.0, 1.0), (5, 0.5, -1.0, 10.0), (1, 0.9, -1.0, 2.0), (40, 0.95, -0.5, 100.0)]
    discounted.append((17, 0.8, -3.0, 7.0))
    undiscounted = [(13, 1.0, -1.0, -1.0), (1, 1.0, -1.0, 5.0), (30, 1.0, -2.0, 0.0), (100, 1.0, -1.0, 1.0)]
    criterion(report, "discounted paths (gamma < 1)", 1, (discounted, []), run_case)
    criterion(report, "no discount (gamma = 1)", 1, (undiscounted, []), run_case)

    def against_dp(i, case):
        name, gamma, n = case
        world = problem(name, slip=None)  # deterministic moves: V*(start) is the optimal path's return
        mdp = dp.as_mdp(world)
        v_star = float(dp.value_iteration(world, gamma=gamma, residual=1e-12).V[mdp.start > 0][0])
        rw = world.rewards
        got = call(fn, (n, gamma, float(rw.step), float(rw.goal)), i)
        if not _near(got, v_star, rel=1e-8, abs_tol=1e-8):
            raise Fail(
                f"case {i} ({name} without slip, gamma={gamma:g}, the optimal path has {n} steps): you returned "
                f"{_shown(got)}, "
                f"DP's V*(start) is {num(v_star)}"
            )

    criterion(report, "the optimal path's value is DP's V*(start) on both cliffs (no slip)", 1,
              ([("thesis-cliff", 0.99, 23), ("sutton-cliff", 1.0, 13)], []), against_dp)  # fmt: skip
    return show(report, quiet)


def _shown(value):
    from . import _shown as shown

    return shown(value)


__all__ += ["cliff_edge_epsilon", "edge_value", "EXPERIMENT_5"]
