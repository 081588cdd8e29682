"""Checks of exercise 3: the learning rate as a discount (thesis fig 3.5 and its table).

``learning_rate_table(fn)`` checks the repeated TD(0) update of fig 3.5's chain, episode by
episode; ``learning_rate_closed_form(fn)`` checks its closed form r P[Binomial(n, alpha) >= k].
Both compare with the chapter's reference (``rlbook.figures.ch3.chain_table``) on many cases and
name the mistake when they recognise it.
"""

from __future__ import annotations

import math

import numpy as np

from . import Fail, Report, call, criterion, num, show

__all__ = ["learning_rate_table", "learning_rate_closed_form"]

RTOL, ATOL = 1e-9, 1e-12


# -- the reference and the mistakes it recognises ---------------------------------------------------
def _table(alpha, episodes, k, r, *, order="far-first", rule="td"):
    """The chain's values after each episode under an update ``rule`` and a visiting ``order``.

    ``order="far-first"`` visits S_k, ..., S_1 (the episode's order, the right one); ``"near-first"``
    updates S_1 first, so S_2 reads the value S_1 got in the same episode. ``rule``: ``"td"``
    V += alpha (target - V) (the right one), ``"no-forget"`` V += alpha target (no (1-alpha)),
    ``"replace"`` V = alpha target (the old value dropped)."""
    V = [0.0] * k
    out = np.zeros((episodes, k))
    states = reversed(range(k)) if order == "far-first" else range(k)
    states = list(states)
    for n in range(episodes):
        for j in states:
            target = r if j == 0 else V[j - 1]
            if rule == "td":
                V[j] += alpha * (target - V[j])
            elif rule == "no-forget":
                V[j] += alpha * target
            else:
                V[j] = alpha * target
        out[n] = V
    return out


MISTAKES = (
    (
        dict(order="near-first"),
        "you updated S_1 first, so S_2 used the value S_1 got in the same episode; the episode visits "
        "S_k first, and each state must use its successor's value from the previous episode",
    ),
    (
        dict(rule="no-forget"),
        "you added alpha * target without taking away alpha * V(S_k): the update is "
        "V <- (1 - alpha) V + alpha * target, so the values cannot grow past r",
    ),
    (dict(rule="replace"), "you replaced V(S_k) by alpha * target: the old value must stay, weighted by (1 - alpha)"),
    (dict(order="near-first", rule="no-forget"), "two mistakes: S_1 updated first and no (1 - alpha)"),
)


def _diagnose(got, alpha, episodes, k, r):
    """A hint naming the mistake when ``got`` is one the check knows, else ''."""
    for options, hint in MISTAKES:
        if got.shape == (episodes, k) and np.allclose(got, _table(alpha, episodes, k, r, **options), RTOL, ATOL):
            return f" ({hint})"
    want = _table(alpha, episodes, k, r)
    if got.shape == (episodes, k):
        if episodes > 1 and np.allclose(got[1:], want[:-1], RTOL, ATOL) and np.allclose(got[0], 0.0):
            return " (your rows are one episode late: row n - 1 holds the values after episode n, not before it)"
        if np.allclose(got[:, ::-1], want, RTOL, ATOL):
            return " (your columns are reversed: column 0 is S_1, the state next to the goal)"
    return ""


def _case_text(alpha, episodes, k, r):
    return f"alpha={alpha:g}, {episodes} episodes, {k} states, r={r:g}"


# -- exercise 3.1: the repeated update -----------------------------------------------------------------
def learning_rate_table(fn, *, quiet=False) -> Report:
    """Check ``fn(alpha, episodes, k, r)``: the values of the chain S_k -> ... -> S_1 -> GOAL
    (reward r on the step into the goal, gamma = 1, V = 0 at the start) after each episode, as an
    array of shape (episodes, k) whose row n - 1 is V_n(S_1), ..., V_n(S_k). Each episode visits
    S_k first and S_1 last and updates each state once, V <- V + alpha (target - V), with target r
    for S_1 and the successor's current value for the others."""
    report = Report("Exercise 3.1 - the chain of fig 3.5, update by update")

    def run_case(i, c):
        alpha, episodes, k, r = c
        from ..figures.ch3 import chain_table  # the chapter's reference

        got = call(fn, (alpha, episodes, k, r), i)
        want = chain_table(alpha, episodes, k, r)
        try:
            got = np.asarray(got, dtype=np.float64)
        except (TypeError, ValueError):
            raise Fail(
                f"case {i}: return an array of numbers of shape ({episodes}, {k}), got {type(got).__name__}"
            ) from None
        if got.shape != want.shape:
            hint = " (rows are episodes, columns are states)" if got.shape == want.shape[::-1] else ""
            raise Fail(
                f"case {i} ({_case_text(*c)}): your array has shape {got.shape}, expected {want.shape}, one row "
                f"per episode and one column per state{hint}"
            )
        bad = np.argwhere(~np.isclose(got, want, RTOL, ATOL))
        if bad.size:
            n, j = (int(x) for x in bad[0])
            raise Fail(
                f"case {i} ({_case_text(*c)}): after episode {n + 1}, V(S{j + 1}): your value is {num(got[n, j])}, "
                f"expected {num(want[n, j])}{_diagnose(got, alpha, episodes, k, r)}"
            )

    g = np.random.default_rng(33)
    table = [(0.5, 4, 3, 1.0), (0.2, 6, 3, 1.0)]
    many = [(0.1, 10, 3, 1.0), (0.9, 5, 4, 2.0), (1.0, 3, 3, 1.0), (0.3, 1, 3, -1.0)]
    many += [
        (round(float(g.uniform(0.05, 0.95)), 3), int(g.integers(1, 25)), int(g.integers(1, 8)), 1.0) for _ in range(6)
    ]
    criterion(report, "the thesis's table: alpha=0.5 and 0.2, three states", 1, (table, []), run_case)
    criterion(report, "many alphas, episode counts, chain lengths and rewards", 2, (many, 4), run_case)  # grading/
    return show(report, quiet)


# -- exercise 3.2: the closed form -----------------------------------------------------------------------
def _binomial_tail(alpha, n, k):
    return math.fsum(math.comb(n, j) * alpha**j * (1 - alpha) ** (n - j) for j in range(k, n + 1))


def learning_rate_closed_form(fn, *, quiet=False) -> Report:
    """Check ``fn(alpha, n, k, r)``: V_n(S_k) of the chain without repeating the updates,
    r * P[Binomial(n, alpha) >= k], as one number (0 when k > n)."""
    report = Report("Exercise 3.2 - the closed form of the chain's values")

    def run_case(i, c):
        alpha, n, k, r = c
        got = call(fn, (alpha, n, k, r), i)
        want = r * _binomial_tail(alpha, n, k)
        try:
            got = float(np.asarray(got, dtype=np.float64).reshape(()))
        except (TypeError, ValueError):
            raise Fail(f"case {i}: return one number, got {type(got).__name__} {np.shape(got)}") from None
        if math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL):
            return
        hint = ""
        if math.isclose(got, r * _binomial_tail(alpha, n, k + 1), rel_tol=RTOL, abs_tol=ATOL):
            hint = " (that is P[B > k]: the value needs at least k transfers, P[B >= k])"
        elif k <= n and math.isclose(got, r * math.comb(n, k) * alpha**k, rel_tol=RTOL, abs_tol=ATOL):
            hint = " (that is only the leading term C(n, k) alpha^k r; sum the probabilities of k, k + 1, ..., n)"
        elif k <= n and math.isclose(got, r * math.comb(n, k) * alpha**k * (1 - alpha) ** (n - k), rel_tol=RTOL):
            hint = " (that is P[B = k] only; the value is P[B >= k], a sum over j = k..n)"
        elif math.isclose(got, r * (1 - _binomial_tail(alpha, n, k)), rel_tol=RTOL, abs_tol=ATOL):
            hint = " (that is P[B < k], the complement)"
        elif math.isclose(got, r * alpha**k, rel_tol=RTOL, abs_tol=ATOL):
            hint = " (alpha^k r is the value after k episodes only in the first state it reaches)"
        raise Fail(
            f"case {i} (alpha={alpha:g}, n={n}, k={k}, r={r:g}): your value is {num(got)}, expected {num(want)}{hint}"
        )

    g = np.random.default_rng(34)
    visible = [(0.5, 3, 3, 1.0), (0.5, 4, 2, 1.0), (0.1, 10, 3, 1.0), (0.3, 2, 5, 1.0), (0.7, 12, 1, 2.0)]
    visible += [
        (round(float(g.uniform(0.05, 0.95)), 3), int(g.integers(1, 40)), int(g.integers(1, 10)), 1.0) for _ in range(8)
    ]
    # 4 hidden cases in grading/hidden.py
    criterion(report, "r P[Binomial(n, alpha) >= k] on many cases (k > n included)", 2, (visible, 4), run_case)
    return show(report, quiet)


# -- 3.4 an experiment: what gamma = 1 leaves to the learning rate (issue 20) ------------------------------
#: Exercise 3.4's experiment: DP on the two-path maze at two discounts, and the closed form's gap
#: between the starts of the short way (13 states from the goal) and the long way (23).
EXPERIMENT_3 = dict(world="two-path-10x10", gammas=(1.0, 0.9), alpha=0.5, short=13, long=23, closed=0.01)
_EXPERIMENT_3_KEYS = ("path_gamma_1", "path_gamma_09", "peak_episode", "peak_gap", "closed_episode")


def _closed(alpha, n, k):
    return math.fsum(math.comb(n, j) * alpha**j * (1 - alpha) ** (n - j) for j in range(k, n + 1))


def _two_way_numbers():
    """Exercise 3.4's numbers as the check computes them (deterministic)."""
    from .. import dp
    from ..figures import path_steps
    from ..worlds import problems

    e = EXPERIMENT_3
    world = problems.load(e["world"])
    paths = [path_steps(world, dp.value_iteration(world, gamma=g).Q) for g in e["gammas"]]
    gaps = [0.0] + [_closed(e["alpha"], n, e["short"]) - _closed(e["alpha"], n, e["long"]) for n in range(1, 200)]
    peak = int(np.argmax(gaps))
    closed = next(n for n in range(peak, len(gaps)) if gaps[n] < e["closed"])
    return paths[0], paths[1], peak, gaps[peak], closed


def two_ways_experiment(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 3.4's experiment: the greedy path length (``rl.figures.path_steps``,
    -1 if it never reaches the goal) of value iteration on the two-path maze at gamma 1
    (``path_gamma_1``) and 0.9 (``path_gamma_09``); with alpha 0.5 and r = 1, the episode n at which
    the closed form's gap V_n(S_13) - V_n(S_23) is largest (``peak_episode``, the first if several),
    that gap (``peak_gap``), and the first episode after the peak at which the gap is below 0.01
    (``closed_episode``)."""
    from .ch1 import _experiment_answer, _near

    report = Report("Exercise 3.4 - Experiment: what gamma = 1 leaves to the learning rate")
    answer = _experiment_answer(fn, _EXPERIMENT_3_KEYS, "my_two_ways_experiment")
    path_1, path_09, peak, gap, closed = _two_way_numbers()
    one = ([None], [])

    def dp_paths(i, _):
        got = (answer["path_gamma_1"], answer["path_gamma_09"])
        if got != (path_1, path_09):
            raise Fail(
                f"you report the greedy paths {got[0]} (gamma = 1) and {got[1]} (gamma = 0.9); value iteration's Q "
                f"gives {path_1} and {path_09} (-1: the greedy path never reaches the goal)"
            )

    def gap_in_time(i, _):
        if answer["peak_episode"] != peak or not _near(answer["peak_gap"], gap):
            raise Fail(
                f"you report the largest gap {answer['peak_gap']!r} at episode {answer['peak_episode']!r}; the closed "
                f"form gives {num(gap)} at episode {peak}"
            )
        if answer["closed_episode"] != closed:
            raise Fail(
                f"closed_episode is {answer['closed_episode']!r}; after its peak the gap first falls below "
                f"{EXPERIMENT_3['closed']:g} at episode {closed}"
            )

    criterion(report, "the greedy paths of DP at gamma 1 and 0.9", 1, one, dp_paths)
    criterion(report, "when the learning-rate discount separates the two ways, and when no longer", 2, one, gap_in_time)
    return show(report, quiet)


__all__ += ["two_ways_experiment", "EXPERIMENT_3"]
