"""Checks of exercise 6: an accumulating and a replacing trace update, and Watkins's cut.

Each function the student writes takes the trace table ``e`` (an (S, A) array, e[s, a] >= 0) as
it was after the previous step and returns the table of this step, where the pair ``(s, a)`` has
just been taken:

* ``accumulating_trace(e, s, a, gamma, lam)``: every trace times gamma * lambda, then
  e[s, a] += 1 (eq. 6.9, for state-action pairs);
* ``replacing_trace(e, s, a, gamma, lam)``: every trace times gamma * lambda, then e[s, a] = 1
  (Singh & Sutton 1996);
* ``watkins_trace(e, Q, s, a, gamma, lam)``: Watkins's Q(lambda). If ``a`` is greedy in the row
  ``Q[s]`` (Q[s, a] == max Q[s]: any tied best action counts), every trace decays by gamma * lambda;
  otherwise every trace is cut to 0. Then the pair just taken gets e[s, a] = 1 (replacing, the
  library's default for ``rl.QLambda``).

A wrong table gets a verdict that names the pair, the two values and, where it recognises it, the
mistake (no decay, gamma without lambda, the other rule, ``a == argmax``, ...).
"""

from __future__ import annotations

import numpy as np

from . import Fail, Report, call, criterion, num, show

__all__ = ["accumulating_trace", "replacing_trace", "watkins_trace"]


# -- the references and the plausible mistakes the verdicts recognise --------------------------------
def _accumulate(e, s, a, gamma, lam):
    out = gamma * lam * np.asarray(e, dtype=float)
    out[s, a] += 1.0
    return out


def _replace(e, s, a, gamma, lam):
    out = gamma * lam * np.asarray(e, dtype=float)
    out[s, a] = 1.0
    return out


def _watkins(e, Q, s, a, gamma, lam):
    Q = np.asarray(Q, dtype=float)
    greedy = Q[s, a] == Q[s].max()
    out = gamma * lam * np.asarray(e, dtype=float) if greedy else np.zeros_like(np.asarray(e, dtype=float))
    out[s, a] = 1.0
    return out


def _mark_only(e, s, a, value):
    out = np.array(e, dtype=float)
    out[s, a] = value(out[s, a])
    return out


def _mistakes_accumulating(e, s, a, gamma, lam):
    e = np.asarray(e, dtype=float)
    before = e.copy()
    before[s, a] += 1.0
    return [
        (_mark_only(e, s, a, lambda x: x + 1.0),
         "the other traces kept their values: every trace decays by gamma * lambda at every step (eq. 6.9)"),
        (_accumulate(e, s, a, gamma, 1.0), "the decay is gamma * lambda, not gamma alone"),
        (_accumulate(e, s, a, 1.0, lam), "the decay is gamma * lambda, not lambda alone"),
        (_replace(e, s, a, gamma, lam),
         "you set the visited pair's trace to 1: that is the replacing rule; accumulating adds 1 to its decayed trace"),
        (gamma * lam * before,
         "you added 1 before the decay: decay first, then add 1, so the pair just taken has gamma*lambda*e + 1"),
    ]  # fmt: skip


def _mistakes_replacing(e, s, a, gamma, lam):
    e = np.asarray(e, dtype=float)
    aggressive = _replace(e, s, a, gamma, lam)
    aggressive[s, :] = 0.0
    aggressive[s, a] = 1.0
    return [
        (_mark_only(e, s, a, lambda x: 1.0),
         "the other traces kept their values: a replacing trace still decays by gamma * lambda at every step; "
         "only the visited pair is set to 1"),
        (_accumulate(e, s, a, gamma, lam),
         "you added 1 to the visited pair's trace: that is the accumulating rule; replacing sets it to 1"),
        (aggressive,
         "you reset the other actions of state s as well: that is the aggressive rule; replacing only sets the "
         "visited pair to 1"),
        (_replace(e, s, a, gamma, 1.0), "the decay is gamma * lambda, not gamma alone"),
        (_replace(e, s, a, 1.0, lam), "the decay is gamma * lambda, not lambda alone"),
    ]  # fmt: skip


def _mistakes_watkins(e, Q, s, a, gamma, lam):
    e = np.asarray(e, dtype=float)
    Q = np.asarray(Q, dtype=float)
    tied = Q[s, a] == Q[s].max()
    first = int(np.argmax(Q[s])) == a
    out = []
    if tied and not first:
        cut = np.zeros_like(e)
        cut[s, a] = 1.0
        out.append((cut, f"action {a} is tied for the best in state {s}: ties count as "
                         "greedy, so compare Q[s, a] with max Q[s], not a with argmax Q[s]"))  # fmt: skip
    if not tied:
        out.append((_replace(e, s, a, gamma, lam),
                    f"action {a} is not greedy in state {s}: Watkins's Q(lambda) cuts every "
                    "trace to 0 after an exploratory action"))  # fmt: skip
        out.append((np.zeros_like(e), "after the cut the pair just taken still gets its trace: e[s, a] = 1"))
    if tied:
        cut = np.zeros_like(e)
        cut[s, a] = 1.0
        out.append((cut, f"action {a} is greedy in state {s}: the traces decay by gamma * "
                         "lambda, they are cut only after a non-greedy action"))  # fmt: skip
        out.append((_accumulate(e, s, a, gamma, lam),
                    "you added 1 to the pair's trace; here the pair just taken is set to 1 (replacing)"))  # fmt: skip
        out.append((_mark_only(e, s, a, lambda x: 1.0), "a greedy action keeps the traces, decayed by gamma * lambda"))
    return out


def _row(values) -> str:
    return "[" + ", ".join(f"{v:g}" for v in values) + "]"


def _compare(i, case_text, got, want, mistakes, shape):
    if got is None or np.shape(got) != shape:
        raise Fail(f"case {i}: return the new trace table, an array of shape {shape}, got "
                   f"{None if got is None else np.shape(got)}")  # fmt: skip
    got = np.asarray(got, dtype=float)
    bad = np.argwhere(~np.isclose(got, want, rtol=1e-12, atol=1e-12))
    if bad.size == 0:
        return
    x, b = (int(v) for v in bad[0])
    hint = next((f" ({text})" for table, text in mistakes if np.allclose(got, table, rtol=1e-12, atol=1e-12)), "")
    raise Fail(f"case {i} ({case_text}): pair ({x}, {b}): your trace is {num(got[x, b])}, expected "
               f"{num(want[x, b])}{hint}")  # fmt: skip


def _student(fn, args, i, e):
    """Call ``fn`` on a copy of the table; accept a returned table or one changed in place."""
    mine = np.array(e, dtype=float)
    out = call(fn, (mine,) + tuple(args), i)
    return mine if out is None else out


# -- the cases ------------------------------------------------------------------------------------------
def _trace_table(g, S=5, A=3):
    """A sparse table of traces in (0, 2]: about half the pairs have one."""
    e = np.round(g.uniform(0.05, 2.0, size=(S, A)), 3)
    e[g.random((S, A)) < 0.5] = 0.0
    return e


def _trace_cases(seed, n):
    g = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        e = _trace_table(g)
        s, a = int(g.integers(e.shape[0])), int(g.integers(e.shape[1]))
        e[s, a] = round(float(g.uniform(0.2, 1.5)), 3)  # the pair was visited before: accumulating != replacing
        e[s, (a + 1) % e.shape[1]] = round(float(g.uniform(0.2, 1.5)), 3)  # another action of s: aggressive shows
        out.append((e, s, a, float(g.choice([0.9, 0.95, 0.99])), float(g.choice([0.5, 0.8, 0.9]))))
    return out


def _check_rule(fn, title, reference, mistakes, seed):
    report = Report(title)

    def run_case(i, c):
        e, s, a, gamma, lam = c
        got = _student(fn, (s, a, gamma, lam), i, e)
        case_text = f"s={s}, a={a}, gamma={gamma:g}, lambda={lam:g}"
        _compare(i, case_text, got, reference(e, s, a, gamma, lam), mistakes(e, s, a, gamma, lam), e.shape)

    visible = _trace_cases(seed, 4) + _fresh_pair_cases(seed)
    return report, run_case, visible, 3  # 3 hidden cases, in the grader-only grading/hidden.py


def _fresh_pair_cases(seed):
    """Cases whose pair just taken had no trace (0) or a tiny one: a rule that only caps the pair's
    trace at 1 (``min(1, e + 0.5)``, say) differs from setting it to 1 here."""
    out = []
    for k, value in enumerate((0.0, 0.05)):
        e, s, a, gamma, lam = _trace_cases(seed + 50 + k, 1)[0]
        e[s, a] = value
        out.append((e, s, a, gamma, lam))
    return out


def accumulating_trace(fn, *, quiet=False) -> Report:
    """Check ``fn(e, s, a, gamma, lam)``: the trace table after the pair (s, a) is taken, with the
    accumulating rule: every trace times gamma * lambda, then e[s, a] += 1 (eq. 6.9)."""
    report, run_case, visible, hidden = _check_rule(
        fn, "Exercise 6.1 - the accumulating trace", _accumulate, _mistakes_accumulating, 61
    )
    criterion(report, "every trace decays by gamma * lambda, the visited pair adds 1", 2, (visible, hidden), run_case)
    return show(report, quiet)


def replacing_trace(fn, *, quiet=False) -> Report:
    """Check ``fn(e, s, a, gamma, lam)``: the trace table after the pair (s, a) is taken, with the
    replacing rule: every trace times gamma * lambda, then e[s, a] = 1."""
    report, run_case, visible, hidden = _check_rule(
        fn, "Exercise 6.2 - the replacing trace", _replace, _mistakes_replacing, 62
    )
    criterion(
        report, "every trace decays by gamma * lambda, the visited pair is set to 1", 2, (visible, hidden), run_case
    )
    return show(report, quiet)


def _watkins_cases(seed, n, kind):
    """Cases whose action is greedy with a tie it does not win by index (``"tied"``), greedy alone
    (``"greedy"``) or not greedy (``"exploratory"``)."""
    g = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        e = _trace_table(g)
        S, A = e.shape
        Q = np.round(g.normal(size=(S, A)), 1)
        s = int(g.integers(S))
        best = float(Q[s].max())
        if kind == "tied":
            a = int(g.integers(1, A))
            Q[s, 0] = Q[s, a] = best + 0.5  # a ties with action 0, which argmax would pick
        elif kind == "greedy":
            a = int(g.integers(A))
            Q[s, a] = best + 0.5
        else:
            a = int(g.integers(A))
            Q[s, (a + 1) % A] = max(best, Q[s, a]) + 0.5
        e[s, a] = round(float(g.uniform(0.2, 1.5)), 3)
        out.append((e, Q, s, a, float(g.choice([0.9, 0.99])), float(g.choice([0.5, 0.8, 0.9]))))
    return out


def watkins_trace(fn, *, quiet=False) -> Report:
    """Check ``fn(e, Q, s, a, gamma, lam)``: Watkins's Q(lambda) trace after action ``a`` was chosen
    in ``s`` from the table ``Q``: if Q[s, a] == max Q[s] (ties count as greedy) every trace decays
    by gamma * lambda, otherwise every trace is cut to 0; then e[s, a] = 1."""
    report = Report("Exercise 6.3 - Watkins's cut")

    def run_case(i, c):
        e, Q, s, a, gamma, lam = c
        given = np.array(Q)
        got = _student(fn, (given, s, a, gamma, lam), i, e)
        if not (isinstance(given, np.ndarray) and given.shape == Q.shape and np.array_equal(given, Q)):
            bad = np.argwhere(np.asarray(given) != Q)
            where = f" (Q{list(map(int, bad[0]))} was {num(Q[tuple(bad[0])])})" if bad.size else ""
            raise Fail(
                f"case {i}: your function changed the Q table it was given{where}: the trace update reads Q, it "
                "must leave the caller's table as it was"
            )
        case_text = f"Q[{s}] = {_row(Q[s])}, a={a}, gamma={gamma:g}, lambda={lam:g}"
        _compare(i, case_text, got, _watkins(e, Q, s, a, gamma, lam), _mistakes_watkins(e, Q, s, a, gamma, lam),
                 e.shape)  # fmt: skip

    greedy = _watkins_cases(63, 2, "greedy") + _watkins_cases(64, 2, "tied")
    # 2 hidden cases each, in the grader-only grading/hidden.py
    criterion(report, "a greedy action (ties included) keeps the traces, decayed", 2, (greedy, 2), run_case)
    criterion(report, "an exploratory action cuts every trace; the new pair gets 1", 2,
              (_watkins_cases(65, 3, "exploratory"), 2), run_case)  # fmt: skip
    return show(report, quiet)


# -- 6.5 a derivation: how large may alpha be under accumulating traces? (issue 20) -----------------------
def safe_alpha(fn, *, quiet=False) -> Report:
    """Check ``fn(gamma, lam, k)``: the largest alpha for which alpha * e stays at most 1 for a pair
    taken on k consecutive steps from a zero trace, under the accumulating rule. Its trace is then
    e_k = 1 + gl + ... + gl^(k-1) = (1 - gl^k) / (1 - gl) with gl = gamma * lam, so the answer is
    1 / e_k; ``k = math.inf`` gives 1 - gl, and gl = 1 gives 1 / k (0 for ever)."""
    import math

    from .ch1 import _near

    report = Report("Exercise 6.5 - Derivation: how large may alpha be under accumulating traces?")

    def want(gamma, lam, k):
        gl = gamma * lam
        if gl == 1.0:
            return 0.0 if math.isinf(k) else 1.0 / k
        return 1.0 - gl if math.isinf(k) else (1.0 - gl) / (1.0 - gl**k)

    def run_case(i, args):
        got = call(fn, args, i)
        if not _near(got, want(*args), rel=1e-9, abs_tol=1e-12):
            gamma, lam, k = args
            hint = ""
            if _near(got, 1.0 - gamma * lam) and not math.isinf(k):
                hint = " (1 - gamma lambda is the limit for ever; after k visits the trace is still smaller)"
            raise Fail(
                f"case {i}: gamma={gamma:g}, lam={lam:g}, k={k}: you returned {got!r}, "
                f"expected {num(want(*args))}{hint}"
            )

    # Every case is visible: a derivation's answer is a formula, and the grader may add cases in grading/.
    finite = [(0.9, 0.8, 1), (0.9, 0.8, 2), (0.95, 0.9, 10), (1.0, 0.5, 3), (0.99, 0.7, 25)]
    limits = [(0.9, 0.8, math.inf), (0.95, 0.9, math.inf), (1.0, 1.0, 4), (1.0, 1.0, math.inf), (0.5, 0.5, math.inf)]
    criterion(report, "k consecutive visits", 1, (finite, []), run_case)
    criterion(report, "visits for ever (k = inf), and gamma lambda = 1", 1, (limits, []), run_case)
    return show(report, quiet)


# -- 6.6 an experiment: when do accumulating traces overshoot? ------------------------------------------------
#: Exercise 6.6's experiment: SARSA(0.9) on the Dyna maze (only the goal pays, +1: no value can exceed 1).
EXPERIMENT_6 = dict(world="sutton-dyna-maze", gamma=0.95, lam=0.9, epsilon=0.1, episodes=30, runs=5, seed=0,
                    max_steps=2000, alphas=tuple(round(0.1 * k, 1) for k in range(1, 11)))  # fmt: skip
_EXPERIMENT_6_KEYS = ("accumulating", "replacing", "bound")
_OVERSHOOT: dict = {}


def _first_overshoot(trace):
    """The smallest alpha of the grid at which SARSA(0.9) with ``trace`` learns some |Q| > 1 (None: never)."""
    if trace not in _OVERSHOOT:
        from ..agents.loop import DivergenceError
        from ..agents.traces import SarsaLambda
        from ..explore import EpsilonGreedy
        from ..run import run
        from ..worlds import problems

        e = EXPERIMENT_6
        world = problems.load(e["world"])
        found = None
        for alpha in e["alphas"]:
            agent = SarsaLambda(alpha=alpha, gamma=e["gamma"], lam=e["lam"], trace=trace,
                                explore=EpsilonGreedy(e["epsilon"]))  # fmt: skip
            try:
                res = run(world, agent, episodes=e["episodes"], runs=e["runs"], seed=e["seed"],
                          max_steps=e["max_steps"], progress=False)  # fmt: skip
                over = float(np.abs(res.Q).max()) > 1.0 + 1e-9
            except DivergenceError:
                over = True
            if over:
                found = alpha
                break
        _OVERSHOOT[trace] = found
    return _OVERSHOOT[trace]


def overshoot_experiment(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 6.6's experiment: for SARSA(0.9) on the Dyna maze (gamma 0.95,
    epsilon-greedy 0.1, 30 episodes, 5 runs from seed 0, episodes cut at 2,000 steps), the smallest
    alpha of 0.1, 0.2, ..., 1.0 at which some learned |Q| exceeds 1 with accumulating traces
    (``accumulating``) and with replacing ones (``replacing``; None if at none), and the bound of 6.5
    for a pair visited for ever (``bound``: 1 - gamma lambda)."""
    from .ch1 import _experiment_answer, _near

    report = Report("Exercise 6.6 - Experiment: when do accumulating traces overshoot?")
    answer = _experiment_answer(fn, _EXPERIMENT_6_KEYS, "my_overshoot_experiment")
    e = EXPERIMENT_6
    one = ([None], [])

    def grid(trace):
        def run_case(i, _):
            want, got = _first_overshoot(trace), answer[trace]
            same = got is None if want is None else _near(got, want)
            if not same:
                raise Fail(
                    f"{trace} = {got!r}; re-running the grid the check finds "
                    + ("no alpha at which |Q| exceeds 1" if want is None else f"|Q| above 1 first at alpha = {want:g}")
                )

        return run_case

    def bound(i, _):
        want = 1.0 - e["gamma"] * e["lam"]
        if not _near(answer["bound"], want):
            raise Fail(
                f"bound = {answer['bound']!r}; a pair visited for ever needs alpha <= 1 - gamma lambda = {num(want)}"
            )

    criterion(report, "accumulating traces: the first alpha with |Q| > 1 (re-run by the check)", 1, one,
              grid("accumulating"))  # fmt: skip
    criterion(report, "replacing traces: the first alpha with |Q| > 1, or None", 1, one, grid("replacing"))
    criterion(report, "the bound of 6.5 for a pair visited for ever", 1, one, bound)
    return show(report, quiet)


__all__ += ["safe_alpha", "overshoot_experiment", "EXPERIMENT_6"]
