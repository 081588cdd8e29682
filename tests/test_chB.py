"""Appendix B: its checks accept the solution and reject the plausible wrong answers named here, with
a reason that names the mistake; the experiment's check cannot be passed by reporting numbers it
does not find itself; the live panel's interval follows the runs slider."""

from pathlib import Path

import nbformat
import numpy as np
import pytest
from scipy import stats

import rlbook as rl
from rlbook import check

ROOT = Path(__file__).resolve().parent.parent


def _solution():
    namespace = {"np": np, "rl": rl, "stats": stats}
    nb = nbformat.read(ROOT / "solutions" / "B-methodology.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith("def "):
            exec(cell.source, namespace)
    return namespace


SOL = _solution()


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


# -- B.1 Welch's interval --------------------------------------------------------------------------------
def _interval(a, b, confidence, *, se=None, df=None, quantile=None):
    a, b = np.asarray(a, float), np.asarray(b, float)
    mean = a.mean() - b.mean()
    half = quantile(confidence, df) * se
    return mean, mean - half, mean + half


def _welch_se_df(a, b):
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    return np.sqrt(va + vb), (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))


def t_quantile(c, df):
    return stats.t.ppf((1 + c) / 2, df)


def test_welch_check_accepts_the_solution_and_names_four_mistakes():
    assert verdict(check.welch_interval, SOL["welch_interval"])[0]

    def pooled(a, b, confidence=0.95):  # Student's interval
        na, nb = len(a), len(b)
        sp2 = ((na - 1) * np.var(a, ddof=1) + (nb - 1) * np.var(b, ddof=1)) / (na + nb - 2)
        return _interval(a, b, confidence, se=np.sqrt(sp2 * (1 / na + 1 / nb)), df=na + nb - 2, quantile=t_quantile)

    def student_df(a, b, confidence=0.95):  # Welch's standard error, n_a + n_b - 2 degrees of freedom
        se, _ = _welch_se_df(a, b)
        return _interval(a, b, confidence, se=se, df=len(a) + len(b) - 2, quantile=t_quantile)

    def z_quantile(a, b, confidence=0.95):
        se, _ = _welch_se_df(a, b)
        return _interval(a, b, confidence, se=se, df=None, quantile=lambda c, df: stats.norm.ppf((1 + c) / 2))

    def mutates(a, b, confidence=0.95):  # right numbers, but sorts the runs in place
        a.sort()
        return SOL["welch_interval"](a, b, confidence)

    ok, text = verdict(check.welch_interval, pooled)
    assert not ok and "Student's interval with a pooled variance" in text
    ok, text = verdict(check.welch_interval, student_df)
    assert not ok and "degrees of freedom are n_a + n_b - 2" in text
    ok, text = verdict(check.welch_interval, z_quantile)
    assert not ok and "z interval" in text
    ok, text = verdict(check.welch_interval, mutates)
    assert not ok and "changed its argument a" in text and "Traceback" not in text
    assert text.count("PASS") == 3  # only the inputs criterion fails


# -- B.2 the permutation test ----------------------------------------------------------------------------
def test_permutation_check_accepts_the_solution_and_names_three_mistakes():
    assert verdict(check.permutation_p_value, SOL["permutation_p_value"])[0]

    def one_sided(a, b, n_resamples=9999, seed=0):  # P(d* >= d): a difference in one direction only
        rng = np.random.default_rng(seed)
        pooled = np.concatenate([a, b])
        obs = np.mean(a) - np.mean(b)
        hits = sum(
            (s := rng.permutation(pooled))[: len(a)].mean() - s[len(a) :].mean() >= obs - 1e-12
            for _ in range(n_resamples)
        )
        return (hits + 1) / (n_resamples + 1)

    def with_replacement(a, b, n_resamples=9999, seed=0):  # a bootstrap under the null, not a permutation
        rng = np.random.default_rng(seed)
        pooled = np.concatenate([a, b])
        obs = abs(np.mean(a) - np.mean(b))
        draws = pooled[rng.integers(pooled.size, size=(n_resamples, pooled.size))]
        d = np.abs(draws[:, : len(a)].mean(axis=1) - draws[:, len(a) :].mean(axis=1))
        return (np.sum(d >= obs - 1e-12) + 1) / (n_resamples + 1)

    def shuffles_its_input(a, b, n_resamples=9999, seed=0):  # shuffles a in place
        rng = np.random.default_rng(seed)
        rng.shuffle(a)
        return SOL["permutation_p_value"](a, b, n_resamples, seed)

    ok, text = verdict(check.permutation_p_value, one_sided)
    assert not ok and "one-sided p-value" in text
    ok, text = verdict(check.permutation_p_value, with_replacement)
    assert not ok and "with replacement" in text
    ok, text = verdict(check.permutation_p_value, shuffles_its_input)
    assert not ok and "changed its argument a" in text


def test_the_exact_reference_is_scipys_exact_test():
    from rlbook.check.chB import _exact, _tiny_cases

    for a, b in _tiny_cases(81)[0]:
        res = stats.permutation_test(
            (a, b),
            lambda x, y, axis=-1: np.abs(np.mean(x, axis=axis) - np.mean(y, axis=axis)),
            permutation_type="independent",
            alternative="greater",
            n_resamples=np.inf,
        )
        assert _exact(a, b) == pytest.approx(res.pvalue, abs=1e-12)
    assert _exact(np.zeros(3), np.ones(3)) == pytest.approx(0.1)


def test_hidden_cases_pass_when_grading(monkeypatch):
    monkeypatch.setenv("RLBOOK_GRADING", "1")
    for fn, student in ((check.welch_interval, SOL["welch_interval"]),
                        (check.permutation_p_value, SOL["permutation_p_value"])):  # fmt: skip
        report = fn(student, quiet=True)
        assert report.passed and report.hidden == 0, report.text()


# -- B.3 the experiment ----------------------------------------------------------------------------------
def _answer(**changes):
    answer = SOL["my_experiment"]()
    answer.update(changes)
    return lambda: answer


def test_experiment_check_accepts_the_solution_and_names_gamed_answers():
    ok, text = verdict(check.decided_comparison, SOL["my_experiment"])
    assert ok, text
    honest = SOL["my_experiment"]()
    assert honest["runs"] == rl.stats.runs_needed(*check.early_learning_runs(10, 1).values(), power=0.8)

    # judged on the pilot's own runs (the same seed)
    ok, text = verdict(check.decided_comparison, _answer(seed=1))
    assert not ok and "repeat the pilot's runs" in text
    # a seed of one's own choosing
    ok, text = verdict(check.decided_comparison, _answer(seed=7))
    assert not ok and "cannot be picked from many seeds" in text
    # more runs than the power analysis justifies
    ok, text = verdict(check.decided_comparison, _answer(runs=honest["runs"] + 5))
    assert not ok and "more runs than it justifies" in text
    # a made-up interval that excludes 0: the check re-runs the runs and finds another one
    ok, text = verdict(check.decided_comparison, _answer(low=1.0, high=2 * honest["mean"]))
    assert not ok and "re-running" in text and "you reported" in text


def test_experiment_check_rejects_an_undecided_run_count():
    # the thesis's 2 runs, reported honestly: not justified, and the re-run interval includes 0
    final = check.early_learning_runs(2, 2)
    d = rl.stats.difference(final["binary"], final["step -1"])
    assert not d.excludes_zero
    fake = _answer(runs=2, mean=d.mean, low=d.low, high=d.high)
    ok, text = verdict(check.decided_comparison, fake)
    assert not ok and "includes 0, so the comparison is not decided" in text


def test_experiment_stub_and_wrong_type_get_a_verdict():
    def stub():
        raise NotImplementedError("write your code here")

    ok, text = verdict(check.decided_comparison, stub)
    assert not ok and "not written yet" in text
    ok, text = verdict(check.decided_comparison, lambda: (1, 2))
    assert not ok and "return a dict" in text


# -- the live panel --------------------------------------------------------------------------------------
def _fake_runs():
    rng = np.random.default_rng(3)
    return {"Q-learning": rng.normal(12.0, 6.0, 50), "SARSA": rng.normal(9.0, 6.0, 50)}


def test_panel_interval_tightens_as_runs_are_added():
    pytest.importorskip("ipywidgets")
    values = _fake_runs()
    panel = rl.widgets.difference_panel(runs=4, values=values)
    bar = panel.figure.axes[1].lines[-2]

    def drawn():
        x, y = bar.get_data()
        return int(x[0]), float(y[0]), float(y[1])

    n, low4, high4 = drawn()
    d4 = rl.stats.difference(values["Q-learning"][:4], values["SARSA"][:4])
    assert n == 4 and (low4, high4) == pytest.approx((d4.low, d4.high))
    panel.update(runs=40)
    n, low40, high40 = drawn()
    d40 = rl.stats.difference(values["Q-learning"][:40], values["SARSA"][:40])
    assert n == 40 and (low40, high40) == pytest.approx((d40.low, d40.high))
    assert high40 - low40 < 0.5 * (high4 - low4)
    assert "40 runs" in panel.figure.axes[1].get_title() and "40 runs per learner" in panel.status.value
    panel.controls["runs"].value = 2  # a slider move redraws too
    assert drawn()[0] == 2 and panel.error is None
    assert panel.png()[:4] == b"\x89PNG"


def test_panel_refuses_runs_out_of_range():
    with pytest.raises(ValueError, match="between 2 and 50"):
        rl.widgets.difference_compute(runs=51, values=_fake_runs())
