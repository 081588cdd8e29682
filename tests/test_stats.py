"""rl.stats against scipy.stats and against numbers derived by hand: intervals, Welch differences,
the probability of improvement, the power rule and optimality gaps; and the results' statistics
(Comparison.difference/table, SweepResult.summary) built from per-run values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as sps

import rlbook as rl
from rlbook import stats as S

TOL = 1e-9


def _pairs(count=40):
    """Random pilot samples of varied sizes, spreads and shifts (seeded)."""
    rng = np.random.default_rng(2026)
    for _ in range(count):
        na, nb = rng.integers(2, 30, size=2)
        a = rng.normal(rng.normal(0, 5), rng.uniform(0.1, 10), na)
        b = rng.normal(rng.normal(0, 5), rng.uniform(0.1, 10), nb)
        yield a, b


def test_t_interval_is_scipys_t_interval_on_the_standard_error():
    for a, _ in _pairs():
        for c in (0.8, 0.95, 0.99):
            got = S.interval(a, confidence=c)
            low, high = sps.t.interval(c, a.size - 1, loc=a.mean(), scale=sps.sem(a))
            assert got.mean == pytest.approx(a.mean(), abs=TOL)
            assert (got.low, got.high) == (pytest.approx(low, abs=TOL), pytest.approx(high, abs=TOL))
            assert (got.n, got.confidence, got.method) == (a.size, c, "t")


def test_a_hand_computed_interval():
    # mean 2, SD (ddof 1) 1, n 3: half-width t_{0.975, 2} / sqrt(3) = 4.302652729749462 / 1.7320508075688772
    got = S.interval([1.0, 2.0, 3.0])
    assert got.high - 2.0 == pytest.approx(4.302652729749462 / math.sqrt(3), abs=1e-12)


def test_bootstrap_intervals_are_scipys_and_seeded():
    a = np.random.default_rng(1).exponential(3.0, 25)
    for method, scipy_method in (("bootstrap", "BCa"), ("percentile", "percentile")):
        got = S.interval(a, method=method, seed=5)
        ref = sps.bootstrap((a,), np.mean, n_resamples=S.RESAMPLES, method=scipy_method, rng=np.random.default_rng(5))
        assert (got.low, got.high) == (pytest.approx(ref.confidence_interval.low, abs=TOL),
                                       pytest.approx(ref.confidence_interval.high, abs=TOL))  # fmt: skip
        assert S.interval(a, method=method, seed=5) == got  # the same seed, the same interval
        assert S.interval(a, method=method, seed=6) != got
    # BCa corrects the skew of an exponential: the interval leans right of the t interval.
    t = S.interval(a)
    bca = S.interval(a, method="bootstrap")
    assert bca.high - bca.mean > bca.mean - bca.low and (bca.low, bca.high) != (t.low, t.high)


def test_welch_difference_is_scipys_welch_test():
    for a, b in _pairs():
        d = S.difference(a, b)
        test = sps.ttest_ind(a, b, equal_var=False)
        low, high = test.confidence_interval(0.95)
        assert d.mean == pytest.approx(a.mean() - b.mean(), abs=TOL)
        assert (d.low, d.high, d.p_value) == (pytest.approx(low, abs=TOL), pytest.approx(high, abs=TOL),
                                              pytest.approx(test.pvalue, abs=TOL))  # fmt: skip
        # the Welch-Satterthwaite degrees of freedom, by hand
        va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
        df = (va + vb) ** 2 / (va**2 / (a.size - 1) + vb**2 / (b.size - 1))
        half = sps.t.ppf(0.975, df) * math.sqrt(va + vb)
        assert d.high - d.mean == pytest.approx(half, rel=1e-9)
        assert (d.n_a, d.n_b, d.method) == (a.size, b.size, "welch")


def test_the_pooled_student_interval_is_not_what_we_give():
    a, b = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0]), np.array([10.0, 30.0, 50.0])
    student = sps.ttest_ind(a, b, equal_var=True).confidence_interval(0.95)
    assert S.difference(a, b).low != pytest.approx(student.low, abs=1e-3)


def test_probability_of_improvement_is_mann_whitney_u_with_ties_halved():
    for a, b in _pairs():
        u = sps.mannwhitneyu(a, b).statistic
        assert S.difference(a, b).prob_improvement == pytest.approx(u / (a.size * b.size), abs=TOL)
    # by hand: a = [1, 2, 3], b = [2, 2]: pairs won 1 + 2 = 2 ... (1 loses twice, 2 ties twice, 3 wins twice)
    assert S.prob_improvement([1, 2, 3], [2, 2]) == pytest.approx((0 + 1 + 2) / 6)
    assert S.prob_improvement([1, 2, 3], [2, 2], better="lower") == pytest.approx((2 + 1 + 0) / 6)
    assert S.difference([5, 6, 7], [1, 2, 3], better="lower").prob_improvement == 0.0


def test_resampled_differences():
    rng = np.random.default_rng(3)
    a, b = rng.normal(2.0, 1.0, 15), rng.normal(0.0, 1.0, 12)
    perm = S.difference(a, b, method="permutation", seed=1)
    ref = sps.permutation_test((a, b), lambda x, y, axis=-1: x.mean(axis) - y.mean(axis), n_resamples=S.RESAMPLES,
                               permutation_type="independent", rng=np.random.default_rng(1))  # fmt: skip
    assert perm.p_value == pytest.approx(ref.pvalue, abs=TOL)
    boot = S.difference(a, b, method="bootstrap", seed=1)
    assert boot.low < boot.mean < boot.high and boot.method == "bootstrap"
    # the three methods broadly agree on a clear difference
    welch = S.difference(a, b)
    assert abs(boot.low - welch.low) < 0.3 and perm.p_value < 0.01 and welch.p_value < 0.01


def test_constant_samples_have_a_point_interval():
    assert (S.interval([3, 3, 3]).low, S.interval([3, 3, 3]).high) == (3.0, 3.0)
    d = S.difference([2, 2], [1, 1, 1])
    assert (d.mean, d.low, d.high, d.p_value, d.prob_improvement) == (1.0, 1.0, 1.0, 0.0, 1.0)
    assert S.difference([1, 1], [1, 1]).p_value == 1.0


def test_power_is_the_noncentral_t_and_runs_needed_matches_cohens_tables():
    for d in (0.2, 0.5, 0.8, 1.3):
        for n in (2, 5, 17, 64, 400):
            df, nc = 2 * n - 2, d * math.sqrt(n / 2)
            crit = sps.t.ppf(0.975, df)
            lower = sps.nct.cdf(-crit, df, nc)  # NaN far out in scipy, where it is 0 to machine precision
            expected = sps.nct.sf(crit, df, nc) + (0.0 if math.isnan(lower) else lower)
            assert S.power(d, n) == pytest.approx(expected, abs=TOL)
            assert S.power(-d, n) == pytest.approx(expected, abs=TOL)  # two-sided
    # Cohen's classic numbers for 80 % power at alpha = 0.05: d = 0.2, 0.5, 0.8 need 394, 64, 26 per group.
    for d, runs in ((0.2, 394), (0.5, 64), (0.8, 26)):
        a, b = _with_effect(d)
        assert S.effect_size(a, b) == pytest.approx(d, abs=1e-12)
        assert S.runs_needed(a, b) == runs
        assert S.power(d, runs) >= 0.8 > S.power(d, runs - 1)
    a, b = _with_effect(0.5)
    assert S.runs_needed(a, b, power=0.9) == 86 and S.runs_needed(a, b, alpha=0.01) == 96


def _with_effect(d, n=10):
    """Two samples of SD 1 (ddof 1) each whose means differ by exactly d."""
    z = np.linspace(-1.0, 1.0, n)
    z = (z - z.mean()) / z.std(ddof=1)
    return z + d, z


def test_runs_needed_refuses_what_no_count_can_decide():
    with pytest.raises(ValueError, match="no difference at all"):
        S.runs_needed([1.0, 2.0, 3.0], [3.0, 2.0, 1.0])
    with pytest.raises(ValueError, match="more than"):
        S.runs_needed(*_with_effect(1e-5))
    assert S.runs_needed([1.0, 1.0], [2.0, 2.0]) == 2  # no noise: two runs decide


def test_bad_input_is_refused_with_the_parameter_named():
    with pytest.raises(ValueError, match="at least 2 runs"):
        S.interval([1.0])
    with pytest.raises(ValueError, match="one number per run"):
        S.interval(np.ones((3, 4)))
    with pytest.raises(ValueError, match="finite"):
        S.difference([1.0, np.nan], [1.0, 2.0])
    with pytest.raises(ValueError, match="confidence must lie"):
        S.interval([1, 2, 3], confidence=95)
    with pytest.raises(ValueError, match="method must be one of"):
        S.difference([1, 2], [3, 4], method="student")
    with pytest.raises(TypeError, match="seed must be an int"):
        S.interval([1, 2, 3], method="bootstrap", seed=np.random.default_rng(0))


def test_band_is_the_interval_of_each_column():
    values = np.random.default_rng(4).normal(size=(7, 5))
    mean, low, high = S.band(values)
    for j in range(5):
        iv = S.interval(values[:, j])
        assert (mean[j], low[j], high[j]) == (pytest.approx(iv.mean), pytest.approx(iv.low), pytest.approx(iv.high))
    assert "no band" in S.band_label(4) and "95% interval of the mean over 5 runs" in S.band_label(5)


@pytest.fixture(scope="module")
def cliff():
    world = rl.problems.load("sutton-cliff")
    agents = {
        "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
        "Q-learning": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    }
    return world, rl.compare(world, agents, episodes=150, runs=8, seed=3)


def test_comparison_difference_is_the_difference_of_per_run_totals(cliff):
    _, cmp = cliff
    a, b = cmp["SARSA"].reward.sum(axis=1), cmp["Q-learning"].reward.sum(axis=1)
    assert cmp.difference("SARSA", "Q-learning") == S.difference(a, b)
    last = slice(-50, None)
    a50, b50 = cmp["SARSA"].steps[:, last].sum(axis=1), cmp["Q-learning"].steps[:, last].sum(axis=1)
    assert cmp.difference("SARSA", "Q-learning", metric="steps", episodes=last) == S.difference(
        a50, b50, better="lower"
    )
    with pytest.raises(KeyError, match="no agent named"):
        cmp.difference("SARSA", "DQN")
    with pytest.raises(ValueError, match="selects no episode"):
        cmp.difference("SARSA", "Q-learning", episodes=slice(500, None))


def test_comparison_table_shows_each_mean_with_its_interval(cliff):
    _, cmp = cliff
    text = cmp.table(keys=("total_reward", "final_steps"))
    iv = S.interval(cmp["SARSA"].reward.sum(axis=1))
    row = next(line for line in text.splitlines() if line.startswith("SARSA"))
    assert f"[{S._number(iv.low)}, {S._number(iv.high)}]" in row
    assert text.splitlines()[-1] == "(mean per run [95% t interval] over 8 runs)"


def test_optimality_gap_against_value_iteration(cliff):
    world, cmp = cliff
    gap = S.optimality_gap(cmp["Q-learning"], world, episodes=slice(-50, None))
    assert gap.optimum == -13.0  # the 13-step path along the cliff, -1 a step (S&B Example 6.6)
    returns = cmp["Q-learning"].reward[:, -50:].mean(axis=1)
    np.testing.assert_array_equal(gap.returns, returns)
    np.testing.assert_array_equal(gap.gap, -13.0 - returns)
    assert np.all(gap.gap >= 0) and gap.uniform is not None and gap.uniform < -1000
    np.testing.assert_allclose(gap.score, (returns - gap.uniform) / (-13.0 - gap.uniform))
    assert gap.episodes == (100, 150)
    with pytest.raises(ValueError, match="states x"):
        S.optimality_gap(cmp["Q-learning"], rl.problems.load("thesis-cliff"))


def test_sweep_summary_has_interval_columns():
    world = rl.problems.load("sutton-cliff")
    agent = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(1) as pool:
        res = rl.sweep(world, {"Q": agent}, grid={"alpha": [0.2, 0.5]}, episodes=20, runs=5, seed=0, executor=pool)
    table = res.summary("steps", confidence=0.9)
    per_run = res.per_run("steps")
    for i, alpha in enumerate(table["alpha"]):
        iv = S.interval(per_run[("Q", (alpha,))], confidence=0.9)
        assert (table["low"][i], table["high"][i]) == (pytest.approx(iv.low), pytest.approx(iv.high))
        assert table["se"][i] == pytest.approx(sps.sem(per_run[("Q", (alpha,))]))
    ax = res.plot("steps", against="alpha")
    (band,) = ax.collections  # 5 runs: the 95 % interval is drawn
    np.testing.assert_allclose(band.get_paths()[0].vertices[1:3, 1], res.summary("steps")["low"])
    assert "95 % interval of the mean" in ax.get_title()
