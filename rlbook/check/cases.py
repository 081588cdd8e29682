"""Worlds the checks share: small random MDPs and library problems."""

from __future__ import annotations

import numpy as np


def random_mdp(seed, n_states=7, n_actions=3):
    from ..worlds.mdp import MDP

    rng = np.random.default_rng(seed)
    P = np.zeros((n_states, n_actions, n_states))
    for s in range(n_states):
        for a in range(n_actions):
            targets = rng.choice(n_states, size=int(rng.integers(1, 4)), replace=False)
            P[s, a, targets] = rng.dirichlet(np.ones(targets.size))
    R = rng.integers(-3, 4, size=(n_states, n_actions, n_states)).astype(float)
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = True
    start = np.r_[np.full(n_states - 1, 1 / (n_states - 1)), 0.0]
    return MDP(P, R, terminal=terminal, start=start, max_steps=200, name=f"random MDP {seed}")


def problem(name, **kw):
    from ..worlds import problems

    return problems.load(name, **kw)
