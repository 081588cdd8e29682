"""Chapters 7 and 8: the findings the chapters print (at small scales), the recipes of figs 7.1-7.5,
the checks of exercise 7 (they accept the solution and name the plausible mistakes), and the live
panels (every control changes what is on screen, one recompute per move, a static picture)."""

from pathlib import Path

import nbformat
import numpy as np
import pytest

import rlbook as rl
from rlbook import check, figures, widgets
from rlbook.check import ch7 as check7

ROOT = Path(__file__).resolve().parent.parent


# -- the findings ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def eta_exp():
    return figures.eta_experiment(etas=(0.3, 0.2, 0.1, 0.0), runs=10)


@pytest.fixture(scope="module")
def model_exp():
    return figures.model_experiment(runs=8)


@pytest.fixture(scope="module")
def dyna_exp():
    return figures.dyna_maze_experiment(runs=20)


def chain():
    P = np.zeros((4, 1, 4))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 3] = P[3, 0, 3] = 1.0
    R = np.zeros((4, 1, 4))
    R[2, 0, 3] = 1.0
    return rl.MDP(P, R, terminal=np.array([False, False, False, True]), name="chain")


def test_the_hand_computed_sweep_on_the_chain():
    # Section 4.1: priorities 0.45 and 0.2025, values alpha, gamma alpha^2, gamma^2 alpha^3; 3 + 2 updates.
    ps = rl.PrioritizedSweeping(alpha=0.5, gamma=0.9, explore=rl.Greedy(), n_planning=10, eta=0.0)
    res = rl.run(chain(), ps, episodes=1, seed=0, step_records=True)
    np.testing.assert_allclose(res.Q[0, :3, 0], [0.10125, 0.225, 0.5], rtol=0, atol=1e-15)
    assert res.updates[0, 0] == 5 and res.step_series("queue_length").tolist() == [0, 0, 0]
    dyna = rl.run(chain(), rl.DynaQ(alpha=0.5, gamma=0.9, explore=rl.Greedy(), n_planning=50), episodes=1, seed=0)
    np.testing.assert_allclose(dyna.Q[0, :3, 0], [0.81, 0.9, 1.0], atol=2e-3)  # the true values, in one episode


def test_eta_at_or_above_gamma_alpha_keeps_the_queue_empty_and_small_eta_learns_fastest(eta_exp):
    s = eta_exp.summary()
    assert eta_exp.settings["gamma"] * eta_exp.settings["alpha"] < 0.2
    assert s[0.3]["empty"] > 0.98 and s[0.2]["empty"] > 0.95
    assert s[0.3]["filled_runs"] == 0 and s[0.0]["filled_runs"] == 10  # a small eta fills the queue of 50
    totals = [s[eta]["total_steps"] for eta in (0.3, 0.2, 0.1, 0.0)]
    assert totals == sorted(totals, reverse=True) and totals[-1] < 0.5 * totals[0]
    q = eta_exp.comparison["Q-learning"]
    assert s[0.3]["total_steps"] > 0.85 * q.steps.sum(axis=1).mean()  # about Q-learning
    assert s[0.0]["updates_per_step"] > 2 * s[0.3]["updates_per_step"]
    for name in eta_exp.names():  # nothing to prioritise before the goal: the first episodes are Q-learning's
        np.testing.assert_array_equal(eta_exp.comparison[name].steps[:, 0], q.steps[:, 0])


def test_dyna_q_beats_traces_beats_prioritized_sweeping_whose_queue_runs_empty(model_exp):
    s = model_exp.summary()
    assert s["Dyna-Q(10)"]["total_steps"] < min(s["Watkins Q(0.8)"]["total_steps"], s["SARSA(0.8)"]["total_steps"])
    assert max(s["Watkins Q(0.8)"]["total_steps"], s["SARSA(0.8)"]["total_steps"]) < s["PS(10)"]["total_steps"]
    assert s["PS(10)"]["total_steps"] < s["Q-learning"]["total_steps"]
    for name, n in (("PS(5)", 5), ("PS(10)", 10)):
        assert s[name]["first_episode_is_q_learning"]
        assert s[name]["empty"] > 0.25 and s[name]["updates_per_step"] < 0.8 * n
    share = figures.empty_share(model_exp.comparison["PS(10)"])
    assert (
        np.all(share[:, 0] > 0.99) and share[:, -1].mean() < 0.1
    )  # empty in episode 1 (but after its goal), busy at the end
    assert s["Dyna-Q(10)"]["updates_per_step"] == 11.0


def test_more_planning_means_fewer_early_steps_and_wider_values_on_the_dyna_maze(dyna_exp):
    s = dyna_exp.summary()
    assert s[0]["early"] > 3 * s[5]["early"] > 3 * 1.5 * s[50]["early"] * 0.9
    assert s[0]["settled"] > 20 and s[50]["settled"] <= 5
    assert s[0]["valued_mean"] == 2.0 and s[5]["valued_mean"] < s[50]["valued_mean"]
    q = rl.run(
        dyna_exp.world, rl.QLearning(alpha=0.1, gamma=0.95, explore=rl.EpsilonGreedy(0.1)), episodes=50, runs=20, seed=0
    )
    np.testing.assert_array_equal(dyna_exp.comparison["n = 0"].steps, q.steps)  # n = 0 is chapter 1's agent


def test_settled_episode():
    assert figures.settled_episode(np.array([100.0, 50, 12, 10, 10, 10, 10, 10])) == 3
    assert figures.settled_episode(np.array([10.0, 10, 10, 10, 10])) == 1


def test_the_closing_comparison_picks_on_other_seeds_and_planning_wins_the_maze():
    cmp = figures.closing_comparison(("maze-15x15",), runs=4, episodes={"maze-15x15": 30})
    assert set(cmp.best["maze-15x15"]) == set(figures.FAMILIES)
    s = cmp.summary()["maze-15x15"]
    assert s["planning"]["rank"] == 1 and s["one-step"]["rank"] == 4
    member = cmp.best["maze-15x15"]["trace"]
    assert cmp.tuning["maze-15x15"][member].seed == 100 and cmp.results["maze-15x15"][member].seed == 0
    again = figures.closing_run("maze-15x15", member, episodes=30, runs=4, seed=0)
    assert again is cmp.results["maze-15x15"][member]  # kept for the session
    with pytest.raises(ValueError, match="problem must be one of"):
        figures.closing_world("nowhere")
    with pytest.raises(ValueError, match="member must be one of"):
        figures.closing_agent("TD(9)", alpha=0.1, gamma=0.9)


# -- findings and verdicts (the chapter's tables and the replication report) -----------------------
class Summarised:
    """An experiment whose summary says what a test wants (the findings that read only the summary
    and the records)."""

    def __init__(self, exp, change):
        self.exp, self.change = exp, change

    def __getattr__(self, name):
        return getattr(self.exp, name)

    def summary(self):
        s = self.exp.summary()
        self.change(s)
        return s


class Fake:
    """A run result made by hand: ``steps`` (runs, episodes), value updates (default: one per
    step), and with ``queue`` an always-empty PS queue record."""

    def __init__(self, steps, updates=None, queue=False):
        self.steps = np.asarray(steps, dtype=np.int64)
        self.runs, self.episodes = self.steps.shape
        self.updates = self.steps.copy() if updates is None else np.asarray(updates)
        self.reward = -self.steps.astype(float)
        self.step_records = {"queue_length": None} if queue else {}

    def mean(self, name="steps"):
        return getattr(self, name).mean(axis=0)

    def step_series(self, name, run=0):
        return np.zeros(int(self.steps[run].sum()))


class FakeComparison(dict):
    def names(self):
        return list(self)


def per_run(total, spread=(-2, -1, 0, 1, 2), episodes=4, scale=1):
    """Runs whose total steps are ``total`` + each of ``spread`` (times ``scale``), over ``episodes``
    episodes (the first episode takes what the others leave)."""
    rows = []
    for d in spread:
        t = int(total + scale * d)
        rows.append([t - 10 * (episodes - 1)] + [10] * (episodes - 1))
    return rows


def levels_of(rows):
    return {r.finding: r.verdict.level for r in rows}


def judged_by_the_rule(rows):
    """Every comparison finding: Compared evidence, and the verdict's level is the rule's."""
    R = figures.replication
    for r in rows:
        assert r.kind in R.KINDS, r.finding
        compared = [e for e in r.evidence if isinstance(e, R.Compared)]
        if compared:
            assert r.verdict.level == R.by_rule(*compared).level, r.finding
    return rows


def test_the_chapter_7_studies_are_registered_with_their_scales():
    R = figures.replication
    assert R.study_of("7.2") is R.study_of("7.3") and R.study_of("7.2").experiment is figures.eta_study
    assert R.study_of("7.4") is R.study_of("7.5") and R.study_of("7.4").thesis_scale == dict(runs=50, episodes=20)
    assert R.study_of("7.1").experiment is None
    tiny = R.study_of("7.2").run(runs=2, episodes=6)
    assert (tiny.runs, tiny.episodes, tiny.main.runs, tiny.high_alpha.settings["alpha"]) == (2, 6, 2, 0.5)
    table = figures.verdicts("7.2", tiny)
    text = table.markdown()
    assert "**Preview** at this chapter's scale (2 runs x 6 episodes): not a verdict" in text
    assert "the thesis's scale, 30 runs x 30 episodes" in text
    assert all(isinstance(r, figures.Finding) for r in R.evaluate("7.2", tiny)) and len(table.rows) == 7
    figures.fig_7_2(tiny), figures.fig_7_3(tiny)  # the recipes draw the bundle's main runs
    import matplotlib.pyplot as plt

    plt.close("all")


def test_the_stored_chapter_7_and_8_verdicts_have_kinds_and_evidence():
    R = figures.replication
    for key in ("7.1", "7.2", "7.4", "S&B 8.2", "closing"):
        rows = figures.verdicts(key).rows
        assert rows and all(r["kind"] in R.KINDS and r["evidence"] for r in rows), key
        assert figures.verdicts(key).judged == "thesis"
    kinds = {r["claim"]: r["kind"] for key in ("7.1", "7.2", "7.4") for r in figures.verdicts(key).rows}
    assert kinds["(the readings) the order does not hang on the lost digits"] == "course"  # never "reproduced"
    assert kinds["planning on the model spreads a reward back without new real steps"] == "course"
    assert {r["kind"] for r in figures.verdicts("S&B 8.2").rows} == {"book"}
    assert {r["kind"] for r in figures.verdicts("closing").rows} == {"course"}
    for r in figures.verdicts("7.4").rows:
        if r["claim"] == "Dyna-Q seemingly faster than PS":
            assert {e["type"] for e in r["evidence"]} == {"difference"} and r["runs"] == 50


def test_the_eta_verdicts_follow_the_rule(eta_exp):
    rows = judged_by_the_rule(figures.eta_findings(eta_exp))
    found = levels_of(rows)
    assert found["eta must be below alpha (binary reward) before anything enters the queue"] == "yes"
    assert found["differences in the first episode are random"] == "yes"  # identical first episodes, same seeds
    closest = next(r for r in rows if r.finding == "eta should be close to zero")
    assert [e.a for e in closest.evidence] == ["eta = 0"] * 3 and all(
        e.metric == "total real steps" for e in closest.evidence
    )

    def never_full(s):
        for d in s.values():
            d["filled_runs"] = 0

    rows = levels_of(figures.eta_findings(Summarised(eta_exp, never_full)))
    assert rows["with a small eta the queue fills up after one goal visit"] == "no"


def eta_bundle(totals, episodes=4):
    """An eta experiment made by hand: {eta: total real steps per run}."""
    cmp = FakeComparison(
        {f"eta = {eta:g}": Fake(per_run(t, episodes=episodes, scale=s)) for eta, (t, s) in totals.items()}
    )
    return figures.EtaExperiment(None, tuple(totals), dict(capacity=50), cmp)


def test_the_smallest_eta_is_judged_by_its_intervals():
    ch7 = figures.ch7
    # eta = 0 clearly fewer steps than 0.3, overlapping 0.1: partly; the other way: no; all clear: yes
    etas = (0.3, 0.1, 0.0)
    levels = lambda totals: [e.level for e in ch7._smallest_first(eta_bundle(totals), etas)]  # noqa: E731
    assert levels({0.3: (1000, 1), 0.1: (500, 100), 0.0: (480, 100)}) == ["yes", "not shown"]
    assert (
        figures.replication.by_rule(
            *ch7._smallest_first(eta_bundle({0.3: (1000, 1), 0.1: (500, 100), 0.0: (480, 100)}), etas)
        ).level
        == "partly"
    )
    assert levels({0.3: (300, 1), 0.1: (400, 1), 0.0: (500, 1)}) == ["no", "no"]
    assert levels({0.3: (900, 1), 0.1: (700, 1), 0.0: (500, 1)}) == ["yes", "yes"]


def model_bundle(totals, *, scale=1):
    """A fig 7.4 experiment made by hand: {agent: total real steps per run}; PS records an empty queue."""
    cmp = FakeComparison(
        {name: Fake(per_run(t, scale=scale), queue=name.startswith("PS")) for name, t in totals.items()}
    )
    return figures.ModelExperiment(None, {}, cmp)


def test_the_model_verdicts_follow_the_rule():
    base = {"Watkins Q(0.8)": 600, "SARSA(0.8)": 620, "Q-learning": 2000}
    rows = levels_of(
        judged_by_the_rule(figures.model_findings(model_bundle({"PS(10)": 900, "Dyna-Q(10)": 400, **base})))
    )
    assert rows["Dyna-Q seemingly faster than PS"] == "yes"
    assert rows["model-based methods are more data-efficient than direct RL"] == "partly"  # Dyna-Q yes, PS no
    assert rows["without reflections PS works like Q-learning"] == "no"  # its first episode is not Q-learning's here
    rows = levels_of(figures.model_findings(model_bundle({"PS(10)": 300, "Dyna-Q(10)": 400, **base})))
    assert rows["Dyna-Q seemingly faster than PS"] == "no"
    assert rows["model-based methods are more data-efficient than direct RL"] == "yes"
    assert rows["PS's queue is mostly empty after its reflections, so it reflects fewer than N times"] == "yes"
    # overlapping runs: the interval includes 0, not shown at this scale
    rows = levels_of(figures.model_findings(model_bundle({"PS(10)": 401, "Dyna-Q(10)": 400, **base}, scale=50)))
    assert rows["Dyna-Q seemingly faster than PS"] == "not shown"


def test_the_model_sensitivity_verdicts_read_the_sweeps():
    study = figures.replication.study_of("7.4").run(runs=3, episodes=8)
    assert set(study.sweeps) == {(w, eta) for w in ("slip", "deterministic") for eta in figures.SWEEP_ETAS}
    rows = judged_by_the_rule(figures.model_findings(study))
    thesis, course = rows[-2], rows[-1]
    assert thesis.finding.startswith("(sensitivity)") and thesis.kind == "thesis" and len(thesis.evidence) == 2
    assert course.kind == "course" and "without slip" in course.measured
    slow = study.sweeps["slip", 0.1].summary()["PS(10)"]["total_steps"]
    assert f"{slow:,.0f} real steps" in thesis.measured
    made = {
        ("slip", 0.1): model_bundle({"PS(10)": 900, "Dyna-Q(10)": 400}),
        ("slip", 0.01): model_bundle({"PS(10)": 800, "Dyna-Q(10)": 400}),
        ("slip", 0.0): model_bundle({"PS(10)": 300, "Dyna-Q(10)": 400}),  # a busy queue: PS catches Dyna-Q
        ("deterministic", 0.0): model_bundle({"PS(10)": 300, "Dyna-Q(10)": 400}),
    }
    rows = figures.model_findings(figures.ModelStudy(study.main, made))
    assert (
        rows[-2].verdict.level == "yes" and rows[-1].verdict.level == "not shown"
    )  # the same gap with and without slip
    made["slip", 0.0] = model_bundle({"PS(10)": 700, "Dyna-Q(10)": 400})  # helps, but stays behind: partly
    rows = figures.model_findings(figures.ModelStudy(study.main, made))
    assert rows[-2].verdict.level == "partly" and rows[-1].verdict.level == "yes"


def test_the_dyna_maze_and_chain_verdicts(dyna_exp):
    rows = judged_by_the_rule(figures.dyna_maze_findings(dyna_exp))
    assert {r.kind for r in rows} == {"book"}
    found = levels_of(rows)
    assert found["more planning steps, shorter episodes once the goal is known"] == "yes"
    assert found["the more planning, the more states know a value early"] == "yes"

    def slow_planning(s):
        s[5]["settled"], s[50]["settled"] = 15, 12

    rows = levels_of(figures.dyna_maze_findings(Summarised(dyna_exp, slow_planning)))
    assert rows["n = 5 needs about 5 episodes and n = 50 needs about 3 episodes"] == "partly"
    (chain_row,) = figures.replication.evaluate("7.1")
    assert chain_row.kind == "course" and chain_row.verdict.level == "yes"
    assert "(0.50)" in chain_row.measured and "0.81, 0.9, 1" in chain_row.measured
    assert isinstance(chain_row.evidence[0], figures.replication.Exact)


# -- the recipes -------------------------------------------------------------------------------------
def labelled(fig):
    for ax in fig.axes:
        if ax.get_visible() and (ax.lines or ax.collections or ax.patches) and ax.get_xlabel() != "":
            assert ax.get_ylabel(), ax.get_title()


def test_recipes_are_registered_and_draw_labelled_figures(eta_exp, model_exp, dyna_exp):
    assert {"7.1", "7.2", "7.3", "7.4", "7.5"} <= set(figures.FIGURES)
    assert figures.FIGURES["7.4"] is figures.fig_7_4
    fig = figures.figure("7.1")
    assert fig.axes[0].get_title().startswith("Fig 7.1")
    fig = figures.fig_7_2(eta_exp)
    assert len(fig.axes) == 4 and all(ax.get_ylabel() == "pairs in\nqueue" for ax in fig.axes)
    assert fig.axes[-1].get_xlabel().startswith("real step")
    fig = figures.fig_7_3(eta_exp)
    assert fig.axes[0].get_yscale() == "log" and "CPU time per real step [µs]" in fig.axes[2].get_ylabel()
    labelled(fig)
    fig = figures.fig_7_4(model_exp)
    assert [line.get_label() for line in fig.axes[0].lines[:6]] == model_exp.names()
    assert all(ax.get_yscale() == "log" for ax in fig.axes)
    labelled(fig)
    fig = figures.fig_7_5(model_exp)
    assert "empty queue" in fig.axes[2].get_ylabel()
    labelled(fig)
    labelled(figures.fig_dyna_maze(dyna_exp))
    fig = figures.fig_dyna_values(dyna_exp)
    assert fig.axes[-1].get_ylabel().startswith("V(s) = max_a Q(s, a)")  # the colour bar
    import matplotlib.pyplot as plt

    plt.close("all")


def test_fig_7_3_plots_cpu_time_but_the_summaries_never_hold_it(eta_exp, model_exp):
    for summary in (eta_exp.summary(), model_exp.summary()):
        for row in summary.values():
            assert not any("cpu" in key for key in row)


# -- exercise 7: the checks ------------------------------------------------------------------------
def solution_functions(name="07-planning.ipynb"):
    namespace = {"np": np, "rl": rl}
    nb = nbformat.read(ROOT / "solutions" / name, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith("def "):
            exec(cell.source, namespace)
    return namespace


EX7 = solution_functions()


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


def test_the_dyna_check_accepts_the_solution_and_names_the_mistakes():
    assert verdict(check.dyna_planning, EX7["dyna_planning"])[0]
    mistakes = {
        "uniform over pairs, not a state then an action": (
            check7._uniform_pairs,
            "Dyna-Q draws a state first, uniformly among the observed states",
        ),
        "rng.integers instead of the library's draws": (check7._integers_draws, "rng.integers draws other numbers"),
        "a random action among all actions": (check7._any_action, "not among all actions"),
        "no learning rate": (check7._no_alpha, "moves Q only alpha of the way"),
    }
    for name, (wrong, hint) in mistakes.items():
        ok, text = verdict(check.dyna_planning, wrong)
        assert not ok and hint in text and "Traceback" not in text, (name, text)

    def random_action_keyerror(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
        for _ in range(n):
            s = seen[int(rng.random() * len(seen))]
            a = int(rng.random() * len(Q[s]))
            s2, r = model[s, a]  # a KeyError for a pair never taken
            Q[s][a] += alpha * (r + gamma * max(Q[s2]) - Q[s][a])

    ok, text = verdict(check.dyna_planning, random_action_keyerror)
    assert not ok and "draw the action among taken[s]" in text

    def one_draw_too_many(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
        EX7["dyna_planning"](Q, model, seen, taken, n, alpha, gamma, terminal, rng)
        rng.random()

    ok, text = verdict(check.dyna_planning, one_draw_too_many)
    assert not ok and "different number of random numbers" in text


def test_the_sweeping_check_accepts_the_solution_and_names_the_mistakes():
    assert verdict(check.ps_reflection, EX7["ps_reflect"])[0]
    mistakes = {
        "priority by the signed delta": (check7._signed_priority, "the priority is the size of the error, |delta|"),
        "the update uses |delta|": (check7._abs_update, "the update uses the signed TD error delta"),
        "increase-key that lowers a priority": (check7._overwrites, "increase-key never lowers it"),
        "p >= eta": (check7._at_least_eta, "only priorities above eta enter the queue"),
        "priorities from the values before the update": (check7._old_values, "after the update of Q[s][a]"),
    }
    for name, (wrong, hint) in mistakes.items():
        ok, text = verdict(check.ps_reflection, wrong)
        assert not ok and hint in text and "Traceback" not in text, (name, text)


def test_the_checks_give_a_verdict_for_a_stub_and_run_their_hidden_cases_when_grading(monkeypatch):
    def stub(*args):
        raise NotImplementedError("write your code here")

    for fn in (check.dyna_planning, check.ps_reflection):
        ok, text = verdict(fn, stub)
        assert not ok and text.count("not written yet") == 2 and "Traceback" not in text
    monkeypatch.setenv("RLBOOK_GRADING", "1")
    for fn, student in ((check.dyna_planning, EX7["dyna_planning"]), (check.ps_reflection, EX7["ps_reflect"])):
        report = fn(student, quiet=True)
        assert report.passed and report.hidden == 0, report.text()


def test_the_students_learners_are_the_librarys():
    world = rl.problems.load("sutton-dyna-maze")
    settings = dict(alpha=0.5, gamma=0.95, explore=rl.EpsilonGreedy(0.2))
    mine = rl.run(world, check.planning_learner(EX7["dyna_planning"])(**settings, n_planning=3), episodes=3, seed=4)
    ref = rl.run(world, rl.DynaQ(**settings, n_planning=3), episodes=3, seed=4)
    assert mine.backend == "reference"
    np.testing.assert_array_equal(mine.Q, ref.Q)
    mine = rl.run(world, check.sweeping_learner(EX7["ps_reflect"])(**settings, n_planning=4, eta=0.0), episodes=3)
    ref = rl.run(world, rl.PrioritizedSweeping(**settings, n_planning=4, eta=0.0), episodes=3)
    np.testing.assert_array_equal(mine.Q, ref.Q)
    np.testing.assert_array_equal(mine.episode_records["planning_updates"], ref.episode_records["planning_updates"])


# -- the panels --------------------------------------------------------------------------------------
def count_computes(panel):
    calls = []
    compute = panel.compute
    panel.compute = lambda **v: calls.append(v) or compute(**v)
    return calls


def ps_view(panel):
    curve, queue = panel.figure.axes[:2]
    return {
        "curve": curve.lines[0].get_ydata().copy(),
        "queue": queue.lines[0].get_ydata().copy(),
        "title": queue.get_title(),
        "status": panel.status.value,
    }


@pytest.mark.parametrize("slider, value", [("eta", 0.0), ("eta", 0.25), ("n_planning", 20)])
def test_each_ps_slider_changes_the_curve_the_queue_and_the_status(slider, value):
    panel = widgets.ps_panel()
    assert set(panel.controls) == {"n_planning", "eta"}
    assert all(not c.continuous_update for c in panel.controls.values())
    before = ps_view(panel)
    calls = count_computes(panel)
    panel.controls[slider].value = value
    assert len(calls) == 1 and calls[0][slider] == value and panel.error is None
    after = ps_view(panel)
    for key in before:
        if isinstance(before[key], str):
            assert after[key] != before[key], key
        else:
            assert not np.array_equal(after[key], before[key]), key
    np.testing.assert_array_equal(after["curve"], panel.data["result"].mean("steps"))
    assert f"{panel.data['total']:,.0f} real steps" in panel.status.value


def test_the_ps_panel_baseline_is_q_learning_computed_once():
    panel = widgets.ps_panel()
    dashed = panel.figure.axes[0].lines[1]
    q = rl.run(
        figures.eta_world(), rl.QLearning(alpha=0.2, gamma=0.99, explore=rl.EpsilonGreedy(0.1)), episodes=25, runs=8
    )
    np.testing.assert_array_equal(dashed.get_ydata(), q.mean("steps"))
    panel.update(n_planning=1, eta=0.0)  # one reflection: the real pair only, Q-learning exactly
    np.testing.assert_array_equal(panel.data["result"].steps, q.steps)
    bundle = panel._repr_mimebundle_()
    assert bundle["image/png"] and "live panel" in bundle["text/plain"]


def test_the_dyna_panel_n_slider_moves_the_curve_and_the_value_map():
    panel = widgets.dyna_panel()
    curve, board = panel.figure.axes[:2]
    before = (curve.lines[3].get_ydata().copy(), board.images[1].get_array().filled(np.nan).copy())
    grey = [line.get_ydata().copy() for line in curve.lines[:3]]
    panel.update(n_planning=50)
    after = (curve.lines[3].get_ydata(), board.images[1].get_array().filled(np.nan))
    assert not np.array_equal(before[0], after[0]) and not np.array_equal(before[1], after[1], equal_nan=True)
    for line, old in zip(curve.lines[:3], grey):
        np.testing.assert_array_equal(line.get_ydata(), old)  # the references do not move
    assert "n = 50" in panel.status.value and panel.data["valued"] > 30
    assert board.images[1].colorbar.ax.get_ylabel().startswith("V(s) after 2 episodes")


def closing_view(panel):
    axes = panel.figure.axes[:3]
    return {f: [ax.lines[i].get_ydata().copy() for ax in axes] for i, f in enumerate(figures.FAMILIES)}


def test_every_closing_control_changes_the_panel():
    panel = widgets.closing_panel(runs=3)
    assert set(panel.controls) == {"problem", "one_step", "trace", "sigmoidal", "planning"}
    for name, value in (("planning", "PS(10)"), ("trace", "Watkins Q(0.8)"), ("one_step", "SARSA")):
        before, status = closing_view(panel), panel.status.value
        panel.controls[name].value = value
        after = closing_view(panel)
        family = {"one_step": "one-step"}.get(name, name)
        assert panel.error is None and panel.status.value != status and value in panel.status.value
        for f in figures.FAMILIES:
            moved = any(not np.array_equal(a, b) for a, b in zip(before[f], after[f]))
            assert moved == (f == family), (name, f)
    before = closing_view(panel)
    panel.controls["problem"].value = "thesis-cliff"
    after = closing_view(panel)
    assert all(not np.array_equal(before[f][0], after[f][0]) for f in figures.FAMILIES)
    assert panel.figure.axes[0].get_title().startswith("thesis-cliff")


def test_slider_benchmarks_are_declared():
    for module in (widgets.ch7, widgets.ch8):
        for label, (make, changes) in module.SLIDER_BENCHMARKS.items():
            assert label.startswith(("ch7", "ch8")) and callable(make) and changes
