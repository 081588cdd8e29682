"""Hidden cases for ``rlbook grade``: grader-only, never in the wheel nor the student bundle.

``cases()`` returns ``{(exercise, criterion name): [cases]}``; each list is added to the hidden
cases of that criterion of the package's check (``rlbook/check/chN.py``), in the form that
criterion's cases take there. ``rlbook grade`` reads this file from the repository's ``grading/``
folder (or from ``--cases DIR``); the students' ``rl.check`` never sees it.
"""

import numpy as np


def cases():
    from rlbook.check import ch2, ch6, ch7
    from rlbook.check.cases import random_mdp

    g = np.random.default_rng(2024)
    out = {}
    # 2.1: more worlds whose terminal state has rewarded outcomes (a sweep must leave it at 0).
    out["2.1", "one in-place sweep, as the reference computes it"] = [
        (ch2._live_terminal(random_mdp(41)), 0.95, 41),
        (ch2._live_terminal(random_mdp(42, n_states=9, n_actions=2)), 1.0, 42),
    ]
    # 2.2: gaps just around the relative tolerance at other magnitudes.
    big = 1e9
    out["2.2", "ties go to the lowest index, within the tolerance"] = [
        np.array(
            [
                [big, big + 5e-4, 0.0],  # tied: 5e-4 < 1e-12 * 1e9
                [big, big + 2e-3, 0.0],  # not tied
                [1e-3, 1e-3 + 5e-13, 0.0],  # tied: the tolerance is at least 1e-12
                [-3.0, -3.0 + 3e-12, -3.0 + 5e-12],  # not tied: 5e-12 is best
            ]
        )
    ]
    # 6.2: the pair just taken had no trace.
    e = np.zeros((4, 3))
    e[0, 1], e[2, 2] = 0.7, 0.3
    out["6.2", "every trace decays by gamma * lambda, the visited pair is set to 1"] = [
        (e, 3, 0, 0.9, 0.8),
        (e, 2, 2, 0.99, 0.5),
    ]
    out["6.1", "every trace decays by gamma * lambda, the visited pair adds 1"] = [(e, 3, 0, 0.9, 0.8)]
    # 7.1 and 7.2: the terminal rule, on more tables.
    out["7.1", "n planning updates, drawn and computed as Dyna-Q does"] = [
        c for c in ch7._dyna_cases(range(200, 260), True) if ch7._into_terminal(c["model"], c["terminal"])
    ][:3]
    out["7.2", "one reflection: the signed update, then |delta| priorities with increase-key"] = ch7._ps_cases(
        [207, 208, 209], live_terminal=True
    )
    del g, ch6
    return out
