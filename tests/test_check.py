"""rlbook.check: each check accepts the solution, rejects the plausible wrong answers named here
with a reason that names the mistake, never shows a traceback, stops endless loops, and hides
what it should. The exercise notebooks are exactly what ``make exercises`` writes."""

import json
from pathlib import Path

import nbformat
import numpy as np
import pytest

import rlbook as rl
from rlbook import check
from rlbook.agents.core import sample_outcome, sample_start  # noqa: F401 - the solutions use them
from rlbook.explore import select  # noqa: F401

ROOT = Path(__file__).resolve().parent.parent


def solution_functions(name):
    """The functions a solution notebook defines, executed from its cells (so the test checks the
    solutions as they are stored)."""
    import math

    namespace = {
        "math": math,
        "np": np,
        "rl": rl,
        "sample_outcome": sample_outcome,
        "sample_start": sample_start,
        "select": select,
    }
    nb = nbformat.read(ROOT / "solutions" / name, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code" and cell.source.lstrip().startswith("def "):
            exec(cell.source, namespace)
    return namespace


EX1 = solution_functions("01-introduction.ipynb")
EX2 = solution_functions("02-fundamentals.ipynb")


def verdict(fn, student):
    report = fn(student, quiet=True)
    return report.passed, report.text()


# -- exercise 1 ---------------------------------------------------------------------------------------
def test_q_update_accepts_the_solution_and_rejects_named_mistakes():
    assert verdict(check.q_update, EX1["q_update"])[0]

    def terminal_without_alpha(Q, s, a, r, s2, done, alpha, gamma):
        return r if done else Q[s][a] + alpha * (r + gamma * max(Q[s2]) - Q[s][a])

    def same_action_target(Q, s, a, r, s2, done, alpha, gamma):  # SARSA-like: Q[s2][a], not the max
        target = r if done else r + gamma * Q[s2][a]
        return Q[s][a] + alpha * (target - Q[s][a])

    def no_discount(Q, s, a, r, s2, done, alpha, gamma):
        target = r if done else r + max(Q[s2])
        return Q[s][a] + alpha * (target - Q[s][a])

    ok, text = verdict(check.q_update, terminal_without_alpha)
    assert not ok and "Q still moves only alpha of the way" in text
    ok, text = verdict(check.q_update, same_action_target)
    assert not ok and "max over the actions in s2" in text
    ok, text = verdict(check.q_update, no_discount)
    assert not ok and "expected" in text and "Traceback" not in text


def test_episode_check_compares_seed_for_seed():
    assert verdict(check.q_learning_episode, EX1["my_episode"])[0]
    q_update = EX1["q_update"]

    def never_stops(world, learner, explore, Q, rng, ctx):  # forgets to end the episode at the goal
        s = sample_start(world, rng)
        total = 0.0
        for _ in range(world.max_steps):
            a = select(explore, Q, s, rng, ctx)
            k = 0 if world.n_outcomes[s][a] == 1 else sample_outcome(world.cum_prob, s, a, rng.random())
            s2, r = world.next_state[s][a][k], world.reward[s][a][k]
            total += r
            Q[s][a] = q_update(Q, s, a, r, s2, world.terminal[s2], learner.alpha, learner.gamma)
            s = s2
        return world.max_steps, total, world.max_steps, True

    def outcome_before_action(world, learner, explore, Q, rng, ctx):  # draws in the wrong order
        s = sample_start(world, rng)
        total, updates = 0.0, 0
        for t in range(world.max_steps):
            u = rng.random()
            a = select(explore, Q, s, rng, ctx)
            k = 0 if world.n_outcomes[s][a] == 1 else sample_outcome(world.cum_prob, s, a, u)
            s2, r = world.next_state[s][a][k], world.reward[s][a][k]
            total += r
            Q[s][a] = q_update(Q, s, a, r, s2, world.terminal[s2], learner.alpha, learner.gamma)
            updates += 1
            if world.terminal[s2]:
                return t + 1, total, updates, False
            s = s2
        return world.max_steps, total, updates, True

    ok, text = verdict(check.q_learning_episode, never_stops)
    assert not ok and "does the episode stop when it enters a terminal state?" in text
    ok, text = verdict(check.q_learning_episode, outcome_before_action)
    assert not ok and "episode 1 has" in text


# -- exercise 2 ---------------------------------------------------------------------------------------
def test_sweep_check_names_jacobi_and_terminal_mistakes():
    assert verdict(check.evaluation_sweep, EX2["my_sweep"])[0]
    solution = EX2["my_sweep"]

    def jacobi(mdp, pi, V, gamma):  # reads the old values everywhere
        old = V.copy()
        solution(mdp, pi, old, gamma)
        for s in range(mdp.n_states):
            v = 0.0
            if not mdp.terminal[s]:
                for a in range(mdp.n_actions):
                    v += pi[s, a] * sum(
                        mdp.prob[s, a, k] * (mdp.reward[s, a, k] + gamma * V[mdp.next_state[s, a, k]])
                        for k in range(mdp.n_outcomes[s, a])
                    )
            old[s] = v
        V[:] = old

    def updates_terminals(mdp, pi, V, gamma):
        solution(mdp, pi, V, gamma)
        V[mdp.terminal] = -1.0

    ok, text = verdict(check.evaluation_sweep, jacobi)
    assert not ok and "reads the old values everywhere" in text
    ok, text = verdict(check.evaluation_sweep, updates_terminals)
    assert not ok and "a terminal state keeps the value 0" in text


def test_greedy_check_names_tie_mistakes():
    assert verdict(check.greedy_policy, EX2["my_greedy"])[0]

    def last_index(Q):
        Q = np.asarray(Q)
        return Q.shape[1] - 1 - np.argmax(Q[:, ::-1], axis=1)

    def exact_argmax(Q):  # no tolerance: 1 + 1e-15 beats 1
        return np.argmax(np.asarray(Q), axis=1)

    ok, text = verdict(check.greedy_policy, last_index)
    assert not ok and "take the lowest index" in text
    ok, text = verdict(check.greedy_policy, exact_argmax)
    assert not ok and "ties go to the lowest index, within the tolerance" in text and "expected 0" in text


def test_batch_check_names_online_updating():
    assert verdict(check.batch_td_pass, EX2["my_batch_pass"])[0]

    def online(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                V[s] += alpha * (r + (0.0 if t == len(episode) - 1 else gamma * V[s2]) - V[s])
        return V

    def bootstraps_past_the_end(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        inc = np.zeros_like(V)
        for episode in episodes:
            for s, r, s2 in episode:
                inc[s] += alpha * (r + gamma * V[s2] - V[s])
        return V + inc

    ok, text = verdict(check.batch_td_pass, online)
    assert not ok and "batch updating sums the increments" in text
    ok, text = verdict(check.batch_td_pass, bootstraps_past_the_end)
    assert not ok and "state" in text and "expected" in text


# -- behaviour of every check ---------------------------------------------------------------------------
def test_endless_loops_errors_and_stubs_get_a_verdict_not_a_traceback():
    def endless(Q):
        while True:
            pass

    def broken(Q):
        return 1 / 0

    def stub(Q):
        raise NotImplementedError("write your code here")

    ok, text = verdict(check.greedy_policy, endless)
    assert not ok and "did not return within 2 s on case 1" in text
    ok, text = verdict(check.greedy_policy, broken)
    assert not ok and "raised ZeroDivisionError: division by zero on case 1" in text and "Traceback" not in text
    ok, text = verdict(check.greedy_policy, stub)
    assert not ok and "not written yet" in text


def test_hidden_checks_are_counted_and_run_when_grading(monkeypatch):
    report = check.greedy_policy(EX2["my_greedy"], quiet=True)
    assert report.hidden == 2 and "2 more checks are hidden" in report.text()
    assert report.score == report.total == 3
    monkeypatch.setenv("RLBOOK_GRADING", "1")
    for fn, student in [
        (check.greedy_policy, EX2["my_greedy"]),
        (check.evaluation_sweep, EX2["my_sweep"]),
        (check.batch_td_pass, EX2["my_batch_pass"]),
        (check.q_update, EX1["q_update"]),
        (check.q_learning_episode, EX1["my_episode"]),
    ]:
        report = fn(student, quiet=True)
        assert report.passed and report.hidden == 0, report.text()


# -- the exercise notebooks -------------------------------------------------------------------------------
def test_exercises_are_generated_from_the_solutions(tmp_path):
    for src in sorted((ROOT / "solutions").glob("*.ipynb")):
        check.strip_notebook(src, tmp_path / src.name)
        want = nbformat.read(tmp_path / src.name, as_version=4)
        have = nbformat.read(ROOT / "exercises" / src.name, as_version=4)
        assert [c.source for c in have.cells] == [c.source for c in want.cells], (
            f"exercises/{src.name} is stale: run `make exercises`"
        )
        assert all("BEGIN SOLUTION" not in c.source for c in have.cells)
        assert all(not c.get("outputs") for c in have.cells if c.cell_type == "code")


def test_strip_source_keeps_indentation_and_refuses_unbalanced_markers():
    src = "def f(x):\n    ### BEGIN SOLUTION\n    return x\n    ### END SOLUTION\n"
    assert check.strip_source(src) == (
        'def f(x):\n    # YOUR CODE HERE\n    raise NotImplementedError("write your code here")\n'
    )
    with pytest.raises(ValueError, match="without"):
        check.strip_source("### BEGIN SOLUTION\nx = 1\n")


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "exercises").glob("*.ipynb")))
def test_exercise_stubs_run_and_every_check_reports_a_failure(name, tmp_path):
    from nbconvert.preprocessors import ExecutePreprocessor

    nb = nbformat.read(ROOT / "exercises" / name, as_version=4)
    ExecutePreprocessor(timeout=300, allow_errors=True).preprocess(nb, {"metadata": {"path": str(tmp_path)}})
    checks = [c for c in nb.cells if c.cell_type == "code" and c.source.startswith("_ = rl.check.")]
    reports = [out.get("text", "") for cell in checks for out in cell.outputs if out.get("output_type") == "stream"]
    n_checks = len(checks)
    assert len(reports) == n_checks and n_checks >= 2
    for text in reports:
        assert "FAIL" in text and "not written yet" in text and "Traceback" not in text, text
    json.dumps(nb)  # the executed notebook is still valid JSON


# -- false passes of earlier checks, each closed by a case (issue 20) -------------------------------------
EX4 = solution_functions("04-exploration.ipynb")
EX6 = solution_functions("06-traces.ipynb")
EX7 = solution_functions("07-planning.ipynb")


def test_episode_check_compares_the_truncation_flag():
    solution = EX1["my_episode"]

    def never_truncated(world, learner, explore, Q, rng, ctx):
        steps, total, updates, _ = solution(world, learner, explore, Q, rng, ctx)
        return steps, total, updates, False

    ok, text = verdict(check.q_learning_episode, never_truncated)
    assert not ok and "fourth value" in text and "world.max_steps" in text
    assert verdict(check.q_learning_episode, solution)[0]


@pytest.mark.parametrize("rule", ["absolute 1e-12", "absolute 1e-3", "np.isclose", "relative 1e-11"])
def test_greedy_check_rejects_other_tolerances(rule):
    def tolerant(Q):
        Q = np.asarray(Q, dtype=float)
        best = Q.max(axis=1, keepdims=True)
        if rule == "np.isclose":
            tied = np.isclose(Q, best)
        elif rule == "relative 1e-11":
            tied = Q >= best - 1e-11 * np.maximum(1.0, np.abs(best))
        else:
            tied = Q >= best - float(rule.split()[1])
        return np.argmax(tied, axis=1)

    ok, text = verdict(check.greedy_policy, tolerant)
    assert not ok and "ties go to the lowest index, within the tolerance (0/2)" in text
    assert "1e-12 * max(1, |best|)" in text


def test_watkins_check_rejects_a_function_that_changes_q():
    solution = EX6["my_watkins"]

    def changes_q(e, Q, s, a, gamma, lam):
        out = solution(e, Q, s, a, gamma, lam)
        Q[s, a] = 99.0
        return out

    ok, text = verdict(check.watkins_trace, changes_q)
    assert not ok and "changed the Q table it was given" in text
    assert verdict(check.watkins_trace, solution)[0]


def test_replacing_check_rejects_a_capped_increment():
    def capped(e, s, a, gamma, lam):
        e = gamma * lam * np.array(e, dtype=float)
        e[s, a] = min(1.0, e[s, a] + 0.5)
        return e

    ok, text = verdict(check.replacing_trace, capped)
    assert not ok and "expected 1" in text
    assert verdict(check.replacing_trace, EX6["my_replacing"])[0]
    assert verdict(check.accumulating_trace, EX6["my_accumulating"])[0]


def test_sweep_check_tests_the_terminal_rule():
    def backs_up_terminals(mdp, pi, V, gamma):
        for s in range(mdp.n_states):
            V[s] = sum(
                pi[s, a]
                * sum(
                    mdp.prob[s, a, k] * (mdp.reward[s, a, k] + gamma * V[mdp.next_state[s, a, k]])
                    for k in range(mdp.n_outcomes[s, a])
                )
                for a in range(mdp.n_actions)
            )

    ok, text = verdict(check.evaluation_sweep, backs_up_terminals)
    assert not ok and "a terminal state keeps the value 0" in text


def test_planning_checks_test_the_terminal_rule():
    def dyna_no_terminal(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
        for _ in range(n):
            s = seen[int(rng.random() * len(seen))]
            a = taken[s][int(rng.random() * len(taken[s]))]
            s2, r = model[s, a]
            Q[s][a] += alpha * (r + gamma * max(Q[s2]) - Q[s][a])

    def ps_no_terminal(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
        EX7["ps_reflect"](Q, model, predecessors, queue, s, a, alpha, gamma, eta, [False] * len(terminal))

    ok, text = verdict(check.dyna_planning, dyna_no_terminal)
    assert not ok and "n planning updates, drawn and computed as Dyna-Q does (0/2)" in text
    ok, text = verdict(check.ps_reflection, ps_no_terminal)
    assert not ok and "one reflection: the signed update, then |delta| priorities with increase-key (0/2)" in text


def test_ps_reflection_that_pops_the_pair_passes():
    solution = EX7["ps_reflect"]

    def pops(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
        queue.pop((s, a), None)  # taken off the queue, as the text says it has been
        solution(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal)

    report = check.ps_reflection(pops, quiet=True)
    assert report.passed and report.score == 4, report.text()


def test_ps_mismatch_names_tie_order_only_when_it_is_one():
    solution = EX7["ps_reflect"]

    def signed(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])
        for ps, pa in predecessors.get(s, []):
            p = model[ps, pa][1] + gamma * max(Q[s]) - Q[ps][pa]
            if p > eta and p > queue.get((ps, pa), float("-inf")):
                queue[ps, pa] = p

    def reversed_order(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
        flipped = {k: v[::-1] for k, v in predecessors.items()}
        solution(Q, model, flipped, queue, s, a, alpha, gamma, eta, terminal)

    ok, text = verdict(check.ps_reflection, signed)
    assert not ok and "ties in the queue" not in text
    ok, text = verdict(check.ps_reflection, reversed_order)
    episode_line = next(line for line in text.splitlines() if "inside a Prioritized Sweeping episode" in line)
    assert "PASS" in episode_line or "ties in the queue go to the pair queued first" in episode_line


def test_frequency_hint_names_the_state_not_a_learning_rate():
    def from_s(Q_exp, count, s, a, s2, c, gamma_exp):
        count[s, a] += 1.0
        Q_exp[s, a] = -count[s, a] / c + gamma_exp * max(Q_exp[s])

    ok, text = verdict(check.frequency_update, from_s)
    assert not ok and "no learning rate" not in text and "not of s" in text


def test_boltzmann_unscaled_draw_gets_no_overflow_hint():
    def unscaled(q, T, rng):
        best = max(q)
        w = [np.exp((x - best) / T) for x in q]
        u, acc = rng.random(), 0.0
        for a, x in enumerate(w):
            acc += x
            if u < acc:
                return a
        return len(q) - 1

    ok, text = verdict(check.boltzmann_choice, unscaled)
    assert not ok and "overflows" not in text and "rng.random() * sum(w)" in text
    assert verdict(check.boltzmann_choice, EX4["my_boltzmann"])[0]


def test_batch_td_text_reads_as_a_product():
    for folder in ("exercises", "solutions"):
        text = (ROOT / folder / "02-fundamentals.ipynb").read_text()
        assert "V(s1) = 0.75 (gamma" not in text and "V(s1) = 0.75 * (gamma + gamma^2)" in text


# -- the experiment and derivation tasks (issue 20): each check accepts the solution's answer and rejects a
# wrong one with a reason. The solution's experiment runs once; the wrong answers are edits of its dict.
EX3 = solution_functions("03-simulator.ipynb")
EX5 = solution_functions("05-on-off-policy.ipynb")


def _edited(answer, **changes):
    return lambda: {**answer, **changes}


def test_cliff_behaviour_experiment_judges_the_verdicts():
    answer = EX1["my_cliff_experiment"]()
    assert verdict(check.cliff_behaviour, lambda: answer)[0]
    ok, text = verdict(check.cliff_behaviour, _edited(answer, behaves_optimally=True))
    assert not ok and "behaves_optimally should be False" in text
    ok, text = verdict(check.cliff_behaviour, _edited(answer, optimal_steps=17))
    assert not ok and "takes 13 steps" in text
    ok, text = verdict(check.cliff_behaviour, lambda: [answer])
    assert not ok and "return a dict" in text


def test_evaluation_experiment_names_swapped_sweeps_and_a_wrong_bound():
    answer = EX2["my_evaluation_experiment"]()
    assert verdict(check.evaluation_experiment, lambda: answer)[0]
    swapped = _edited(answer, in_place_sweeps=answer["two_array_sweeps"], two_array_sweeps=answer["in_place_sweeps"])
    ok, text = verdict(check.evaluation_experiment, swapped)
    assert not ok and "the two are swapped" in text
    ok, text = verdict(check.evaluation_experiment, _edited(answer, bound=0.95 * 1e-6))
    assert not ok and "eq. 2.6" in text


def test_two_ways_experiment_rejects_a_dp_path_and_an_off_by_one():
    answer = EX3["my_two_ways_experiment"]()
    assert answer["path_gamma_1"] == -1 and answer["path_gamma_09"] == 13
    assert verdict(check.two_ways_experiment, lambda: answer)[0]
    ok, text = verdict(check.two_ways_experiment, _edited(answer, path_gamma_1=13))
    assert not ok and "value iteration's Q gives -1 and 13" in text
    ok, text = verdict(check.two_ways_experiment, _edited(answer, closed_episode=answer["closed_episode"] - 1))
    assert not ok and "first falls below 0.01" in text


def test_exploration_verdict_rejects_the_reversed_difference_and_a_wrong_verdict():
    answer = EX4["my_exploration_experiment"]()
    assert answer["verdict"] == "Boltzmann" and verdict(check.exploration_verdict, lambda: answer)[0]
    reversed_ = _edited(answer, mean=-answer["mean"], low=-answer["high"], high=-answer["low"])
    ok, text = verdict(check.exploration_verdict, reversed_)
    assert not ok and "Boltzmann minus epsilon-greedy" in text
    ok, text = verdict(check.exploration_verdict, _edited(answer, verdict="undecided"))
    assert not ok and "should be 'Boltzmann'" in text


def test_cliff_edge_epsilon_accepts_the_dp_answer_within_the_tolerance_only():
    answer = EX5["my_edge_experiment"]()
    assert verdict(check.cliff_edge_epsilon, lambda: answer)[0]
    ok, text = verdict(check.cliff_edge_epsilon, _edited(answer, leave_edge=0.1))  # the thesis's epsilon
    assert not ok and "look below 0.1" in text
    ok, text = verdict(check.cliff_edge_epsilon, _edited(answer, top_row=answer["top_row"] + 0.001))
    assert not ok and "top row" in text


def test_edge_value_rejects_a_missing_undiscounted_case_and_an_extra_step():
    assert verdict(check.edge_value, EX5["edge_value"])[0]

    def no_gamma_one(n, gamma, step, goal):
        return step * (1 - gamma ** (n - 1)) / (1 - gamma) + gamma ** (n - 1) * goal

    def one_step_too_many(n, gamma, step, goal):
        return EX5["edge_value"](n + 1, gamma, step, goal)

    ok, text = verdict(check.edge_value, no_gamma_one)
    assert not ok and "ZeroDivisionError" in text
    ok, text = verdict(check.edge_value, one_step_too_many)
    assert not ok and "n - 1 of them pay step" in text


def test_safe_alpha_rejects_the_limit_for_every_k():
    assert verdict(check.safe_alpha, EX6["safe_alpha"])[0]

    def limit_only(gamma, lam, k):
        return 1 - gamma * lam

    ok, text = verdict(check.safe_alpha, limit_only)
    assert not ok and "the trace is still smaller" in text


def test_overshoot_experiment_rejects_a_wrong_rule_and_bound():
    answer = EX6["my_overshoot_experiment"]()
    assert answer == {"accumulating": 0.5, "replacing": None, "bound": pytest.approx(0.145)}
    assert verdict(check.overshoot_experiment, lambda: answer)[0]
    ok, text = verdict(check.overshoot_experiment, _edited(answer, replacing=1.0))
    assert not ok and "no alpha at which |Q| exceeds 1" in text
    ok, text = verdict(check.overshoot_experiment, _edited(answer, bound=1 / (1 - 0.95 * 0.9)))
    assert not ok and "1 - gamma lambda" in text


def test_planning_verdict_rejects_an_undecided_saving_called_fewer():
    answer = EX7["my_planning_experiment"]()
    assert (answer["verdict_five"], answer["verdict_fifty"]) == ("fewer", "undecided")
    assert verdict(check.planning_verdict, lambda: answer)[0]
    ok, text = verdict(check.planning_verdict, _edited(answer, verdict_fifty="fewer"))
    assert not ok and "verdict_fifty should be 'undecided'" in text
    flipped = _edited(answer, five_vs_none=tuple(-x for x in answer["five_vs_none"]))
    ok, text = verdict(check.planning_verdict, flipped)
    assert not ok and "the other way round" in text


def test_every_exercise_has_an_experiment_and_hides_what_you_should_see():
    for path in sorted((ROOT / "exercises").glob("*.ipynb")):
        nb = nbformat.read(path, as_version=4)
        headings = [c.source for c in nb.cells if c.cell_type == "markdown" and c.source.startswith("## ")]
        assert any("Experiment" in h.splitlines()[0] for h in headings), path.name
        for c in nb.cells:
            if c.cell_type == "markdown" and "What you should see" in c.source:
                assert "<details><summary>What you should see</summary>" in c.source, path.name


def test_no_solution_line_appears_in_its_exercise():
    for src in sorted((ROOT / "solutions").glob("*.ipynb")):
        lines, inside = [], False
        for cell in nbformat.read(src, as_version=4).cells:
            for line in cell.source.splitlines() if cell.cell_type == "code" else ():
                s = line.strip()
                if s in ("### BEGIN SOLUTION", "### END SOLUTION"):
                    inside = s == "### BEGIN SOLUTION"
                elif inside and len(s) >= 4 and not s.startswith("#"):
                    lines.append(s)
        nb = nbformat.read(ROOT / "exercises" / src.name, as_version=4)
        text = "\n".join(c.source for c in nb.cells)
        assert not [s for s in lines if s in text], src.name


def _solution_lines(path, shortest=12):
    """The lines of a solution notebook's solution blocks (not comments), at least ``shortest`` long."""
    lines, inside = [], False
    for cell in nbformat.read(path, as_version=4).cells:
        for line in cell.source.splitlines() if cell.cell_type == "code" else ():
            s = line.strip()
            if s in ("### BEGIN SOLUTION", "### END SOLUTION"):
                inside = s == "### BEGIN SOLUTION"
            elif inside and len(s) >= shortest and not s.startswith("#"):
                lines.append(s)
    return lines


def _stored_text(path):
    """A notebook's sources and its stored text outputs."""
    parts = []
    for cell in nbformat.read(path, as_version=4).cells:
        parts.append(cell.source)
        for out in cell.get("outputs", []):
            parts.append(out.get("text", ""))
            parts.append("".join(out.get("data", {}).get("text/plain", "")))
    return "\n".join(parts)


def test_no_solution_line_appears_in_a_lesson_or_replication_notebook():
    # Set-up lines (loading a problem, a settings dict) are allowed: a lesson and an answer both start so.
    setup = ("rl.problems.load(", "settings = dict(", "import ")
    lines = {
        (src.name, s)
        for src in sorted((ROOT / "solutions").glob("*.ipynb"))
        for s in _solution_lines(src)
        if not any(word in s for word in setup)
    }
    found = []
    for notebook in sorted((ROOT / "chapters").glob("*.ipynb")) + sorted((ROOT / "replication").glob("*.ipynb")):
        text = _stored_text(notebook)
        found += [f"{notebook.name}: {s} (from {name})" for name, s in sorted(lines) if s in text]
    assert found == [], "solution lines outside solutions/:\n" + "\n".join(found)
