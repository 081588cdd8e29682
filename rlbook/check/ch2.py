"""Checks of exercise 2: a policy-evaluation sweep, greedy improvement, a batch TD(0) pass."""

from __future__ import annotations

import numpy as np

from . import Fail, Report, call, criterion, num, show
from .cases import problem, random_mdp

__all__ = ["evaluation_sweep", "greedy_policy", "batch_td_pass"]


# -- chapter 2: policy evaluation, greedy improvement, batch TD -------------------------------------
def evaluation_sweep(fn, *, quiet=False) -> Report:
    """Check ``fn(mdp, pi, V, gamma)``, one in-place sweep of iterative policy evaluation (eq. 2.5):
    for every non-terminal state in order, V[s] <- sum_a pi[s, a] sum_k prob (reward + gamma V[s']),
    reading values already updated in this sweep. ``pi`` is an (S, A) matrix of probabilities; the
    function changes ``V`` and returns nothing."""
    from ..dp import evaluation_sweep as reference_sweep
    from ..dp import policy_matrix

    report = Report("Exercise 2.1 - one sweep of policy evaluation")

    def run_case(i, c):
        mdp, gamma, seed = c
        g = np.random.default_rng(seed)
        pi = g.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states)
        deterministic = policy_matrix(g.integers(mdp.n_actions, size=mdp.n_states), mdp.n_states, mdp.n_actions)
        rows = g.random(mdp.n_states) < 0.4  # some states follow one action only
        pi[rows] = deterministic[rows]
        V0 = np.round(g.normal(size=mdp.n_states), 2)
        V0[mdp.terminal] = 0.0
        want = V0.copy()
        reference_sweep(mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, want, want, 0.0)
        mine = V0.copy()
        out = call(fn, (mdp, pi.copy(), mine, gamma), i)
        if out is not None and np.shape(out) == mine.shape and not np.array_equal(np.asarray(out), V0):
            mine = np.asarray(out, dtype=float)  # returned instead of changed in place: accept
        bad = np.flatnonzero(~np.isclose(mine, want, rtol=1e-12, atol=1e-12))
        if bad.size:
            s = int(bad[0])
            hint = ""
            jacobi = V0.copy()
            reference_sweep(
                mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal, pi, gamma, jacobi, V0.copy(), 0.0
            )
            if np.allclose(mine, jacobi, atol=1e-12):
                hint = (
                    " (your sweep reads the old values everywhere; in place, states later in the sweep use "
                    "the values already updated)"
                )
            elif mdp.terminal[s]:
                hint = " (a terminal state keeps the value 0)"
            raise Fail(
                f"case {i} ({mdp.name}, gamma={gamma:g}): state {s}: your value is {num(mine[s])}, "
                f"expected {num(want[s])} after one sweep{hint}"
            )

    # The terminal rule: a world whose terminal state has outcomes with rewards (a table may hold
    # anything there), so a sweep that backs up a terminal state gives it a value other than 0.
    mdps = [(random_mdp(1), 0.9, 1), (random_mdp(2), 1.0, 2), (problem("sutton-cliff").to_mdp(), 0.9, 3)]
    mdps += [(_live_terminal(random_mdp(3)), 0.9, 6)]
    criterion(report, "one in-place sweep, as the reference computes it", 2, (mdps, 2), run_case)  # grading/
    return show(report, quiet)


def _live_terminal(mdp):
    """A copy of ``mdp`` (its tables as a plain namespace) whose terminal states have outcomes with
    rewards; the sweep must leave them at 0 all the same."""
    from types import SimpleNamespace

    names = ("next_state", "prob", "reward", "n_outcomes", "terminal", "n_states", "n_actions")
    copy = SimpleNamespace(**{k: np.array(getattr(mdp, k)) if k not in ("n_states", "n_actions") else getattr(mdp, k)
                              for k in names})  # fmt: skip
    copy.name = f"{mdp.name}, terminal rows with rewards"
    for t in np.flatnonzero(copy.terminal):
        copy.next_state[t, :, 0] = 0
        copy.prob[t, :, 0] = 1.0
        copy.reward[t, :, 0] = 2.0
        copy.n_outcomes[t, :] = 1
    return copy


def greedy_policy(fn, *, quiet=False) -> Report:
    """Check ``fn(Q)``, the greedy deterministic policy of an (S, A) table: per state the lowest-index
    action among those within 1e-12 * max(1, |best|) of the best (the tie rule of ``rlbook.greedy``
    for dynamic programming), as an (S,) integer array."""
    from ..greedy import TIE_TOL, first_best

    report = Report("Exercise 2.2 - greedy policy improvement")

    def run_case(i, Q):
        got = call(fn, (Q.copy(),), i)
        want = first_best(Q, tol=TIE_TOL)
        got = np.asarray(got)
        if got.shape != want.shape:
            raise Fail(f"case {i}: you returned shape {got.shape}, expected one action per state {want.shape}")
        bad = np.flatnonzero(got != want)
        if bad.size:
            s = int(bad[0])
            row = ", ".join(repr(float(x)) for x in Q[s])
            hint = ""
            top = Q[s].max()
            if 0 <= got[s] < Q.shape[1] and Q[s, got[s]] == top == Q[s, want[s]] and got[s] > want[s]:
                hint = " (among tied best actions take the lowest index)"
            elif not 0 <= got[s] < Q.shape[1]:
                hint = " (that is not an action)"
            elif Q[s, got[s]] < top - 1e-9 * max(1.0, abs(top)):
                hint = " (that action is not among the best)"
            elif got[s] < want[s]:
                hint = (
                    " (that action is not tied with the best: actions tie within 1e-12 * max(1, |best|), a relative "
                    "tolerance, and no more)"
                )
            else:
                hint = (
                    " (these actions are tied: within 1e-12 * max(1, |best|) of the best, a tolerance relative to |Q|)"
                )
            raise Fail(
                f"case {i}: state {s} with Q = [{row}]: you chose action {int(got[s])}, expected {int(want[s])}{hint}"
            )

    g = np.random.default_rng(7)
    untied = [g.normal(size=(6, 4)) for _ in range(2)]
    ties = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 2.0, -1.0], [-3.0, -3.0, -5.0, -3.0], [5.0, 1.0, 5.0, 5.0]])
    near = np.array([[1.0, 1.0 + 1e-15, 0.0], [0.3, 0.1 + 0.2, 0.2], [-1e6, -1e6 * (1 + 1e-13), 0.0 - 2e6]])
    # Gaps just above and just below the tolerance, at |Q| near 1 and near 1e6: an absolute tolerance
    # (1e-12 or 1e-3), np.isclose's defaults or a relative one of another size each choose wrongly here.
    gaps = np.array(
        [
            [1.0, 1.0 + 4e-12, 0.0],  # not tied: 4e-12 > 1e-12
            [1e6, 1e6 + 5e-7, 0.0],  # tied: 5e-7 < 1e-12 * 1e6
            [1e6, 1e6 + 3e-6, 0.0],  # not tied: 3e-6 > 1e-6
            [-1e6 - 8e-7, -1e6, 5.0 - 2e6],  # tied: 8e-7 < 1e-6
            [0.5, 0.5 + 2e-4, 0.5 + 1e-3],  # not tied: a 1e-3 tolerance ties all three
        ]
    )
    # The hidden cases (one each) are in the grader-only grading/hidden.py.
    criterion(report, "the best action where it is unique", 1, (untied, 1), run_case)
    criterion(report, "ties go to the lowest index, within the tolerance", 2, ([ties, near, gaps], 1), run_case)
    return show(report, quiet)


def batch_td_pass(fn, *, quiet=False) -> Report:
    """Check ``fn(V, episodes, alpha, gamma)``, one pass of batch TD(0) (Sutton & Barto sec. 6.3,
    thesis fig. 2.8): for every step (s, r, s2) of every episode add alpha * (r + gamma V[s2] - V[s])
    to an increment of s, with V of the episode's end taken as 0, and only after the whole pass add
    the increments to V. Returns the new V (an array)."""
    report = Report("Exercise 2.3 - a batch TD(0) pass")

    def reference(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        inc = np.zeros_like(V)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                last = t == len(episode) - 1
                inc[s] += alpha * (r + (0.0 if last else gamma * V[s2]) - V[s])
        return V + inc

    def online(V, episodes, alpha, gamma):
        V = np.array(V, dtype=float)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                last = t == len(episode) - 1
                V[s] += alpha * (r + (0.0 if last else gamma * V[s2]) - V[s])
        return V

    def run_case(i, c):
        V, episodes, alpha, gamma = c
        got = call(fn, (np.array(V, dtype=float), [list(e) for e in episodes], alpha, gamma), i)
        want = reference(V, episodes, alpha, gamma)
        got = np.asarray(got, dtype=float) if got is not None else None
        if got is None or got.shape != want.shape:
            raise Fail(
                f"case {i}: return the new values as an array of {want.size} numbers, got "
                f"{None if got is None else got.shape}"
            )
        bad = np.flatnonzero(~np.isclose(got, want, rtol=1e-12, atol=1e-12))
        if bad.size:
            s = int(bad[0])
            hint = ""
            if np.allclose(got, online(V, episodes, alpha, gamma), atol=1e-12):
                hint = (
                    " (you changed V during the pass; batch updating sums the increments and applies them at the end)"
                )
            raise Fail(
                f"case {i} (alpha={alpha:g}, gamma={gamma:g}): state {s}: your value is {num(got[s])}, "
                f"expected {num(want[s])} after one pass{hint}"
            )

    # Fig 2.8's episodes: s1 -> s2 -> s5 (end) with rewards 0, 0; three times s2 -> s3 -> s4 (end), rewards 1, 1.
    fig = [[(0, 0.0, 1), (1, 0.0, 4)]] + [[(1, 1.0, 2), (2, 1.0, 3)]] * 3
    visible = [([0.0] * 5, fig, 0.1, 1.0), ([0.5, 0.2, -0.1, 0.3, 0.0], fig, 0.5, 0.9)]
    criterion(report, "one batch pass over the recorded episodes", 2, (visible, 1), run_case)  # 1 in grading/
    return show(report, quiet)


# -- 2.5 an experiment: in place or two arrays, and how close to V^pi (issue 20) ---------------------------
#: Exercise 2.5's experiment: the uniform random policy on the Dyna maze, evaluated to this residual.
EXPERIMENT_2 = dict(world="sutton-dyna-maze", gamma=0.95, residual=1e-6)
_EXPERIMENT_2_KEYS = ("in_place_sweeps", "two_array_sweeps", "max_error", "bound", "within_bound")


def _evaluation_numbers():
    """Exercise 2.5's numbers as the check computes them (deterministic)."""
    from .. import dp

    e = EXPERIMENT_2
    world = problem(e["world"])
    mdp = dp.as_mdp(world)
    pi = np.full((mdp.n_states, mdp.n_actions), 1.0 / mdp.n_actions)
    gs = dp.policy_evaluation(world, pi, gamma=e["gamma"], residual=e["residual"])
    jacobi = dp.policy_evaluation(world, pi, gamma=e["gamma"], residual=e["residual"], in_place=False)
    exact = dp.exact_values(world, pi, e["gamma"])
    bound = e["gamma"] * e["residual"] / (1 - e["gamma"])
    return gs.sweeps, jacobi.sweeps, float(np.abs(gs.V - exact).max()), bound


def evaluation_experiment(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 2.5's experiment: the sweeps policy evaluation needs in place
    (``in_place_sweeps``) and with two arrays (``two_array_sweeps``) for the uniform random policy on
    the Dyna maze (gamma 0.95, residual 1e-6); the largest error of the in-place values against the
    exact ones (``max_error``), the bound of eq. 2.6 (``bound``: gamma eps / (1 - gamma)) and whether
    the error is within it (``within_bound``)."""
    from .ch1 import _experiment_answer, _near, _same_verdict

    report = Report("Exercise 2.5 - Experiment: in place or two arrays, and how close?")
    answer = _experiment_answer(fn, _EXPERIMENT_2_KEYS, "my_evaluation_experiment")
    in_place, two, error, bound = _evaluation_numbers()
    one = ([None], [])

    def sweeps(i, _):
        got = (answer["in_place_sweeps"], answer["two_array_sweeps"])
        if got != (in_place, two):
            swapped = " (the two are swapped)" if got == (two, in_place) else ""
            raise Fail(
                f"you report {got[0]} sweeps in place and {got[1]} with two arrays; rl.dp.policy_evaluation takes "
                f"{in_place} and {two}{swapped}"
            )

    def accuracy(i, _):
        if not _near(answer["bound"], bound):
            raise Fail(f"bound is {answer['bound']!r}; eq. 2.6 gives gamma * residual / (1 - gamma) = {num(bound)}")
        if not _near(answer["max_error"], error, rel=1e-6, abs_tol=1e-12):
            raise Fail(
                f"max_error is {answer['max_error']!r}; the largest |V - V^pi| of the in-place result against "
                f"rl.dp.exact_values is {num(error)}"
            )
        if not _same_verdict(answer["within_bound"], error <= bound):
            raise Fail(f"within_bound should be {error <= bound}: the error {num(error)}, the bound {num(bound)}")

    criterion(report, "the sweeps of the two kinds of evaluation", 1, one, sweeps)
    criterion(report, "the error against the exact values, the bound of eq. 2.6 and the verdict", 2, one, accuracy)
    return show(report, quiet)


__all__ += ["evaluation_experiment", "EXPERIMENT_2"]
