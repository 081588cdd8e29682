"""Chapter 5 (off-policy against on-policy on the cliff): the findings the chapter reports, as
seeded tests at a modest scale; the values each learner converges to, by dynamic programming; the
hand-checkable toy; the exercise's checks (accepting the solution, rejecting named mistakes); the
live panels (every slider changes what is drawn or said); the figure recipes."""

import numpy as np
import pytest

import rlbook as rl
from rlbook import check, figures, widgets
from rlbook.results import RunResult

pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


@pytest.fixture(scope="module")
def thesis_cliff():
    return rl.problems.load("thesis-cliff")


@pytest.fixture(scope="module")
def sutton_cliff():
    return rl.problems.load("sutton-cliff")


@pytest.fixture(scope="module")
def greedy_thesis(thesis_cliff):
    return figures.cliff_experiment(thesis_cliff, rl.EpsilonGreedy(0.1), episodes=1000, runs=10, seed=0)


@pytest.fixture(scope="module")
def mb_thesis(thesis_cliff):
    return figures.cliff_experiment(thesis_cliff, rl.MaxBoltzmann(0.6, 15.0), episodes=400, runs=10, seed=0)


# -- figs 5.1-5.2: epsilon-greedy -----------------------------------------------------------------
def test_sarsa_earns_more_online_and_q_learning_falls_about_every_second_episode(greedy_thesis):
    s = greedy_thesis.summary()
    sarsa, q = s["SARSA"], s["Q-learning"]
    assert sarsa["total_reward"] > q["total_reward"] + 10 * (sarsa["total_reward_se"] + q["total_reward_se"])
    assert 0.3 < q["falls_last_100"] < 0.6  # an edge walker with epsilon 0.1: 1 - 0.975**20 = 0.40
    assert sarsa["falls_last_100"] < 0.1


def test_q_learning_walks_the_edge_and_sarsa_a_longer_path(greedy_thesis):
    s = greedy_thesis.summary()
    assert s["Q-learning"]["paths"] == {23: 10}  # every run: the 23-step edge path
    longer = sum(n for k, n in s["SARSA"]["paths"].items() if k > 23)
    assert longer >= 9 and s["SARSA"]["paths"].get(27, 0) >= 8  # mostly the top row


def test_the_same_on_sutton_and_bartos_cliff(sutton_cliff):
    exp = figures.cliff_experiment(sutton_cliff, rl.EpsilonGreedy(0.1), episodes=500, runs=10, seed=0)
    s = exp.summary()
    assert s["SARSA"]["total_reward"] > s["Q-learning"]["total_reward"]
    assert s["Q-learning"]["paths"] == {13: 10}
    assert sum(n for k, n in s["SARSA"]["paths"].items() if k > 13) >= 7
    assert s["Q-learning"]["falls_last_100"] > 3 * s["SARSA"]["falls_last_100"]


def test_epsilon_greedy_comparison_reuses_chapter_2s_experiment(sutton_cliff):
    mine = figures.on_off_comparison(sutton_cliff, rl.EpsilonGreedy(0.1), episodes=50, runs=3, seed=4)
    theirs = figures.cliff_comparison(
        alpha=0.5, gamma=1.0, epsilon=0.1, episodes=50, runs=3, seed=4, world=sutton_cliff
    )
    for name in ("SARSA", "Q-learning"):
        for field in ("steps", "reward", "updates", "Q"):  # everything but the measured CPU time
            np.testing.assert_array_equal(getattr(mine[name], field), getattr(theirs[name], field))


# -- fig 5.3: Max-Boltzmann -----------------------------------------------------------------------
def test_under_max_boltzmann_the_gap_shrinks_and_turns(greedy_thesis, mb_thesis):
    g, m = greedy_thesis.summary(), mb_thesis.summary()
    # epsilon-greedy: SARSA ahead, Q-learning falls several times as often
    assert g["SARSA"]["total_reward"] > g["Q-learning"]["total_reward"]
    assert g["Q-learning"]["falls_per_episode"] > 3 * g["SARSA"]["falls_per_episode"]
    # Max-Boltzmann: Q-learning ahead, and the falls about equal, at first and overall
    assert m["Q-learning"]["total_reward"] > m["SARSA"]["total_reward"]
    assert m["Q-learning"]["falls_per_episode"] < 1.15 * m["SARSA"]["falls_per_episode"]
    assert abs(m["Q-learning"]["falls_first_100"] - m["SARSA"]["falls_first_100"]) < 0.05


def test_under_max_boltzmann_q_learnings_policy_converges_first(mb_thesis, sutton_cliff):
    s = mb_thesis.summary()
    assert s["Q-learning"]["paths"].get(23, 0) >= 8
    assert s["SARSA"]["paths"].get(23, 0) <= 2
    exp = figures.cliff_experiment(sutton_cliff, rl.MaxBoltzmann(0.6, 15.0), episodes=100, runs=10, seed=0, every=20)
    q, sarsa = exp.optimal["Q-learning"].mean(axis=0), exp.optimal["SARSA"].mean(axis=0)
    assert list(exp.checkpoints) == [20, 40, 60, 80, 100]
    assert q[-1] == 1.0 and sarsa[-1] < 0.5 and np.all(q[2:] >= sarsa[2:])
    first = exp.first_optimal("Q-learning")
    assert np.all(np.isfinite(first)) and np.nanmax(first) <= 100


def test_checkpoints_reuse_the_same_runs(sutton_cliff):
    exp = figures.cliff_experiment(sutton_cliff, rl.MaxBoltzmann(0.6, 15.0), episodes=40, runs=3, seed=2, every=20)
    direct = rl.run(
        sutton_cliff,
        rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.MaxBoltzmann(0.6, 15.0)),
        episodes=20,
        runs=3,
        seed=2,
    )
    full = exp.comparison["Q-learning"]
    np.testing.assert_array_equal(direct.steps, full.steps[:, :20])  # run r's first 20 episodes
    want = [figures.path_steps(sutton_cliff, q) == 13 for q in direct.Q]
    assert list(exp.optimal["Q-learning"][:, 0]) == want


# -- what each learner converges to (dynamic programming) -------------------------------------------
def test_fixed_points_put_sarsa_off_the_edge_and_q_learning_on_it(thesis_cliff, sutton_cliff):
    star = figures.behaviour_values(thesis_cliff, None, gamma=0.99)
    assert figures.path_steps(thesis_cliff, star) == 23
    q_star = rl.value_iteration(thesis_cliff, gamma=0.99, residual=1e-12).V
    np.testing.assert_allclose(star.max(axis=1)[~thesis_cliff.terminal], q_star[~thesis_cliff.terminal], atol=1e-7)
    d = figures.fixed_point_paths(thesis_cliff, [0.0, 0.003, 0.005, 0.1])
    assert d["SARSA"] == [23, 23, 25, 27] and d["Q-learning"] == 23
    assert figures.fixed_point_paths(sutton_cliff, [0.005, 0.01, 0.1, 0.2])["SARSA"] == [13, 15, 15, 17]
    mb = rl.MaxBoltzmann(0.6, 15.0)
    assert figures.path_steps(thesis_cliff, figures.behaviour_values(thesis_cliff, mb, gamma=0.99)) == 25
    calm = rl.problems.load("thesis-cliff", slip=None)
    assert figures.path_steps(calm, figures.behaviour_values(calm, mb, gamma=0.99)) == 23
    assert figures.path_steps(sutton_cliff, figures.behaviour_values(sutton_cliff, mb, gamma=1.0)) == 13


def test_sarsa_fixed_point_is_the_value_of_its_own_epsilon_greedy_policy(sutton_cliff):
    explore = rl.EpsilonGreedy(0.1)
    Q = figures.behaviour_values(sutton_cliff, explore, gamma=1.0)
    pi = figures.soft_policy(Q, explore)
    np.testing.assert_allclose(pi.sum(axis=1), 1.0)
    V = rl.policy_evaluation(sutton_cliff, pi, gamma=1.0, residual=1e-11).V
    np.testing.assert_allclose((pi * Q).sum(axis=1)[~sutton_cliff.terminal], V[~sutton_cliff.terminal], atol=1e-6)


def test_soft_policy_of_each_strategy():
    Q = np.array([[0.0, -1.0, -100.0, 0.0]])
    np.testing.assert_allclose(figures.soft_policy(Q), [[0.5, 0.0, 0.0, 0.5]])
    np.testing.assert_allclose(figures.soft_policy(Q, rl.EpsilonGreedy(0.2)), [[0.45, 0.05, 0.05, 0.45]])
    w = np.exp(np.array([0.0, -1.0, -100.0, 0.0]) / 15.0)
    want = 0.4 * np.array([0.5, 0, 0, 0.5]) + 0.6 * w / w.sum()
    np.testing.assert_allclose(figures.soft_policy(Q, rl.MaxBoltzmann(0.6, 15.0)), [want])
    with pytest.raises(ValueError, match="explore must be"):
        figures.soft_policy(Q, rl.Boltzmann(1.0))


# -- records: falls --------------------------------------------------------------------------------
def _result(steps, reward, truncated=None):
    steps = np.array([steps], dtype=np.int64)
    reward = np.array([reward], dtype=np.float64)
    truncated = np.zeros_like(steps, dtype=bool) if truncated is None else np.array([truncated])
    zeros = np.zeros(steps.shape)
    return RunResult(steps, reward, zeros, zeros, truncated, np.zeros((1, 1, 1)))


def test_falls_are_read_off_the_records(thesis_cliff, sutton_cliff):
    # the thesis's cliff: the goal after 23 steps (-22 + 1), the abyss at step 5 (-4 - 100), cut at 50
    res = _result([23, 5, 50], [-21.0, -104.0, -50.0], [False, False, True])
    np.testing.assert_array_equal(figures.falls(thesis_cliff, res), [[0, 1, 0]])
    # Sutton & Barto's: no fall (13 steps), two falls (2 + 2 + 13 steps), cut at 30 with one fall
    res = _result([13, 17, 30], [-13.0, -13.0 - 2 * 99 - 2, -30.0 - 99], [False, False, True])
    np.testing.assert_array_equal(figures.falls(sutton_cliff, res), [[0, 2, 1]])


def test_falls_match_a_run(greedy_thesis, thesis_cliff):
    res = greedy_thesis.comparison["Q-learning"]
    f = figures.falls(thesis_cliff, res)
    assert set(np.unique(f)) <= {0.0, 1.0}
    # every episode either ends in the goal (-1 a step, +1 at the goal) or in the abyss (-100 instead)
    goal = res.reward == 2 - res.steps
    abyss = res.reward == -99 - res.steps
    assert np.all(goal ^ abyss) and np.array_equal(f == 1, abyss)
    assert 0.3 < f[:, -100:].mean() < 0.6


# -- the toy and the code difference ------------------------------------------------------------
def test_toy_episode_gives_the_hand_computed_updates():
    sarsa = rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.2))
    q = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.2))
    assert figures.toy_episode(sarsa)[1] == [(0, 1, -1.0, -11.0), (1, 2, -20.0, -60.0), (3, 0, -3.0, -2.5)]
    assert figures.toy_episode(q)[1] == [(1, 2, -20.0, -60.0), (3, 0, -3.0, -2.5)]
    draws = np.random.default_rng(figures.TOY_SEED).random(4)
    assert draws[0] >= 0.2 and draws[1] >= 0.2 and draws[2] < 0.2 and int(draws[3] * 4) == 2


def test_the_two_learners_differ_in_their_target_line():
    diff = figures.onestep_difference()
    changed = [line for line in diff if line[:1] in "+-" and line[:3] not in ("+++", "---")]
    assert "-    return r + learner.gamma * Q[s2][a2]" in changed
    assert "+    return r + learner.gamma * max_value(Q[s2])" in changed
    assert {"-Sarsa.TARGET_READS_NEXT_ACTION = True", "+QLearning.TARGET_READS_NEXT_ACTION = False"} <= set(changed)
    # Nothing else but the two functions' names and docstrings.
    assert len(changed) == 8, changed


def test_a_one_step_learner_needs_a_target_or_an_update():
    from rlbook.agents.onestep import OneStepLearner, one_step_episode

    class Targetless(OneStepLearner):
        pass

    with pytest.raises(TypeError, match="needs target or update"):
        rl.register(episode=one_step_episode, kernel=None)(Targetless)


# -- the exercise's checks ----------------------------------------------------------------------------
def sarsa_solution(Q, s, a, r, s2, a2, done, alpha, gamma):
    target = r if done else r + gamma * Q[s2][a2]
    return Q[s][a] + alpha * (target - Q[s][a])


def q_solution(Q, s, a, r, s2, a2, done, alpha, gamma):
    target = r if done else r + gamma * max(Q[s2])
    return Q[s][a] + alpha * (target - Q[s][a])


def sarsa_with_max(Q, s, a, r, s2, a2, done, alpha, gamma):  # SARSA bootstrapping from the max
    return q_solution(Q, s, a, r, s2, a2, done, alpha, gamma)


def q_with_next_action(Q, s, a, r, s2, a2, done, alpha, gamma):  # Q-learning using the action taken next
    return sarsa_solution(Q, s, a, r, s2, a2, done, alpha, gamma)


def terminal_without_alpha(Q, s, a, r, s2, a2, done, alpha, gamma):  # Q(s, a) = r at the end
    return r if done else sarsa_solution(Q, s, a, r, s2, a2, done, alpha, gamma)


def fall_as_terminal(Q, s, a, r, s2, a2, done, alpha, gamma):  # Sutton & Barto's fall taken as the end
    return sarsa_solution(Q, s, a, r, s2, a2, done or r == -100.0, alpha, gamma)


def verdict(fn, *args):
    report = fn(*args, quiet=True)
    return report.passed, report.text()


def test_update_checks_accept_the_solutions_in_either_form():
    assert verdict(check.sarsa_update, sarsa_solution)[0]
    assert verdict(check.q_learning_update, q_solution)[0]

    def weighted(Q, s, a, r, s2, a2, done, alpha, gamma):
        target = r if done else r + gamma * Q[s2][a2]
        return (1 - alpha) * Q[s][a] + alpha * target

    assert verdict(check.sarsa_update, weighted)[0]


def test_sarsa_check_names_the_mistakes():
    ok, text = verdict(check.sarsa_update, sarsa_with_max)
    assert not ok and "a step after which the agent explores (0/2)" in text
    assert "SARSA's target uses Q(s2, a2)" in text and "not the max over s2" in text
    ok, text = verdict(check.sarsa_update, terminal_without_alpha)
    assert not ok and "Q still moves only alpha of the way" in text
    ok, text = verdict(check.sarsa_update, fall_as_terminal)
    assert not ok and "falling off Sutton & Barto's cliff does not end the episode" in text
    assert "PASS  a step into the abyss or the goal (terminal)" in text  # only the fall criterion fails


def test_q_learning_check_names_the_mistakes():
    ok, text = verdict(check.q_learning_update, q_with_next_action)
    assert not ok and "Q-learning's target uses max_b Q(s2, b)" in text
    assert "PASS  a step whose next action is the greedy one" in text  # a greedy a2 hides the mistake
    ok, text = verdict(check.q_learning_update, terminal_without_alpha)
    assert not ok and "Q still moves only alpha of the way" in text


def test_run_check_compares_seed_for_seed():
    assert verdict(check.on_off_episodes, sarsa_solution, q_solution)[0]
    ok, text = verdict(check.on_off_episodes, sarsa_with_max, q_with_next_action)  # the two swapped
    assert not ok and "FAIL  SARSA with your update" in text and "FAIL  Q-learning with your update" in text
    assert "expected" in text and "run the update checks above first" in text
    ok, text = verdict(check.on_off_episodes, sarsa_solution, terminal_without_alpha)
    assert not ok and "PASS  SARSA with your update" in text and "FAIL  Q-learning with your update" in text


def test_stubs_get_a_failing_verdict_not_an_error():
    def stub(*args):
        raise NotImplementedError("write your code here")

    for fn, args in (
        (check.sarsa_update, (stub,)),
        (check.q_learning_update, (stub,)),
        (check.on_off_episodes, (stub, stub)),
    ):
        ok, text = verdict(fn, *args)
        assert not ok and "not written yet" in text and "Traceback" not in text


def test_hidden_cases_pass_when_grading(monkeypatch):
    monkeypatch.setenv("RLBOOK_GRADING", "1")
    for fn, args in (
        (check.sarsa_update, (sarsa_solution,)),
        (check.q_learning_update, (q_solution,)),
        (check.on_off_episodes, (sarsa_solution, q_solution)),
    ):
        report = fn(*args, quiet=True)
        assert report.passed and report.hidden == 0, report.text()


def test_student_learners_learn_like_the_library(thesis_cliff):
    YourSarsa, YourQ = check.student_learners(sarsa_solution, q_solution)
    explore = rl.EpsilonGreedy(0.1)
    for mine, ref in ((YourSarsa, rl.Sarsa), (YourQ, rl.QLearning)):
        a = rl.run(thesis_cliff, mine(alpha=0.2, gamma=0.99, explore=explore), episodes=5, seed=3, backend="reference")
        b = rl.run(thesis_cliff, ref(alpha=0.2, gamma=0.99, explore=explore), episodes=5, seed=3, backend="reference")
        np.testing.assert_array_equal(a.steps, b.steps)
        np.testing.assert_array_equal(a.Q, b.Q)


# -- the live panels -----------------------------------------------------------------------------
def panel_view(panel):
    fig = panel.figure
    reward_ax = fig.axes[0]
    return {
        "curves": np.concatenate([line.get_ydata() for line in reward_ax.lines]),
        "falls": np.concatenate([line.get_ydata() for line in fig.axes[1].lines]),
        "heat": np.concatenate([np.ma.filled(ax.images[1].get_array(), np.nan).ravel() for ax in fig.axes[2:4]]),
        "status": panel.status.value,
    }


def _changed(before, after):
    return {
        k
        for k in before
        if (
            before[k] != after[k]
            if isinstance(before[k], str)
            else not np.array_equal(before[k], after[k], equal_nan=True)
        )
    }


@pytest.mark.parametrize(
    "strategy, slider, value",
    [
        ("epsilon-greedy", "epsilon", 0.3),
        ("epsilon-greedy", "alpha", 0.6),
        ("max-boltzmann", "epsilon", 0.2),
        ("max-boltzmann", "T", 3.0),
        ("max-boltzmann", "alpha", 0.2),
    ],
)
def test_every_slider_changes_the_curves_the_values_and_the_status(sutton_cliff, strategy, slider, value):
    panel = widgets.on_off_panel(sutton_cliff, strategy=strategy, episodes=60, runs=3)
    assert panel.error is None
    before = panel_view(panel)
    panel.controls[slider].value = value  # what a user's slider move does
    assert panel.error is None and panel.values()[slider] == value
    assert {"curves", "falls", "heat", "status"} <= _changed(before, panel_view(panel))
    assert panel.timings["compute"] > 0 and panel.timings["draw"] > 0


def test_panel_runs_the_library_comparison_and_shows_the_dp_path(sutton_cliff):
    panel = widgets.on_off_panel(sutton_cliff, episodes=60, runs=3)
    panel.update(epsilon=0.2)
    cmp = figures.on_off_comparison(sutton_cliff, rl.EpsilonGreedy(0.2), episodes=60, runs=3, seed=0)
    for name in ("SARSA", "Q-learning"):
        np.testing.assert_array_equal(panel.data["comparison"][name].Q, cmp[name].Q)
    assert len(panel.data["SARSA"]["expected"]) - 1 == 17  # eq. 5.1 at epsilon 0.2: the top row
    assert len(panel.data["Q-learning"]["expected"]) - 1 == 13
    assert "expected (DP): 17 steps" in panel.status.value
    assert set(panel.controls) == {"epsilon", "alpha"}
    assert set(widgets.on_off_panel(sutton_cliff, strategy="max-boltzmann", episodes=20, runs=2).controls) == {
        "epsilon",
        "alpha",
        "T",
    }
    with pytest.raises(ValueError, match="strategy must be one of"):
        widgets.on_off_panel(sutton_cliff, strategy="softmax")


def test_panel_has_a_static_picture_and_labelled_axes(thesis_cliff):
    panel = widgets.on_off_panel(thesis_cliff, episodes=40, runs=2)
    bundle = panel._repr_mimebundle_()
    assert bundle["image/png"] and "live panel" in bundle["text/plain"]
    axes = panel.figure.axes
    assert axes[0].get_ylabel() == "reward per episode" and axes[1].get_xlabel() == "episode"
    assert axes[-1].get_ylabel() == "max_a Q(s, a) of run 0"  # the shared colour bar


def test_slider_benchmarks_are_declared():
    from rlbook.widgets import ch5

    assert ch5.SLIDER_BENCHMARKS and all(callable(make) and changes for make, changes in ch5.SLIDER_BENCHMARKS.values())


# -- the figure recipes ----------------------------------------------------------------------------
def test_recipes_are_registered_and_draw(mb_thesis, greedy_thesis):
    for number in ("5.1", "5.2", "5.3"):
        assert number in figures.FIGURES
    fig = figures.fig_5_1(greedy_thesis)
    assert fig.axes[1].get_ylabel() == "runs (of 10)"
    fig = figures.fig_5_2(greedy_thesis)
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert "falls per episode (mean of runs)" in labels and "total value updates so far" in labels
    assert any("trailing mean over 20 episodes" in (leg.get_title().get_text()) for leg in fig.legends)
    small = figures.cliff_experiment(
        rl.problems.load("sutton-cliff"), rl.MaxBoltzmann(0.6, 15.0), episodes=40, runs=3, every=20
    )
    fig = figures.fig_5_3(small)
    assert fig.axes[5].get_ylabel() == "share of the 3 runs"


def test_path_labels(thesis_cliff, sutton_cliff):
    assert figures.path_label(thesis_cliff, 23) == "23 steps (the edge)"
    assert figures.path_label(thesis_cliff, 25) == "25 steps (1 row up)"
    assert figures.path_label(thesis_cliff, 27) == "27 steps (the top row)"
    assert figures.path_label(thesis_cliff, 29) == "29 steps (a detour)"
    assert figures.path_label(sutton_cliff, -1) == "no path to the goal"


# -- findings and verdicts (figures/replication.py) ----------------------------------------------
def _levels(rows):
    return [r.verdict.level for r in rows]


def _swapped(exp):
    """The same experiment with the two learners' records swapped: every claim about who does what
    should now fail."""
    from rlbook.results import Comparison

    cmp = Comparison({"SARSA": exp.comparison["Q-learning"], "Q-learning": exp.comparison["SARSA"]})
    falls = {"SARSA": exp.falls["Q-learning"], "Q-learning": exp.falls["SARSA"]}
    optimal = {"SARSA": exp.optimal["Q-learning"], "Q-learning": exp.optimal["SARSA"]} if exp.optimal else {}
    return figures.CliffExperiment(exp.world, exp.explore, exp.alpha, exp.gamma, cmp, falls, exp.checkpoints, optimal)


def test_cliff_studies_are_registered_at_the_thesis_scale():
    for number, episodes in (("5.1", 2000), ("5.2", 2000), ("5.3", 400)):
        study = figures.replication.study_of(number)
        assert study.thesis_scale == {"runs": 50, "episodes": episodes}
        assert study.reading
    assert figures.replication.study_of("5.1").experiment is figures.cliff_experiment
    assert figures.replication.study_of("5.3").experiment is figures.max_boltzmann_cliff


def test_epsilon_greedy_verdicts_at_the_thesis_scale_and_with_the_learners_swapped():
    from rlbook.figures.replication import KINDS, Compared, Exact

    exp = figures.replication.study_of("5.2").run()  # 50 runs x 2,000 episodes: well under a second
    paths, reward = figures.evaluate("5.1", exp), figures.evaluate("5.2", exp)
    assert _levels(paths) == ["yes", "yes", "yes"]
    assert _levels(reward) == ["yes", "yes", "yes", "yes"]
    assert [r.kind for r in paths] == ["thesis", "thesis", "course"]  # the fixed point is the course's addition
    assert all(r.kind == "thesis" for r in reward) and all(r.kind in KINDS for r in paths + reward)
    # the comparisons carry their Welch interval over the 50 runs; the rest their numbers
    for row in (paths[0], paths[1], reward[0], reward[3]):
        (e,) = row.evidence
        assert isinstance(e, Compared) and e.difference.n_a == e.difference.n_b == 50 and e.level == "yes"
    assert isinstance(paths[2].evidence[0], Exact) and isinstance(reward[1].evidence[0], Exact)
    assert reward[0].evidence[0].difference.low > 0  # SARSA's total reward is higher, the interval says so
    assert "50 of 50 runs" in paths[0].measured and "-85,944" in reward[0].measured
    bad_paths, bad_reward = figures.evaluate("5.1", _swapped(exp)), figures.evaluate("5.2", _swapped(exp))
    assert _levels(bad_paths)[:2] == ["no", "no"]
    assert bad_reward[0].verdict.level == "no" and bad_reward[3].verdict.level == "no"
    table = figures.verdicts("5.2", exp)  # a chapter's own data: a preview, never a verdict
    assert "**Preview**" in table.caption() and "50 runs x 2,000 episodes" in table.caption()


def _with_sarsa_reward(exp, change):
    """``exp`` with hand-made rewards: Q-learning's runs total 0, 1, ..., runs - 1 and SARSA's
    the same plus ``change`` (one number per run)."""
    import dataclasses

    from rlbook.results import Comparison

    q, sarsa = exp.comparison["Q-learning"], exp.comparison["SARSA"]
    base = np.zeros(q.reward.shape)
    base[:, 0] = np.arange(q.runs)
    made = base.copy()
    made[:, 0] += change
    cmp = Comparison(
        {"SARSA": dataclasses.replace(sarsa, reward=made), "Q-learning": dataclasses.replace(q, reward=base)}
    )
    return figures.CliffExperiment(exp.world, exp.explore, exp.alpha, exp.gamma, cmp, exp.falls)


def test_the_online_reward_verdict_follows_the_rule(greedy_thesis):
    runs = greedy_thesis.runs
    spread = np.linspace(-1.0, 1.0, runs)
    # totals 0..9 give a standard error near 1: a gap of 10 excludes 0, one of 0.5 does not
    ahead = figures.evaluate("5.2", _with_sarsa_reward(greedy_thesis, 10.0 + spread))[0]
    behind = figures.evaluate("5.2", _with_sarsa_reward(greedy_thesis, -10.0 + spread))[0]
    level = figures.evaluate("5.2", _with_sarsa_reward(greedy_thesis, 0.5 + spread))[0]
    assert ahead.verdict.level == "yes" and ahead.evidence[0].difference.low > 0
    assert behind.verdict.level == "no" and behind.evidence[0].difference.high < 0
    assert level.verdict.level == "not shown"
    assert level.evidence[0].difference.low < 0 < level.evidence[0].difference.high
    assert "not shown at this scale" in str(level.verdict)


def test_max_boltzmann_verdicts_follow_the_numbers():
    from rlbook.figures.replication import Compared

    exp = figures.max_boltzmann_cliff(runs=20, episodes=400, every=50)
    rows = figures.evaluate("5.3", exp)
    assert _levels(rows)[:2] == ["yes", "yes"]  # Q-learning's policy converges first and it earns more
    assert rows[3].verdict.level == "no"  # it keeps falling on the thesis's cliff
    assert len(rows[2].evidence) == 2 and all(isinstance(e, Compared) for e in rows[2].evidence)  # first, last 100
    swapped = figures.evaluate("5.3", _swapped(exp))
    assert swapped[0].verdict.level == "no" and swapped[1].verdict.level == "no"
    # at a tiny scale nothing converges: the verdicts say so rather than crash
    tiny = figures.replication.study_of("5.3").run(runs=2, episodes=20)
    assert tiny.checkpoints[-1] == 20 and figures.evaluate("5.3", tiny)[0].verdict.level != "yes"
    assert "2 runs x 20 episodes" in figures.verdicts("5.3", tiny).caption()


def test_the_chapter_shows_the_stored_verdicts():
    for number in ("5.1", "5.2", "5.3"):
        table = figures.verdicts(number)
        assert "Judged at the thesis's scale (50 runs x" in table.caption()
        assert all(isinstance(r, dict) and r["kind"] in ("thesis", "course") for r in table.rows)
    rows = figures.verdicts("5.1").rows
    course = [line for line in figures.verdicts("5.1").markdown().splitlines() if line.startswith("| SARSA's path")]
    assert rows[2]["kind"] == "course" and course and "**holds**" in course[0] and "reproduced" not in course[0]
    assert figures.verdicts("5.2").rows[0]["evidence"][0]["type"] == "difference"
