r"""How sure is a finding? Intervals, differences, runs needed and optimality gaps, on ``scipy.stats``.

Runs are the unit of evidence. A run of a learner is one independent sample: its episodes are not,
since every episode learns from the ones before it. So every function here takes one number per
run (a run's total steps, its mean reward over the last 100 episodes, ...), never pooled episodes::

    import rlbook as rl
    a = cmp["SARSA"].reward.sum(axis=1)          # one total per run
    b = cmp["Q-learning"].reward.sum(axis=1)
    rl.stats.interval(a)                         # mean and 95 % t interval
    d = rl.stats.difference(a, b)                # mean(a) - mean(b), Welch interval, p, P(a beats b)
    print(d)                                     # one line of text
    rl.stats.runs_needed(a, b)                   # runs per agent for 80 % power at alpha = 0.05

The formulas are scipy's: ``scipy.stats.t.interval`` on the standard error, ``ttest_ind(...,
equal_var=False)`` for Welch's test and interval, ``mannwhitneyu`` for the probability of
improvement, ``bootstrap`` and ``permutation_test`` (seeded) for the resampling methods, and the
noncentral t distribution for the power of a t-test.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

METHODS_INTERVAL = ("t", "bootstrap", "percentile")
METHODS_DIFFERENCE = ("welch", "bootstrap", "permutation")
RESAMPLES = 9_999


def _samples(name, values) -> np.ndarray:
    """``values`` as a 1-D float array of at least two finite numbers, or a ValueError naming it."""
    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 1:
        raise ValueError(f"{name} must be one number per run (a 1-D array), got shape {x.shape}")
    if x.size < 2:
        raise ValueError(f"{name} needs at least 2 runs to say how sure a mean is, got {x.size}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite numbers, got {x[~np.isfinite(x)][:3]}")
    return x


def _confidence(confidence) -> float:
    c = float(confidence)
    if not 0.0 < c < 1.0:
        raise ValueError(f"confidence must lie strictly between 0 and 1, got {confidence!r}")
    return c


def _method(method, allowed) -> str:
    if method not in allowed:
        raise ValueError(f"method must be one of {', '.join(map(repr, allowed))}, got {method!r}")
    return method


def _number(x) -> str:
    """A number as a reader wants it: thousands separated, a few significant digits."""
    if not math.isfinite(x):
        return str(x)
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    if abs(x) >= 10:
        return f"{x:.1f}"
    return f"{x:.3g}"


@dataclass(frozen=True)
class Interval:
    """A mean with its confidence interval, from ``n`` runs."""

    mean: float
    low: float
    high: float
    n: int
    confidence: float
    method: str

    def __str__(self) -> str:
        return (
            f"{_number(self.mean)} [{_number(self.low)}, {_number(self.high)}] "
            f"({self.confidence:.0%} {self.method} interval, {self.n} runs)"
        )

    def as_dict(self) -> dict:
        return dict(mean=self.mean, low=self.low, high=self.high, n=self.n, confidence=self.confidence,
                    method=self.method)  # fmt: skip


@dataclass(frozen=True)
class Difference:
    """``mean(a) - mean(b)`` with its interval, a two-sided p-value, and ``prob_improvement``: the
    probability that a run of a beats a run of b (ties count half)."""

    mean: float
    low: float
    high: float
    p_value: float
    prob_improvement: float
    n_a: int
    n_b: int
    method: str
    confidence: float = 0.95
    better: str = "higher"

    @property
    def text(self) -> str:
        """The difference in one line: what a verdict's evidence column shows."""
        return (
            f"difference {_number(self.mean)}, {self.confidence:.0%} interval [{_number(self.low)}, "
            f"{_number(self.high)}], p = {self.p_value:.2g}, a run of a beats a run of b "
            f"{self.prob_improvement:.0%} of the time ({self.n_a} vs {self.n_b} runs, {self.method})"
        )

    def __str__(self) -> str:
        return self.text

    @property
    def excludes_zero(self) -> bool:
        return self.low > 0.0 or self.high < 0.0

    def as_dict(self) -> dict:
        return dict(mean=self.mean, low=self.low, high=self.high, p_value=self.p_value,
                    prob_improvement=self.prob_improvement, n_a=self.n_a, n_b=self.n_b, method=self.method,
                    confidence=self.confidence, better=self.better)  # fmt: skip


def _rng(seed):
    if isinstance(seed, np.random.Generator):
        raise TypeError("seed must be an int, so that the same call gives the same interval; got a Generator")
    return np.random.default_rng(seed)


def interval(samples, *, confidence=0.95, method="t", seed=0) -> Interval:
    """The mean of ``samples`` (one number per run) with its confidence interval.

    ``method="t"``: ``scipy.stats.t.interval`` with n - 1 degrees of freedom on the standard error
    (SD with ddof = 1 over sqrt(n)). ``"bootstrap"``: scipy's BCa bootstrap, ``"percentile"``: its
    percentile bootstrap, both with 9,999 resamples drawn from ``seed``. Samples that are all equal
    give the interval [mean, mean].
    """
    from scipy import stats

    x = _samples("samples", samples)
    c = _confidence(confidence)
    _method(method, METHODS_INTERVAL)
    mean = float(x.mean())
    if np.all(x == x[0]):
        return Interval(mean, mean, mean, x.size, c, method)
    if method == "t":
        low, high = stats.t.interval(c, x.size - 1, loc=mean, scale=stats.sem(x))
    else:
        res = stats.bootstrap(
            (x,),
            np.mean,
            confidence_level=c,
            n_resamples=RESAMPLES,
            method="BCa" if method == "bootstrap" else "percentile",
            rng=_rng(seed),
        )
        low, high = res.confidence_interval
    return Interval(mean, float(low), float(high), x.size, c, method)


def _mean_difference(x, y, axis=-1):
    return np.mean(x, axis=axis) - np.mean(y, axis=axis)


def prob_improvement(a, b, *, better="higher") -> float:
    """The probability that a run of ``a`` beats a run of ``b``: the Mann-Whitney U of a over
    ``n_a * n_b`` (ties count half). ``better="lower"`` for costs such as steps."""
    from scipy import stats

    x, y = _samples("a", a), _samples("b", b)
    if better not in ("higher", "lower"):
        raise ValueError(f"better must be 'higher' or 'lower', got {better!r}")
    if better == "lower":
        x, y = -x, -y
    return float(stats.mannwhitneyu(x, y, alternative="two-sided").statistic / (x.size * y.size))


def difference(a, b, *, confidence=0.95, method="welch", seed=0, better="higher") -> Difference:
    """``mean(a) - mean(b)`` for one number per run of each, with its interval and p-value.

    ``method="welch"``: Welch's t-test, ``scipy.stats.ttest_ind(a, b, equal_var=False)``; the
    interval uses the Welch-Satterthwaite degrees of freedom. ``"bootstrap"``: a BCa bootstrap of
    the difference (each sample resampled apart, 9,999 times from ``seed``), its p-value twice the
    smaller tail of the bootstrap distribution beyond 0. ``"permutation"``: the p-value of a
    permutation test of the difference of means (``scipy.stats.permutation_test``), the interval
    the percentile bootstrap's. ``prob_improvement`` is P(a run of a beats a run of b), where
    ``better`` says whether higher (reward) or lower (steps) values win.

    Two samples that are both constant have a known difference: its interval is that one point,
    and p is 1 when they are equal, 0 when not.
    """
    from scipy import stats

    x, y = _samples("a", a), _samples("b", b)
    c = _confidence(confidence)
    _method(method, METHODS_DIFFERENCE)
    p_a = prob_improvement(x, y, better=better)
    mean = float(x.mean() - y.mean())
    if np.all(x == x[0]) and np.all(y == y[0]):
        return Difference(mean, mean, mean, float(mean == 0.0 and 1.0), p_a, x.size, y.size, method, c, better)
    if method == "welch":
        with warnings.catch_warnings():
            # one constant sample: scipy warns of precision loss in its moments; the test is exact there
            warnings.filterwarnings("ignore", "Precision loss", RuntimeWarning)
            test = stats.ttest_ind(x, y, equal_var=False)
            low, high = test.confidence_interval(c)
        p = float(test.pvalue)
    else:
        res = stats.bootstrap(
            (x, y),
            _mean_difference,
            confidence_level=c,
            n_resamples=RESAMPLES,
            method="BCa" if method == "bootstrap" else "percentile",
            rng=_rng(seed),
        )
        low, high = res.confidence_interval
        if method == "bootstrap":
            dist = res.bootstrap_distribution
            p = float(min(1.0, 2.0 * min(np.mean(dist <= 0.0), np.mean(dist >= 0.0))))
        else:
            p = float(
                stats.permutation_test(
                    (x, y),
                    _mean_difference,
                    permutation_type="independent",
                    alternative="two-sided",
                    n_resamples=RESAMPLES,
                    rng=_rng(seed),
                ).pvalue
            )
    return Difference(mean, float(low), float(high), p, p_a, x.size, y.size, method, c, better)


def effect_size(a, b) -> float:
    """Cohen's d of a pilot: (mean_a - mean_b) / sqrt((s_a^2 + s_b^2) / 2), SDs with ddof = 1."""
    x, y = _samples("a", a), _samples("b", b)
    pooled = math.sqrt((x.var(ddof=1) + y.var(ddof=1)) / 2.0)
    diff = float(x.mean() - y.mean())
    if pooled == 0.0:
        return math.copysign(math.inf, diff) if diff else 0.0
    return diff / pooled


def power(d, runs, *, alpha=0.05) -> float:
    """The power of a two-sided two-sample t-test at level ``alpha`` with ``runs`` per agent when
    the true effect size is ``d``: the noncentral t with 2 runs - 2 degrees of freedom and
    noncentrality d sqrt(runs / 2), both tails (as statsmodels' ``TTestIndPower``)."""
    from scipy import stats

    if int(runs) != runs or runs < 2:
        raise ValueError(f"runs must be an integer of at least 2, got {runs!r}")
    if not 0.0 < alpha < 1.0:
        raise ValueError(f"alpha must lie strictly between 0 and 1, got {alpha!r}")
    if math.isinf(d):
        return 1.0
    df = 2 * int(runs) - 2
    nc = abs(float(d)) * math.sqrt(runs / 2.0)
    crit = stats.t.ppf(1.0 - alpha / 2.0, df)
    # The lower tail P(T < -crit) written as P(T > crit) under -nc: scipy's cdf gives NaN far out.
    return float(stats.nct.sf(crit, df, nc) + stats.nct.sf(crit, df, -nc))


MAX_RUNS = 10_000_000


def runs_needed(a, b, *, power=0.8, alpha=0.05) -> int:
    """The smallest number of runs per agent at which a two-sided two-sample t-test at level
    ``alpha`` has at least ``power`` for the effect size the pilot runs ``a`` and ``b`` show
    (:func:`effect_size`). A ValueError when the pilot shows no difference at all, or when more
    than ten million runs would be needed."""
    target = float(power)
    if not 0.0 < target < 1.0:
        raise ValueError(f"power must lie strictly between 0 and 1, got {power!r}")
    d = effect_size(a, b)
    if d == 0.0:
        raise ValueError("the pilot runs show no difference at all (d = 0): no number of runs detects it")

    def enough(n):
        return _power(d, n, alpha=alpha) >= target

    # The power grows with n: double until enough, then bisect.
    high = 2
    while not enough(high):
        high *= 2
        if high > MAX_RUNS:
            raise ValueError(f"the pilot's effect size d = {d:.3g} needs more than {MAX_RUNS:,} runs per agent")
    low = max(2, high // 2)
    if enough(low):
        return low
    while high - low > 1:
        mid = (low + high) // 2
        low, high = (low, mid) if enough(mid) else (mid, high)
    return high


_power = power

MIN_BAND_RUNS = 5
"""Fewer runs than this give no band in a plot: an interval from 2-4 runs is mostly its own noise."""


def band(values, *, confidence=0.95) -> tuple:
    """Per column of ``values`` (runs, points): the mean over the runs and its t interval, as
    ``(mean, low, high)`` arrays; what a learning curve's band shows. The same numbers as
    :func:`interval` on each column (with all-equal columns giving [mean, mean])."""
    from scipy import stats

    x = np.asarray(values, dtype=np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError(f"values must have shape (runs, points) with at least 2 runs, got {x.shape}")
    c = _confidence(confidence)
    mean = x.mean(axis=0)
    half = stats.t.ppf(0.5 + c / 2.0, x.shape[0] - 1) * x.std(axis=0, ddof=1) / math.sqrt(x.shape[0])
    return mean, mean - half, mean + half


def band_label(runs: int, confidence=0.95) -> str:
    """What a plot's band is, in words: '95 % interval over 10 runs', or why there is none."""
    if runs < MIN_BAND_RUNS:
        return f"no band: {runs} run{'s' if runs != 1 else ''} are too few for an interval (at least {MIN_BAND_RUNS})"
    return f"band: {confidence:.0%} interval of the mean over {runs} runs"


@dataclass(frozen=True)
class OptimalityGap:
    """Each run's mean return per episode against the exact optimum from the start set.

    ``optimum`` is V*(start) by value iteration (the start distribution's expectation), ``returns``
    one mean return per run over the chosen episodes, ``gap = optimum - returns`` (0 is optimal),
    and ``score`` the DP-normalised score (returns - V_uniform) / (optimum - V_uniform): 1 for the
    optimum, 0 for the uniformly random policy (None where that policy never ends its episodes)."""

    optimum: float
    uniform: float | None
    returns: np.ndarray
    gap: np.ndarray
    score: np.ndarray | None
    gamma: float
    episodes: tuple

    def interval(self, *, confidence=0.95, of="gap") -> Interval:
        values = {"gap": self.gap, "score": self.score, "returns": self.returns}[of]
        if values is None:
            raise ValueError("no score: the uniformly random policy does not end its episodes in this world")
        return interval(values, confidence=confidence)


def optimality_gap(result, world, *, gamma=1.0, episodes=None) -> OptimalityGap:
    """How far each run of ``result`` (an ``rl.run`` result on ``world``) falls short of the best
    possible return from the start set, found exactly by dynamic programming.

    The learner's rewards are recorded undiscounted, so the optimum is taken with ``gamma = 1``
    (an episodic world whose best policy ends its episodes) unless told otherwise. ``episodes``: a
    slice of episodes to average each run's return over (default: all; ``slice(-100, None)`` for
    the last 100). Only tabular worlds allow this, and it makes scores comparable across worlds.
    """
    from .dp import as_mdp, policy_evaluation, value_iteration

    mdp = as_mdp(world)
    if result.Q.shape[1:] != (mdp.n_states, mdp.n_actions):
        raise ValueError(
            f"result was run on a world of {result.Q.shape[1]} states x {result.Q.shape[2]} actions; "
            f"world has {mdp.n_states} x {mdp.n_actions}"
        )
    chosen = slice(None) if episodes is None else episodes
    if not isinstance(chosen, slice):
        raise TypeError(f"episodes must be a slice (such as slice(-100, None)) or None, got {episodes!r}")
    rewards = np.asarray(result.reward, dtype=np.float64)[:, chosen]
    if rewards.shape[1] == 0:
        raise ValueError(f"episodes={episodes!r} selects no episode of the {result.episodes} run")
    vi = value_iteration(mdp, gamma=gamma, residual=1e-10)
    if not vi.converged:
        raise ValueError(f"value iteration did not converge at gamma = {gamma}: the optimum is not finite here")
    optimum = float(mdp.start @ vi.V)
    uniform = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a random walk that never ends its episodes does not converge
        walk = policy_evaluation(mdp, np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions), gamma=gamma,
                                 residual=1e-8)  # fmt: skip
    if walk.converged and np.all(np.isfinite(walk.V)):
        uniform = float(mdp.start @ walk.V)
    returns = rewards.mean(axis=1)
    score = None
    if uniform is not None and optimum != uniform:
        score = (returns - uniform) / (optimum - uniform)
    indices = range(result.episodes)[chosen]
    return OptimalityGap(optimum, uniform, returns, optimum - returns, score, float(gamma),
                         (indices.start, indices.stop))  # fmt: skip


__all__ = [
    "Interval",
    "Difference",
    "OptimalityGap",
    "interval",
    "difference",
    "prob_improvement",
    "effect_size",
    "power",
    "runs_needed",
    "optimality_gap",
    "band",
    "band_label",
    "MIN_BAND_RUNS",
]
