"""Chapter 6 (eligibility traces and the sigmoidal CAD): the findings the chapter reports, as seeded
tests at a modest scale; the numbers behind figs 6.1-6.5; the exercise's checks (accepting the
solution, rejecting named mistakes); the live panels (every slider changes what is drawn or said,
the heavy references are computed once); the figure recipes."""

import importlib
from pathlib import Path

import nbformat
import numpy as np
import pytest

import rlbook as rl
from rlbook import check, figures, widgets
from rlbook.agents import credit

ROOT = Path(__file__).resolve().parent.parent


pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


@pytest.fixture(scope="module")
def hill():
    return figures.hill_world()


# -- figs 6.1 and 6.4: the two CADs ----------------------------------------------------------------
def test_the_lambda_cad_flattens_as_lambda_grows():
    heads = [credit.lambda_cad(lam, 200)[0] for lam in figures.CAD_LAMBDAS]
    assert heads == sorted(heads, reverse=True)  # f(1) = 1 - lambda falls with lambda
    for lam in figures.CAD_LAMBDAS:
        f = credit.lambda_cad(lam, 2000)
        assert f.sum() == pytest.approx(1.0, abs=1e-12)
        assert (np.arange(1, 2001) * f).sum() == pytest.approx(1 / (1 - lam), rel=1e-9)  # mean delay


def test_sigmoid_credit_is_the_unused_rest_of_the_cad():
    np.testing.assert_allclose(figures.sigmoid_credit(-1.0, 4.0, 6)[[1, 2, 3, 5]], [0.78, 0.57, 0.38, 0.10], atol=0.006)
    assert figures.normalisation_constant(-1.0, 4.0) == pytest.approx(4.511, abs=5e-4)
    # A step-like sigmoid spreads the credit evenly over theta + 1/2 steps, then stops.
    c = figures.sigmoid_credit(-50.0, 4.0, 7)
    np.testing.assert_allclose(c, [1, 1 - 1 / 4.5, 1 - 2 / 4.5, 1 - 3 / 4.5, 1 - 4 / 4.5, 0, 0], atol=1e-12)


def test_td_minus_point_six_three_is_not_td_point_95_but_a_lost_zero_would_be():
    # EQUATIONS.md sec. 0.6: the trace of TD(-0.6, 3) is 1, .77, .56, .38, .25, .15, .09; its
    # closest lambda trace is about 0.71. Read as TD(-0.06, 3) (a zero lost), it is 0.96.
    np.testing.assert_allclose(
        figures.sigmoid_credit(-0.6, 3.0, 7), [1, 0.77, 0.56, 0.38, 0.25, 0.15, 0.09], atol=0.006
    )
    assert figures.geometric_fit(figures.sigmoid_credit(-0.6, 3.0, 8)) == pytest.approx(0.71, abs=0.01)
    assert figures.geometric_fit(figures.sigmoid_credit(-0.06, 3.0, 8)) == pytest.approx(0.958, abs=0.005)


def test_geometric_fit_recovers_a_lambda_trace():
    assert figures.geometric_fit(0.83 ** np.arange(10)) == pytest.approx(0.83, abs=1e-4)


# -- fig 6.5: forward = backward where the proofs say so -------------------------------------------
def test_equivalence_check_numbers():
    chk = figures.equivalence_check(60, seed=1)
    worst = {name: m for name, m, _ in chk.table()}
    assert worst["TD(lambda) vs lambda-return"] < 1e-12
    assert worst["TD(lambda,theta) vs tail-to-MC return"] < 1e-12
    assert chk.tail_residual < 1e-12  # the gap to eq. 6.8 is alpha (1 - W) R^MC, exactly
    assert worst["TD(lambda,theta) vs eq. 6.8 as printed"] > 1e-3
    assert worst["replacing TD(lambda) vs lambda-return"] > 1e-3
    assert worst["TD(lambda,theta) vs tail-to-MC, revisits"] > 1e-3
    by = chk.by_setting("TD(lambda,theta) vs eq. 6.8 as printed")
    assert set(by) <= set(figures.ch6.SIGMOID_CHECKS) and sum(n for n, _, _ in by.values()) == 60


def test_weight_matrix_rows_are_the_forward_view():
    W = figures.weight_matrix(5, lam=0.5, gamma=0.9)
    np.testing.assert_allclose(W[1, 1:], 0.45 ** np.arange(4))
    assert np.all(np.tril(W, -1) == 0)
    S = figures.weight_matrix(5, lam=-1.0, theta=4.0)
    np.testing.assert_allclose(S[0], figures.sigmoid_credit(-1.0, 4.0, 5))


# -- fig 6.6: the lambda sweep ----------------------------------------------------------------------
def test_lambda_095_leads_early_and_08_later():
    cmp = figures.lambda_sweep(lams=(0.8, 0.95), episodes=700, runs=8, seed=0)
    means = figures.window_means(cmp, [10, 100, 400, 700])
    w80, w95 = means["lambda = 0.8"], means["lambda = 0.95"]
    assert w95[0][0] < 0.8 * w80[0][0]  # episodes 11-100: lambda = 0.95 much faster
    assert w80[2][0] + 2 * w80[2][1] < w95[2][0] - 2 * w95[2][1]  # episodes 401-700: lambda = 0.8 faster
    lead = figures.takes_lead(cmp, "lambda = 0.8", "lambda = 0.95")
    assert lead is not None and 150 < lead < 500


# -- figs 6.7-6.8: the delayed-reward hill ------------------------------------------------------------
def test_hill_points_and_routes(hill):
    p = figures.hill_points(hill)
    assert hill.kind_of(p["start"]) == "S" and p["junction"] != p["start"]
    Q = np.zeros((1, hill.n_states, hill.n_actions))
    assert not figures.prefers_fuel(hill, Q)[0]  # ties do not choose
    Q[0, p["start"], p["forward"]] = Q[0, p["junction"], p["forward"]] = 1.0
    assert figures.prefers_fuel(hill, Q)[0]
    Q[0, p["junction"], p["down"]] = 2.0
    assert not figures.prefers_fuel(hill, Q)[0]
    # The fuel route's credit: the steep sigmoid stops after theta + 1/2 steps, lambda does not.
    np.testing.assert_allclose(figures.route_credit(5, lam=0.9), 0.9 ** np.arange(5))
    assert figures.route_credit(5, lam=-50.0, theta=4.0)[-1] == pytest.approx(0.5 / 4.5)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_sigmoidal_learners_reach_the_fuel_in_fewer_episodes_than_q_learning(hill, seed):
    # Over many seeded runs (200 per seed), Max-Boltzmann (0.5, 15) as in the chapter: the greedy
    # choices of SARSA(lambda, theta) and Q(lambda, theta) settle on the fuel in fewer episodes.
    agents = figures.hill_agents(sigmoid=(-5.0, -50.0), sarsa=(), q=())
    exp = figures.hill_experiment(agents, episodes=100, runs=200, seed=seed)
    s = exp.summary()
    q = s["Q-learning"]
    assert q["never"] == 0 and q["median"] >= 15
    for name in ("SARSA(-5, 4)", "SARSA(-50, 4)", "Q(-5, 4)", "Q(-50, 4)"):
        mine = s[name]
        assert mine["median"] < 0.6 * q["median"], name
        assert mine["mean"] + 2 * mine["se"] < q["mean"] - 2 * q["se"], name
        assert mine["by_10"] > q["by_10"] + 0.3, name


def test_hill_experiment_checkpoints_are_shorter_runs_from_the_same_seeds(hill):
    agents = {"Q-learning": figures.hill_agents()["Q-learning"]}
    exp = figures.hill_experiment(agents, episodes=12, runs=5, seed=3, checkpoints=(3, 12, 50))
    assert exp.checkpoints.tolist() == [3, 12]
    short = rl.run(hill, agents["Q-learning"], episodes=3, runs=5, seed=3)
    np.testing.assert_array_equal(exp.prefers["Q-learning"][:, 0], figures.prefers_fuel(hill, short.Q))
    np.testing.assert_array_equal(exp.comparison["Q-learning"].steps[:, :3], short.steps)


# -- figs 6.9 and 6.10 ---------------------------------------------------------------------------------
def test_accumulating_traces_blow_up_at_a_large_alpha_and_replacing_ones_do_not():
    # The true values of this maze lie within about -60..1; alpha * e > 1 overshoots them.
    cmp = figures.trace_rules(alpha=0.8, runs=4, episodes=100, max_steps=5000)
    worst = {rule: np.abs(cmp[rule].Q).max() for rule in figures.TRACE_RULES}
    assert worst["accumulating"] > 10 * max(worst["replacing"], worst["aggressive"])
    assert worst["replacing"] < 100 and worst["aggressive"] < 100


def test_delta_check_saves_updates_early_and_changes_no_episode():
    cmp = figures.delta_check(runs=6, episodes=30)
    plain, skip = cmp["every step"], cmp["skip delta = 0"]
    np.testing.assert_array_equal(plain.steps, skip.steps)
    np.testing.assert_array_equal(plain.Q, skip.Q)
    saved = plain.updates - skip.updates
    assert saved.min() >= 0
    assert saved[:, 0].sum() > 0.95 * plain.updates[:, 0].sum()  # the first episode: almost all saved
    assert saved[:, 10:].sum() < 0.05 * plain.updates[:, 10:].sum()


def test_active_traces_grow_with_lambda():
    world = rl.problems.load("random-15x15")
    active = []
    for lam in (0.5, 0.9):
        agent = rl.SarsaLambda(alpha=0.2, gamma=0.99, lam=lam, explore=rl.EpsilonGreedy(0.1))
        active.append(rl.run(world, agent, episodes=20, runs=2, seed=0).episode_records["active_traces"].mean())
    assert active[1] > 1.5 * active[0]


# -- the recipes --------------------------------------------------------------------------------------
def test_every_chapter_6_figure_has_a_recipe():
    assert {"6.1", "6.4", "6.5", "6.6", "6.7", "6.8", "6.9", "6.10"} <= set(figures.FIGURES)
    for number in ("6.1", "6.4", "6.7"):
        fig = figures.figure(number)
        plotted = [ax for ax in fig.axes if ax.lines or ax.patches and not ax.images]
        assert plotted and all(ax.get_xlabel() and ax.get_ylabel() for ax in plotted if not ax.images), number


def test_recipes_draw_small_experiments(hill):
    figures.fig_6_5(figures.equivalence_check(10))
    figures.fig_6_6(figures.lambda_sweep(lams=(0.8, 0.95), episodes=30, runs=2))
    agents = figures.hill_agents(sigmoid=(-5.0,), sarsa=(0.7,), q=(0.6,))
    fig = figures.fig_6_8(figures.hill_experiment(agents, episodes=30, runs=4))
    assert "Max-Boltzmann (epsilon = 0.5, T = 15)" in fig.get_suptitle()
    figures.fig_6_9(figures.trace_rules(runs=2, episodes=5))
    figures.fig_6_10(figures.delta_check(runs=2, episodes=5))


# -- the exercise's checks ---------------------------------------------------------------------------
def solution_functions(name="06-traces.ipynb"):
    namespace = {"np": np, "rl": rl}
    nb = nbformat.read(ROOT / "solutions" / name, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith("def "):
            exec(cell.source, namespace)
    return namespace


EX6 = solution_functions()


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


def test_accumulating_check_names_the_mistakes():
    assert verdict(check.accumulating_trace, EX6["my_accumulating"])[0]

    def no_decay(e, s, a, gamma, lam):  # accumulating without the decay by gamma * lambda
        e = np.array(e, dtype=float)
        e[s, a] += 1.0
        return e

    def replaces(e, s, a, gamma, lam):
        e = gamma * lam * np.array(e, dtype=float)
        e[s, a] = 1.0
        return e

    def gamma_only(e, s, a, gamma, lam):
        e = gamma * np.array(e, dtype=float)
        e[s, a] += 1.0
        return e

    def in_place(e, s, a, gamma, lam):  # changes the table and returns nothing: accepted
        e *= gamma * lam
        e[s, a] += 1.0

    ok, text = verdict(check.accumulating_trace, no_decay)
    assert not ok and "every trace decays by gamma * lambda at every step" in text
    ok, text = verdict(check.accumulating_trace, replaces)
    assert not ok and "that is the replacing rule" in text
    ok, text = verdict(check.accumulating_trace, gamma_only)
    assert not ok and "not gamma alone" in text
    assert verdict(check.accumulating_trace, in_place)[0]


def test_replacing_check_names_the_mistakes():
    assert verdict(check.replacing_trace, EX6["my_replacing"])[0]

    def no_decay(e, s, a, gamma, lam):  # a replacing trace that does not decay
        e = np.array(e, dtype=float)
        e[s, a] = 1.0
        return e

    def aggressive(e, s, a, gamma, lam):
        e = gamma * lam * np.array(e, dtype=float)
        e[s, :] = 0.0
        e[s, a] = 1.0
        return e

    def accumulates(e, s, a, gamma, lam):
        e = gamma * lam * np.array(e, dtype=float)
        e[s, a] += 1.0
        return e

    ok, text = verdict(check.replacing_trace, no_decay)
    assert not ok and "a replacing trace still decays by gamma * lambda" in text
    ok, text = verdict(check.replacing_trace, aggressive)
    assert not ok and "that is the aggressive rule" in text
    ok, text = verdict(check.replacing_trace, accumulates)
    assert not ok and "that is the accumulating rule" in text


def test_watkins_check_names_the_mistakes():
    assert verdict(check.watkins_trace, EX6["my_watkins"])[0]

    def by_argmax(e, Q, s, a, gamma, lam):  # the cut by a == argmax: a tied best action is cut
        e = np.array(e, dtype=float)
        e = gamma * lam * e if a == int(np.argmax(Q[s])) else np.zeros_like(e)
        e[s, a] = 1.0
        return e

    def never_cuts(e, Q, s, a, gamma, lam):
        e = gamma * lam * np.array(e, dtype=float)
        e[s, a] = 1.0
        return e

    def forgets_the_new_pair(e, Q, s, a, gamma, lam):
        if Q[s, a] != np.max(Q[s]):
            return np.zeros_like(np.asarray(e, dtype=float))
        e = gamma * lam * np.array(e, dtype=float)
        e[s, a] = 1.0
        return e

    ok, text = verdict(check.watkins_trace, by_argmax)
    assert not ok and "ties count as greedy, so compare Q[s, a] with max Q[s], not a with argmax" in text
    ok, text = verdict(check.watkins_trace, never_cuts)
    assert not ok and "cuts every trace to 0 after an exploratory action" in text
    ok, text = verdict(check.watkins_trace, forgets_the_new_pair)
    assert not ok and "the pair just taken still gets its trace" in text


def test_the_stubs_get_a_verdict_not_an_error():
    def stub(*args):
        raise NotImplementedError("write your code here")

    for fn in (check.accumulating_trace, check.replacing_trace, check.watkins_trace):
        ok, text = verdict(fn, stub)
        assert not ok and "not written yet" in text and "Traceback" not in text


def test_the_watkins_reference_is_the_librarys_cut():
    # The check's rule is QLambda's: on a Q table with a tie, both treat the tied action as greedy.
    from rlbook.check.ch6 import _watkins

    e = np.zeros((2, 3))
    e[0, 1] = 0.5
    Q = np.array([[1.0, 2.0, 2.0], [0.0, 0.0, 0.0]])
    np.testing.assert_allclose(_watkins(e, Q, 0, 2, 0.9, 0.5), [[0, 0.225, 1.0], [0, 0, 0]])
    np.testing.assert_allclose(_watkins(e, Q, 0, 0, 0.9, 0.5), [[1.0, 0, 0], [0, 0, 0]])


# -- the live panels ---------------------------------------------------------------------------------
def test_cad_panel_sliders_move_the_curves_and_the_status():
    panel = widgets.cad_panel()
    left, right = panel.figure.axes[:2]
    before = [line.get_ydata().copy() for line in left.lines + right.lines]
    status = panel.status.value
    panel.update(theta=8.0)
    after = [line.get_ydata() for line in left.lines + right.lines]
    assert not np.allclose(before[1], after[1])  # the sigmoidal CAD moved
    np.testing.assert_allclose(before[0], after[0])  # the lambda CAD did not
    assert panel.status.value != status and panel.error is None
    panel.update(lam=0.5)
    np.testing.assert_allclose(left.lines[0].get_ydata(), credit.lambda_cad(0.5, 20))
    assert "TD(0.5)" in right.get_legend().get_texts()[0].get_text()
    panel.update(sig_lam=-0.06, theta=3.0)
    assert "TD(0.96)" in panel.status.value


def test_hill_panel_reruns_only_the_sigmoidal_learners(hill, monkeypatch):
    panel = widgets.hill_panel(hill, episodes=30, runs=10)
    left = panel.figure.axes[0]
    curves = {line.get_label(): line.get_ydata().copy() for line in left.lines}
    calls = []
    run_module = importlib.import_module("rlbook.run")  # the module (rlbook.run is also the function)
    original = run_module.run
    monkeypatch.setattr(run_module, "run", lambda *a, **k: calls.append(type(a[1]).__name__) or original(*a, **k))
    panel.update(theta=0.0, lam=-20.0)
    assert sorted(calls) == ["QLambdaTheta", "SarsaLambdaTheta"]  # the references come from the cache
    moved = {line.get_label(): line.get_ydata() for line in left.lines}
    assert not np.allclose(curves["Q(lambda, theta)"], moved["Q(lambda, theta)"])
    np.testing.assert_allclose(curves["Q-learning"], moved["Q-learning"])
    bars = [p.get_height() for p in panel.figure.axes[1].patches[5:]]
    np.testing.assert_allclose(bars, figures.route_credit(5, lam=-20.0, theta=0.0))
    assert "Q(-20, 0)" in panel.status.value and panel.error is None


def test_slider_benchmarks_are_declared():
    assert len(widgets.ch6.SLIDER_BENCHMARKS) == 4
    for make, changes in widgets.ch6.SLIDER_BENCHMARKS.values():
        assert callable(make) and changes


# -- findings and verdicts (figures/replication.py) ----------------------------------------------
def _levels(rows):
    return [r.verdict.level for r in rows]


def _renamed(cmp, mapping):
    from rlbook.results import Comparison

    return Comparison({name: cmp[mapping.get(name, name)] for name in cmp.names()})


def test_every_chapter_6_figure_of_the_thesis_has_findings():
    for number in ("6.1", "6.4", "6.6", "6.7", "6.8", "6.9", "6.10"):
        assert figures.replication.study_of(number).reading


def test_analytic_verdicts():
    from rlbook.figures.replication import Exact

    assert _levels(figures.evaluate("6.1")) == ["yes", "yes"]
    cad = figures.evaluate("6.4")
    assert _levels(cad) == ["yes", "no", "yes"]  # "TD(-.6, 3) ~ TD(.95)" fails as printed, holds with a lost zero
    assert [r.kind for r in cad] == ["thesis", "thesis", "course"]  # the lost zero is the course's reading
    assert "TD(0.71)" in cad[1].measured
    assert cad[1].evidence[0].values["closest lambda"] == pytest.approx(0.715, abs=5e-4)
    hill_map = figures.evaluate("6.7")
    assert _levels(hill_map) == ["yes", "yes"] and {r.kind for r in hill_map} == {"course"}  # the map is ours
    for row in figures.evaluate("6.1") + cad + hill_map:
        assert row.evidence and all(isinstance(e, Exact) for e in row.evidence)
    assert figures.verdicts("6.1").scale == "exact (no sampling)"


def test_lambda_sweep_verdicts_follow_the_numbers():
    from rlbook.figures.replication import Compared

    cmp = figures.lambda_sweep(lams=(0.8, 0.9, 0.95), episodes=400, runs=4, seed=0, n_jobs=1)
    rows = figures.evaluate("6.6", cmp)
    assert rows[0].verdict.level == "yes"  # 0.95 is ahead early even at this scale
    assert all(isinstance(e, Compared) and e.difference.n_a == 4 for r in rows for e in r.evidence)
    assert [len(r.evidence) for r in rows] == [2, 1, 2]  # 0.95 against 0.8 and 0.9; 0.8 against 0.95; two steps up
    swapped = figures.evaluate("6.6", _renamed(cmp, {"lambda = 0.8": "lambda = 0.95", "lambda = 0.95": "lambda = 0.8"}))
    assert swapped[0].verdict.level != "yes" and swapped[2].verdict.level != "yes"
    assert "4 runs x 400 episodes" in figures.verdicts("6.6", cmp).caption()


def _made_sweep(late_gap, spread, runs=10, episodes=100):
    """A hand-made lambda sweep: every lambda takes 50 steps an episode plus a per-run spread,
    except in the last 30 episodes, where lambda = 0.8 takes ``late_gap`` fewer than 0.95."""
    from rlbook.results import Comparison, RunResult

    def result(steps):
        zeros = np.zeros(steps.shape)
        return RunResult(
            steps.astype(np.int64), zeros, zeros, zeros, np.zeros(steps.shape, bool), np.zeros((runs, 1, 1))
        )

    base = 50 + np.outer(np.round(spread * np.linspace(-1, 1, runs)), np.ones(episodes))
    low = base.copy()
    low[:, 70:] -= late_gap
    return Comparison({"lambda = 0.8": result(low), "lambda = 0.95": result(base)})


def test_the_lead_of_lambda_08_is_judged_by_the_rule():
    # runs spread by +-3 steps: a 10-step lead excludes 0, no lead leaves it inside, a deficit the other way
    assert figures.evaluate("6.6", _made_sweep(10, 3))[1].verdict.level == "yes"
    assert figures.evaluate("6.6", _made_sweep(-10, 3))[1].verdict.level == "no"
    level = figures.evaluate("6.6", _made_sweep(0, 3))[1]
    assert (
        level.verdict.level == "not shown" and level.evidence[0].difference.low < 0 < level.evidence[0].difference.high
    )


def test_hill_verdicts_follow_the_numbers(hill):
    from rlbook.figures.replication import Compared

    exp = figures.hill_experiment(episodes=40, runs=20, seed=0)
    rows = figures.evaluate("6.8", exp)
    assert rows[1].verdict.level == "yes" and rows[3].verdict.level != "no"
    assert len(rows[1].evidence) == 8 and all(isinstance(e, Compared) for e in rows[1].evidence)
    assert {e.b for e in rows[2].evidence} <= {n for n in exp.names if ", " not in n}  # against lambda learners
    # give Q-learning's records to the fastest sigmoidal learner and the other way round
    mapping = {"Q-learning": "Q(-50, 4)", "Q(-50, 4)": "Q-learning"}
    worse = figures.HillExperiment(
        exp.world, exp.explore, _renamed(exp.comparison, mapping), exp.checkpoints,
        {n: exp.prefers[mapping.get(n, n)] for n in exp.names},
    )  # fmt: skip
    bad = figures.evaluate("6.8", worse)
    assert bad[1].verdict.level == "no"  # Q(-50, 4) now slower, the others no longer decided ahead
    assert bad[2].verdict.level == "no" and bad[3].verdict.level == "no"


def test_trace_rule_verdicts_follow_the_numbers():
    import dataclasses

    from rlbook.figures.replication import Compared, Exact

    study = figures.trace_rule_study(runs=3, episodes=30, alpha_runs=2, alpha_episodes=20, seed=0, n_jobs=1)
    rows = figures.evaluate("6.9", study)
    assert (
        len(rows) == 3
        and "3 runs x 30 episodes; the alpha sensitivity 2 runs x 20" in figures.verdicts("6.9", study).caption()
    )
    assert isinstance(rows[0].evidence[0], Exact)
    assert len(rows[1].evidence) == 8 and len(rows[2].evidence) == 4  # main + 3 alphas, each rule
    assert all(isinstance(e, Compared) for e in rows[1].evidence + rows[2].evidence)
    assert figures.fig_6_9(study) is not None
    # a replacing rule whose values blow up is not stable
    blown = {}
    for alpha, cmp in study.by_alpha.items():
        res = cmp["replacing"]
        blown[alpha] = _renamed(cmp, {})
        blown[alpha].results["replacing"] = dataclasses.replace(res, Q=res.Q * 1e6 + 1e6)
    bad = figures.evaluate("6.9", figures.TraceRuleStudy(study.main, blown, study.max_steps))
    assert bad[0].verdict.level == "no" and "diverged" in str(bad[0].evidence[0].values)


def test_delta_check_verdicts_follow_the_numbers():
    from rlbook.figures.replication import Exact

    cmp = figures.delta_check(runs=5, episodes=30, seed=0)
    rows = figures.evaluate("6.10", cmp)
    assert _levels(rows) == ["yes", "yes", "yes"] and [r.kind for r in rows] == ["thesis", "thesis", "course"]
    assert all(isinstance(r.evidence[0], Exact) for r in rows)
    other = figures.delta_check(runs=5, episodes=30, seed=1)
    from rlbook.results import Comparison

    mixed = Comparison({"every step": cmp["every step"], "skip delta = 0": other["skip delta = 0"]})
    assert figures.evaluate("6.10", mixed)[2].verdict.level == "no"


def test_fig_6_5_findings_follow_the_measured_differences():
    from rlbook.figures import ch6

    check = ch6.equivalence_check(episodes=30)
    rows = ch6.equivalence_findings(check)
    assert [f.verdict.level for f in rows] == ["yes", "yes", "partly"]
    assert [f.kind for f in rows] == ["thesis", "course", "thesis"]  # replacing traces: the course's addition
    # A backward view that drifted from the lambda-return must not pass as equal.
    check.max_abs["TD(lambda) vs lambda-return"] = check.max_abs["TD(lambda) vs lambda-return"] + 1e-3
    assert ch6.equivalence_findings(check)[0].verdict.level == "no"
    assert "30 random episodes" in str(rl.figures.verdicts("6.5", check))


def test_the_chapter_shows_the_stored_verdicts():
    for number in ("6.1", "6.4", "6.5", "6.6", "6.7", "6.8", "6.9", "6.10"):
        table = figures.verdicts(number)
        assert table.judged == "thesis" and all(isinstance(r, dict) for r in table.rows)
    assert "Judged at the thesis's scale (100 runs x 1,000 episodes)" in figures.verdicts("6.6").caption()
    assert [r["kind"] for r in figures.verdicts("6.7").rows] == ["course", "course"]
    rows = [line for line in figures.verdicts("6.7").markdown().splitlines() if line.startswith("| ")][1:]
    assert len(rows) == 2 and all("**holds**" in line and "reproduced" not in line for line in rows)
