"""Checks that the exercises call: a verdict per criterion that says what is wrong.

A check runs the student's function on many cases against the reference and prints a short
report, like an autograder would: a score and a reason for each criterion, never a traceback,
never the test code, "k more checks are hidden" where some are (the instructor runs them with
``RLBOOK_GRADING=1``), and a time limit per case, so that an endless loop gets a verdict ("did
not return within 2 s on case 3") instead of freezing the notebook. Random learners are checked
exactly: the student's learner and the reference run from the same seeds on the reference backend
and must agree to the last bit.

    import rlbook as rl
    rl.check.evaluation_sweep(my_sweep)        # prints the report and returns it

Each check returns a :class:`Report` (``.passed``, ``.score``, ``.total``); its text is what the
notebook shows. Instructors: ``python -m rlbook.check strip solutions/ exercises/`` writes the
exercise notebooks from the solutions by replacing what lies between ``### BEGIN SOLUTION`` and
``### END SOLUTION`` (nbgrader's markers) with a stub.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
from dataclasses import dataclass, field

import numpy as np

TIME_LIMIT = 2.0  # seconds per case


# -- reports -----------------------------------------------------------------------------------------
@dataclass
class Criterion:
    name: str
    points: int
    passed: bool
    reason: str = ""


@dataclass
class Report:
    """The verdict of one check: one line per criterion, the score, and the hidden checks."""

    title: str
    criteria: list = field(default_factory=list)
    hidden: int = 0

    @property
    def score(self) -> int:
        return sum(c.points for c in self.criteria if c.passed)

    @property
    def total(self) -> int:
        return sum(c.points for c in self.criteria)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.criteria)

    def text(self) -> str:
        lines = [f"{self.title}: {self.score}/{self.total} points"]
        for c in self.criteria:
            mark = "PASS" if c.passed else "FAIL"
            lines.append(
                f"  {mark}  {c.name} ({c.points if c.passed else 0}/{c.points})" + ("" if c.passed else f": {c.reason}")
            )
        if self.hidden:
            lines.append(
                f"  {self.hidden} more check{'s are' if self.hidden > 1 else ' is'} hidden (your instructor runs them)."
            )
        elif self.passed:
            lines.append("  All checks passed.")
        return "\n".join(lines)

    def __repr__(self):
        return self.text()


def grading() -> bool:
    """Whether the hidden cases run too (the instructor sets ``RLBOOK_GRADING=1``)."""
    return os.environ.get("RLBOOK_GRADING") == "1"


class _Fail(Exception):
    """A case failed; the message is the reason shown to the student."""


# -- running the student's code safely -------------------------------------------------------------
class _TimeLimit(BaseException):
    """Raised inside the student's code when its time is up (BaseException: a bare ``except
    Exception`` in the student's code cannot swallow it)."""


@contextlib.contextmanager
def _time_limit(seconds):
    """Stop the block after ``seconds``: a SIGALRM timer in the main thread (a Jupyter cell runs
    there), a trace function elsewhere. Either raises _TimeLimit inside the running Python code."""
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "setitimer"):

        def on_alarm(signum, frame):
            raise _TimeLimit

        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            yield
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    else:
        import time

        deadline = time.monotonic() + seconds

        def tracer(frame, event, arg):
            if time.monotonic() > deadline:
                raise _TimeLimit
            return tracer

        old = sys.gettrace()
        sys.settrace(tracer)
        try:
            yield
        finally:
            sys.settrace(old)


def _call(fn, args, case, limit=TIME_LIMIT):
    """``fn(*args)``, turning a timeout or an exception into a _Fail with a one-line reason."""
    try:
        with _time_limit(limit):
            return fn(*args)
    except _TimeLimit:
        raise _Fail(f"did not return within {limit:g} s on case {case} (an endless loop?)") from None
    except NotImplementedError:
        raise _Fail("not written yet (the function raises NotImplementedError)") from None
    except Exception as error:  # noqa: BLE001 - the student's error, reported in one line
        raise _Fail(f"raised {type(error).__name__}: {error} on case {case}") from None


def _criterion(report, name, points, cases, run_case):
    """Run ``run_case(i, case)`` over visible cases (and hidden ones when grading); the first
    failure is the criterion's reason."""
    visible, hidden = cases
    todo = list(visible) + (list(hidden) if grading() else [])
    if not grading():
        report.hidden += len(hidden)
    try:
        for i, case in enumerate(todo, start=1):
            run_case(i, case)
    except _Fail as fail:
        report.criteria.append(Criterion(name, points, False, str(fail)))
        return False
    report.criteria.append(Criterion(name, points, True))
    return True


def _show(report, quiet):
    if not quiet:
        print(report.text())
    return report


def _num(x) -> str:
    return f"{x:.6g}"


# -- cases -----------------------------------------------------------------------------------------
def _random_mdp(seed, n_states=7, n_actions=3):
    from .worlds.mdp import MDP

    rng = np.random.default_rng(seed)
    P = np.zeros((n_states, n_actions, n_states))
    for s in range(n_states):
        for a in range(n_actions):
            targets = rng.choice(n_states, size=int(rng.integers(1, 4)), replace=False)
            P[s, a, targets] = rng.dirichlet(np.ones(targets.size))
    R = rng.integers(-3, 4, size=(n_states, n_actions, n_states)).astype(float)
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = True
    start = np.r_[np.full(n_states - 1, 1 / (n_states - 1)), 0.0]
    return MDP(P, R, terminal=terminal, start=start, max_steps=200, name=f"random MDP {seed}")


def _problem(name, **kw):
    from .worlds import problems

    return problems.load(name, **kw)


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
        got = _call(fn, (given,) + args[1:], i)
        want = expect(Q.tolist(), *args[1:])
        if not isinstance(got, (int, float, np.floating)) or not math.isclose(got, want, rel_tol=1e-12, abs_tol=1e-12):
            _, s, a, r, s2, done, alpha, gamma = args
            hint = ""
            if done and math.isclose(got, r, abs_tol=1e-12) and alpha != 1.0:
                hint = " (at a terminal step the target is r, but Q still moves only alpha of the way)"
            elif not done and math.isclose(got, Q[s, a] + alpha * (r + gamma * Q[s2, a] - Q[s, a]), abs_tol=1e-12):
                hint = " (the target uses max over the actions in s2, not the same action)"
            raise _Fail(
                f"case {i}: Q={Q.tolist()}, s={s}, a={a}, r={r:g}, s2={s2}, done={done}, alpha={alpha:g}, "
                f"gamma={gamma:g}: you returned {got!r}, expected {_num(want)}{hint}"
            )

    # Visible cases by hand, so that each plausible mistake shows: a discount below 1, a best next
    # action other than a, a terminal step with alpha < 1 and Q(s, a) != r. Hidden ones at random.
    Q = np.array([[0.0, 1.0, -1.0], [2.0, 0.5, 3.0], [-2.0, -1.0, 0.0], [1.5, 1.5, 0.0]])
    step = [(Q, 0, 1, -1.0, 1, False, 0.5, 0.9), (Q, 3, 0, 0.0, 2, False, 0.1, 1.0)]
    end = [(Q, 1, 2, 1.0, 3, True, 0.5, 0.9), (Q, 2, 0, -1.0, 3, True, 0.1, 1.0)]
    seeds = rng.integers(1 << 30, size=5).tolist()
    _criterion(report, "a step into a non-terminal state", 1, (step, [case(x, False) for x in seeds[:3]]), run)
    _criterion(report, "a step into a terminal state", 1, (end, [case(x, True) for x in seeds[3:]]), run)
    return _show(report, quiet)


_STUDENT_LEARNER = None


def _student_learner(episode):
    """A learner class, registered (reference only) with the student's episode function."""
    global _STUDENT_LEARNER
    from .agents.base import Learner
    from .parts import register

    if _STUDENT_LEARNER is None:
        _STUDENT_LEARNER = type("YourLearner", (Learner,), {"__doc__": "The learner the exercise checks."})
    return register(episode=episode, kernel=None)(_STUDENT_LEARNER)


def q_learning_episode(episode, *, quiet=False) -> Report:
    """Check an episode function ``episode(world, learner, explore, Q, rng, ctx)`` (the signature
    every registered learner has) against ``rl.QLearning``'s, from the same seeds: the same steps,
    rewards, updates and Q table after every run, to the last bit."""
    from .agents.onestep import QLearning
    from .explore import EpsilonGreedy, Greedy, Uniform
    from .run import run

    report = Report("Exercise 1.2 - a Q-learning episode")
    learner = _student_learner(episode)
    cases_visible = [("sutton-cliff", 0.5, 1.0, EpsilonGreedy(0.1), 3, 0), ("random MDP", 0.3, 0.9, Uniform(), 5, 1)]
    cases_hidden = [("maze-15x15", 0.5, 0.95, EpsilonGreedy(0.2), 3, 2), ("random MDP", 1.0, 1.0, Greedy(), 5, 3)]

    def world_of(name, seed):
        return _random_mdp(seed) if name == "random MDP" else _problem(name, max_steps=500)

    def run_case(i, c):
        name, alpha, gamma, explore, episodes, seed = c
        world = world_of(name, seed)
        mine = _call(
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
                    raise _Fail(f"{where}: episode {e + 1} has {_num(got)} {unit}, expected {_num(want)}{hint}")
        diff = np.argwhere(mine.Q[0] != ref.Q[0])
        if diff.size:
            s, a = diff[0]
            raise _Fail(
                f"{where}: after {episodes} episodes Q[{s}, {a}] = {_num(mine.Q[0, s, a])}, "
                f"expected {_num(ref.Q[0, s, a])}"
            )

    _criterion(
        report,
        "the same episodes and Q table as rl.QLearning, seed for seed",
        2,
        (cases_visible, cases_hidden),
        run_case,
    )
    return _show(report, quiet)


# -- chapter 2: policy evaluation, greedy improvement, batch TD -------------------------------------
def evaluation_sweep(fn, *, quiet=False) -> Report:
    """Check ``fn(mdp, pi, V, gamma)``, one in-place sweep of iterative policy evaluation (eq. 2.5):
    for every non-terminal state in order, V[s] <- sum_a pi[s, a] sum_k prob (reward + gamma V[s']),
    reading values already updated in this sweep. ``pi`` is an (S, A) matrix of probabilities; the
    function changes ``V`` and returns nothing."""
    from .dp import evaluation_sweep as reference_sweep
    from .dp import policy_matrix

    report = Report("Exercise 2.1 - one sweep of policy evaluation")

    def run_case(i, c):
        mdp, gamma, seed = c
        g = np.random.default_rng(seed)
        pi = g.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states)
        deterministic = policy_matrix(g.integers(mdp.n_actions, size=mdp.n_states), mdp.n_states, mdp.n_actions)
        rows = g.random(mdp.n_states) < 0.4  # some states follow one action only
        pi[rows] = deterministic[rows]
        V0 = np.round(g.normal(size=mdp.n_states), 2)
        V0[mdp.terminal] = 0.0
        want = V0.copy()
        reference_sweep(mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, want, want, 0.0)
        mine = V0.copy()
        out = _call(fn, (mdp, pi.copy(), mine, gamma), i)
        if out is not None and np.shape(out) == mine.shape and not np.array_equal(np.asarray(out), V0):
            mine = np.asarray(out, dtype=float)  # returned instead of changed in place: accept
        bad = np.flatnonzero(~np.isclose(mine, want, rtol=1e-12, atol=1e-12))
        if bad.size:
            s = int(bad[0])
            hint = ""
            jacobi = V0.copy()
            reference_sweep(
                mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, jacobi, V0.copy(), 0.0
            )
            if np.allclose(mine, jacobi, atol=1e-12):
                hint = (
                    " (your sweep reads the old values everywhere; in place, states later in the sweep use "
                    "the values already updated)"
                )
            elif mdp.terminal[s]:
                hint = " (a terminal state keeps the value 0)"
            raise _Fail(
                f"case {i} ({mdp.name}, gamma={gamma:g}): state {s}: your value is {_num(mine[s])}, "
                f"expected {_num(want[s])} after one sweep{hint}"
            )

    mdps = [(_random_mdp(1), 0.9, 1), (_random_mdp(2), 1.0, 2), (_problem("sutton-cliff").to_mdp(), 0.9, 3)]
    hidden = [(_random_mdp(5), 0.5, 4), (_problem("maze-15x15").to_mdp(), 0.99, 5)]
    _criterion(report, "one in-place sweep, as the reference computes it", 2, (mdps, hidden), run_case)
    return _show(report, quiet)


def greedy_policy(fn, *, quiet=False) -> Report:
    """Check ``fn(Q)``, the greedy deterministic policy of an (S, A) table: per state the lowest-index
    action among those within 1e-12 * max(1, |best|) of the best (the tie rule of ``rlbook.greedy``
    for dynamic programming), as an (S,) integer array."""
    from .greedy import TIE_TOL, first_best

    report = Report("Exercise 2.2 - greedy policy improvement")

    def run_case(i, Q):
        got = _call(fn, (Q.copy(),), i)
        want = first_best(Q, tol=TIE_TOL)
        got = np.asarray(got)
        if got.shape != want.shape:
            raise _Fail(f"case {i}: you returned shape {got.shape}, expected one action per state {want.shape}")
        bad = np.flatnonzero(got != want)
        if bad.size:
            s = int(bad[0])
            row = ", ".join(repr(float(x)) for x in Q[s])
            hint = ""
            if np.isclose(Q[s, got[s]], Q[s].max(), rtol=1e-9) and got[s] > want[s]:
                hint = " (among tied best actions take the lowest index)"
            elif Q[s, got[s]] < Q[s].max() - 1e-9:
                hint = " (that action is not among the best)"
            raise _Fail(
                f"case {i}: state {s} with Q = [{row}]: you chose action {int(got[s])}, expected {int(want[s])}{hint}"
            )

    g = np.random.default_rng(7)
    untied = [g.normal(size=(6, 4)) for _ in range(2)]
    ties = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 2.0, -1.0], [-3.0, -3.0, -5.0, -3.0], [5.0, 1.0, 5.0, 5.0]])
    near = np.array([[1.0, 1.0 + 1e-15, 0.0], [0.3, 0.1 + 0.2, 0.2], [-1e6, -1e6 * (1 + 1e-13), 0.0 - 2e6]])
    _criterion(report, "the best action where it is unique", 1, (untied, [g.normal(size=(9, 8))]), run_case)
    _criterion(report, "ties go to the lowest index, within the tolerance", 2, ([ties, near], [ties[::-1]]), run_case)
    return _show(report, quiet)


def batch_td_pass(fn, *, quiet=False) -> Report:
    """Check ``fn(V, episodes, alpha, gamma)``, one pass of batch TD(0) (Sutton & Barto sec. 6.3,
    thesis fig. 2.8): for every step (s, r, s2) of every episode add alpha * (r + gamma V[s2] - V[s])
    to an increment of s, with V of the episode's end taken as 0, and only after the whole pass add
    the increments to V. Returns the new V (an array)."""
    report = Report("Exercise 2.3 - a batch TD(0) pass")

    def reference(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        inc = np.zeros_like(V)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                last = t == len(episode) - 1
                inc[s] += alpha * (r + (0.0 if last else gamma * V[s2]) - V[s])
        return V + inc

    def online(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                last = t == len(episode) - 1
                V[s] += alpha * (r + (0.0 if last else gamma * V[s2]) - V[s])
        return V

    def run_case(i, c):
        V, episodes, alpha, gamma = c
        got = _call(fn, (np.array(V, dtype=float), [list(e) for e in episodes], alpha, gamma), i)
        want = reference(V, episodes, alpha, gamma)
        got = np.asarray(got, dtype=float) if got is not None else None
        if got is None or got.shape != want.shape:
            raise _Fail(
                f"case {i}: return the new values as an array of {want.size} numbers, got "
                f"{None if got is None else got.shape}"
            )
        bad = np.flatnonzero(~np.isclose(got, want, rtol=1e-12, atol=1e-12))
        if bad.size:
            s = int(bad[0])
            hint = ""
            if np.allclose(got, online(V, episodes, alpha, gamma), atol=1e-12):
                hint = (
                    " (you changed V during the pass; batch updating sums the increments and applies them at the end)"
                )
            raise _Fail(
                f"case {i} (alpha={alpha:g}, gamma={gamma:g}): state {s}: your value is {_num(got[s])}, "
                f"expected {_num(want[s])} after one pass{hint}"
            )

    # Fig 2.8's episodes: s1 -> s2 -> s5 (end) with rewards 0, 0; three times s2 -> s3 -> s4 (end), rewards 1, 1.
    fig = [[(0, 0.0, 1), (1, 0.0, 4)]] + [[(1, 1.0, 2), (2, 1.0, 3)]] * 3
    g = np.random.default_rng(3)
    rand = [
        [(int(g.integers(5)), float(g.integers(-2, 3)), int(g.integers(5))) for _ in range(int(g.integers(1, 6)))]
        for _ in range(6)
    ]
    visible = [([0.0] * 5, fig, 0.1, 1.0), ([0.5, 0.2, -0.1, 0.3, 0.0], fig, 0.5, 0.9)]
    hidden = [([0.1 * k for k in range(5)], rand, 0.2, 0.8)]
    _criterion(report, "one batch pass over the recorded episodes", 2, (visible, hidden), run_case)
    return _show(report, quiet)


# -- instructors: exercises from solutions -----------------------------------------------------------
BEGIN, END = "### BEGIN SOLUTION", "### END SOLUTION"
STUB = 'raise NotImplementedError("write your code here")'


def strip_source(source: str) -> str:
    """The cell source with every solution block replaced by a stub at the block's indentation."""
    out, skipping = [], False
    for line in source.splitlines(keepends=True):
        stripped = line.strip()
        if stripped == BEGIN:
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}# YOUR CODE HERE\n{indent}{STUB}\n")
            skipping = True
        elif stripped == END:
            if not skipping:
                raise ValueError(f"{END} without {BEGIN}")
            skipping = False
        elif not skipping:
            out.append(line)
    if skipping:
        raise ValueError(f"{BEGIN} without {END}")
    return "".join(out)


def strip_notebook(src, dst) -> None:
    """Write the exercise notebook ``dst`` from the solution notebook ``src``: solution blocks
    become stubs, outputs and execution counts are cleared, and cells tagged ``solution`` (worked
    answers in markdown) are dropped."""
    import nbformat

    nb = nbformat.read(src, as_version=4)
    cells = []
    for cell in nb.cells:
        if "solution" in cell.get("metadata", {}).get("tags", []):
            continue
        if cell.cell_type == "code":
            cell.source = strip_source(cell.source)
            cell.outputs, cell.execution_count = [], None
        cells.append(cell)
    nb.cells = cells
    nbformat.write(nb, dst)


def _main(argv=None):
    import argparse
    from pathlib import Path

    parser = argparse.ArgumentParser(
        prog="python -m rlbook.check", description="Write exercise notebooks from solution notebooks."
    )
    parser.add_argument("command", choices=["strip"])
    parser.add_argument("solutions", type=Path)
    parser.add_argument("exercises", type=Path)
    args = parser.parse_args(argv)
    args.exercises.mkdir(parents=True, exist_ok=True)
    for src in sorted(args.solutions.glob("*.ipynb")):
        strip_notebook(src, args.exercises / src.name)
        print(f"{src} -> {args.exercises / src.name}")
    return 0


if __name__ == "__main__":
    sys.exit(_main())
