"""Small worlds shared by the tests."""

import numpy as np

import rlbook as rl


def random_mdp(seed, n_states=8, n_actions=3, width=3, max_steps=300):
    """A random episodic MDP: each action has up to ``width`` outcomes, the last state terminal."""
    rng = np.random.default_rng(seed)
    P = np.zeros((n_states, n_actions, n_states))
    for s in range(n_states):
        for a in range(n_actions):
            targets = rng.choice(n_states, size=rng.integers(1, width + 1), replace=False)
            P[s, a, targets] = rng.dirichlet(np.ones(targets.size))
    R = rng.normal(size=(n_states, n_actions, n_states)).round(2)
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = True
    start = np.r_[np.full(n_states - 1, 1 / (n_states - 1)), 0.0]
    return rl.MDP(P, R, terminal=terminal, start=start, max_steps=max_steps, name=f"random-{seed}")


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
