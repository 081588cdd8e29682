r"""Eligibility traces: SARSA(lambda), Watkins Q(lambda), and the thesis's sigmoidal SARSA(lambda,
theta) and Q(lambda, theta) (thesis ch. 6, eqs. 6.9-6.27; Sutton & Barto ch. 12).

A one-step learner credits only the pair it just left. A trace learner keeps an *eligibility*
e(s, a) for every pair it visited and moves all of them with the same TD error:

    Q(s, a) <- Q(s, a) + alpha * delta * e(s, a)          for every pair with e(s, a) > 0

**lambda traces** (SarsaLambda, QLambda). After each step every trace decays by gamma * lambda; the
pair just taken is marked by one of three rules (``trace=``):

* ``"accumulating"``: e(s, a) += 1 (eq. 6.9);
* ``"replacing"``: e(s, a) = 1 (Singh & Sutton 1996);
* ``"aggressive"``: e(s, a) = 1 and the traces of the state's other actions are reset to 0.

**sigmoidal traces** (SarsaLambdaTheta, QLambdaTheta), the thesis's own contribution. The credit a
step n steps back receives follows the normalised sigmoid (eq. 6.7), lambda < 0, theta >= 0:

    G_hat(n) = 1 / (C_N * (1 + exp(-lambda * (n - theta)))),    C_N = sum_{k >= 0} of the same without C_N

so full credit reaches back about theta steps and then falls off with steepness |lambda|. Each pair
keeps a credit trace e (eq. 6.24), a discount trace g (eq. 6.25) and a timer phi, the steps since
its last visit. A visit sets e = 1, g = 1, phi = 0; every other step e -= G_hat(phi), g *= gamma,
phi += 1; the update is Q += alpha * delta * g * e. The credit trace is replacing by construction,
so these learners take ``trace="replacing"`` or ``"aggressive"`` only. (The thesis's reset value
of g is blank in the text and must be 1; see EQUATIONS.md sec. 0.5.)

**Watkins's cut** (QLambda, QLambdaTheta). Q-learning's target follows the greedy policy, so credit
may only flow back along greedy actions: after an exploratory action the traces are cut (all set to
0) and only the new pair keeps one. As in ``QLearning``, the next action is chosen *after* the
update, and the cut asks whether it is greedy in the row that update left: ``Q[s2, a2] == max
Q[s2]`` (any tied best action counts as greedy, unlike ``a2 == argmax``). Sutton & Barto's box
chooses a2 before the update; choosing it after is what makes lambda = 0 equal Q-learning to the
last bit, also where a step bumps into a wall and s2 = s.

**The active set.** Traces live in flat arrays over the pairs (p = s * n_actions + a); ``active``
lists the pairs with a trace, so a step costs O(active traces), not O(states x actions). A trace
that falls below ``cutoff`` (e for lambda traces, g * e for sigmoidal ones) is dropped; the
sigmoidal trace never reaches 0 by itself, so it needs the cutoff. ``skip_zero=True`` is the
thesis's delta == 0 check (fig 6.10): a step whose TD error is exactly 0 updates no Q value.
``updates`` counts the Q values written; the per-episode extra record ``active_traces`` is the mean
number of active traces per step. The numba twins in ``rlbook/fast/traces.py`` say the same thing.
"""

from __future__ import annotations

import math

import numpy as np

from ..explore import observe, select
from ..greedy import max_value
from ..parts import Bool, Choice, Real, register
from .base import Learner
from .core import sample_outcome, sample_start, step_size, stop_requested

TRACES = ("accumulating", "replacing", "aggressive")
ACCUMULATING, REPLACING, AGGRESSIVE = 0, 1, 2


# -- the sigmoidal credit assignment distribution (eq. 6.7) ------------------------------------------
def _sigmoid(lam, theta, k) -> float:
    x = -lam * (k - theta)  # >= 0 past theta (lam < 0): the term falls off
    return 1.0 / (1.0 + math.exp(x)) if x < 700.0 else math.exp(-x)


def sigmoid_cad(lam: float, theta: float, n: int) -> np.ndarray:
    """G_sig(k; lambda, theta) = 1 / (1 + exp(-lambda (k - theta))) for k = 0..n-1 (lambda < 0)."""
    return np.array([_sigmoid(lam, theta, k) for k in range(n)])


def normalised_sigmoid_cad(lam: float, theta: float, tol: float = 1e-17) -> np.ndarray:
    """G_hat(k) = G_sig(k) / C_N for k = 0, 1, ... until the rest of the mass is below ``tol``.

    C_N sums the infinite series: past theta the terms fall at least geometrically with ratio
    exp(lambda), so once a term times exp(lambda) / (1 - exp(lambda)) (a bound on the tail) is
    below ``tol`` times the sum, the rest cannot matter."""
    if not lam < 0:
        raise ValueError(f"lam must be < 0 for the sigmoidal CAD, got {lam!r}")
    r = math.exp(lam)
    terms, total, k = [], 0.0, 0
    while True:
        g = _sigmoid(lam, theta, k)
        terms.append(g)
        total += g
        k += 1
        if k > theta and g * r / (1.0 - r) < tol * total:
            break
    return np.array(terms) / total


# -- the active set of traces ------------------------------------------------------------------------
def clear_traces(learner) -> None:
    """Drop every trace (the start of an episode, and Watkins's cut)."""
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        learner.e[p] = 0.0
        learner.pos[p] = -1
    learner.n_active[0] = 0


def _add(learner, p) -> None:
    if learner.pos[p] < 0:
        n = learner.n_active[0]
        learner.active[n] = p
        learner.pos[p] = n
        learner.n_active[0] = n + 1


def _drop(learner, i) -> None:
    """Remove the i-th active pair (the last one takes its place)."""
    p = learner.active[i]
    n = learner.n_active[0] - 1
    last = learner.active[n]
    learner.active[i] = last
    learner.pos[last] = i
    learner.pos[p] = -1
    learner.e[p] = 0.0
    learner.n_active[0] = n


def _reset_state(learner, s, a, A) -> None:
    """The aggressive rule: the traces of the state's other actions go to 0."""
    for b in range(A):
        p = s * A + b
        if b != a and learner.pos[p] >= 0:
            _drop(learner, learner.pos[p])


def mark(learner, s, a, A) -> None:
    """A lambda trace for the pair just taken, by the learner's rule."""
    p = s * A + a
    if learner.trace == AGGRESSIVE:
        _reset_state(learner, s, a, A)
    if learner.trace == ACCUMULATING:
        learner.e[p] += 1.0
    else:
        learner.e[p] = 1.0
    _add(learner, p)


def decay(learner, factor) -> None:
    """Every lambda trace times ``factor`` (gamma * lambda); those below the cutoff are dropped."""
    i = 0
    while i < learner.n_active[0]:
        p = learner.active[i]
        learner.e[p] *= factor
        if learner.e[p] < learner.cutoff:
            _drop(learner, i)
        else:
            i += 1


def update(learner, Q, A, step) -> int:
    """Q += step * e for every active pair (``step`` = alpha * delta); returns the values written."""
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        Q[p // A][p % A] += step * learner.e[p]
    return learner.n_active[0]


def mark_sigmoid(learner, s, a, A) -> None:
    """A sigmoidal trace for the pair just taken: credit 1, discount 1, timer 0 (eqs. 6.24-6.25)."""
    p = s * A + a
    if learner.trace == AGGRESSIVE:
        _reset_state(learner, s, a, A)
    learner.e[p] = 1.0
    learner.g[p] = 1.0
    learner.timer[p] = 0
    _add(learner, p)


def decay_sigmoid(learner, gamma) -> None:
    """One step for every sigmoidal trace: credit minus G_hat(timer), discount times gamma, then the
    timer counts the step; traces whose g * e falls below the cutoff are dropped."""
    G_hat = learner.G_hat
    i = 0
    while i < learner.n_active[0]:
        p = learner.active[i]
        phi = learner.timer[p]
        if phi < G_hat.shape[0]:
            learner.e[p] -= G_hat[phi]
        learner.g[p] *= gamma
        learner.timer[p] = phi + 1
        if learner.g[p] * learner.e[p] < learner.cutoff:
            _drop(learner, i)
        else:
            i += 1


def update_sigmoid(learner, Q, A, step) -> int:
    """Q += step * g * e for every active pair; returns the values written."""
    for i in range(learner.n_active[0]):
        p = learner.active[i]
        Q[p // A][p % A] += step * learner.g[p] * learner.e[p]
    return learner.n_active[0]


# -- the episodes ------------------------------------------------------------------------------------
def sarsa_lambda_episode(world, learner, explore, Q, rng, ctx):
    """One SARSA(lambda) episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = select(explore, Q, s, rng, ctx)
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s][a]
        else:
            a2 = select(explore, Q, s2, rng, ctx)
            delta = r + gamma * Q[s2][a2] - Q[s][a]
        mark(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta * learner.e[s * A + a], ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        decay(learner, gamma * learner.lam)
        s, a = s2, a2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


def q_lambda_episode(world, learner, explore, Q, rng, ctx):
    """One Watkins Q(lambda) episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        if t > 0:  # Watkins: decay if the action chosen in the updated row is greedy, else cut
            if Q[s][a] == max_value(Q[s]):
                decay(learner, gamma * learner.lam)
            else:
                clear_traces(learner)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s][a]
        else:
            delta = r + gamma * max_value(Q[s2]) - Q[s][a]
        mark(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta * learner.e[s * A + a], ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


def sarsa_lambda_theta_episode(world, learner, explore, Q, rng, ctx):
    """One SARSA(lambda, theta) episode; returns (steps, reward, updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    a = select(explore, Q, s, rng, ctx)
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        if t > 0:
            decay_sigmoid(learner, gamma)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s][a]
        else:
            a2 = select(explore, Q, s2, rng, ctx)
            delta = r + gamma * Q[s2][a2] - Q[s][a]
        mark_sigmoid(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update_sigmoid(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s, a = s2, a2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


def q_lambda_theta_episode(world, learner, explore, Q, rng, ctx):
    """One Q(lambda, theta) episode (sigmoidal traces, Watkins's cut); returns (steps, reward,
    updates, truncated)."""
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    gamma, A = learner.gamma, len(Q[0])
    clear_traces(learner)
    s = sample_start(world, rng)
    if terminal[s]:  # started on a terminal state: over before it began (T = 0)
        return 0, 0.0, 0, False
    total, updates, traced = 0.0, 0, 0
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        if t > 0:
            if Q[s][a] == max_value(Q[s]):
                decay_sigmoid(learner, gamma)
            else:
                clear_traces(learner)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        if terminal[s2]:
            delta = r - Q[s][a]
        else:
            delta = r + gamma * max_value(Q[s2]) - Q[s][a]
        mark_sigmoid(learner, s, a, A)
        traced += learner.n_active[0]
        if delta != 0.0 or not learner.skip_zero:
            updates += update_sigmoid(learner, Q, A, alpha * delta)
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            ctx.episode_extra[0] = traced / (t + 1)
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0] = traced / world.max_steps
    return world.max_steps, total, updates, True


# -- the parts ---------------------------------------------------------------------------------------
class _SigmoidalTrace(Choice):
    """The trace rules of the sigmoidal learners: replacing or aggressive, never accumulating."""

    def check(self, value):
        if isinstance(value, str) and value == "accumulating":
            raise ValueError(
                "trace='accumulating' is not available for the sigmoidal learners: their credit trace is "
                "replacing by construction (eq. 6.24 sets it to 1 at every visit); use 'replacing' or 'aggressive'"
            )
        return super().check(value)

    def bad_values(self):
        return super().bad_values() + ["accumulating"]


class _Traced(Learner):
    """What the four trace learners share: the trace rule, the cutoff, the delta == 0 shortcut."""

    cutoff = Real(1e-8, 0.0, 1.0, doc="a trace below this is dropped from the active set")
    skip_zero = Bool(False, doc="skip the Q updates of a step whose TD error is exactly 0 (thesis fig 6.10)")
    ARRAYS = ("visits", "e", "active", "pos", "n_active")
    FINAL_STATE = ("e",)  # the traces at the run's end, one per pair (s * n_actions + a)
    EPISODE_RECORDS = ("active_traces",)

    def arrays(self, mdp) -> dict:
        n = mdp.n_states * mdp.n_actions
        return super().arrays(mdp) | {
            "e": np.zeros(n),
            "active": np.zeros(n, dtype=np.int64),
            "pos": np.full(n, -1, dtype=np.int64),
            "n_active": np.zeros(1, dtype=np.int64),
        }


class _LambdaTraced(_Traced):
    lam = Real(0.9, 0.0, 1.0, doc="trace decay lambda: credit n steps back is (gamma lambda)^n")
    trace = Choice("replacing", TRACES, doc="how a visit marks its pair")


class _Sigmoidal(_Traced):
    lam = Real(-1.0, -50.0, -0.01, doc="steepness of the sigmoidal credit, in [-50, -0.01] (lambda < 0)")
    theta = Real(4.0, 0.0, 1000.0, doc="how many steps back full credit reaches (the sigmoid's midpoint)")
    trace = _SigmoidalTrace("replacing", TRACES, doc="how a visit marks its pair: 'replacing' or 'aggressive'")
    ARRAYS = _Traced.ARRAYS + ("g", "timer", "G_hat")

    def arrays(self, mdp) -> dict:
        n = mdp.n_states * mdp.n_actions
        return super().arrays(mdp) | {
            "g": np.zeros(n),
            "timer": np.zeros(n, dtype=np.int64),
            "G_hat": normalised_sigmoid_cad(self.lam, self.theta),
        }


@register(episode=sarsa_lambda_episode)
class SarsaLambda(_LambdaTraced):
    """SARSA(lambda): on-policy TD control with eligibility traces (eq. 6.26)."""

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        return int(np.sum(steps) + np.sum(truncated))  # as SARSA: a2 is chosen before a cut episode ends


@register(episode=q_lambda_episode)
class QLambda(_LambdaTraced):
    """Watkins Q(lambda): off-policy TD control with traces cut after non-greedy actions (eq. 6.27)."""


@register(episode=sarsa_lambda_theta_episode)
class SarsaLambdaTheta(_Sigmoidal):
    """SARSA(lambda, theta): SARSA with the thesis's sigmoidal credit trace (eqs. 6.24-6.26)."""

    @staticmethod
    def expected_draws(steps, truncated, updates) -> int:
        return int(np.sum(steps) + np.sum(truncated))


@register(episode=q_lambda_theta_episode)
class QLambdaTheta(_Sigmoidal):
    """Q(lambda, theta): Watkins's cut with the sigmoidal credit trace."""
