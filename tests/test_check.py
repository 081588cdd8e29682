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
    namespace = {"np": np, "rl": rl, "sample_outcome": sample_outcome, "sample_start": sample_start, "select": select}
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
