"""Chapter 3: the findings of its figures that are robust (seeded), the fig 3.5 table exactly, the
checks of exercise 3 (they accept the solution and name the mistakes below), and the live panels
(every slider changes what is plotted or the status line)."""

import dataclasses
import math
from pathlib import Path

import matplotlib
import nbformat
import numpy as np
import pytest

import rlbook as rl
from rlbook import check, figures
from rlbook.figures import ch3, replication
from rlbook.widgets import ch3 as panels

ROOT = Path(__file__).resolve().parent.parent


pytestmark = pytest.mark.usefixtures("close_figures")  # tests/conftest.py


# -- fig 3.1: every DP agent finds an optimal policy ------------------------------------------------
def test_the_three_dp_agents_are_optimal_everywhere():
    world = rl.problems.load("random-obstacles-20x20")
    agents = ch3.dp_policies(world)
    assert len(agents) == 3
    for agent in agents.values():
        assert agent.optimal, agent.label
        assert agent.steps == len(world.shortest_path()) - 1 == 38
        assert world.terminal[agent.path[-1]]


@pytest.mark.parametrize("seed", [1, 2])
def test_dp_agents_are_optimal_on_other_obstacle_mazes(seed):
    world = rl.problems.load("random-obstacles-20x20", seed=seed)
    assert all(agent.optimal for agent in ch3.dp_policies(world).values())


# -- fig 3.2: the landscape changes the best path; Q-learning finds it ---------------------------------
def test_topology_makes_the_optimal_path_longer_and_q_learning_finds_it():
    data = ch3.topology_experiment()
    assert len(data.flat_path) - 1 == 11  # the diagonal, landscape off
    assert len(data.dp_path) - 1 == 13  # a steep step blocks the diagonal
    assert data.optimal_runs("Q-learning") >= 18
    assert data.optimal_runs("SARSA") >= 12
    for res in data.comparison.results.values():
        assert res.steps[:, -100:].mean() < 20  # both learn to solve the maze


# -- figs 3.3, 3.4, 3.6: gamma = 1 against gamma = 0.9 ---------------------------------------------------
def test_the_two_ways_have_13_and_23_steps_and_gamma_one_values_every_way_the_same():
    world = rl.problems.load("two-path-10x10")
    short, long_ = ch3.two_ways(world)
    assert (len(short) - 1, len(long_) - 1) == (ch3.SHORT_WAY, ch3.LONG_WAY) == (13, 23)
    v1 = rl.value_iteration(world, gamma=1.0, residual=1e-12).V
    assert np.allclose(v1[~world.terminal], 1.0)  # every way to the goal is worth the same
    v9 = rl.value_iteration(world, gamma=0.9, residual=1e-12).V
    assert v9[short[1]] > v9[long_[1]]  # gamma < 1 prefers the short way


@pytest.fixture(scope="module")
def discount():
    return ch3.discount_experiment(episodes=3000, runs=10, checkpoints=(100, 1000))


def test_gamma_one_learns_exactly_like_gamma_0_9_at_first(discount):
    one, nine = discount.comparison["gamma=1"].steps, discount.comparison["gamma=0.9"].steps
    first = ch3.first_difference(one, nine)
    assert np.all(first > 1000)  # identical step records for the first thousand episodes, every run
    k = list(discount.checkpoints).index(1000)
    assert discount.short["gamma=1"][k] == discount.short["gamma=0.9"][k] == 1.0


def test_in_the_long_run_gamma_one_loses_its_preference(discount):
    one, nine = discount.comparison["gamma=1"], discount.comparison["gamma=0.9"]
    assert discount.short["gamma=1"][-1] == 0.0 and discount.short["gamma=0.9"][-1] == 1.0
    assert discount.flat["gamma=1"][-1] > 0.1 and discount.flat["gamma=0.9"][-1] == 0.0
    assert one.steps[:, -500:].mean() > 100 > 20 > nine.steps[:, -500:].mean()
    assert np.all(discount.gap["gamma=1"][-1] == 0.0)  # Q(S, N) == Q(S, S) exactly


def test_a_small_alpha_keeps_gamma_one_on_the_short_way_longer():
    data = ch3.discount_experiment(alpha=0.1, episodes=3000, runs=5, checkpoints=())
    assert np.array_equal(data.comparison["gamma=1"].steps, data.comparison["gamma=0.9"].steps)


# -- fig 3.5: the table, exactly ---------------------------------------------------------------------------
def test_the_table_of_fig_3_5_exactly():
    # alpha = 1/2: every value is a dyadic fraction, so floating point is exact here.
    table = ch3.chain_table(0.5, 4)
    np.testing.assert_array_equal(table, [[0.5, 0, 0], [0.75, 0.25, 0], [0.875, 0.5, 0.125], [0.9375, 0.6875, 0.3125]])
    for n in (6, 25):
        np.testing.assert_array_equal(ch3.chain_table(0.5, n), ch3.thesis_chain_table(0.5, n))
        np.testing.assert_array_equal(ch3.chain_table(0.5, n), ch3.chain_closed_form(0.5, n))


@pytest.mark.parametrize("alpha", [0.1, 0.37, 0.9])
def test_the_thesis_rows_and_the_closed_form_match_the_updates(alpha):
    a, r = alpha, 2.0
    table = ch3.chain_table(a, 40, r=r)
    np.testing.assert_allclose(table, ch3.thesis_chain_table(a, 40, r=r), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(ch3.chain_table(a, 40, k=9, r=r), ch3.chain_closed_form(a, 40, k=9, r=r), atol=1e-13)
    # The printed rows 2-4 of the thesis's table.
    x = 1 - a
    np.testing.assert_allclose(table[1], [x * a * r + a * r, a**2 * r, 0.0], atol=1e-15)
    np.testing.assert_allclose(table[2], [(x**2 + x + 1) * a * r, 2 * x * a**2 * r + a**2 * r, a**3 * r], atol=1e-15)
    np.testing.assert_allclose(
        table[3],
        [(x**3 + x**2 + x + 1) * a * r, (3 * x**2 + 2 * x + 1) * a**2 * r, 3 * x * a**3 * r + a**3 * r],
        atol=1e-15,
    )


def test_the_update_polynomials_are_the_binomial_tails():
    polys = ch3.chain_polynomials(12, k=5)
    for n in range(1, 13):
        for k in range(1, 6):
            coef = polys[n - 1][k - 1]
            tail = ch3.binomial_tail_polynomial(n, k)
            assert coef[: len(tail)] == tail and not any(coef[len(tail) :])
    assert ch3.format_polynomial(polys[1][0]) == "2a - a^2"


def test_equations_md_numbers_and_the_library_td0_agree():
    np.testing.assert_allclose(
        ch3.chain_table(0.5, 10)[[2, 4, 9]],
        [[0.875, 0.5, 0.125], [0.969, 0.813, 0.5], [0.999, 0.989, 0.945]],
        atol=6e-4,
    )
    np.testing.assert_allclose(
        ch3.chain_table(0.1, 60)[[9, 59]], [[0.651, 0.264, 0.070], [0.998, 0.986, 0.947]], atol=6e-4
    )
    world = rl.GridWorld.from_text("S..G", rewards="binary")
    east = np.full(world.n_states, world.action_names.index("E"))
    res = rl.td0(world, east, alpha=0.37, gamma=1.0, episodes=30, seed=0)
    np.testing.assert_array_equal(res.history[1:, [2, 1, 0]], ch3.chain_table(0.37, 30))


def test_floating_point_ends_the_learning_rate_discount_only_for_large_alpha():
    assert ch3.first_exact_one(0.5, 13) == 104
    assert ch3.first_exact_one(0.9, 13) < ch3.first_exact_one(0.5, 13)
    assert ch3.first_exact_one(0.1, 13, max_episodes=5000) is None


# -- fig 3.7: five reward functions ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def rewards():
    return ch3.reward_experiment()


def test_punishing_walls_harder_does_not_help(rewards):
    total = {label.split(":")[0]: res.steps.sum(axis=1).mean() for label, res in rewards.items()}
    assert total["cyan"] > 5 * total["green"]
    assert total["magenta"] > total["blue"]


def test_discounting_slows_a_little_and_step_punishment_speeds_the_first_episodes(rewards):
    res = {label.split(":")[0]: r for label, r in rewards.items()}
    green, blue, red = (res[c].steps.sum(axis=1) for c in ("green", "blue", "red"))
    se = np.hypot(green.std(), blue.std()) / np.sqrt(green.size)
    assert 0 < green.mean() - blue.mean() < 0.05 * blue.mean() and green.mean() - blue.mean() > 3 * se
    assert res["red"].steps[:, :10].sum(axis=1).mean() > 1.5 * res["green"].steps[:, :10].sum(axis=1).mean()
    assert red.mean() < green.mean()  # ... and yet the binary reward catches up and ends ahead


def test_step_punishment_leaves_holes_in_the_greedy_policy(rewards):
    steps = {label.split(":")[0]: s for label, s in ch3.greedy_policy_steps(rewards).items()}
    holes = {c: int(np.sum(~np.isfinite(s))) for c, s in steps.items()}
    assert holes["green"] > 10 and holes["blue"] > 10 and holes["red"] < 10
    optima = ch3.reward_optima()
    assert all(20 < v < 30 for v in optima.values())  # every reward asks for a short way


def test_steps_to_goal_finds_loops():
    world = rl.problems.load("two-path-10x10")
    best = rl.value_iteration(world, gamma=0.9, residual=1e-12)
    assert ch3.steps_to_goal(world, best.policy) == 13
    north = np.zeros(world.n_states, dtype=np.int64)
    assert math.isinf(ch3.steps_to_goal(world, north))


# -- the recipes are registered and draw ------------------------------------------------------------------
def test_every_chapter_3_figure_has_a_recipe_that_draws(rewards, discount):
    for number in ("3.1", "3.2", "3.3", "3.4", "3.5", "3.6", "3.7"):
        assert number in figures.FIGURES
    assert isinstance(ch3.fig_3_4(discount), matplotlib.figure.Figure)
    assert isinstance(ch3.fig_3_6(discount), matplotlib.figure.Figure)
    assert isinstance(ch3.fig_3_7(rewards), matplotlib.figure.Figure)
    for number in ("3.1", "3.2", "3.3", "3.5"):
        fig = figures.figure(number)
        assert fig.axes
        for ax in fig.axes:  # every axis with ticks is labelled (maze views and tables have none)
            if ax.axison and len(ax.get_xticks()) and ax.get_label() != "<colorbar>":
                assert ax.get_xlabel() and ax.get_ylabel(), (number, ax.get_title())
            if ax.get_label() == "<colorbar>":
                assert ax.get_ylabel(), (number, "colour bar without a label")


# -- exercise 3: the checks ---------------------------------------------------------------------------------
def solution_functions():
    namespace = {"np": np, "rl": rl, "math": math}
    nb = nbformat.read(ROOT / "solutions" / "03-simulator.ipynb", as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith("def "):
            exec(cell.source, namespace)
    return namespace


EX3 = solution_functions()


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


def _chain(update, order="far-first"):
    def table(alpha, episodes, k=3, r=1.0):
        V = [0.0] * k
        out = np.zeros((episodes, k))
        states = list(range(k - 1, -1, -1)) if order == "far-first" else list(range(k))
        for n in range(episodes):
            for j in states:
                V[j] = update(V[j], r if j == 0 else V[j - 1], alpha)
            out[n] = V
        return out

    return table


def test_table_check_accepts_the_solution_and_names_the_mistakes():
    assert verdict(check.learning_rate_table, EX3["my_chain_table"])[0]
    # S_1 updated first: S_2 reads the successor's value of the same episode, not the previous one.
    same_episode = _chain(lambda v, t, a: (1 - a) * v + a * t, order="near-first")
    # The (1 - alpha) forgotten: the values grow past r.
    forgets_one_minus_alpha = _chain(lambda v, t, a: v + a * t)
    # The old value dropped altogether.
    replaces_the_value = _chain(lambda v, t, a: a * t)

    def one_episode_late(alpha, episodes, k=3, r=1.0):
        return np.vstack([np.zeros((1, k)), EX3["my_chain_table"](alpha, episodes, k, r)[:-1]])

    ok, text = verdict(check.learning_rate_table, same_episode)
    assert not ok and "successor's value from the previous episode" in text
    ok, text = verdict(check.learning_rate_table, forgets_one_minus_alpha)
    assert not ok and "without taking away alpha * V(S_k)" in text
    ok, text = verdict(check.learning_rate_table, replaces_the_value)
    assert not ok and "the old value must stay" in text
    ok, text = verdict(check.learning_rate_table, one_episode_late)
    assert not ok and "one episode late" in text
    ok, text = verdict(check.learning_rate_table, lambda alpha, episodes, k=3, r=1.0: np.zeros((k, episodes)))
    assert not ok and "shape" in text and "Traceback" not in text


def test_closed_form_check_accepts_the_solution_and_names_the_mistakes():
    assert verdict(check.learning_rate_closed_form, EX3["my_closed_form"])[0]
    solution = EX3["my_closed_form"]

    def strictly_more(alpha, n, k, r=1.0):  # P[B > k]
        return solution(alpha, n, k + 1, r)

    def leading_term(alpha, n, k, r=1.0):
        return r * math.comb(n, k) * alpha**k if k <= n else 0.0

    def exactly_k(alpha, n, k, r=1.0):
        return r * math.comb(n, k) * alpha**k * (1 - alpha) ** (n - k) if k <= n else 0.0

    ok, text = verdict(check.learning_rate_closed_form, strictly_more)
    assert not ok and "that is P[B > k]" in text
    ok, text = verdict(check.learning_rate_closed_form, leading_term)
    assert not ok and "only the leading term" in text
    ok, text = verdict(check.learning_rate_closed_form, exactly_k)
    assert not ok and "P[B = k] only" in text


def test_stubs_get_a_failing_verdict():
    def stub(*args):
        raise NotImplementedError("write your code here")

    for fn in (check.learning_rate_table, check.learning_rate_closed_form):
        ok, text = verdict(fn, stub)
        assert not ok and "not written yet" in text


def test_hidden_cases_pass_for_the_solution_when_grading(monkeypatch):
    monkeypatch.setenv("RLBOOK_GRADING", "1")
    for fn, student in (
        (check.learning_rate_table, EX3["my_chain_table"]),
        (check.learning_rate_closed_form, EX3["my_closed_form"]),
    ):
        report = fn(student, quiet=True)
        assert report.passed and report.hidden == 0, report.text()


# -- the live panels: every slider changes the picture ----------------------------------------------------------
def _lines(ax):
    return [np.array(line.get_ydata(), dtype=float).copy() for line in ax.lines]


def test_discount_panel_alpha_and_gamma_change_the_panel():
    panel = panels.discount_panel()
    curve, maze_one, maze_two = panel.figure.axes[0], panel.figure.axes[1], panel.figure.axes[2]
    before, status = _lines(curve), panel.status.value
    heat_one = maze_one.images[1].get_array().copy()
    panel.update(alpha=0.9)  # gamma = 1 evens out within the panel's episodes
    assert not np.allclose(_lines(curve)[0], before[0])
    assert panel.status.value != status and "0/8 runs prefer the short way" in panel.status.value
    assert not np.allclose(maze_one.images[1].get_array(), heat_one)
    heat_two = maze_two.images[1].get_array().copy()
    panel.update(gamma=0.7)
    assert not np.allclose(maze_two.images[1].get_array(), heat_two)
    assert "gamma=0.7" in panel.status.value and maze_two.get_title() == "gamma=0.7"


def test_chain_panel_alpha_and_episodes_change_the_bars():
    panel = panels.chain_panel()
    left = panel.figure.axes[0]
    heights = [rect.get_height() for rect in left.patches]
    panel.update(alpha=0.2)
    after = [rect.get_height() for rect in left.patches]
    assert not np.allclose(heights, after)
    np.testing.assert_allclose(after, ch3.chain_closed_form(0.2, 10, k=25)[-1], atol=1e-12)
    status = panel.status.value
    panel.update(episodes=40)
    assert not np.allclose([rect.get_height() for rect in left.patches], after)
    assert panel.status.value != status


@pytest.mark.parametrize("change", [{"wall": -10.0}, {"step": -0.3}, {"gamma": 0.9}])
def test_reward_panel_sliders_change_the_curve_values_and_status(change):
    panel = panels.reward_panel()
    curve, maze = panel.figure.axes[0], panel.figure.axes[1]
    line = curve.lines[1]
    before, heat, status = line.get_ydata().copy(), maze.images[1].get_array().copy(), panel.status.value
    panel.update(**change)
    assert not np.allclose(line.get_ydata(), before)
    assert not np.allclose(maze.images[1].get_array(), heat)
    assert panel.status.value != status


def test_slider_benchmarks_build_and_move_their_panels():
    assert len(panels.SLIDER_BENCHMARKS) >= 3
    for make, changes in panels.SLIDER_BENCHMARKS.values():
        panel = make()
        panel.update(**changes[0])
        assert panel.error is None and panel.timings["compute"] >= 0


# -- the findings and verdicts (rlbook/figures/ch3.py): the chapter's tables and the report's ------------
def levels(rows):
    return [row.verdict.level for row in rows]


def test_every_chapter_3_figure_has_findings_whose_studies_the_recipes_draw():
    for number in ("3.1", "3.2", "3.3", "3.4", "3.5", "3.6", "3.7"):
        assert number in replication.BY_FIGURE, number
    assert replication.study_of("3.3") is replication.study_of("3.4")
    assert replication.study_of("3.4").experiment is replication.study_of("3.6").experiment is ch3.discount_study
    assert replication.study_of("3.6").thesis_scale == {"runs": 20, "episodes": 10_000}
    small = ch3.DiscountStudy(ch3.discount_experiment(episodes=40, runs=2))
    for recipe in (ch3.fig_3_3, ch3.fig_3_4, ch3.fig_3_6):  # the report passes the study to each figure
        assert recipe(small).axes


def test_dp_policy_findings_follow_the_optimality_check():
    agents = ch3.dp_policies()
    assert levels(ch3.dp_policy_findings(agents, seeds=(1,))) == ["yes"]
    label = next(iter(agents))
    broken = {**agents, label: dataclasses.replace(agents[label], optimal=False)}
    row = ch3.dp_policy_findings(broken, seeds=())[0]
    assert row.verdict.level == "no" and row.measured.startswith("2/3 optimal")


def test_topology_findings_need_every_run_to_solve_the_maze():
    rows = ch3.topology_findings(ch3.topology_experiment())
    assert levels(rows) == ["yes", "yes"]
    # The second row checks the course's own map (the thesis's is lost): a course check, not tallied.
    assert [row.kind for row in rows] == ["thesis", "course"]
    assert rows[1].evidence[0].values == {"DP-optimal path, landscape on": 13, "shortest path, landscape off": 11}
    early = ch3.topology_experiment(episodes=20, runs=2)  # 20 episodes: still searching
    assert early.runs == 2 and early.episodes == 20
    assert ch3.topology_findings(early)[0].verdict.level == "partly"


def _with_steps(run, label, steps):
    res = run.comparison[label]
    cmp = type(run.comparison)({**run.comparison.results, label: dataclasses.replace(res, steps=steps)})
    return dataclasses.replace(run, comparison=cmp)


def test_discount_findings_judge_faster_by_the_interval(discount):
    rows = ch3.discount_findings(discount)
    # Identical agents: the interval of the difference straddles 0, "not shown", and the why says why.
    assert levels(rows) == ["yes", "yes", "not shown"]
    assert "the same steps in the first 300 episodes" in rows[2].measured
    assert "as fast, not faster" in rows[2].verdict.why
    (e,) = rows[2].evidence
    assert (
        isinstance(e, replication.Compared)
        and e.expect == "lower"
        and e.difference.n_a == discount.comparison["gamma=1"].runs
    )
    assert e.difference.low < 0 < e.difference.high
    nine = discount.comparison["gamma=0.9"].steps
    # gamma = 0.9 paying 20,000 steps more per run early on: gamma = 1 is faster, the interval says so
    # (the runs' totals spread by thousands, so a small offset would stay "not shown").
    slower_nine = nine.copy()
    slower_nine[:, 0] += 20_000 + 100 * np.arange(nine.shape[0])
    assert ch3.discount_findings(_with_steps(discount, "gamma=0.9", slower_nine))[2].verdict.level == "yes"
    # gamma = 1 paying as much more: the interval excludes 0 the other way, "no".
    one = discount.comparison["gamma=1"].steps.copy()
    one[:, 0] += 20_000 + 100 * np.arange(one.shape[0])
    assert ch3.discount_findings(_with_steps(discount, "gamma=1", one))[2].verdict.level == "no"
    # No run preferring the short way at episode 30: "no problem at first" is not reproduced.
    unsure = dataclasses.replace(discount, short={k: np.zeros_like(v) for k, v in discount.short.items()})
    assert ch3.discount_findings(unsure)[1].verdict.level == "partly"


def test_the_slippery_maze_is_a_course_check_with_its_interval(discount):
    slippery = ch3.discount_experiment(episodes=200, runs=5, checkpoints=(), slip=ch3.SLIP_4)
    rows = ch3.discount_findings(ch3.DiscountStudy(discount, slippery=slippery))
    assert len(rows) == 4 and rows[3].kind == "course"
    assert isinstance(rows[3].evidence[0], replication.Compared)
    assert rows[3].verdict.level == rows[3].evidence[0].level


def test_long_run_findings_follow_whether_the_preference_is_lost(discount):
    rows = ch3.long_run_findings(ch3.DiscountStudy(discount))
    assert levels(rows) == ["yes", "yes"]
    assert "no run prefers it from episode" in rows[0].measured
    assert all(isinstance(e, replication.Compared) for e in rows[0].evidence)
    preference, steps = rows[0].evidence
    assert (preference.difference.low, preference.difference.high) == (-1.0, -1.0)  # every run lost it, none kept
    assert steps.difference.low > 0 and steps.expect == "higher"
    early = ch3.discount_experiment(episodes=300, runs=3)  # too early: every run still prefers it
    rows = ch3.long_run_findings(early)
    assert levels(rows) == ["not shown", "no"]  # identical agents; and the values are still ordered


def test_when_it_happens_is_a_course_check_by_learning_rate():
    by_alpha = {a: ch3.discount_experiment(alpha=a, episodes=1200, runs=5, checkpoints=()) for a in (0.7, 0.9)}
    rows = ch3.long_run_findings(ch3.DiscountStudy(by_alpha[0.9], by_alpha=by_alpha))
    assert rows[-1].kind == "course" and rows[-1].finding.startswith("when it happens")
    (e,) = rows[-1].evidence
    assert (e.a, e.b, e.expect) == ("alpha 0.9", "alpha 0.7", "lower")
    assert rows[-1].verdict.level == "yes" and e.difference.high < 0


def test_chain_findings_are_exact():
    rows = ch3.chain_findings()
    assert levels(rows) == ["yes", "yes"]
    assert "as polynomials identical: True" in rows[0].measured
    for row in rows:
        assert row.kind == "thesis" and isinstance(row.evidence[0], replication.Exact)
    assert rows[0].evidence[0].values["V_6(S_3), alpha 0.5"] == 0.65625


def _swap(cmp, pairs):
    labels = list(cmp.names())
    colour = {label.split(":")[0]: label for label in labels}
    swap = {}
    for a, b in pairs:
        swap[colour[a]], swap[colour[b]] = cmp[colour[b]], cmp[colour[a]]
    return type(cmp)({k: swap.get(k, cmp[k]) for k in labels})


def test_reward_findings_follow_the_intervals(rewards):
    labels = list(rewards.names())
    green, blue = labels[1], labels[2]
    tied = type(rewards)({k: rewards[green] if k == blue else rewards[k] for k in labels})  # blue = green
    learned = ch3.greedy_policy_steps(rewards)  # the slow part: computed once, its holes reused below
    rows = ch3.reward_findings(ch3.RewardStudy(rewards, learned=learned, others={"alpha 0.5": tied}))
    assert levels(rows) == ["yes"] * 5
    for row in rows:
        assert row.kind == "thesis" and row.evidence
        assert all(isinstance(e, replication.Compared) for e in row.evidence)
        assert row.verdict == replication.by_rule(*row.evidence, why=row.verdict.why)
    assert rows[1].verdict.why == "the same rule on the sensitivity runs: alpha 0.5 not shown"
    assert rows[4].verdict.why.startswith("more than level: the binary reward ends ahead")
    # Blue the same as green: the interval of green - blue straddles 0, "not shown" (not a tie within 2 SE).
    assert ch3.reward_findings(ch3.RewardStudy(tied, learned=learned))[1].verdict.level == "not shown"
    # Swap cyan with green and magenta with blue: punishing walls harder would then help, the verdict says no.
    swapped = _swap(rewards, [("cyan", "green"), ("magenta", "blue")])
    assert ch3.reward_findings(ch3.RewardStudy(swapped, learned=learned))[0].verdict.level == "no"
    # Swap only cyan with green: one comparison each way, "partly".
    half = _swap(rewards, [("cyan", "green")])
    assert ch3.reward_findings(ch3.RewardStudy(half, learned=learned))[0].verdict.level == "partly"
    # Red as slow as cyan: the binary reward no longer catches up.
    slow_red = type(rewards)({k: rewards[labels[3]] if k == labels[0] else rewards[k] for k in labels})
    assert ch3.reward_findings(ch3.RewardStudy(slow_red, learned=learned))[4].verdict.level == "no"


def test_the_studies_run_at_a_small_scale():
    for number in ("3.2", "3.4", "3.6", "3.7"):
        data = replication.study_of(number).run(runs=2, episodes=20)
        table = replication.verdicts(number, data)
        assert table.scale == "2 runs x 20 episodes" and table.caption().startswith("**Preview**")
        assert "20 runs x" in table.caption()
        assert all(row["verdict"] in replication.LEVELS and row["kind"] in replication.KINDS for row in table.rows)
    assert replication.verdicts("3.1", None).scale == replication.verdicts("3.5", None).scale == "exact (no sampling)"


def test_the_store_holds_chapter_3_judged_at_the_thesis_scale():
    for number in ("3.1", "3.2", "3.4", "3.5", "3.6", "3.7"):
        table = replication.verdicts(number)
        assert table.judged == "thesis" and table.caption().startswith(
            ("Judged at the thesis's scale", "Exact (no sampling)")
        )
        for row in table.rows:
            assert row["kind"] in replication.KINDS and row["evidence"], row["claim"]
            if row["evidence"][0]["type"] == "difference":
                assert row["evidence"][0]["runs_a"] >= 10
    topology = replication.verdicts("3.2")
    assert [r["kind"] for r in topology.rows] == ["thesis", "course"]
    course = topology.markdown().split("The course's own checks")[1]
    assert "reproduced" not in course and "**holds**" in course
    assert replication.verdicts("3.7").scale == "20 runs x 2,000 episodes"
