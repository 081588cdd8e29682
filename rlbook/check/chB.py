"""Checks of exercise B (appendix B, "How sure are we?"): Welch's interval, a permutation test, and
an experiment decided with the fewest runs.

The student writes

    welch_interval(a, b, confidence)                  -> (mean, low, high) of mean(a) - mean(b)
    permutation_p_value(a, b, n_resamples, seed)      -> the two-sided p-value of mean(a) - mean(b)
    my_experiment()                                   -> a dict: the pilot, the runs, the interval

``welch_interval`` is compared with ``scipy.stats.ttest_ind(a, b, equal_var=False)
.confidence_interval(confidence)`` to 1e-9 on samples of unequal sizes and spreads (where Student's
pooled interval differs), at three confidence levels. ``permutation_p_value`` is compared, on tiny
samples, with the exact test (every split of the pooled runs enumerated, as ``scipy.stats.
permutation_test`` does when the resamples outnumber the splits) and, on larger ones, with
``scipy.stats.permutation_test`` itself; both within four Monte Carlo standard errors of the
reference. Both checks also require the student's function to leave its inputs unchanged.

``decided_comparison`` re-runs the student's experiment itself: the pilot (10 runs from seed 1),
the number of runs the pilot's power analysis gives at the power the student declares (80 % to
95 %), the final runs (seed 2, new runs), and Welch's interval on them, which must be the one the
student reports and must exclude 0. Seeds and the pilot are fixed, so that neither the pilot nor
the verdict can be picked from many tries.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from . import Fail, Report, call, criterion, num, show

__all__ = [
    "welch_interval",
    "permutation_p_value",
    "decided_comparison",
    "early_learning_runs",
    "EXPERIMENT_B",
]

RESAMPLES = 9_999


def _limit(factor):
    """``factor`` times the framework's time per case, read at call time (tests shorten it)."""
    from . import TIME_LIMIT

    return factor * TIME_LIMIT


# -- B.1 Welch's interval ------------------------------------------------------------------------------
def _welch_cases(kind, seed):
    """(a, b, confidence) cases: "equal" sizes and spreads; "unequal" sizes and spreads (Welch and
    Student differ most); "levels" at 90 % and 99 %."""
    rng = np.random.default_rng(seed)
    out = []
    # The visible cases; as many more of each kind are hidden, in the grader-only grading/hidden.py.
    if kind == "equal":
        shapes, levels = [(5, 5, 1.0), (10, 10, 1.0)], [0.95] * 2
    elif kind == "unequal":
        shapes, levels = [(3, 12, 6.0), (15, 4, 0.2), (2, 9, 4.0)], [0.95] * 3
    else:
        shapes, levels = [(6, 11, 3.0), (12, 5, 0.5)], [0.9, 0.99]
    for (na, nb, ratio), c in zip(shapes, levels):
        scale = float(rng.choice([1.0, 50.0, 2000.0]))
        a = rng.normal(rng.normal(0.0, 2.0) * scale, scale, na)
        b = rng.normal(rng.normal(0.0, 2.0) * scale, scale * ratio, nb)
        if rng.random() < 0.4:  # totals of steps: whole numbers
            a, b = np.round(a), np.round(b)
        out.append((a, b, c))
    return out, len(shapes)


def _welch_reference(a, b, c):
    from scipy import stats

    res = stats.ttest_ind(a, b, equal_var=False)
    low, high = res.confidence_interval(c)
    return float(a.mean() - b.mean()), float(low), float(high)


def _welch_parts(a, b):
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    se = math.sqrt(va + vb)
    df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
    return se, df


def _welch_hint(a, b, c, got):
    """What a wrong (low, high) looks like it computed, or ''."""
    from scipy import stats

    mean = float(a.mean() - b.mean())
    se, df = _welch_parts(a, b)
    q = (1.0 + c) / 2.0
    pooled = stats.ttest_ind(a, b, equal_var=True).confidence_interval(c)
    se0 = math.sqrt(a.var() / a.size + b.var() / b.size)
    candidates = [
        (
            (pooled[0], pooled[1]),
            "that is Student's interval with a pooled variance; Welch's uses s_a^2/n_a + s_b^2/n_b and the "
            "Welch-Satterthwaite degrees of freedom",
        ),
        (
            (mean - stats.t.ppf(q, a.size + b.size - 2) * se, mean + stats.t.ppf(q, a.size + b.size - 2) * se),
            "the standard error is right, but the degrees of freedom are n_a + n_b - 2: Welch's interval uses "
            "the Welch-Satterthwaite degrees of freedom",
        ),
        (
            (mean - stats.norm.ppf(q) * se, mean + stats.norm.ppf(q) * se),
            "that is a z interval (the normal quantile); with few runs the t quantile is wider",
        ),
        (
            (mean - stats.t.ppf(c, df) * se, mean + stats.t.ppf(c, df) * se),
            "the quantile is one-sided: a two-sided interval puts (1 - confidence)/2 in each tail",
        ),
        (
            (mean - stats.t.ppf(q, df) * se0, mean + stats.t.ppf(q, df) * se0),
            "the variances must be sample variances with n - 1 (ddof=1)",
        ),
        (
            (mean - stats.t.ppf(q, min(a.size, b.size) - 1) * se, mean + stats.t.ppf(q, min(a.size, b.size) - 1) * se),
            "min(n_a, n_b) - 1 degrees of freedom is the cautious textbook shortcut; use Welch-Satterthwaite's",
        ),
        ((-mean - stats.t.ppf(q, df) * se, -mean + stats.t.ppf(q, df) * se), "that is mean(b) - mean(a)"),
    ]
    for (lo, hi), hint in candidates:
        if _near(got[1], lo) and _near(got[2], hi):
            return f" ({hint})"
    return ""


def _near(x, y, tol=1e-9):
    return math.isclose(float(x), float(y), rel_tol=tol, abs_tol=tol)


def _triple(got, i, what="(mean, low, high)"):
    """``got`` as three floats: a sequence of three numbers or an object with mean, low, high."""
    if all(hasattr(got, k) for k in ("mean", "low", "high")):
        got = (got.mean, got.low, got.high)
    try:
        values = [float(x) for x in got]
    except TypeError:
        raise Fail(f"case {i}: you returned {got!r}; return three numbers {what}") from None
    if len(values) != 3:
        raise Fail(f"case {i}: you returned {len(values)} numbers; return three, {what}")
    return values


def _unchanged(before, after, i, what):
    for name, x, y in zip(("a", "b"), before, after):
        if not (isinstance(y, np.ndarray) and y.shape == x.shape and np.array_equal(x, y)):
            raise Fail(
                f"case {i}: your function changed its argument {name} (it was {_short(x)}, now {_short(y)}): "
                f"{what} must leave the runs it is given as they were; work on a copy"
            )


def _short(x):
    x = np.asarray(x)
    text = np.array2string(x[:5], precision=4, separator=", ")
    return text[:-1] + ", ...]" if x.size > 5 else text


def welch_interval(fn, *, quiet=False) -> Report:
    """Check ``fn(a, b, confidence)``: mean(a) - mean(b) with Welch's interval, three numbers
    ``(mean, low, high)``, against ``scipy.stats.ttest_ind(a, b, equal_var=False)``."""
    report = Report("Exercise B.1 - Welch's interval of a difference")

    def run_case(i, case):
        a, b, c = case
        got = _triple(call(fn, (a.copy(), b.copy(), c), i), i)
        want = _welch_reference(a, b, c)
        if all(_near(g, w) for g, w in zip(got, want)):
            return
        where = f"case {i}: n_a = {a.size}, n_b = {b.size}, s_a = {num(a.std(ddof=1))}, s_b = {num(b.std(ddof=1))}"
        if not _near(got[0], want[0]):
            hint = " (that is mean(b) - mean(a))" if _near(got[0], -want[0]) else ""
            raise Fail(f"{where}: your mean is {num(got[0])}, expected mean(a) - mean(b) = {num(want[0])}{hint}")
        raise Fail(
            f"{where}, {c:.0%}: you returned [{num(got[1])}, {num(got[2])}], expected [{num(want[1])}, "
            f"{num(want[2])}]{_welch_hint(a, b, c, got)}"
        )

    def unchanged(i, case):
        a, b, c = case
        given = (a.copy(), b.copy())
        call(fn, (given[0], given[1], c), i)
        _unchanged((a, b), given, i, "welch_interval")

    criterion(report, "equal sizes and spreads", 1, _welch_cases("equal", 71), run_case)
    criterion(report, "unequal sizes and spreads (where Welch and Student differ)", 2, _welch_cases("unequal", 72),
              run_case)  # fmt: skip
    criterion(report, "90 % and 99 % intervals", 1, _welch_cases("levels", 73), run_case)
    criterion(report, "leaves the runs it is given unchanged", 1, _welch_cases("unequal", 74), unchanged)
    return show(report, quiet)


# -- B.2 a permutation test ----------------------------------------------------------------------------
def _exact(a, b, *, side="two"):
    """The exact permutation p-value by enumerating every split of the pooled runs: the share of
    splits whose difference of means is at least as far from 0 as the observed one (``side="two"``),
    at least as large (``"greater"``), at least as small (``"less"``), or strictly farther (``">"``)."""
    pooled = np.concatenate([a, b])
    n, na = pooled.size, a.size
    total = pooled.sum()
    obs = a.mean() - b.mean()
    tol = 1e-12 * max(1.0, abs(obs), float(np.abs(pooled).max()))
    hits = count = 0
    for idx in itertools.combinations(range(n), na):
        sa = pooled[list(idx)].sum()
        d = sa / na - (total - sa) / (n - na)
        count += 1
        if side == "two":
            hits += abs(d) >= abs(obs) - tol
        elif side == "greater":
            hits += d >= obs - tol
        elif side == "less":
            hits += d <= obs + tol
        else:
            hits += abs(d) > abs(obs) + tol
    return hits / count


def _doubled(a, b):
    """scipy's two-sided p: twice the smaller one-sided p (at most 1), exact."""
    return min(1.0, 2.0 * min(_exact(a, b, side="greater"), _exact(a, b, side="less")))


def _with_replacement(a, b, resamples=40_000, seed=12345):
    """The p-value of a test that resamples the pooled runs with replacement (a bootstrap under the
    null, not a permutation test), by Monte Carlo."""
    rng = np.random.default_rng(seed)
    pooled = np.concatenate([a, b])
    draws = pooled[rng.integers(pooled.size, size=(resamples, pooled.size))]
    d = draws[:, : a.size].mean(axis=1) - draws[:, a.size :].mean(axis=1)
    obs = abs(a.mean() - b.mean())
    return float(np.mean(np.abs(d) >= obs - 1e-12 * max(1.0, obs)))


def _tolerance(p, resamples=RESAMPLES, both=False):
    """Four Monte Carlo standard errors of a p estimated from ``resamples`` (of two such estimates
    when ``both``), plus the +1 that some estimators add."""
    p = min(max(p, 1.0 / (resamples + 1)), 0.5)
    return 4.0 * math.sqrt((2.0 if both else 1.0) * p * (1.0 - p) / resamples) + 2.0 / (resamples + 1)


def _tiny_cases(seed):
    """Tiny samples (at most 10 runs in all, so every split can be enumerated), both signs."""
    rng = np.random.default_rng(seed)
    fixed = [
        (np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0])),  # the most extreme split: p = 2/20
        (np.array([3.0, 5.0, 4.0, 6.0]), np.array([1.0, 2.0, 4.0])),
        (np.array([10.0, 12.0]), np.array([11.0, 15.0, 16.0, 13.0, 14.0])),
    ]
    random = []
    for na, nb in ((4, 5), (5, 5)):  # 4 more are hidden, in grading/hidden.py
        a = np.round(rng.normal(0.0, 3.0, na))
        b = np.round(rng.normal(rng.choice([-2.0, 2.0]), 3.0, nb))
        random.append((a, b))
    return fixed + random, 4


def _large_cases(seed):
    rng = np.random.default_rng(seed)
    cases = []
    for na, nb, shift in ((12, 10, 0.8), (8, 20, -0.6), (15, 15, 0.5)):  # 2 more are hidden, in grading/hidden.py
        scale = float(rng.choice([1.0, 100.0]))
        a = rng.normal(shift * scale, scale, na)
        b = rng.normal(0.0, scale * rng.uniform(0.7, 1.5), nb)
        cases.append((a, b))
    return cases, 2


def _scipy_p(a, b, seed):
    from scipy import stats

    res = stats.permutation_test(
        (a, b),
        lambda x, y, axis=-1: np.abs(np.mean(x, axis=axis) - np.mean(y, axis=axis)),
        permutation_type="independent",
        alternative="greater",
        n_resamples=RESAMPLES,
        rng=np.random.default_rng(seed),
    )
    return float(res.pvalue)


def _scipy_signed(a, b, alternative, seed):
    """scipy's permutation test of mean(a) - mean(b) with ``alternative`` (its "two-sided" doubles
    the smaller one-sided p)."""
    from scipy import stats

    return float(
        stats.permutation_test(
            (a, b),
            lambda x, y, axis=-1: np.mean(x, axis=axis) - np.mean(y, axis=axis),
            permutation_type="independent",
            alternative=alternative,
            n_resamples=RESAMPLES,
            rng=np.random.default_rng(seed),
        ).pvalue
    )


def _p_number(got, i):
    if isinstance(got, (np.ndarray, list, tuple)) or not isinstance(got, (int, float, np.floating, np.integer)):
        raise Fail(f"case {i}: you returned {got!r}; return the p-value, one number between 0 and 1")
    got = float(got)
    if not 0.0 <= got <= 1.0:
        raise Fail(f"case {i}: you returned p = {num(got)}; a p-value lies between 0 and 1")
    return got


def _permutation_hint(a, b, got):
    tol = _tolerance(0.5)
    if abs(got - _exact(a, b, side=">")) <= tol and _exact(a, b, side=">") < _exact(a, b) - tol:
        return (
            " (count the rearrangements at least as far from 0 as the observed difference, >=, not >: ties "
            "with the observed split count)"
        )
    for side in ("greater", "less"):
        one = _exact(a, b, side=side)
        if abs(got - one) <= _tolerance(one):
            return (
                f" (that is a one-sided p-value, P(difference {'>=' if side == 'greater' else '<='} observed): the "
                "two-sided test counts a difference as large in either direction, |d*| >= |d|)"
            )
    boot = _with_replacement(a, b)
    if abs(got - boot) <= _tolerance(boot, both=True) and abs(boot - _exact(a, b)) > 2 * tol:
        return (
            " (your rearrangements seem to draw the runs with replacement; a permutation test shuffles the pooled "
            "runs, so every run is used exactly once in each rearrangement)"
        )
    return ""


def permutation_p_value(fn, *, quiet=False) -> Report:
    """Check ``fn(a, b, n_resamples, seed)``: the two-sided p-value of a permutation test of
    mean(a) - mean(b), against the exact test on tiny samples and ``scipy.stats.permutation_test``
    on larger ones, within four Monte Carlo standard errors at 9,999 resamples."""
    report = Report("Exercise B.2 - a permutation test of a difference")

    def tiny(i, case):
        a, b = case
        got = _p_number(call(fn, (a.copy(), b.copy(), RESAMPLES, i), i, limit=_limit(5)), i)
        want, doubled = _exact(a, b), _doubled(a, b)
        tol = _tolerance(want)
        if abs(got - want) <= tol or abs(got - doubled) <= _tolerance(doubled):
            return
        raise Fail(
            f"case {i}: a = {_short(a)}, b = {_short(b)}: you returned p = {num(got)}, expected {num(want)} "
            f"(exact, every split of the {a.size + b.size} runs) within +-{tol:.3f}, four Monte Carlo standard "
            f"errors at {RESAMPLES:,} resamples{_permutation_hint(a, b, got)}"
        )

    def large(i, case):
        a, b = case
        got = _p_number(call(fn, (a.copy(), b.copy(), RESAMPLES, 100 + i), i, limit=_limit(5)), i)
        want = _scipy_p(a, b, seed=1000 + i)
        tol = _tolerance(want, both=True)
        doubled = _scipy_signed(a, b, "two-sided", seed=2000 + i)
        if abs(got - want) <= tol or abs(got - doubled) <= _tolerance(doubled, both=True):
            return
        hint = ""
        for k, alternative in enumerate(("greater", "less")):
            one = _scipy_signed(a, b, alternative, seed=3000 + 10 * i + k)
            if abs(got - one) <= _tolerance(one, both=True):
                hint = " (that is a one-sided p-value: the two-sided test counts |d*| >= |d|)"
        raise Fail(
            f"case {i}: n_a = {a.size}, n_b = {b.size}, mean(a) - mean(b) = {num(a.mean() - b.mean())}: you returned "
            f"p = {num(got)}, scipy.stats.permutation_test gives {num(want)} (within +-{tol:.3f}, four standard "
            f"errors of two Monte Carlo estimates){hint}"
        )

    def unchanged(i, case):
        a, b = case
        given = (a.copy(), b.copy())
        first = _p_number(call(fn, (given[0], given[1], 999, 7), i, limit=_limit(5)), i)
        _unchanged((a, b), given, i, "permutation_p_value")
        again = _p_number(call(fn, (a.copy(), b.copy(), 999, 7), i, limit=_limit(5)), i)
        if first != again:
            raise Fail(
                f"case {i}: the same seed gave p = {num(first)} and then {num(again)}: draw the rearrangements "
                "from np.random.default_rng(seed), so that a p-value can be reproduced"
            )

    criterion(report, "tiny samples, against the exact test (every split)", 2, _tiny_cases(81), tiny)
    criterion(report, "larger samples, against scipy.stats.permutation_test", 1, _large_cases(82), large)
    criterion(report, "leaves its inputs unchanged; the same seed gives the same p", 1, _large_cases(83), unchanged)
    return show(report, quiet)


# -- B.3 an experiment decided with the fewest runs --------------------------------------------------
#: The comparison of exercise B.3: fig 3.7's "punishing every step speeds early learning". Q-learning
#: (alpha 0.2, gamma 0.95, epsilon-greedy 0.1) on the stochastic 15x15 maze with the binary reward
#: against the step-punishing (standard) reward; one number per run: the steps of its first 10
#: episodes. The pilot and the final seed are fixed.
EXPERIMENT_B = dict(
    world="maze-15x15",
    rewards={"binary": "binary", "step -1": "standard"},
    alpha=0.2,
    gamma=0.95,
    epsilon=0.1,
    episodes=10,
    pilot_runs=10,
    pilot_seed=1,
    final_seed=2,
    powers=(0.8, 0.95),
    max_runs=60,
)

_EARLY: dict = {}


def early_learning_runs(runs, seed) -> dict:
    """Exercise B.3's runs: ``{"binary": steps, "step -1": steps}``, each an array of one number per
    run (the steps of its first 10 episodes), ``runs`` runs from ``seed`` (``rl.run``: run r's
    stream is ``SeedSequence(seed).spawn(runs)[r]``, so the first n runs do not depend on ``runs``)."""
    from ..agents.onestep import QLearning
    from ..explore import EpsilonGreedy
    from ..run import run
    from ..worlds import problems

    runs, seed = int(runs), int(seed)
    key = (runs, seed)
    if key not in _EARLY:
        e = EXPERIMENT_B
        base = problems.load(e["world"])
        out = {}
        for name, rewards in e["rewards"].items():
            agent = QLearning(alpha=e["alpha"], gamma=e["gamma"], explore=EpsilonGreedy(e["epsilon"]))
            res = run(base.replace(rewards=rewards), agent, episodes=e["episodes"], runs=runs, seed=seed,
                      progress=False)  # fmt: skip
            out[name] = res.steps.sum(axis=1).astype(np.float64)
        _EARLY[key] = out
    return {name: values.copy() for name, values in _EARLY[key].items()}


KEYS = ("pilot_runs", "pilot_seed", "power", "runs", "seed", "mean", "low", "high")


def decided_comparison(fn, *, quiet=False) -> Report:
    """Check ``fn()``, the student's experiment: a dict with the pilot (``pilot_runs``,
    ``pilot_seed``), the ``power`` chosen, the ``runs`` and ``seed`` of the final runs and the
    interval of mean(binary) - mean(step -1) on them (``mean``, ``low``, ``high``). The check
    re-runs the pilot and the final runs itself."""
    from .. import stats

    report = Report("Exercise B.3 - decide a comparison with the fewest runs")
    e = EXPERIMENT_B
    answer = call(fn, (), 1, limit=_limit(60))
    if not isinstance(answer, dict):
        raise Fail(f"my_experiment returned {type(answer).__name__}; return a dict with the keys {', '.join(KEYS)}")
    missing = [k for k in KEYS if k not in answer]
    if missing:
        raise Fail(f"the dict my_experiment returned has no {', '.join(missing)}")
    try:
        pilot_runs, pilot_seed, runs, seed = (int(answer[k]) for k in ("pilot_runs", "pilot_seed", "runs", "seed"))
        power = float(answer["power"])
        reported = [float(answer[k]) for k in ("mean", "low", "high")]
    except (TypeError, ValueError) as error:
        raise Fail(f"the values of your dict must be numbers ({error})") from None
    one = ([None], [])

    def protocol(i, _):
        if (pilot_runs, pilot_seed) != (e["pilot_runs"], e["pilot_seed"]):
            raise Fail(
                f"your pilot is {pilot_runs} runs from seed {pilot_seed}; the exercise fixes it at "
                f"{e['pilot_runs']} runs from seed {e['pilot_seed']}, so that no pilot is picked from many tries"
            )
        if seed == pilot_seed:
            raise Fail(
                f"your final runs come from the pilot's seed {seed}: they would repeat the pilot's runs. Judge on "
                f"new runs (seed {e['final_seed']})"
            )
        if seed != e["final_seed"]:
            raise Fail(
                f"your final runs come from seed {seed}; the exercise fixes seed {e['final_seed']}, so that the "
                "verdict cannot be picked from many seeds"
            )

    pilot = early_learning_runs(e["pilot_runs"], e["pilot_seed"])
    low_power, high_power = e["powers"]

    def justified(i, _):
        if not low_power <= power <= high_power:
            raise Fail(f"your power is {power:g}; choose one from {low_power:g} to {high_power:g}")
        needed = stats.runs_needed(pilot["binary"], pilot["step -1"], power=power)
        if runs != needed:
            more = "more" if runs > needed else "fewer"
            raise Fail(
                f"you ran {runs} runs per agent; the pilot's power analysis at {power:.0%} asks for {needed} "
                f"(rl.stats.runs_needed on the pilot): {more} runs than it justifies"
            )

    rerun = []  # the check's own run of the student's final runs, made once for both criteria

    def final_difference():
        if not 2 <= runs <= e["max_runs"]:
            raise Fail(f"runs must lie between 2 and {e['max_runs']}, got {runs}")
        if not rerun:
            final = early_learning_runs(runs, seed)
            rerun.append(stats.difference(final["binary"], final["step -1"]))
        return rerun[0]

    def matches(i, _):
        d = final_difference()
        want = (d.mean, d.low, d.high)
        if not all(_near(g, w, 1e-9) for g, w in zip(reported, want)):
            hint = " (that is mean(step -1) - mean(binary))" if _near(reported[0], -d.mean) else ""
            raise Fail(
                f"re-running {runs} runs from seed {seed}, the check finds the difference {num(d.mean)} "
                f"[{num(d.low)}, {num(d.high)}] (rl.stats.difference(binary, step -1)); you reported "
                f"{num(reported[0])} [{num(reported[1])}, {num(reported[2])}]{hint}"
            )

    def decided(i, _):
        d = final_difference()
        if not d.excludes_zero:
            raise Fail(
                f"on your {runs} runs from seed {seed} the interval is [{num(d.low)}, {num(d.high)}]: it includes 0, "
                "so the comparison is not decided"
            )

    criterion(report, "a fixed pilot, and new runs for the verdict", 1, one, protocol)
    criterion(report, "the number of runs follows from the pilot (rl.stats.runs_needed)", 2, one, justified)
    criterion(report, "your interval is Welch's on your final runs (re-run by the check)", 1, one, matches)
    criterion(report, "the comparison is decided: the interval excludes 0", 1, one, decided)
    return show(report, quiet)
