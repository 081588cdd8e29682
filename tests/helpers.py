"""Small worlds shared by the tests."""

import numpy as np

import rlbook as rl
from rlbook.testing import random_mdp  # noqa: F401 - the random MDP the conformance checks use


def chain(rewards, max_steps=100):
    """A deterministic chain 0 -> 1 -> ... -> n (terminal) with one action and the given rewards."""
    n = len(rewards)
    P = np.zeros((n + 1, 1, n + 1))
    R = np.zeros((n + 1, 1, n + 1))
    for s, r in enumerate(rewards):
        P[s, 0, s + 1] = 1.0
        R[s, 0, s + 1] = r
    P[n, 0, n] = 1.0
    terminal = np.zeros(n + 1, dtype=bool)
    terminal[n] = True
    return rl.MDP(P, R, terminal=terminal, max_steps=max_steps, name="chain")
