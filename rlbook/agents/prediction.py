r"""Prediction without a model: TD(0) and Monte Carlo, online and batch (thesis section 2.6).

Both learn V^pi from sampled experience instead of full backups. After a transition
(s_t, r_{t+1}, s_{t+1}):

    TD(0) (eq. 2.10):  delta = r_{t+1} + gamma * V(s_{t+1}) - V(s_t),   V(s_t) += alpha * delta

with V(terminal) = 0. It *bootstraps*: the target uses the current estimate of the next state,
so it assumes the Markov property. Monte Carlo (eq. 2.11) waits for the end of the episode and
moves V(s_t) towards the observed return

    G_t = r_{t+1} + gamma * r_{t+2} + ... + gamma^(T-t-1) * r_T,   V(s_t) += alpha * (G_t - V(s_t)).

With ``alpha=None`` it takes the sample average instead (alpha = 1/N(s), N(s) the number of
returns seen from s), which weighs every return equally; a constant alpha weighs the return k
episodes back by alpha*(1-alpha)^k (eq. 2.9). *First-visit* MC uses only the first visit of s in
an episode, *every-visit* MC all of them.

Batch updating (fig. 2.8, Sutton & Barto section 6.3): given a fixed set of recorded episodes,
sweep them again and again; during a pass add up the increments alpha*delta (TD) or
alpha*(G - V) (MC) without changing V, apply the sum at the end of the pass, and stop when in
every state the summed error (sum of delta, or of G - V, over the pass) is below ``residual``,
i.e. the largest increment is below alpha * residual. For a small enough alpha (alpha times
the visits of a state in one pass below 1) batch MC converges to the average return seen from each state
and batch TD(0) to the exact values of the maximum-likelihood Markov model of the data, which
is why they disagree on V(s1) in fig. 2.8.

Recorded episodes are plain lists of ``(state, reward, next_state)`` transitions; the last
transition of an episode ends it, so its next state has value 0.

Random draws (online learners), in this order, from one ``numpy.random.Generator``:
an episode's start state, one ``rng.random()`` and only if more than one state can start; at each
step the policy's action, one draw and only if pi(.|s) has more than one action with
probability > 0; then the outcome, one draw and only if the action has more than one outcome
(the first k with u < mdp.cum_prob[s, a, k]). Start and outcome are drawn by the helpers of
``rlbook/agents/core.py`` that every learner uses.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass, field

import numpy as np

from .._validate import check_int, check_real
from ..worlds.mdp import as_mdp, policy_matrix
from .core import sample_outcome, sample_start

__all__ = ["PredictionResult", "td0", "monte_carlo", "td0_batch", "mc_batch"]


@dataclass
class PredictionResult:
    """``V`` (S,) the learned values; ``history`` (n + 1, S) the values before the first and after
    every episode (online) or pass (batch); ``updates`` the number of value updates;
    ``converged`` (batch: the residual was met; online: always True); ``steps`` (online) the
    length of each episode and ``truncated`` whether it was cut off by ``mdp.max_steps``."""

    V: np.ndarray
    history: np.ndarray
    updates: int = 0
    converged: bool = True
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    truncated: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))


# ---------------------------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------------------------
def _check_episodes(episodes, n_states):
    n_states = check_int("n_states", n_states, 1)
    if isinstance(episodes, (str, bytes)) or not hasattr(episodes, "__iter__"):
        raise TypeError(f"episodes must be a list of episodes, got {type(episodes).__name__}")
    checked = []
    for i, episode in enumerate(episodes):
        steps = []
        for j, step in enumerate(episode):
            if len(step) != 3:
                raise ValueError(f"episodes[{i}][{j}] must be a (state, reward, next_state) triple, got {step!r}")
            s, r, s2 = step
            for what, x in (("state", s), ("next_state", s2)):
                if isinstance(x, bool) or not isinstance(x, numbers.Integral) or not 0 <= x < n_states:
                    raise ValueError(f"episodes[{i}][{j}] {what} must be an integer in [0, {n_states - 1}], got {x!r}")
            r = check_real(f"episodes[{i}][{j}] reward", r)
            steps.append((int(s), r, int(s2)))
        if not steps:
            raise ValueError(f"episodes[{i}] must hold at least one transition, got an empty episode")
        checked.append(steps)
    if not checked:
        raise ValueError("episodes must hold at least one episode, got none")
    return checked, n_states


def _rng(seed):
    if isinstance(seed, np.random.Generator):
        return seed
    return np.random.default_rng(check_int("seed", seed, 0))


def _returns(episode, gamma):
    """G_t for every step t of one episode, computed backwards: G_t = r_{t+1} + gamma G_{t+1}."""
    G = np.zeros(len(episode))
    g = 0.0
    for t in range(len(episode) - 1, -1, -1):
        g = episode[t][1] + gamma * g
        G[t] = g
    return G


def _first_visits(episode):
    """True at the steps where the state is visited for the first time in the episode."""
    seen = set()
    first = []
    for s, _, _ in episode:
        first.append(s not in seen)
        seen.add(s)
    return first


# ---------------------------------------------------------------------------------------------
# Batch updating on recorded episodes
# ---------------------------------------------------------------------------------------------
def td0_batch(episodes, n_states, *, gamma, alpha=0.01, residual=1e-10, max_passes=100_000) -> PredictionResult:
    """Batch TD(0): repeat passes over ``episodes``, summing alpha*delta per state, apply per pass."""
    episodes, n_states = _check_episodes(episodes, n_states)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    residual = check_real("residual", residual, 0.0, None, low_open=True)
    max_passes = check_int("max_passes", max_passes, 1)
    V = np.zeros(n_states)
    history = [V.copy()]
    updates, converged = 0, False
    for _ in range(max_passes):
        increment = np.zeros(n_states)
        for episode in episodes:
            for t, (s, r, s2) in enumerate(episode):
                last = t == len(episode) - 1
                delta = r + (0.0 if last else gamma * V[s2]) - V[s]  # V(terminal) = 0
                increment[s] += alpha * delta
                updates += 1
        V = V + increment  # V changes only once per pass: that is batch updating
        history.append(V.copy())
        if np.abs(increment).max() < alpha * residual:
            converged = True
            break
        if not np.all(np.isfinite(V)):
            break  # alpha too large: diverged
    return PredictionResult(V=V, history=np.array(history), updates=updates, converged=converged)


def mc_batch(
    episodes, n_states, *, gamma, first_visit=True, alpha=0.01, residual=1e-10, max_passes=100_000
) -> PredictionResult:
    """Batch Monte Carlo: repeat passes, summing alpha*(G_t - V(s_t)) per state, apply per pass."""
    episodes, n_states = _check_episodes(episodes, n_states)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    residual = check_real("residual", residual, 0.0, None, low_open=True)
    max_passes = check_int("max_passes", max_passes, 1)
    # The returns do not depend on V, so compute them once.
    returns = [_returns(episode, gamma) for episode in episodes]
    used = [_first_visits(episode) if first_visit else [True] * len(episode) for episode in episodes]
    V = np.zeros(n_states)
    history = [V.copy()]
    updates, converged = 0, False
    for _ in range(max_passes):
        increment = np.zeros(n_states)
        for episode, G, use in zip(episodes, returns, used):
            for t, (s, _, _) in enumerate(episode):
                if use[t]:
                    increment[s] += alpha * (G[t] - V[s])
                    updates += 1
        V = V + increment
        history.append(V.copy())
        if np.abs(increment).max() < alpha * residual:
            converged = True
            break
        if not np.all(np.isfinite(V)):
            break
    return PredictionResult(V=V, history=np.array(history), updates=updates, converged=converged)


# ---------------------------------------------------------------------------------------------
# Online learners: generate episodes with the policy, learn as they come
# ---------------------------------------------------------------------------------------------
def _sample_action(only_action, pi_cum, s, rng):
    """The policy's action in s: one draw, and only if more than one action has probability > 0
    (``only_action[s]`` is that action when only one has, else -1)."""
    if only_action[s] >= 0:
        return only_action[s]
    u = rng.random()
    a = 0
    while u >= pi_cum[s][a]:
        a += 1
    return a


def _sample_step(tables, s, a, rng):
    """The world's answer to a in s: one draw, and only if the action has more than one outcome."""
    k = 0 if tables.n_outcomes[s][a] == 1 else sample_outcome(tables.cum_prob, s, a, rng.random())
    return tables.next_state[s][a][k], tables.reward[s][a][k]


def _policy_tables(mdp, policy):
    pi = policy_matrix(policy, mdp.n_states, mdp.n_actions)
    pi_cum = np.cumsum(pi, axis=1)
    only_action = np.where((pi > 0).sum(axis=1) == 1, np.argmax(pi, axis=1), -1)
    # Force the last possible action's cumulative probability to 1, so rounding cannot let a
    # draw fall off the end.
    for s in range(mdp.n_states):
        pi_cum[s, np.flatnonzero(pi[s])[-1] :] = 1.0
    return only_action.tolist(), pi_cum.tolist()


def _check_online(mdp, policy, gamma, episodes, V0):
    mdp = as_mdp(mdp)
    only_action, pi_cum = _policy_tables(mdp, policy)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    episodes = check_int("episodes", episodes, 1)
    if V0 is None:
        V = np.zeros(mdp.n_states)
    else:
        V = np.array(V0, dtype=np.float64)
        if V.shape != (mdp.n_states,) or not np.all(np.isfinite(V)):
            raise ValueError(f"V0 must be {mdp.n_states} finite numbers, got shape {V.shape}")
    V[mdp.terminal] = 0.0
    return mdp, only_action, pi_cum, gamma, episodes, V


def td0(mdp, policy, *, alpha, gamma, episodes, seed, V0=None) -> PredictionResult:
    """Online TD(0) prediction of V^pi: update after every step (eq. 2.10)."""
    mdp, only_action, pi_cum, gamma, episodes, V = _check_online(mdp, policy, gamma, episodes, V0)
    tables = mdp.tables(as_lists=True)  # plain lists: Python indexes them faster than numpy
    alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    rng = _rng(seed)
    history = np.zeros((episodes + 1, mdp.n_states))
    history[0] = V
    steps = np.zeros(episodes, dtype=np.int64)
    truncated = np.zeros(episodes, dtype=bool)
    updates = 0
    for e in range(episodes):
        s = sample_start(tables, rng)
        t = 0
        while t < mdp.max_steps and not tables.terminal[s]:
            a = _sample_action(only_action, pi_cum, s, rng)
            s2, r = _sample_step(tables, s, a, rng)
            delta = r + gamma * V[s2] - V[s]  # V[terminal] stays 0
            V[s] += alpha * delta
            updates += 1
            t += 1
            s = s2
        steps[e] = t
        truncated[e] = not tables.terminal[s]
        history[e + 1] = V
    return PredictionResult(V=V, history=history, updates=updates, steps=steps, truncated=truncated)


def monte_carlo(mdp, policy, *, gamma, episodes, seed, first_visit=True, alpha=None, V0=None) -> PredictionResult:
    """Online Monte Carlo prediction of V^pi: after each episode move V(s_t) towards G_t (eq. 2.11).

    ``alpha=None`` takes sample averages (alpha = 1/N(s)); a number is a constant step size.
    A truncated episode (``mdp.max_steps``) is learned from as if it had ended there.
    """
    mdp, only_action, pi_cum, gamma, episodes, V = _check_online(mdp, policy, gamma, episodes, V0)
    tables = mdp.tables(as_lists=True)  # plain lists: Python indexes them faster than numpy
    if alpha is not None:
        alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    rng = _rng(seed)
    N = np.zeros(mdp.n_states, dtype=np.int64)  # returns seen per state (for sample averages)
    history = np.zeros((episodes + 1, mdp.n_states))
    history[0] = V
    steps = np.zeros(episodes, dtype=np.int64)
    truncated = np.zeros(episodes, dtype=bool)
    updates = 0
    for e in range(episodes):
        # Generate one whole episode with pi ...
        episode = []
        s = sample_start(tables, rng)
        while len(episode) < mdp.max_steps and not tables.terminal[s]:
            a = _sample_action(only_action, pi_cum, s, rng)
            s2, r = _sample_step(tables, s, a, rng)
            episode.append((s, r, s2))
            s = s2
        # ... then learn from its returns.
        G = _returns(episode, gamma)
        use = _first_visits(episode) if first_visit else [True] * len(episode)
        for t, (s_t, _, _) in enumerate(episode):
            if not use[t]:
                continue
            N[s_t] += 1
            step = 1.0 / N[s_t] if alpha is None else alpha
            V[s_t] += step * (G[t] - V[s_t])
            updates += 1
        steps[e] = len(episode)
        truncated[e] = not tables.terminal[s]
        history[e + 1] = V
    return PredictionResult(V=V, history=history, updates=updates, steps=steps, truncated=truncated)
