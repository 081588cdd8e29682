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

Prediction methods for ``rl.predict`` (``rlbook/predict.py``; numba twins in
``rlbook/fast/prediction.py``), each a small part with validated parameters and a repr:

* ``TD(alpha, n=1)``: n-step TD (Sutton & Barto 2nd ed., sec. 7.1), online. V(s_tau) moves towards
  G = r_{tau+1} + ... + gamma^(h-tau-1) r_h + gamma^(h-tau) V(s_h), h = min(tau + n, T), as soon as
  s_h is known; V(terminal) = 0, so past the end the return is the Monte Carlo one. n = 1 is TD(0).
* ``MonteCarlo(alpha=None, first_visit=True)``: after the episode, V(s_t) towards G_t (eq. 2.11);
  ``alpha=None`` takes sample averages.
* ``TDLambda(alpha, lam, trace="accumulating" | "replacing")``: the online backward view
  (eqs. 6.9-6.11, S&B sec. 12.2): the same update as ``credit.td_lambda(..., online=True)``.
* ``LambdaReturn(alpha, lam, offline="sequential" | "frozen")``: the offline lambda-return. At the
  episode's end the lambda-returns are computed with V as it was before the episode (the linear
  recursion of ``credit.lambda_returns``), then applied. ``"sequential"`` (the default) is S&B's
  offline lambda-return algorithm (eq. 12.4, fig. 12.3): one update after another, each against
  the current V, = ``credit.offline(..., sequential=True)``. ``"frozen"`` is the thesis's offline
  rule (sec. 6.3): every increment against the frozen V, their sum added at the end, =
  ``credit.offline(..., sequential=False)``; it can overshoot on revisits (on the 19-state walk it
  diverges from alpha = 0.5).
* ``TrueOnlineTD(alpha, lam)``: true online TD(lambda) (S&B sec. 12.5, van Seijen et al. 2016)
  with the dutch trace, tabular: it reproduces the online lambda-return algorithm (sec. 12.4) at
  every step; lam = 0 is TD(0) and lam = 1 constant-alpha every-visit MC at each episode's end (to
  rounding).

A method learns from one episode at a time, given as ``states`` (s_0 .. s_T) and ``rewards``
(r_1 .. r_T, ``rewards[t]`` earned on leaving ``states[t]``). The learning draws no random
numbers and does not change the episode (the policy is fixed), so an online method can learn
from the episode after it has been generated, in step order, with the same numbers as while it
is generated. A truncated episode (``mdp.max_steps``) ends at a non-terminal s_T: TD, TD(lambda),
the lambda-return and true online TD bootstrap from V(s_T) there, Monte Carlo learns from the
rewards it saw.
"""

from __future__ import annotations

import inspect
import numbers
from dataclasses import dataclass, field

import numpy as np

from .._validate import check_int, check_real
from ..parts import Bool, Choice, Int, Part, Real
from ..worlds.mdp import as_mdp, policy_matrix
from .core import sample_outcome, sample_start

__all__ = [
    "PredictionResult",
    "td0",
    "monte_carlo",
    "td0_batch",
    "mc_batch",
    "PredictionMethod",
    "TD",
    "MonteCarlo",
    "TDLambda",
    "LambdaReturn",
    "TrueOnlineTD",
    "run_prediction",
]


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


def policy_tables(pi):
    """From an (S, A) policy matrix: ``only_action`` (S,) the one action with probability > 0, or -1
    where there are several (then one draw picks it), and ``pi_cum`` (S, A) the cumulative
    probabilities, forced to 1 from the last possible action on, so rounding cannot let a draw fall
    off the end."""
    pi = np.asarray(pi, dtype=np.float64)
    pi_cum = np.cumsum(pi, axis=1)
    only_action = np.where((pi > 0).sum(axis=1) == 1, np.argmax(pi, axis=1), -1).astype(np.int64)
    for s in range(pi.shape[0]):
        pi_cum[s, np.flatnonzero(pi[s])[-1] :] = 1.0
    return only_action, pi_cum


def _policy_tables(mdp, policy):
    only_action, pi_cum = policy_tables(policy_matrix(policy, mdp.n_states, mdp.n_actions))
    return only_action.tolist(), pi_cum.tolist()


def generate_episode(tables, only_action, pi_cum, rng):
    """One episode with the policy: ``states`` s_0 .. s_T and ``rewards`` r_1 .. r_T (lists). Draws:
    the start (if several states can start), then at each step the action (if pi(.|s) has several)
    and the outcome (if the action has several). A start on a terminal state is an episode of 0
    steps; an episode stops after ``tables.max_steps`` steps (truncated if s_T is not terminal)."""
    s = sample_start(tables, rng)
    states, rewards = [s], []
    while len(rewards) < tables.max_steps and not tables.terminal[s]:
        a = _sample_action(only_action, pi_cum, s, rng)
        s, r = _sample_step(tables, s, a, rng)
        states.append(s)
        rewards.append(r)
    return states, rewards


# ---------------------------------------------------------------------------------------------
# Prediction methods: parameters declared as the learners' are (rlbook/parts.py), not registered
# ---------------------------------------------------------------------------------------------
_ALPHA = dict(low=0.0, high=1.0, low_open=True, doc="step size")
_LAM = dict(low=0.0, high=1.0, doc="lambda: 0 is one-step TD, 1 Monte Carlo")


class _StepSize(Real):
    """A step size in (0, 1], or None for sample averages (alpha = 1/N(s))."""

    def check(self, value):
        return None if value is None else super().check(value)

    def to_kernel(self, value):
        return 0.0 if value is None else float(value)

    def describe(self):
        return "None (sample averages) or " + super().describe()

    def bad_values(self):
        return [v for v in super().bad_values() if v is not None]


class PredictionMethod(Part):
    """Base class of the prediction methods of ``rl.predict``: parameters declared as the learners'
    (``Real``, ``Int``, ``Choice``: validated at the door, a repr that evaluates back, equality), but
    not registered as learners: ``rl.predict`` runs them, not ``rl.run``.

    ``REQUIRED``: the parameters without a default. ``KIND``: the method's number in the kernel.
    ``learn(states, rewards, V, gamma, memory)`` is the reference update after one episode (V a
    list, changed in place), returning the number of value updates; ``memory(n_states)`` what it
    keeps from one episode to the next within a run (counts, traces, work space)."""

    REQUIRED: tuple = ()
    KIND = -1
    example = "rl.TD(alpha=0.1)"

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        sig = cls.__signature__
        cls.__signature__ = sig.replace(
            parameters=[
                p.replace(default=inspect.Parameter.empty) if p.name in cls.REQUIRED else p
                for p in sig.parameters.values()
            ]
        )

    def __init__(self, *args, **kwargs):
        given = set(list(self._params)[: len(args)]) | set(kwargs)
        missing = [name for name in self.REQUIRED if name not in given]
        if missing:
            raise TypeError(f"{type(self).__name__}() needs {' and '.join(missing)}, e.g. {self.example}")
        super().__init__(*args, **kwargs)

    def kernel_args(self):
        """(kind, alpha, n, lam, option) for ``rlbook.fast.prediction.predict_runs``."""
        raise NotImplementedError  # pragma: no cover - every method overrides it

    def memory(self, n_states):
        return None

    def learn(self, states, rewards, V, gamma, memory) -> int:  # pragma: no cover - overridden
        raise NotImplementedError


class TD(PredictionMethod):
    """n-step TD (S&B sec. 7.1), online: V(s_tau) += alpha (G_{tau:tau+n} - V(s_tau)) once s_{tau+n} is
    seen, in step order; the return past the episode's end is the Monte Carlo one. ``n=1``: TD(0)."""

    REQUIRED = ("alpha",)
    KIND = 0
    example = "rl.TD(alpha=0.1, n=4)"
    alpha = Real(None, **_ALPHA)
    n = Int(1, low=1, doc="steps of real rewards before the bootstrap")

    def kernel_args(self):
        return self.KIND, self.alpha, self.n, 0.0, 0

    def learn(self, states, rewards, V, gamma, memory):
        alpha, n, T = self.alpha, self.n, len(rewards)
        for tau in range(T):
            h = min(tau + n, T)
            g, w = 0.0, 1.0
            for i in range(tau, h):  # r_{tau+1} + gamma r_{tau+2} + ... + gamma^(h-tau-1) r_h
                g += w * rewards[i]
                w *= gamma
            g += w * V[states[h]]  # + gamma^(h-tau) V(s_h); V(terminal) = 0
            s = states[tau]
            V[s] += alpha * (g - V[s])
        return T


class MonteCarlo(PredictionMethod):
    """Monte Carlo prediction (eq. 2.11): after the episode, V(s_t) += alpha (G_t - V(s_t)) in step
    order, at the first visit of s_t only (``first_visit=True``) or at every visit; ``alpha=None``
    takes sample averages, alpha = 1/N(s) with N(s) the returns seen from s in the run."""

    KIND = 1
    example = "rl.MonteCarlo(alpha=0.05)"
    alpha = _StepSize(None, **_ALPHA)
    first_visit = Bool(True, doc="learn from the first visit of a state in an episode only")

    def kernel_args(self):
        return self.KIND, 0.0 if self.alpha is None else self.alpha, 1, 0.0, int(self.first_visit)

    def memory(self, n_states):
        return [0] * n_states  # N(s), returns seen per state (for sample averages)

    def learn(self, states, rewards, V, gamma, memory):
        N, alpha, T = memory, self.alpha, len(rewards)
        G = [0.0] * T
        g = 0.0
        for t in range(T - 1, -1, -1):  # G_t = r_{t+1} + gamma G_{t+1}, backwards
            g = rewards[t] + gamma * g
            G[t] = g
        seen, updates = set(), 0
        for t in range(T):
            s = states[t]
            if self.first_visit:
                if s in seen:
                    continue
                seen.add(s)
            N[s] += 1
            step = 1.0 / N[s] if alpha is None else alpha
            V[s] += step * (G[t] - V[s])
            updates += 1
        return updates


class TDLambda(PredictionMethod):
    """TD(lambda), the online backward view (eqs. 6.9-6.11; S&B sec. 12.2): at each step every trace
    decays by gamma lambda, the state just left gets e += 1 (``"accumulating"``) or e = 1
    (``"replacing"``), and every state moves by alpha delta e(s). Traces start at 0 each episode."""

    REQUIRED = ("alpha", "lam")
    KIND = 2
    example = "rl.TDLambda(alpha=0.1, lam=0.8)"
    alpha = Real(None, **_ALPHA)
    lam = Real(None, **_LAM)
    trace = Choice("accumulating", ("accumulating", "replacing"), doc="how a visit sets the trace")

    def kernel_args(self):
        return self.KIND, self.alpha, 1, self.lam, int(self.trace == "replacing")

    def memory(self, n_states):
        return [0.0] * n_states  # the trace e(s)

    def learn(self, states, rewards, V, gamma, memory):
        e, alpha, T = memory, self.alpha, len(rewards)
        replacing = self.trace == "replacing"
        decay = gamma * self.lam
        for x in range(len(e)):
            e[x] = 0.0
        for t in range(T):
            s, r, s2 = states[t], rewards[t], states[t + 1]
            delta = r + gamma * V[s2] - V[s]
            for x in range(len(e)):
                e[x] *= decay
            e[s] = 1.0 if replacing else e[s] + 1.0
            step = alpha * delta
            for x in range(len(e)):
                V[x] += step * e[x]
        return T


class LambdaReturn(PredictionMethod):
    """The offline lambda-return: at the episode's end, R^lambda_t for every step with V as it was
    before the episode (R^lambda_{T-1} = r_T + gamma V(s_T), R^lambda_t = r_{t+1} + gamma ((1 - lambda)
    V(s_{t+1}) + lambda R^lambda_{t+1})), then V(s_t) towards them.

    ``offline="sequential"`` (default): S&B's offline lambda-return algorithm (eq. 12.4, fig. 12.3),
    V(s_t) += alpha (R^lambda_t - V(s_t)) for t = 0..T-1, each against the current V; it cannot
    overshoot for alpha <= 1. ``offline="frozen"``: the thesis's offline rule (sec. 6.3), each
    increment against the V of before the episode and their sum added; a state visited k times
    moves k alpha times its mean error, so it overshoots once alpha > 1/k and can diverge."""

    REQUIRED = ("alpha", "lam")
    KIND = 3
    example = "rl.LambdaReturn(alpha=0.4, lam=0.8)"
    alpha = Real(None, **_ALPHA)
    lam = Real(None, **_LAM)
    offline = Choice("sequential", ("sequential", "frozen"), doc="S&B eq. 12.4, or the thesis's sec. 6.3")

    def kernel_args(self):
        return self.KIND, self.alpha, 1, self.lam, int(self.offline == "frozen")

    def learn(self, states, rewards, V, gamma, memory):
        alpha, lam, T = self.alpha, self.lam, len(rewards)
        if T == 0:
            return 0
        G = [0.0] * T
        G[T - 1] = rewards[T - 1] + gamma * V[states[T]]
        for t in range(T - 2, -1, -1):
            G[t] = rewards[t] + gamma * ((1 - lam) * V[states[t + 1]] + lam * G[t + 1])
        if self.offline == "sequential":
            for t in range(T):
                s = states[t]
                V[s] += alpha * (G[t] - V[s])
        else:
            change = {}
            for t in range(T):
                s = states[t]
                change[s] = change.get(s, 0.0) + alpha * (G[t] - V[s])
            for s, c in change.items():
                V[s] += c
        return T


class TrueOnlineTD(PredictionMethod):
    """True online TD(lambda) (S&B sec. 12.5), tabular, with the dutch trace. At each step, with
    v = V(s), v' = V(s') (0 at a terminal) and delta = r + gamma v' - v:
    z <- gamma lambda z + (1 - alpha gamma lambda z(s)) 1_s;
    V <- V + alpha (delta + v - v_old) z - alpha (v - v_old) 1_s;  v_old <- v'.
    z and v_old start at 0 each episode."""

    REQUIRED = ("alpha", "lam")
    KIND = 4
    example = "rl.TrueOnlineTD(alpha=0.1, lam=0.9)"
    alpha = Real(None, **_ALPHA)
    lam = Real(None, **_LAM)

    def kernel_args(self):
        return self.KIND, self.alpha, 1, self.lam, 0

    def memory(self, n_states):
        return [0.0] * n_states  # the dutch trace z(s)

    def learn(self, states, rewards, V, gamma, memory):
        z, alpha, T = memory, self.alpha, len(rewards)
        decay = gamma * self.lam
        c = alpha * gamma * self.lam
        for x in range(len(z)):
            z[x] = 0.0
        v_old = 0.0
        for t in range(T):
            s, r, s2 = states[t], rewards[t], states[t + 1]
            v, v2 = V[s], V[s2]
            delta = r + gamma * v2 - v
            zs = z[s]
            for x in range(len(z)):
                z[x] *= decay
            z[s] += 1.0 - c * zs
            step = alpha * (delta + v - v_old)
            for x in range(len(z)):
                V[x] += step * z[x]
            V[s] -= alpha * (v - v_old)
            v_old = v2
        return T


def run_prediction(tables, only_action, pi_cum, method, gamma, episodes, rng, V0):
    """One run of a prediction method, the reference: ``episodes`` episodes with the policy, learning
    after each. ``tables``: ``mdp.tables(as_lists=True)``; ``only_action``, ``pi_cum`` from
    ``policy_tables`` (lists); ``rng`` a Generator; ``V0`` the initial values (terminals at 0).
    Returns ``history`` (episodes + 1, S), ``steps``, ``truncated`` and ``updates`` per episode."""
    V = [float(v) for v in V0]  # plain floats: Python indexes a list faster, and never warns
    memory = method.memory(len(V))
    history = np.zeros((episodes + 1, len(V)))
    history[0] = V
    steps = np.zeros(episodes, dtype=np.int64)
    truncated = np.zeros(episodes, dtype=bool)
    updates = np.zeros(episodes, dtype=np.int64)
    for e in range(episodes):
        states, rewards = generate_episode(tables, only_action, pi_cum, rng)
        updates[e] = method.learn(states, rewards, V, gamma, memory)
        steps[e] = len(rewards)
        truncated[e] = not tables.terminal[states[-1]]
        history[e + 1] = V
    return history, steps, truncated, updates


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


def _online(mdp, only_action, pi_cum, method, gamma, episodes, seed, V):
    history, steps, truncated, updates = run_prediction(
        mdp.tables(as_lists=True), only_action, pi_cum, method, gamma, episodes, _rng(seed), V
    )
    return PredictionResult(
        V=history[-1].copy(), history=history, updates=int(updates.sum()), steps=steps, truncated=truncated
    )


def td0(mdp, policy, *, alpha, gamma, episodes, seed, V0=None) -> PredictionResult:
    """Online TD(0) prediction of V^pi: update after every step (eq. 2.10). The same numbers as
    ``rl.predict(mdp, rl.TD(alpha), ...)`` given the same Generator (here one Generator,
    ``default_rng(seed)``, where ``rl.predict`` spawns one per run)."""
    mdp, only_action, pi_cum, gamma, episodes, V = _check_online(mdp, policy, gamma, episodes, V0)
    alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    return _online(mdp, only_action, pi_cum, TD(alpha), gamma, episodes, seed, V)


def monte_carlo(mdp, policy, *, gamma, episodes, seed, first_visit=True, alpha=None, V0=None) -> PredictionResult:
    """Online Monte Carlo prediction of V^pi: after each episode move V(s_t) towards G_t (eq. 2.11).

    ``alpha=None`` takes sample averages (alpha = 1/N(s)); a number is a constant step size.
    A truncated episode (``mdp.max_steps``) is learned from as if it had ended there. The same
    numbers as ``rl.predict(mdp, rl.MonteCarlo(alpha, first_visit), ...)`` given the same Generator.
    """
    mdp, only_action, pi_cum, gamma, episodes, V = _check_online(mdp, policy, gamma, episodes, V0)
    if alpha is not None:
        alpha = check_real("alpha", alpha, 0.0, 1.0, low_open=True)
    method = MonteCarlo(alpha=alpha, first_visit=bool(first_visit))
    return _online(mdp, only_action, pi_cum, method, gamma, episodes, seed, V)
