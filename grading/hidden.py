"""Hidden cases for ``rlbook grade``: grader-only, never in the wheel nor the student bundle.

``cases()`` returns ``{(exercise, criterion name): [cases]}``, every hidden case of every check, in
the form that criterion's cases take in the package's check (``rlbook/check/chN.py``). The package
holds only the visible cases and, per criterion, the number of hidden ones it announces ("k more
checks are hidden"); this file holds at least that many (tests/test_classroom.py checks it), some
criteria more. ``rlbook grade`` reads this file from the repository's ``grading/`` folder (or from
``--cases DIR``), as does ``rl.check`` with ``RLBOOK_GRADING=1`` in a checkout; a student's
installed rlbook never sees it.

The cases are built from the package's generic helpers (random tables, trace tables, models) with
seeds and parameters that only this file holds.
"""

import numpy as np


def _q_update_case(seed, done):
    """Exercise 1.1: (Q, s, a, r, s2, done, alpha, gamma) at random."""
    g = np.random.default_rng(seed)
    Q = g.integers(-4, 5, size=(4, 3)).astype(float) / 2
    return (
        Q,
        int(g.integers(4)),
        int(g.integers(3)),
        float(g.integers(-2, 3)),
        int(g.integers(4)),
        done,
        float(g.choice([0.1, 0.5, 1.0])),
        float(g.choice([0.0, 0.9, 1.0])),
    )


def _frequency_case(seed):
    """Exercise 4.4: (Q_exp, count, s, a, s2, c, gamma_exp) at random."""
    g = np.random.default_rng(seed)
    S, A = int(g.integers(3, 7)), int(g.integers(2, 5))
    count = g.integers(0, 6, size=(S, A)).astype(float)
    Q = -np.round(g.random((S, A)) * 3, 2) * (count > 0)
    s, a, s2 = int(g.integers(S)), int(g.integers(A)), int(g.integers(S))
    return Q, count, s, a, s2, float(g.choice([1.0, 5.0, 0.5])), float(g.choice([0.0, 0.5, 0.9, 0.99]))


def _update_cases(kind, seed):
    """Exercises 5.1 and 5.2: transitions of one kind from learnt tables (two visible ones of the
    package's first two tables are drawn first from the same generator, then skipped here)."""
    from rlbook.check import ch5

    rng = np.random.default_rng(seed)
    if kind == "fall":
        tables = [ch5._learnt("sutton-cliff", 1), ch5._learnt("sutton-cliff", 2)]
    else:
        tables = [ch5._learnt("thesis-cliff", 1), ch5._learnt("sutton-cliff", 1), ch5._learnt("thesis-cliff", 2)]
    hidden = []
    for i, (world, Q) in enumerate(tables):
        cases = ch5._transitions(world, Q, kind, rng, 4)
        hidden += cases[2:] if i < 2 else cases
    return hidden


def _welch_hidden(kind, seed):
    """Exercise B.1: (a, b, confidence) cases, the second half of each kind's shapes."""
    rng = np.random.default_rng(seed)
    if kind == "equal":
        shapes = [(5, 5, 1.0), (10, 10, 1.0), (3, 3, 1.0), (20, 20, 1.0)]
        levels = [0.95] * 4
    elif kind == "unequal":
        shapes = [(3, 12, 6.0), (15, 4, 0.2), (2, 9, 4.0), (25, 6, 3.0), (7, 30, 0.25), (4, 5, 8.0)]
        levels = [0.95] * 6
    else:
        shapes = [(6, 11, 3.0), (12, 5, 0.5), (8, 8, 2.0), (3, 20, 5.0)]
        levels = [0.9, 0.99, 0.99, 0.9]
    out = []
    for (na, nb, ratio), c in zip(shapes, levels, strict=True):
        scale = float(rng.choice([1.0, 50.0, 2000.0]))
        a = rng.normal(rng.normal(0.0, 2.0) * scale, scale, na)
        b = rng.normal(rng.normal(0.0, 2.0) * scale, scale * ratio, nb)
        if rng.random() < 0.4:  # totals of steps: whole numbers
            a, b = np.round(a), np.round(b)
        out.append((a, b, c))
    return out[len(out) // 2 :]


def _tiny_hidden(seed):
    """Exercise B.2: tiny samples (every split can be enumerated), after the package's two random ones."""
    rng = np.random.default_rng(seed)
    out = []
    for na, nb in ((4, 5), (5, 5), (3, 6), (6, 4), (2, 7), (5, 4)):
        a = np.round(rng.normal(0.0, 3.0, na))
        b = np.round(rng.normal(rng.choice([-2.0, 2.0]), 3.0, nb))
        out.append((a, b))
    return out[2:]


def _large_hidden(seed):
    """Exercise B.2: larger samples, after the package's three."""
    rng = np.random.default_rng(seed)
    out = []
    for na, nb, shift in ((12, 10, 0.8), (8, 20, -0.6), (15, 15, 0.5), (20, 9, -0.9), (10, 12, 0.3)):
        scale = float(rng.choice([1.0, 100.0]))
        a = rng.normal(shift * scale, scale, na)
        b = rng.normal(0.0, scale * rng.uniform(0.7, 1.5), nb)
        out.append((a, b))
    return out[3:]


def cases():
    from rlbook.check import ch2, ch4, ch6, ch7
    from rlbook.check.cases import problem, random_mdp
    from rlbook.explore import EpsilonGreedy, Greedy, MaxBoltzmann

    out = {}
    # -- exercise 1 -------------------------------------------------------------------------------
    seeds = np.random.default_rng(11).integers(1 << 30, size=5).tolist()
    out["1.1", "a step into a non-terminal state"] = [_q_update_case(x, False) for x in seeds[:3]]
    out["1.1", "a step into a terminal state"] = [_q_update_case(x, True) for x in seeds[3:]]
    out["1.2", "the same episodes and Q table as rl.QLearning, seed for seed"] = [
        ("maze-15x15", 0.5, 0.95, EpsilonGreedy(0.2), 3, 2),
        ("random MDP", 1.0, 1.0, Greedy(), 5, 3),
    ]

    # -- exercise 2 -------------------------------------------------------------------------------
    # 2.1: two more worlds, then worlds whose terminal state has rewarded outcomes (a sweep must
    # leave it at 0).
    out["2.1", "one in-place sweep, as the reference computes it"] = [
        (random_mdp(5), 0.5, 4),
        (problem("maze-15x15").to_mdp(), 0.99, 5),
        (ch2._live_terminal(random_mdp(41)), 0.95, 41),
        (ch2._live_terminal(random_mdp(42, n_states=9, n_actions=2)), 1.0, 42),
    ]
    g = np.random.default_rng(7)
    g.normal(size=(2, 6, 4))  # the package's two visible tables come first from this generator
    out["2.2", "the best action where it is unique"] = [g.normal(size=(9, 8))]
    ties = np.array([[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 2.0, -1.0], [-3.0, -3.0, -5.0, -3.0], [5.0, 1.0, 5.0, 5.0]])
    big = 1e9  # gaps just around the relative tolerance at other magnitudes
    out["2.2", "ties go to the lowest index, within the tolerance"] = [
        ties[::-1],
        np.array(
            [
                [big, big + 5e-4, 0.0],  # tied: 5e-4 < 1e-12 * 1e9
                [big, big + 2e-3, 0.0],  # not tied
                [1e-3, 1e-3 + 5e-13, 0.0],  # tied: the tolerance is at least 1e-12
                [-3.0, -3.0 + 3e-12, -3.0 + 5e-12],  # not tied: 5e-12 is best
            ]
        ),
    ]
    g = np.random.default_rng(3)
    episodes = [
        [(int(g.integers(5)), float(g.integers(-2, 3)), int(g.integers(5))) for _ in range(int(g.integers(1, 6)))]
        for _ in range(6)
    ]
    out["2.3", "one batch pass over the recorded episodes"] = [([0.1 * k for k in range(5)], episodes, 0.2, 0.8)]

    # -- exercise 3 -------------------------------------------------------------------------------
    g = np.random.default_rng(33)
    for _ in range(6):  # the package's visible cases come first from this generator
        g.uniform(0.05, 0.95), g.integers(1, 25), g.integers(1, 8)
    out["3.1", "many alphas, episode counts, chain lengths and rewards"] = [
        (round(float(g.uniform(0.01, 1.0)), 4), int(g.integers(1, 60)), int(g.integers(1, 15)), 0.5) for _ in range(4)
    ]
    g = np.random.default_rng(34)
    for _ in range(8):
        g.uniform(0.05, 0.95), g.integers(1, 40), g.integers(1, 10)
    out["3.2", "r P[Binomial(n, alpha) >= k] on many cases (k > n included)"] = [
        (round(float(g.uniform(0.01, 1.0)), 4), int(g.integers(1, 80)), int(g.integers(1, 20)), -1.5) for _ in range(4)
    ]

    # -- exercise 4 -------------------------------------------------------------------------------
    out["4.1", "ties: one draw picks among the tied actions"] = [
        (q, None, 100 + s) for s, q in enumerate(ch4._rows(3, 60))
    ]
    g = np.random.default_rng(4)
    out["4.2", "the same action and draws as the rule"] = [
        (q, float(np.round(g.random(), 2)), 400 + k) for k, q in enumerate(ch4._rows(6, 80))
    ]
    temps = [0.5, 1.0, 3.0, 10.0, 100.0]
    out["4.3", "the same action and draw as the rule"] = [
        (q, temps[(k + 2) % len(temps)], 600 + k) for k, q in enumerate(ch4._rows(8, 80))
    ]
    out["4.4", "one update, as the rule says"] = [_frequency_case(100 + k) for k in range(20)]

    # -- exercise 5 -------------------------------------------------------------------------------
    for exercise in ("5.1", "5.2"):
        out[exercise, "a step whose next action is the greedy one"] = _update_cases("greedy", 51)
        out[exercise, "a step after which the agent explores"] = _update_cases("explore", 52)
        out[exercise, "a step into the abyss or the goal (terminal)"] = _update_cases("terminal", 53)
        out[exercise, "a fall off Sutton & Barto's cliff (back to the start)"] = _update_cases("fall", 54)
    runs = [
        ("thesis-cliff", 0.5, 0.9, MaxBoltzmann(0.6, 15.0), 3, 2),
        ("sutton-cliff", 0.1, 0.95, EpsilonGreedy(0.3), 4, 3),
    ]
    out["5.3", "SARSA with your update, seed for seed with rl.Sarsa"] = list(runs)
    out["5.3", "Q-learning with your update, seed for seed with rl.QLearning"] = list(runs)

    # -- exercise 6 -------------------------------------------------------------------------------
    e = np.zeros((4, 3))  # the pair just taken had no trace
    e[0, 1], e[2, 2] = 0.7, 0.3
    out["6.1", "every trace decays by gamma * lambda, the visited pair adds 1"] = ch6._trace_cases(161, 3) + [
        (e, 3, 0, 0.9, 0.8)
    ]
    out["6.2", "every trace decays by gamma * lambda, the visited pair is set to 1"] = ch6._trace_cases(162, 3) + [
        (e, 3, 0, 0.9, 0.8),
        (e, 2, 2, 0.99, 0.5),
    ]
    out["6.3", "a greedy action (ties included) keeps the traces, decayed"] = ch6._watkins_cases(163, 2, "tied")
    out["6.3", "an exploratory action cuts every trace; the new pair gets 1"] = ch6._watkins_cases(
        165, 2, "exploratory"
    )

    # -- exercise 7 (and the terminal rule, on more tables) ---------------------------------------
    out["7.1", "n planning updates, drawn and computed as Dyna-Q does"] = (
        ch7._dyna_cases([11, 12, 13, 14])
        + [c for c in ch7._dyna_cases(range(200, 260), True) if ch7._into_terminal(c["model"], c["terminal"])][:3]
    )
    out["7.1", "inside a Dyna-Q episode: the same episodes and Q table as rl.DynaQ, seed for seed"] = [
        ("sutton-dyna-maze", 20, 4, 2, {}),
        ("random-10x10", 7, 3, 3, {}),
    ]
    out["7.2", "one reflection: the signed update, then |delta| priorities with increase-key"] = ch7._ps_cases(
        [21, 22, 23, 24, 25]
    ) + ch7._ps_cases([207, 208, 209], live_terminal=True)
    out["7.2", "inside a Prioritized Sweeping episode: the same episodes and Q table as rl.PrioritizedSweeping"] = [
        ("sutton-dyna-maze", 30, 4, 2, {}),
        ("random-10x10", 10, 3, 3, {}),
    ]

    # -- appendix B -------------------------------------------------------------------------------
    out["B.1", "equal sizes and spreads"] = _welch_hidden("equal", 71)
    out["B.1", "unequal sizes and spreads (where Welch and Student differ)"] = _welch_hidden("unequal", 72)
    out["B.1", "90 % and 99 % intervals"] = _welch_hidden("levels", 73)
    out["B.1", "leaves the runs it is given unchanged"] = _welch_hidden("unequal", 74)
    out["B.2", "tiny samples, against the exact test (every split)"] = _tiny_hidden(81)
    out["B.2", "larger samples, against scipy.stats.permutation_test"] = _large_hidden(82)
    out["B.2", "leaves its inputs unchanged; the same seed gives the same p"] = _large_hidden(83)
    return out
