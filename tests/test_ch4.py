"""Chapter 4 (exploration): the findings the chapter reproduces, as seeded tests where they are
robust; the exercise checks accept the solutions and reject the named wrong answers; the live
panels follow their sliders; the figure recipes draw what they promise."""

import math
from pathlib import Path

import matplotlib
import nbformat
import numpy as np
import pytest

import rlbook as rl
from rlbook import check, figures, widgets

ROOT = Path(__file__).resolve().parent.parent


# -- the readings and the small computations -----------------------------------------------------
def test_chapter_world_reads_the_goal_as_100_and_keeps_the_rest_standard():
    maze = figures.ch4_world()
    assert maze.rewards.goal == figures.CH4_GOAL == 100.0
    assert maze.rewards.step == maze.rewards.wall == -1.0
    assert figures.ch4_world(goal=None).rewards.goal == 1.0  # the library's literal reading
    assert figures.ch4_world("hidden-goal", goal=None).rewards.goal == 100.0


def test_expected_steps_by_dynamic_programming():
    maze = figures.ch4_world()
    steps = figures.expected_steps(maze)
    assert len(maze.shortest_path()) - 1 == 21 < steps["fastest"] < 25  # slips cost a little
    assert 3000 < steps["random"] < 3400  # a random walk, the closed pocket left out


def test_hidden_goal_paths_and_their_rewards():
    world = figures.ch4_world("hidden-goal")
    paths = figures.hidden_goal_paths(world)
    assert world.kind_of(paths["optimal"][-1]) == "G" and world.kind_of(paths["without G"][-1]) == "g"
    assert figures.path_reward(world, paths["optimal"]) == 76.0  # 100 - 2 x 10 - 4 steps
    assert figures.path_reward(world, paths["without G"]) == -6.0


def test_boltzmann_probabilities_depend_only_on_the_gaps():
    row = [-1.0, -3.0, -1.0, -6.0]
    p = figures.boltzmann_probabilities(row, 1.0)
    np.testing.assert_allclose(p, [0.466837, 0.063180, 0.466837, 0.003146], atol=1e-6)
    np.testing.assert_allclose(figures.boltzmann_probabilities(np.array(row) - 100.0, 1.0), p, rtol=1e-12)
    np.testing.assert_array_equal(figures.boltzmann_probabilities(row, 1e-3), [0.5, 0.0, 0.5, 0.0])


# -- robust findings, seeded ----------------------------------------------------------------------
def test_an_interior_epsilon_is_best_on_the_maze_and_greedy_runs_are_erratic():
    sweep = figures.epsilon_sweep((0.0, 0.01, 0.1, 0.5), episodes=1000, runs=30)
    total = sweep.total("steps")[0]
    assert sweep.best("steps") == 0.01  # not greedy, not the exploring end
    assert total[1] < total[0] and total[1] < total[2] < total[3]
    spread = sweep.spread("steps")
    assert spread[0] > 2.5 * spread[2]  # tiny epsilon: the runs differ much more
    final = sweep.final("steps")[0]
    assert final[0] > final[1] + 1.0  # greedy keeps a poorer route


def test_with_the_goal_read_as_1_greedy_is_best():
    sweep = figures.epsilon_sweep((0.0, 0.01, 0.1), episodes=1000, runs=20, goal=1.0)
    assert sweep.best("steps") == 0.0


def test_on_the_hidden_goal_a_balanced_T_finds_the_goal_in_most_runs_and_a_tiny_T_in_few():
    world = figures.ch4_world("hidden-goal")
    sweep = figures.hidden_goal_sweep((0.1, 10.0, 100.0), episodes=500, runs=20)
    learned = {T: figures.exploits_goal(r, world).mean() for T, r in zip(sweep.values, sweep.results)}
    assert learned[10.0] >= 0.9 and learned[0.1] <= 0.1
    reward = dict(zip(sweep.values, sweep.final("reward")[0]))
    assert reward[10.0] > 70.0  # uses the goal (+76 is optimal)
    assert learned[100.0] >= 0.9 and reward[100.0] < 0.0  # knows the way, but keeps wandering


def test_max_boltzmann_beats_plain_boltzmann_and_epsilon_greedy_at_the_thesis_settings():
    agents = {
        "eps": rl.EpsilonGreedy(0.5),
        "B10": rl.Boltzmann(10.0),
        "B15": rl.Boltzmann(15.0),
        "MB": rl.MaxBoltzmann(0.6, 15.0),
    }
    for seed in (0, 1):
        cmp = figures.max_boltzmann_comparison(agents, episodes=500, runs=10, seed=seed)
        total = {n: r.reward.sum(axis=1).mean() for n, r in cmp.items()}
        assert total["MB"] > max(total["eps"], total["B10"], total["B15"])


def test_directed_exploration_on_the_tougher_hidden_goal():
    hard = figures.ch4_world("hidden-goal-hard", goal=None)
    agents = {
        "freq600": rl.FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=600),
        "freq400": rl.FrequencyBased(c=5.0, gamma_exp=0.9, explore_episodes=400),
        "err1": rl.ErrorBased(c=1.0, gamma_exp=0.9, explore_episodes=400),
        "err5": rl.ErrorBased(c=5.0, gamma_exp=0.9, explore_episodes=400),
    }
    cmp = figures.directed_comparison(agents, episodes=800, runs=8)
    assert figures.exploits_goal(cmp["freq600"], hard).all()  # explored long enough
    assert not figures.exploits_goal(cmp["freq400"], hard).any()  # switched too early
    assert not figures.found_goal(cmp["err1"]).any()  # painful way: error-based never goes there
    assert np.array_equal(cmp["err1"].steps, cmp["err5"].steps)  # c cannot matter under this switch
    sudden = cmp["freq600"].reward.mean(axis=0)
    assert sudden[590:600].max() < 0 < 55 < sudden[605:615].min()  # converges when exploring stops


def test_strong_annealing_of_the_learning_rate_is_slower_than_a_constant_one():
    cmp = figures.annealing_comparison((0.6, 1.0), episodes=300, runs=10)
    total = {n: r.steps.sum(axis=1).mean() for n, r in cmp.items()}
    assert total["α=1/n^1"] > 1.5 * total["constant α=0.2"]


# -- the exercise checks ---------------------------------------------------------------------------
def solution_functions():
    namespace = {"np": np, "rl": rl, "math": math}
    nb = nbformat.read(ROOT / "solutions" / "04-exploration.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and "### BEGIN SOLUTION" in cell.source:
            exec(cell.source, namespace)
    return namespace


EX4 = solution_functions()


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


def test_greedy_check_accepts_the_solution_and_names_the_tie_mistakes():
    assert verdict(check.greedy_choice, EX4["my_greedy"])[0]

    def first_index(q, rng):  # ties broken by argmax
        return int(np.argmax(q))

    def draws_always(q, rng):  # a draw even without a tie
        u = rng.random()
        tied = [a for a in range(len(q)) if q[a] == max(q)]
        return tied[int(u * len(tied))]

    def integers_among_ties(q, rng):
        tied = [a for a in range(len(q)) if q[a] == max(q)]
        return tied[0] if len(tied) == 1 else tied[int(rng.integers(len(tied)))]

    ok, text = verdict(check.greedy_choice, first_index)
    assert not ok and "first of the tied actions (argmax)" in text
    ok, text = verdict(check.greedy_choice, draws_always)
    assert not ok and "draw only on a tie" in text
    ok, text = verdict(check.greedy_choice, integers_among_ties)
    assert not ok and "rng.integers or rng.choice" in text


def test_epsilon_greedy_check_names_its_mistakes():
    assert verdict(check.epsilon_greedy_choice, EX4["my_epsilon_greedy"])[0]
    greedy = EX4["my_greedy"]

    def excludes_greedy(q, epsilon, rng):  # the random branch leaves the greedy action out
        if rng.random() < epsilon:
            best = int(np.argmax(q))
            others = [a for a in range(len(q)) if a != best]
            return others[int(rng.random() * len(others))]
        return greedy(q, rng)

    def two_draws(q, epsilon, rng):  # draws the random action before testing u < epsilon
        u, random_action = rng.random(), int(rng.random() * len(q))
        return random_action if u < epsilon else greedy(q, rng)

    def argmax_branch(q, epsilon, rng):
        if rng.random() < epsilon:
            return int(rng.random() * len(q))
        return int(np.argmax(q))

    ok, text = verdict(check.epsilon_greedy_choice, excludes_greedy)
    assert not ok and "leaves out the greedy action" in text
    ok, text = verdict(check.epsilon_greedy_choice, two_draws)
    assert not ok and "before you know whether to explore" in text
    ok, text = verdict(check.epsilon_greedy_choice, argmax_branch)
    assert not ok and "argmax" in text


def test_boltzmann_check_names_overflow_and_other_mistakes():
    assert verdict(check.boltzmann_choice, EX4["my_boltzmann"])[0]

    def without_max(q, T, rng):  # exp(Q/T) overflows at small T
        w = [math.exp(x / T) for x in q]
        u, acc = rng.random() * sum(w), 0.0
        for a, x in enumerate(w):
            acc += x
            if u < acc:
                return a
        return len(q) - 1

    def numpy_without_max(q, T, rng):  # inf / inf = nan: never a valid choice
        w = np.exp(np.asarray(q) / T)
        return int(np.searchsorted(np.cumsum(w / w.sum()), rng.random(), side="right"))

    def favours_low_values(q, T, rng):
        return EX4["my_boltzmann"](-np.asarray(q), T, rng)

    ok, text = verdict(check.boltzmann_choice, without_max)
    assert not ok and "OverflowError" in text and "subtract the largest Q first" in text and "Traceback" not in text
    with np.errstate(all="ignore"):
        ok, text = verdict(check.boltzmann_choice, numpy_without_max)
    assert not ok and "exp((Q - max Q) / T)" in text
    ok, text = verdict(check.boltzmann_choice, favours_low_values)
    assert not ok and "favour the lowest values" in text


def test_frequency_update_check_names_a_learning_rate_and_the_count_order():
    assert verdict(check.frequency_update, EX4["my_frequency_update"])[0]

    def with_learning_rate(Q_exp, count, s, a, s2, c, gamma_exp):  # Q_exp learnt with a learning rate
        count[s, a] += 1
        Q_exp[s, a] += 0.5 * (-count[s, a] / c + gamma_exp * Q_exp[s2].max() - Q_exp[s, a])

    def counts_after(Q_exp, count, s, a, s2, c, gamma_exp):  # the reward uses the old count
        Q_exp[s, a] = -count[s, a] / c + gamma_exp * Q_exp[s2].max()
        count[s, a] += 1

    def same_action(Q_exp, count, s, a, s2, c, gamma_exp):  # Q_exp[s2, a] instead of the max
        count[s, a] += 1
        Q_exp[s, a] = -count[s, a] / c + gamma_exp * Q_exp[s2, a]

    ok, text = verdict(check.frequency_update, with_learning_rate)
    assert not ok and "no learning rate" in text
    ok, text = verdict(check.frequency_update, counts_after)
    assert not ok and "count this execution first" in text
    ok, text = verdict(check.frequency_update, same_action)
    assert not ok and "not the same action's" in text


@pytest.mark.parametrize(
    "fn", [check.greedy_choice, check.epsilon_greedy_choice, check.boltzmann_choice, check.frequency_update]
)
def test_a_stub_gets_a_failing_verdict_not_an_error(fn):
    def stub(*args):
        raise NotImplementedError("write your code here")

    ok, text = verdict(fn, stub)
    assert not ok and "not written yet" in text and "Traceback" not in text


# -- the live panels --------------------------------------------------------------------------------
def line_data(panel, ax=0, line=0):
    return np.array(panel.figure.axes[ax].lines[line].get_ydata(), dtype=float)


def test_epsilon_panel_follows_epsilon_and_the_goal_reading():
    sweep = figures.epsilon_sweep((0.0, 0.05, 0.2), episodes=200, runs=4)
    panel = widgets.epsilon_panel(episodes=100, runs=4, sweeps={100.0: sweep})
    before, status = line_data(panel), panel.status.value
    heat = panel.figure.axes[1].images[1]
    values = heat.get_array().copy()
    panel.controls["epsilon"].value = 0.3
    assert panel.data["epsilon"] == 0.3 and not np.allclose(line_data(panel), before)
    assert panel.status.value != status and "ε = 0.3" in panel.status.value
    assert not np.ma.allclose(heat.get_array(), values)
    marker = [ln for ln in panel.figure.axes[2].lines if list(ln.get_xdata()) == [0.3, 0.3]]
    assert marker  # the sweep panel's marker moved to the slider's epsilon
    greedy = line_data(panel, line=1)
    panel.controls["goal"].value = 1.0
    assert not np.allclose(line_data(panel, line=1), greedy) and "goal reward 1:" in panel.status.value
    assert panel.timings["compute"] > 0 and panel.timings["draw"] > 0 and panel.error is None


def test_boltzmann_panel_follows_the_temperature():
    panel = widgets.boltzmann_panel(T=10.0, episodes=150, runs=4)
    before, status = line_data(panel), panel.status.value
    arrows = np.ravel(panel.figure.axes[1].collections[-1].U).copy()
    panel.controls["T"].value = 0.1
    assert not np.allclose(line_data(panel), before) and panel.status.value != status
    assert "0 learned to go there" in panel.status.value
    assert not np.allclose(np.ravel(panel.figure.axes[1].collections[-1].U), arrows)


def test_max_boltzmann_panel_follows_both_sliders():
    panel = widgets.max_boltzmann_panel(episodes=100, runs=3)
    mb = line_data(panel)
    panel.update(epsilon=0.9)
    assert not np.allclose(line_data(panel), mb)
    mb, boltzmann = line_data(panel), line_data(panel, line=1)
    panel.update(T=3.0)
    assert not np.allclose(line_data(panel), mb) and not np.allclose(line_data(panel, line=1), boltzmann)
    assert "T = 3" in panel.status.value


def test_slider_benchmarks_are_declared():
    assert len(widgets.ch4.SLIDER_BENCHMARKS) == 5
    for make, changes in widgets.ch4.SLIDER_BENCHMARKS.values():
        assert callable(make) and changes


# -- the recipes --------------------------------------------------------------------------------------
def test_every_chapter_4_figure_has_a_recipe():
    assert {f"4.{k}" for k in range(1, 12)} <= set(figures.FIGURES)
    assert figures.FIGURES["4.11"] is figures.fig_4_11


def test_recipes_draw_labelled_figures_from_small_experiments():
    sweep = figures.epsilon_sweep((0.0, 0.1, 0.3), episodes=60, runs=3)
    tsweep = figures.temperature_sweep((0.1, 1.0), episodes=60, runs=3)
    hsweep = figures.hidden_goal_sweep((1.0, 10.0), episodes=60, runs=3)
    mb = figures.max_boltzmann_comparison({"MB": rl.MaxBoltzmann(0.6, 15.0)}, episodes=60, runs=3)
    hard = figures.directed_comparison({"freq": rl.FrequencyBased(explore_episodes=20)}, episodes=60, runs=3)
    drawn = [
        figures.fig_4_1(),
        figures.fig_4_2(sweep),
        figures.fig_4_3(sweep, sweep),
        figures.fig_4_4(sweep, runs=3),
        figures.fig_4_5(),
        figures.fig_4_6(tsweep, sweep),
        figures.fig_4_7(),
        figures.fig_4_8(hsweep),
        figures.fig_4_9(mb),
        figures.fig_4_10(hard),
        figures.fig_switch_sensitivity({(k, g): {"exploits": 0.5} for k in (1, 2) for g in (0.5, 0.9)}),
    ]
    for fig in drawn:
        for ax in fig.axes:
            plotted = ax.get_visible() and len(ax.get_xticks()) and len(ax.get_yticks())
            if plotted and ax.get_label() != "<colorbar>":
                assert ax.get_xlabel() and ax.get_ylabel(), (fig.get_suptitle(), ax.get_title())
        matplotlib.pyplot.close(fig)


# -- the findings: verdicts follow the rule ----------------------------------------------------------
R = figures.replication


def levels(rows):
    return [r.verdict.level for r in rows]


def follow_the_rule(rows):
    """Every finding has a kind; a compared one carries its evidence and its verdict is the rule's."""
    for row in rows:
        assert row.kind in R.KINDS
        compared = [e for e in row.evidence if isinstance(e, R.Compared)]
        if compared:
            assert row.verdict.level == R.by_rule(*compared).level, row.finding
        for e in compared:
            assert e.difference.n_a >= 2 and e.difference.n_b >= 2 and e.episodes
        assert "at most 0" not in row.measured and "at least 100" not in row.measured


def test_every_chapter_4_figure_has_findings_and_its_study_takes_its_scale():
    for k in range(1, 12):
        study = R.study_of(f"4.{k}")
        assert study.findings.__module__ == "rlbook.figures.ch4"
    assert R.study_of("4.2") is R.study_of("4.4")
    assert R.study_of("4.3").thesis_scale == {"runs": 100, "episodes": 1000}


def test_exact_findings_need_no_experiment_and_carry_their_numbers():
    for number in ("4.1", "4.5", "4.7"):
        rows = R.evaluate(number)
        assert rows and all(isinstance(e, R.Exact) for r in rows for e in r.evidence)
        assert all(r.evidence for r in rows)
        table = R.verdicts(number)  # the store
        assert "exact (no sampling)" in table.caption().lower() and "replication store" in table.caption()
    assert levels(R.evaluate("4.5")) == ["yes", "no"]  # shift invariance: the sign of Q does not matter
    # our drawings of the lost maps: checks of the course's set-up, never tallied as reproduced
    for number in ("4.1", "4.7"):
        rows = R.evaluate(number)
        assert [r.kind for r in rows] == ["course"] and levels(rows) == ["yes"]


def fake_sweep(values, per_value_steps, episodes=100):
    """A Sweep with ``runs`` runs per value, each run's steps spread evenly over the episodes."""
    from types import SimpleNamespace

    results = []
    for totals in per_value_steps:
        totals = np.asarray(totals, dtype=np.float64)
        steps = np.repeat(totals[:, None] / episodes, episodes, axis=1)
        results.append(SimpleNamespace(steps=steps, reward=-steps, runs=len(totals)))
    return figures.Sweep("epsilon", tuple(values), tuple(results), "maze-15x15", episodes, len(totals), 0, 100.0)


NOISE = np.random.default_rng(0).normal(0, 1, 20)


def test_the_rule_on_constructed_epsilon_sweeps():
    values = (0.0, 0.01, 0.1, 0.5, 1.0)
    n = NOISE
    # the claims hold: an interior optimum, greedy erratic and slower at the end (its routes are longer)
    good = fake_sweep(values, [3000 + 600 * n, 2600 + 50 * n, 2550 + 50 * n, 2400 + 50 * n, 9e4 + n])
    rows = figures.epsilon_findings(figures.EpsilonStudy(good))
    follow_the_rule(rows)
    assert levels(rows) == ["yes", "yes", "yes", "yes"]  # ε = 0.5 is the cheapest, as the thesis says
    # they fail: greedy is cheapest and no more erratic, ε = 0.5 costs more than ε = 0.01
    bad = fake_sweep(values, [2000 + 50 * n, 2600 + 50 * n, 2700 + 50 * n, 2800 + 50 * n, 9e4 + n])
    rows = figures.epsilon_findings(bad)
    follow_the_rule(rows)
    assert levels(rows) == ["partly", "no", "not shown", "no"]  # a bare Sweep: no goal-1 rows
    assert "greedy is cheaper" in rows[0].verdict.why and "greedy (ε = 0)" in rows[1].verdict.why
    # the same numbers for greedy and ε = 0.01, shifted a little: the interval includes 0
    close = fake_sweep(values, [2600 + 50 * n, 2600 + 50 * n[::-1], 2700 + 50 * n, 2800 + 50 * n, 9e4 + n])
    assert levels(figures.epsilon_findings(close))[0] == "partly"
    assert "not shown" in figures.epsilon_findings(close)[0].verdict.why


def test_the_literal_reading_is_judged_as_a_thesis_finding_and_our_reading_as_a_course_check():
    values = (0.0, 0.01, 0.1, 0.5, 1.0)
    n = NOISE
    sweep = fake_sweep(values, [3000 + 600 * n, 2600 + 50 * n, 2550 + 50 * n, 2400 + 50 * n, 9e4 + n])
    literal = fake_sweep((0.0, 0.01, 0.1), [2000 + 50 * n, 2300 + 50 * n, 2500 + 50 * n])
    rows = figures.epsilon_findings(figures.EpsilonStudy(sweep, literal))
    follow_the_rule(rows)
    thesis_literal, check_reading = rows[-2], rows[-1]
    assert thesis_literal.kind == "thesis" and thesis_literal.verdict.level == "no"  # greedy wins under goal 1
    assert check_reading.kind == "course" and check_reading.verdict.level == "yes"
    table = R.VerdictTable([check_reading], "test").markdown().split("\n\n*")[0]  # the table without its caption
    assert "**holds**" in table and "reproduced" not in table


class FakeComparison:
    """A stand-in for rl.compare's result: named results with steps and reward (runs, episodes)."""

    def __init__(self, results):
        self.results = results

    def items(self):
        return self.results.items()

    def names(self):
        return list(self.results)


def fake_result(per_episode):
    from types import SimpleNamespace

    steps = np.asarray(per_episode, dtype=np.float64)
    return SimpleNamespace(steps=steps, reward=-steps, runs=steps.shape[0], episodes=steps.shape[1])


def large_maze(freq_before, freq_after, rivals, runs=10, episodes=500, eps=None):
    """Per-episode steps: frequency-based explores (``freq_before``) until its switch at 400; the
    rivals walk ``rivals[name]`` steps an episode; each run a little noise."""
    rng = np.random.default_rng(1)
    noise = lambda: rng.normal(0, 1, (runs, episodes))  # noqa: E731
    freq = np.where(np.arange(episodes) < 400, freq_before, freq_after) + noise()
    results = {"frequency K=400": fake_result(freq)}
    for name, level in rivals.items():
        results[name] = fake_result(level + noise())
    if eps is not None:
        results["ε-greedy ε=0.01"] = fake_result(eps + noise())
    return FakeComparison(results)


def test_the_rule_on_constructed_large_maze_comparisons():
    thesis = ("Boltzmann T=10", "Boltzmann T=30", "Max-Boltzmann ε=0.6 T=15")
    # frequency-based costs less in total and walks the shortest episodes after its switch
    cmp = large_maze(100, 20, dict.fromkeys(thesis, 90), eps=80)
    rows = figures.large_maze_findings(cmp)
    follow_the_rule(rows)
    assert levels(rows) == ["yes", "yes", "partly"]  # ε-greedy: cheaper in total, slower at the end
    assert rows[2].kind == "course" and "ε-greedy" in rows[2].verdict.why
    # one rival is cheaper in total (as Max-Boltzmann at the thesis's scale): partly, not reproduced
    rows = figures.large_maze_findings(large_maze(100, 20, {"Boltzmann T=10": 90, "Max-Boltzmann ε=0.6 T=15": 40}))
    assert levels(rows)[0] == "partly" and "the other way against Max-Boltzmann" in rows[0].verdict.why
    # every rival is cheaper and faster: no
    rows = figures.large_maze_findings(large_maze(100, 50, dict.fromkeys(thesis, 30)))
    assert levels(rows) == ["no", "no"]
    # the same numbers for everyone, up to noise: not shown at this scale
    rows = figures.large_maze_findings(large_maze(60, 60, dict.fromkeys(thesis, 60), runs=3))
    assert levels(rows) == ["not shown", "not shown"]
    # runs that end before the switch cannot show the convergence after it
    short = large_maze(100, 20, dict.fromkeys(thesis, 90), episodes=300)
    assert figures.large_maze_findings(short)[1].verdict.level == "not shown"


def test_the_rule_on_a_constructed_annealing_comparison():
    def cmp(levels_by_name):
        rng = np.random.default_rng(2)
        return FakeComparison({k: fake_result(v + rng.normal(0, 1, (8, 50))) for k, v in levels_by_name.items()})

    rows = figures.annealing_findings(cmp({"constant α=0.2": 50, "α=1/n^0.6": 40, "α=1/n^1": 120}))
    follow_the_rule(rows)
    assert levels(rows) == ["yes", "partly"] and "α=1/n^0.6 is cheaper" in rows[1].verdict.why
    rows = figures.annealing_findings(cmp({"constant α=0.2": 50, "α=1/n^0.8": 80, "α=1/n^1": 120}))
    assert levels(rows) == ["yes", "yes"]
    table = figures.annealing_verdicts(cmp({"constant α=0.2": 50, "α=1/n^1": 50}))
    assert table.judged == "preview" and "Preview" in table.caption() and "8 runs x 50 episodes" in table.caption()
    assert table.levels() == ["not shown", "not shown"]


def test_epsilon_study_at_a_tiny_scale_computes_a_preview():
    data = R.study_of("4.3").run(runs=2, episodes=20)
    assert (data.runs, data.episodes, data.literal.runs) == (2, 20, 2)
    table = R.verdicts("4.3", data)
    assert len(table.rows) == 6 and "2 runs x 20 episodes" in table.caption()
    assert "Preview" in table.caption() and "100 runs x 1,000 episodes" in table.caption()
    follow_the_rule(R.evaluate("4.3", data))
    # the recipes draw the study's bundle: fig 4.3 shows the goal-1 check dashed, with no bars from 2 runs
    fig = figures.fig_4_3(data)
    assert any("goal reward 1" in t.get_text() for t in fig.axes[0].get_legend().get_texts())
    assert "no bars: 2 runs are too few" in fig.get_suptitle()
    matplotlib.pyplot.close(fig)


def test_temperature_and_hidden_goal_studies_at_a_tiny_scale():
    data = R.study_of("4.6").run(runs=2, episodes=20)
    assert data.reference.episodes == 20 and data.literal.goal == 1.0
    rows = R.evaluate("4.6", data)
    assert len(rows) == 3
    follow_the_rule(rows)
    matplotlib.pyplot.close(figures.fig_4_6(data))
    hidden = R.study_of("4.8").run(runs=2, episodes=20)
    rows = R.evaluate("4.8", hidden)
    follow_the_rule(rows)
    # 20 episodes are too few to learn the hidden goal: no balanced agent earns more than the others
    assert rows[1].verdict.level != "yes" and "0 of 2" in rows[1].measured


def test_hidden_goal_verdicts_follow_the_numbers():
    sweep = figures.hidden_goal_sweep((0.1, 10.0, 30.0), episodes=300, runs=6)
    rows = figures.hidden_goal_findings(sweep)
    follow_the_rule(rows)
    assert levels(rows) == ["yes", "yes", "yes"]
    assert "T = 0.1 0 of 6" in rows[0].measured  # counts of runs, not "at most 0%"
    with pytest.raises(ValueError, match="must include temperatures"):
        figures.hidden_goal_findings(figures.hidden_goal_sweep((0.1, 10.0), episodes=20, runs=2))


def test_max_boltzmann_verdicts_follow_the_rule():
    cmp = R.study_of("4.9").run(runs=3, episodes=150)
    rows = figures.max_boltzmann_findings(cmp)
    follow_the_rule(rows)
    assert len(rows) == 3 and "3 runs x 150 episodes" in R.verdicts("4.9", cmp).caption()
    # without its best agents, Max-Boltzmann (only T = 15) must lose to a far better epsilon-greedy
    agents = {k: v for k, v in figures.MAX_BOLTZMANN_AGENTS.items() if k.endswith("T=15") or k.startswith("B")}
    agents["ε-greedy ε=0.01"] = rl.EpsilonGreedy(0.01)
    worse = figures.max_boltzmann_findings(figures.max_boltzmann_comparison(agents, runs=5, episodes=300))
    assert worse[0].verdict.level == "partly" and len(worse) == 2  # beats Boltzmann, not ε-greedy ε = 0.01
    assert [e.level for e in worse[0].evidence][-1] == "no"


def test_directed_verdicts_at_a_small_scale():
    cmp = R.study_of("4.10").run(runs=3, episodes=700)
    rows = figures.directed_findings(cmp)
    follow_the_rule(rows)
    assert levels(rows) == ["yes", "yes", "yes", "no", "yes"]
    assert rows[-1].kind == "course"  # c cannot matter: the course's reading of the switch
    assert "our minimum K is 600" in rows[1].verdict.why
    # too short to pass the K = 600 switch: nobody learns G, and the verdict says so
    short = figures.directed_findings(figures.directed_comparison(runs=2, episodes=500))
    assert short[1].verdict.level == "no" and "no frequency agent learns G" in short[1].verdict.why


def test_large_maze_verdicts_state_what_a_small_scale_cannot_measure():
    cmp = R.study_of("4.11").run(runs=2, episodes=3)
    rows = figures.large_maze_findings(cmp)
    follow_the_rule(rows)
    assert rows[1].verdict.level == "not shown" and "before the switch" in rows[1].verdict.why
    fig = figures.fig_4_11(cmp)  # no bands from 2 runs, and the title says why
    assert "no band: 2 runs are too few" in fig.get_suptitle()
    matplotlib.pyplot.close(fig)


def test_the_stored_verdicts_of_chapter_4_are_judged_at_the_thesis_scale():
    for number, scale in (("4.3", "100 runs x 1,000 episodes"), ("4.11", "10 runs x 1,000 episodes")):
        table = R.verdicts(number)
        assert table.judged == "thesis" and scale in table.caption()
        for row in table.rows:
            assert row["kind"] in R.KINDS
            if row["evidence"] and row["evidence"][0]["type"] == "difference":
                assert all(e["runs_a"] >= 5 for e in row["evidence"])
    # fig 4.11 at the thesis's scale: Max-Boltzmann costs fewer steps than frequency-based
    first = R.verdicts("4.11").rows[0]
    assert first["verdict"] == "partly"
    assert [e["result"] for e in first["evidence"]] == ["yes", "yes", "no"]
