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

    visible, hidden = _trace_cases(seed, 4) + _fresh_pair_cases(seed), _trace_cases(seed + 100, 3)
    return report, run_case, visible, hidden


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
    criterion(report, "a greedy action (ties included) keeps the traces, decayed", 2,
              (greedy, _watkins_cases(163, 2, "tied")), run_case)  # fmt: skip
    criterion(report, "an exploratory action cuts every trace; the new pair gets 1", 2,
              (_watkins_cases(65, 3, "exploratory"), _watkins_cases(165, 2, "exploratory")), run_case)  # fmt: skip
    return show(report, quiet)
