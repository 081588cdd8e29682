"""Checks of exercise 4: greedy, epsilon-greedy and Boltzmann selection with the library's draw
rules, and the exploration-value update of frequency-based exploration.

Selection is checked seed for seed: the student's function and the library's get generators in the
same state, and must return the same action *and* leave the generator in the same state (the same
draws). Then a whole run: the student's function becomes a registered strategy (reference backend
only) and must give the same episodes and Q table as the library's strategy, to the last bit.
Known mistakes are recognised and named (the reason says which one).
"""

from __future__ import annotations

import math

import numpy as np

from . import TIME_LIMIT, Fail, Report, call, criterion, num, show
from .cases import problem, random_mdp

__all__ = ["greedy_choice", "epsilon_greedy_choice", "boltzmann_choice", "frequency_update"]


# -- the rules, as the exercise states them (the library's own functions are the reference) ---------
def _reference_greedy(q, rng):
    from ..greedy import greedy_action

    return greedy_action(list(map(float, q)), rng)


def _reference_epsilon(q, epsilon, rng):
    from ..explore import EpsilonGreedy

    return EpsilonGreedy(epsilon).select([list(map(float, q))], 0, rng)


def _reference_boltzmann(q, T, rng):
    from ..explore import Boltzmann

    return Boltzmann(T).select([list(map(float, q))], 0, rng)


# -- known mistakes: what a plausible wrong answer returns (to name it in the verdict) -------------
def _first_index(q, rng):
    return int(np.argmax(q))


def _draw_always(q, rng):
    u = rng.random()
    best = max(q)
    tied = [a for a, x in enumerate(q) if x == best]
    return tied[int(u * len(tied))]


def _integers_among_ties(q, rng):
    best = max(q)
    tied = [a for a, x in enumerate(q) if x == best]
    return tied[0] if len(tied) == 1 else tied[int(rng.integers(len(tied)))]


GREEDY_MISTAKES = {
    "first index": (_first_index, "you always take the first of the tied actions (argmax); break ties at random"),
    "draw always": (_draw_always, "you make a random draw even when one action is best; draw only on a tie"),
    "integers": (
        _integers_among_ties,
        "you pick the tied action with rng.integers or rng.choice; use one u = rng.random() and "
        "take the floor(u * n)-th tied action in index order",
    ),
}


def _eps_excludes_greedy(q, epsilon, rng):
    if rng.random() < epsilon:
        greedy = int(np.argmax(q))
        others = [a for a in range(len(q)) if a != greedy]
        return others[int(rng.random() * len(others))]
    return _reference_greedy(q, rng)


def _eps_two_draws(q, epsilon, rng):
    u, random_action = rng.random(), int(rng.random() * len(q))
    return random_action if u < epsilon else _reference_greedy(q, rng)


def _eps_inverted(q, epsilon, rng):
    if rng.random() >= epsilon:
        return int(rng.random() * len(q))
    return _reference_greedy(q, rng)


def _eps_argmax(q, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.random() * len(q))
    return int(np.argmax(q))


def _eps_integers(q, epsilon, rng):
    if rng.random() < epsilon:
        return int(rng.integers(len(q)))
    return _reference_greedy(q, rng)


EPSILON_MISTAKES = {
    "excludes greedy": (
        _eps_excludes_greedy,
        "your random branch leaves out the greedy action; with probability "
        "epsilon every action (the greedy one too) is equally likely",
    ),
    "two draws": (
        _eps_two_draws,
        "you draw the random action before you know whether to explore; draw it only when u < epsilon",
    ),
    "inverted": (_eps_inverted, "you explore when u >= epsilon; explore when u < epsilon"),
    "argmax": (
        _eps_argmax,
        "your greedy branch takes the first of the tied actions (argmax); break ties with the "
        "greedy rule of exercise 4.1",
    ),
    "integers": (_eps_integers, "you draw the random action with rng.integers; use int(rng.random() * n)"),
}


def _boltz_no_shift(q, T, rng):
    w = [math.exp(x / T) for x in q]
    u, acc = rng.random() * sum(w), 0.0
    for a, x in enumerate(w):
        acc += x
        if u < acc:
            return a
    return len(q) - 1


def _boltz_unscaled(q, T, rng):
    best = max(q)
    w = [math.exp((x - best) / T) for x in q]
    u, acc = rng.random(), 0.0
    for a, x in enumerate(w):
        acc += x
        if u < acc:
            return a
    return len(q) - 1


def _boltz_no_shift_numpy(q, T, rng):
    w = np.exp(np.asarray(q, dtype=float) / T)
    p = w / w.sum()
    u, acc = rng.random(), 0.0
    for a, x in enumerate(p):
        acc += x
        if u < acc:
            return a
    return len(q) - 1


def _boltz_no_T(q, T, rng):
    return _reference_boltzmann(q, 1.0, rng)


def _boltz_minimises(q, T, rng):
    return _reference_boltzmann([-x for x in q], T, rng)


BOLTZMANN_MISTAKES = {
    "no shift": (
        _boltz_no_shift,
        "you compute exp(Q / T) without subtracting the largest Q first; "
        "use exp((Q - max Q) / T), which cannot overflow",
    ),
    "no shift (numpy)": (
        _boltz_no_shift_numpy,
        "you compute exp(Q / T) without subtracting the largest Q first, which overflows to inf here (and "
        "inf / inf is nan); use exp((Q - max Q) / T), which cannot overflow",
    ),
    "unscaled draw": (
        _boltz_unscaled,
        "your draw u = rng.random() is not scaled to the weights: draw u = rng.random() * sum(w) (or divide "
        "the weights by their sum)",
    ),
    "no T": (_boltz_no_T, "your weights ignore the temperature; divide by T"),
    "minimises": (_boltz_minimises, "you favour the lowest values; the weight exp((Q - max) / T) favours the highest"),
}


def _named(mistakes, args, got, seed, state):
    """The first known mistake that returns what the student returned on this case and leaves the
    generator where the student's left it, if any."""
    for _, (fn, text) in mistakes.items():
        rng = np.random.default_rng(seed)
        try:
            with np.errstate(all="ignore"):
                if fn(*args, rng) == got and _state(rng) == state:
                    return text
        except Exception:  # noqa: BLE001 - a mistake that fails on the case simply does not match
            continue
    return ""


def _fmt_row(q):
    return "[" + ", ".join(f"{float(x):g}" for x in q) + "]"


def _state(rng):
    return rng.bit_generator.state["state"]["state"]


def _stable_without_shift(args) -> bool:
    """Whether exp(Q / T), not shifted by max Q, gives finite probabilities on this case."""
    q, T = args
    with np.errstate(all="ignore"):
        w = np.exp(np.asarray(q, dtype=float) / T)
        return bool(np.all(np.isfinite(w / w.sum())))


def _same_on_probes(fn, mistakes, hint, i) -> bool:
    """Whether ``fn`` chooses as the mistake whose hint is ``hint`` on small, stable cases."""
    match = [mistake for mistake, text in mistakes.values() if text == hint]
    if not match:
        return False
    for seed in range(5):
        args = (np.array([0.0, 0.5, 1.0]), 1.0)
        mine, theirs = np.random.default_rng(seed), np.random.default_rng(seed)
        try:
            if call(fn, args + (mine,), i) != match[0](*args, theirs):
                return False
        except Fail:
            return False
    return True


def _check_rows(fn, reference, mistakes, extra_name=None, overflow_hint=False):
    """A criterion over (q, extra, seed) cases: the same action and the same draws as the reference."""

    def run_case(i, case):
        q, extra, seed = case
        args = (np.array(q, dtype=np.float64),) + (() if extra is None else (extra,))
        mine, ref = np.random.default_rng(seed), np.random.default_rng(seed)
        where = f"case {i}: q = {_fmt_row(q)}" + ("" if extra is None else f", {extra_name} = {extra:g}")
        where += f", seed {seed}"
        big = overflow_hint and max(abs(float(x)) for x in q) / extra > 700.0
        try:
            with np.errstate(all="ignore"):
                got = call(fn, args + (mine,), i)
        except Fail as fail:
            if big and "Overflow" in str(fail) and _overflows(args):
                raise Fail(
                    f"{where}: {fail} (exp(Q / T) overflows here; subtract the largest Q first: "
                    "exp((Q - max Q) / T) is at most 1)"
                ) from None
            raise
        want = reference(*args, ref)
        if not isinstance(got, (int, np.integer)) or isinstance(got, bool):
            raise Fail(f"{where}: return the action as an integer index, got {got!r}")
        if got != want:
            hint = _named(mistakes, args, got, seed, _state(mine))
            # Where exp(Q / T) is not finite, a missing shift is the likely cause, unless the student's
            # rule behaves as the named mistake also on a case where nothing overflows.
            if overflow_hint and not _stable_without_shift(args) and not _same_on_probes(fn, mistakes, hint, i):
                hint = (
                    "exp(Q / T) overflows or underflows here: every weight is inf or 0, and inf / inf or 0 / 0 "
                    "is nan; use exp((Q - max Q) / T), whose largest weight is 1"
                )
            raise Fail(f"{where}: you chose action {int(got)}, expected {want}" + (f" ({hint})" if hint else ""))
        if _state(mine) != _state(ref):
            hint = _named(mistakes, args, got, seed, _state(mine))
            extra_draws = "more" if _draws(mine, seed) > _draws(ref, seed) else "fewer"
            raise Fail(
                f"{where}: the right action, but you made {extra_draws} random draws than the rule "
                f"({_draws(ref, seed)})" + (f" ({hint})" if hint else "")
            )

    return run_case


def _overflows(args) -> bool:
    """Whether exp(Q / T) without the shift overflows on this case (the overflow hint's premise)."""
    q, T = args[0], args[1]
    return max(float(x) for x in q) / T > 709.0


def _draws(rng, seed, limit=16):
    """How many rng.random() draws from ``seed`` give ``rng``'s state (up to ``limit``; else limit+1)."""
    probe = np.random.default_rng(seed)
    target = _state(rng)
    for k in range(limit + 1):
        if _state(probe) == target:
            return k
        probe.random()
    return limit + 1


def _rows(seed, n, *, ties=True):
    """Random Q rows: 2 to 8 actions, half of them with exact ties at the best value."""
    g = np.random.default_rng(seed)
    rows = []
    for k in range(n):
        size = int(g.integers(2, 9))
        q = np.round(g.normal(scale=3.0, size=size), 1)
        if ties and k % 2 == 0:
            tied = g.choice(size, size=int(g.integers(2, size + 1)), replace=False)
            q[tied] = q.max() + float(g.integers(0, 3))
        rows.append(q.tolist())
    return rows


# -- whole runs: the student's function as a registered strategy (reference backend) -------------
_STRATEGIES: dict = {}
_CURRENT: dict = {}


def _student_strategy(kind):
    """A Strategy class for ``kind``, registered once (reference only); its code calls the student's
    function stored in ``_CURRENT[kind]`` (so a new attempt needs no new class)."""
    if kind in _STRATEGIES:
        return _STRATEGIES[kind]
    from ..explore import Strategy, directed_select
    from ..parts import Int, Real, register

    if kind == "greedy":

        def select(explore, Q, s, rng, ctx):
            return _CURRENT["greedy"](np.asarray(Q[s]), rng)

        cls = type("YourGreedy", (Strategy,), {"__doc__": "The exercise's greedy choice."})
        cls = register(select=select, kernel=None)(cls)
    elif kind == "epsilon":

        def select(explore, Q, s, rng, ctx):
            return _CURRENT["epsilon"](np.asarray(Q[s]), explore.epsilon, rng)

        cls = type("YourEpsilonGreedy", (Strategy,), {"epsilon": Real(0.1, 0.0, 1.0), "__doc__": "The exercise's."})
        cls = register(select=select, kernel=None)(cls)
    elif kind == "boltzmann":

        def select(explore, Q, s, rng, ctx):
            return _CURRENT["boltzmann"](np.asarray(Q[s]), explore.T, rng)

        cls = type(
            "YourBoltzmann", (Strategy,), {"T": Real(1.0, 0.0, None, low_open=True), "__doc__": "The exercise's."}
        )
        cls = register(select=select, kernel=None)(cls)
    else:

        def observe(explore, s, a, r, s2, change, ctx):
            _CURRENT["frequency"](explore.Q_exp, explore.count, s, a, s2, explore.c, explore.gamma_exp)

        def arrays(self, mdp):
            shape = (mdp.n_states, mdp.n_actions)
            return {"Q_exp": np.zeros(shape), "count": np.zeros(shape)}

        body = {
            "c": Real(1.0, 0.0, None, low_open=True),
            "gamma_exp": Real(0.9, 0.0, 1.0),
            "explore_episodes": Int(400, 0),
            "ARRAYS": ("Q_exp", "count"),
            "arrays": arrays,
            "__doc__": "Frequency-based exploration with the exercise's update.",
        }
        cls = register(select=directed_select, observe=observe, kernel=None)(
            type("YourFrequencyBased", (Strategy,), body)
        )
    _STRATEGIES[kind] = cls
    return cls


def _same_runs(kind, fn, cases):
    """A criterion: whole Q-learning runs with the student's strategy equal the library's."""
    from ..agents.onestep import QLearning
    from ..run import run

    def world_of(name, seed):
        return random_mdp(seed, n_states=9, n_actions=4) if name == "random MDP" else problem(name, max_steps=400)

    def run_case(i, c):
        name, mine_strategy, ref_strategy, episodes, seed = c
        world = world_of(name, seed)
        _CURRENT[kind] = fn
        agent = QLearning(alpha=0.5, gamma=0.95, explore=mine_strategy)
        mine = call(
            lambda: run(world, agent, episodes=episodes, seed=seed, backend="reference", progress=False),
            (),
            i,
            limit=5 * TIME_LIMIT,
        )
        ref = run(
            world,
            QLearning(alpha=0.5, gamma=0.95, explore=ref_strategy),
            episodes=episodes,
            seed=seed,
            backend="reference",
            progress=False,
        )
        where = f"case {i} ({name}, {ref_strategy!r}, seed {seed})"
        for e in range(episodes):
            if mine.steps[0, e] != ref.steps[0, e] or mine.reward[0, e] != ref.reward[0, e]:
                raise Fail(
                    f"{where}: episode {e + 1} took {mine.steps[0, e]} steps (reward {num(mine.reward[0, e])}), "
                    f"expected {ref.steps[0, e]} (reward {num(ref.reward[0, e])})"
                )
        diff = np.argwhere(mine.Q[0] != ref.Q[0])
        if diff.size:
            s, a = diff[0]
            raise Fail(
                f"{where}: after {episodes} episodes Q[{s}, {a}] = {num(mine.Q[0, s, a])}, "
                f"expected {num(ref.Q[0, s, a])}"
            )

    return run_case


# -- the checks ---------------------------------------------------------------------------------------
def greedy_choice(fn, *, quiet=False) -> Report:
    """Check ``fn(q, rng)``, the greedy action of one row of Q (a 1-D array): the best action, and
    among exact ties one draw ``u = rng.random()`` picks the ``floor(u * n)``-th of the ``n`` tied
    actions in index order; no draw when one action is best."""
    report = Report("Exercise 4.1 - greedy choice with random tie-breaking")
    unique = [(q, None, s) for s, q in enumerate(_rows(1, 12, ties=False))]
    ties = [([0.0, 0.0, 0.0, 0.0], None, 3), ([-1.0, 2.0, 2.0, -4.0, 2.0], None, 5), ([-3.0, -3.0], None, 8)]
    ties += [(q, None, 20 + s) for s, q in enumerate(_rows(2, 40))]
    hidden = 60  # in the grader-only grading/hidden.py, as are the other checks' hidden cases
    criterion(
        report,
        "the best action, no draw when it is unique",
        1,
        (unique, []),
        _check_rows(fn, _reference_greedy, GREEDY_MISTAKES),
    )
    criterion(
        report,
        "ties: one draw picks among the tied actions",
        2,
        (ties, hidden),
        _check_rows(fn, _reference_greedy, GREEDY_MISTAKES),
    )
    cls = _student_strategy("greedy")
    from ..explore import Greedy

    runs = [("hidden-goal", cls(), Greedy(), 3, 0), ("random MDP", cls(), Greedy(), 5, 1)]
    criterion(report, "whole runs equal rl.Greedy's, seed for seed", 1, (runs, []), _same_runs("greedy", fn, runs))
    return show(report, quiet)


def epsilon_greedy_choice(fn, *, quiet=False) -> Report:
    """Check ``fn(q, epsilon, rng)``: one draw ``u``; if ``u < epsilon``, one more draw for a
    uniformly random action ``int(rng.random() * n)`` (any action, the greedy one included),
    otherwise the greedy action with the tie rule of ``greedy_choice``."""
    report = Report("Exercise 4.2 - epsilon-greedy selection")
    eps = [0.0, 0.1, 0.5, 0.9, 1.0]
    visible = [(q, eps[k % len(eps)], 40 + k) for k, q in enumerate(_rows(5, 60))]
    hidden = 80
    criterion(
        report,
        "the same action and draws as the rule",
        2,
        (visible, hidden),
        _check_rows(fn, _reference_epsilon, EPSILON_MISTAKES, "epsilon"),
    )
    from ..explore import EpsilonGreedy

    cls = _student_strategy("epsilon")
    runs = [("sutton-cliff", cls(0.1), EpsilonGreedy(0.1), 3, 0), ("random MDP", cls(0.3), EpsilonGreedy(0.3), 5, 2)]
    criterion(
        report, "whole runs equal rl.EpsilonGreedy's, seed for seed", 1, (runs, []), _same_runs("epsilon", fn, runs)
    )
    return show(report, quiet)


def boltzmann_choice(fn, *, quiet=False) -> Report:
    """Check ``fn(q, T, rng)``: weights ``w(a) = exp((q(a) - max q) / T)`` (math.exp), one draw
    ``u = rng.random() * sum(w)`` and the first action whose running sum of weights exceeds ``u``.
    Must work for any Q range and any T > 0 (no overflow, and a tiny T becomes greedy)."""
    report = Report("Exercise 4.3 - Boltzmann selection")
    temps = [0.5, 1.0, 3.0, 10.0, 100.0]
    visible = [(q, temps[k % len(temps)], 60 + k) for k, q in enumerate(_rows(7, 50))]
    hidden = 80
    extreme = [
        ([1000.0, 999.0, 0.0], 0.01, 1),
        ([-500.0, -800.0, -500.0], 0.001, 2),
        ([800.0, -800.0], 1.0, 3),
        ([-2.0, -2.0, -2.0, -2.0], 1e-6, 4),
        ([100.0, 98.0, 99.0], 1e-3, 5),
    ]
    criterion(
        report,
        "the same action and draw as the rule",
        2,
        (visible, hidden),
        _check_rows(fn, _reference_boltzmann, BOLTZMANN_MISTAKES, "T"),
    )
    criterion(
        report,
        "large Q over small T: no overflow, greedy in the limit",
        1,
        (extreme, []),
        _check_rows(fn, _reference_boltzmann, BOLTZMANN_MISTAKES, "T", overflow_hint=True),
    )
    from ..explore import Boltzmann

    cls = _student_strategy("boltzmann")
    runs = [("hidden-goal", cls(10.0), Boltzmann(10.0), 3, 0), ("random MDP", cls(0.5), Boltzmann(0.5), 5, 3)]
    criterion(
        report, "whole runs equal rl.Boltzmann's, seed for seed", 1, (runs, []), _same_runs("boltzmann", fn, runs)
    )
    return show(report, quiet)


def _reference_update(Q_exp, count, s, a, s2, c, gamma_exp):
    count[s, a] += 1.0
    Q_exp[s, a] = -count[s, a] / c + gamma_exp * max(Q_exp[s2])


FREQUENCY_MISTAKES = (
    (
        "count after",
        lambda Q, n, s, a, s2, c, g, old, target, Q0: math.isclose(Q[s, a], target + 1.0 / c, rel_tol=1e-9),
        "count this execution first: R_exp = -n(s, a) / c with n including the step just taken",
    ),
    (
        "plus",
        lambda Q, n, s, a, s2, c, g, old, target, Q0: math.isclose(Q[s, a], target + 2.0 * n[s, a] / c, rel_tol=1e-9),
        "the exploration reward is minus the count over c: often-tried pairs look worse",
    ),
    (
        "state s",
        lambda Q, n, s, a, s2, c, g, old, target, Q0: (
            s != s2 and math.isclose(Q[s, a], -n[s, a] / c + g * max(Q0[s]), rel_tol=1e-9, abs_tol=1e-12)
        ),
        "the target takes the best value of the next state, max_b Q_exp[s2, b], not of s",
    ),
    (
        "a learning rate",
        lambda Q, n, s, a, s2, c, g, old, target, Q0: (
            old != target
            and min(old, target) < Q[s, a] < max(old, target)
            and _round_rate((Q[s, a] - old) / (target - old))
        ),
        "Q_exp is overwritten with the new value, not moved part of the way: no learning rate",
    ),
)


def _round_rate(rate) -> bool:
    """Whether ``rate`` is a step size someone would write (0.1, 0.25, 0.5, ...): two decimals."""
    return 0.0 < rate < 1.0 and math.isclose(rate, round(rate, 2), rel_tol=0.0, abs_tol=1e-9)


def frequency_update(fn, *, quiet=False) -> Report:
    """Check ``fn(Q_exp, count, s, a, s2, c, gamma_exp)``, frequency-based exploration's update after
    executing ``a`` in ``s`` and arriving in ``s2``: count the execution, ``count[s, a] += 1``, then
    overwrite ``Q_exp[s, a] = -count[s, a] / c + gamma_exp * max_b Q_exp[s2, b]`` (no learning
    rate). Both (S, A) arrays are changed in place; nothing is returned."""
    report = Report("Exercise 4.4 - the exploration-value update (frequency-based)")

    def case(seed):
        g = np.random.default_rng(seed)
        S, A = int(g.integers(3, 7)), int(g.integers(2, 5))
        count = g.integers(0, 6, size=(S, A)).astype(float)
        Q = -np.round(g.random((S, A)) * 3, 2) * (count > 0)
        s, a, s2 = int(g.integers(S)), int(g.integers(A)), int(g.integers(S))
        return Q, count, s, a, s2, float(g.choice([1.0, 5.0, 0.5])), float(g.choice([0.0, 0.5, 0.9, 0.99]))

    def run_case(i, c):
        Q, count, s, a, s2, cc, g = c
        mine_Q, mine_n = Q.copy(), count.copy()
        call(fn, (mine_Q, mine_n, s, a, s2, cc, g), i)
        want_Q, want_n = Q.copy(), count.copy()
        _reference_update(want_Q, want_n, s, a, s2, cc, g)
        where = f"case {i} (s={s}, a={a}, s2={s2}, c={cc:g}, gamma_exp={g:g}, count[s, a] was {count[s, a]:g})"
        if not np.array_equal(mine_n, want_n):
            bad = tuple(int(i) for i in np.argwhere(mine_n != want_n)[0])
            raise Fail(
                f"{where}: count{list(bad)} is {num(mine_n[bad])}, expected {num(want_n[bad])} "
                "(add 1 to count[s, a], change nothing else)"
            )
        bad = np.argwhere(~np.isclose(mine_Q, want_Q, rtol=1e-12, atol=1e-12))
        if bad.size:
            where_q = tuple(int(i) for i in bad[0])
            hint = ""
            if where_q == (s, a):
                for _, test, text in FREQUENCY_MISTAKES:
                    if test(mine_Q, want_n, s, a, s2, cc, g, Q[s, a], want_Q[s, a], Q):
                        hint = f" ({text})"
                        break
                if not hint and s2 != s and math.isclose(mine_Q[s, a], -want_n[s, a] / cc + g * Q[s2, a], rel_tol=1e-9):
                    hint = " (the target takes the best value max_b Q_exp[s2, b], not the same action's)"
                if not hint and math.isclose(mine_Q[s, a], -want_n[s, a] / cc + max(Q[s2]), rel_tol=1e-9) and g != 1:
                    hint = " (discount the next state's value by gamma_exp)"
            else:
                hint = " (only Q_exp[s, a] changes)"
            raise Fail(
                f"{where}: Q_exp{list(where_q)} is {num(mine_Q[where_q])}, expected {num(want_Q[where_q])}{hint}"
            )

    visible = [case(k) for k in range(8)]
    criterion(report, "one update, as the rule says", 2, (visible, 20), run_case)
    from ..explore import FrequencyBased

    cls = _student_strategy("frequency")
    params = dict(c=5.0, gamma_exp=0.9, explore_episodes=3)
    runs = [
        ("hidden-goal-hard", cls(**params), FrequencyBased(**params), 5, 0),
        (
            "random MDP",
            cls(c=1.0, gamma_exp=0.5, explore_episodes=4),
            FrequencyBased(c=1.0, gamma_exp=0.5, explore_episodes=4),
            6,
            4,
        ),
    ]
    criterion(
        report, "whole runs equal rl.FrequencyBased's, seed for seed", 1, (runs, []), _same_runs("frequency", fn, runs)
    )
    return show(report, quiet)


# -- 4.6 an experiment: epsilon-greedy or Boltzmann on the hidden goal? (issue 20) -------------------------
#: Exercise 4.6's experiment, fixed so that the check can re-run it.
EXPERIMENT_4 = dict(world="hidden-goal", alpha=0.2, gamma=0.99, epsilon=0.1, T=10.0, episodes=200, runs=20, seed=0,
                    last=50)  # fmt: skip
_EXPERIMENT_4_KEYS = ("mean", "low", "high", "verdict")
_VERDICTS_4 = ("epsilon-greedy", "Boltzmann", "undecided")
_RERUN_4: list = []


def _exploration_difference():
    """Exercise 4.6's difference as the check computes it: the reward of the last 50 episodes,
    epsilon-greedy minus Boltzmann, Welch's interval over the runs."""
    if not _RERUN_4:
        from ..agents.onestep import QLearning
        from ..explore import Boltzmann, EpsilonGreedy
        from ..run import compare

        e = EXPERIMENT_4
        agents = {
            "epsilon-greedy": QLearning(alpha=e["alpha"], gamma=e["gamma"], explore=EpsilonGreedy(e["epsilon"])),
            "Boltzmann": QLearning(alpha=e["alpha"], gamma=e["gamma"], explore=Boltzmann(e["T"])),
        }
        cmp = compare(problem(e["world"]), agents, episodes=e["episodes"], runs=e["runs"], seed=e["seed"],
                      progress=False)  # fmt: skip
        _RERUN_4.append(
            cmp.difference("epsilon-greedy", "Boltzmann", metric="reward", episodes=slice(-e["last"], None))
        )
    return _RERUN_4[0]


def exploration_verdict(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 4.6's experiment: Q-learning on the hidden-goal task with
    epsilon-greedy (0.1) and with Boltzmann (T = 10), the difference of their total reward over the
    last 50 episodes (epsilon-greedy minus Boltzmann: ``mean``, ``low``, ``high``, Welch's 95 %
    interval over 20 runs) and the ``verdict``: ``"epsilon-greedy"``, ``"Boltzmann"`` (the one that
    earns more, when the interval excludes 0) or ``"undecided"``. The check re-runs the comparison."""
    from .ch1 import _experiment_answer, _near

    report = Report("Exercise 4.6 - Experiment: epsilon-greedy or Boltzmann on the hidden goal?")
    answer = _experiment_answer(fn, _EXPERIMENT_4_KEYS, "my_exploration_experiment")
    d = _exploration_difference()
    one = ([None], [])

    def interval(i, _):
        got = [answer[k] for k in ("mean", "low", "high")]
        if not all(_near(g, w) for g, w in zip(got, (d.mean, d.low, d.high))):
            hint = " (that is Boltzmann minus epsilon-greedy)" if _near(got[0], -d.mean) else ""
            raise Fail(
                f"you report {', '.join(_shown(g) for g in got)}; re-running the comparison the check finds "
                f"{num(d.mean)} [{num(d.low)}, {num(d.high)}] (Comparison.difference of the reward over the last "
                f"{EXPERIMENT_4['last']} episodes){hint}"
            )

    def verdict(i, _):
        want = "undecided" if not d.excludes_zero else ("epsilon-greedy" if d.mean > 0 else "Boltzmann")
        if answer["verdict"] not in _VERDICTS_4:
            raise Fail(f"verdict must be one of {', '.join(map(repr, _VERDICTS_4))}, got {_shown(answer['verdict'])}")
        if answer["verdict"] != want:
            raise Fail(
                f"the verdict should be {want!r}: the interval [{num(d.low)}, {num(d.high)}] "
                f"{'excludes' if d.excludes_zero else 'includes'} 0"
            )

    criterion(report, "the difference and its interval (re-run by the check)", 2, one, interval)
    criterion(report, "the verdict follows from the interval", 1, one, verdict)
    return show(report, quiet)


def _shown(value):
    from . import _shown as shown

    return shown(value)


__all__ += ["exploration_verdict", "EXPERIMENT_4"]
