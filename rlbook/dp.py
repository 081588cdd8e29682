r"""Dynamic programming on the MDP tables: the thesis's section 2.5 (pp.12-17), plus the two other
optimality models of section 2.2 (finite horizon and average reward).

Every function reads the outcome tables of :class:`rlbook.MDP`: from state ``s`` action ``a`` has
``n_outcomes[s, a]`` possible results ``k``, each with probability ``prob[s, a, k]``, reward
``reward[s, a, k]`` and next state ``next_state[s, a, k]``. One *full backup* of a state is

    Q(s, a) = sum_k prob[s, a, k] * (reward[s, a, k] + gamma * V(next_state[s, a, k]))

Policy evaluation (eq. 2.5) repeats, for every state in turn, the Bellman equation for a policy pi

    V(s) <- sum_a pi(a|s) Q(s, a)

*in place* (Gauss-Seidel): a state updated earlier in the sweep already uses its new value, which
converges faster than keeping two arrays (``in_place=False`` gives the two-array Jacobi sweep).
It stops when the *Bellman residual*, the largest change in one sweep, falls below ``residual``
(epsilon). A sweep is a gamma-contraction, so the values are then within gamma*eps/(1-gamma) of
V^pi, and the greedy policy of a value-iteration result stopped at eps is within
2*gamma*eps/(1-gamma) of optimal (eq. 2.6; Williams & Baird 1993).

Policy improvement takes, in every state, the action with the largest Q(s, a). Policy iteration
alternates evaluation and improvement until the policy stops changing (fig. 2.4). Value iteration
folds the improvement into the sweep:

    V(s) <- max_a Q(s, a)

Ties. Two actions whose Q values agree to within ``TIE_TOL * max(1, |max Q|)`` (1e-12 relative)
count as tied and the lowest action index wins. The tolerance is far above float noise (about
1e-16 relative), so rounding can never flip a policy, and far below any difference DP resolves.
Policy iteration also keeps the current action wherever it is still among the tied best, so it
cannot ping-pong between equally good policies. (Learning agents must not break ties by index;
for DP, where the values are exact, a deterministic rule is what makes results reproducible.)

Terminal states are absorbing with reward 0 (see ``rlbook/worlds/mdp.py``), so their value is 0
by definition: the sweeps skip them and any ``V0`` entry there is set to 0.

Two other optimality models (section 2.2, fig. 2.3):

* finite horizon h: maximise E[r_1 + ... + r_h]; backward induction V_t = max_a Q_t with
  V_h = 0 gives a *time-dependent* policy pi_t(s), t = 0..h-1;
* average reward: maximise rho = lim E[(r_1 + ... + r_n) / n]. Relative value iteration
  iterates W <- T W - (T W)(ref), with T the undiscounted optimal backup; (T W)(s) - W(s) tends
  to the gain rho and W to the bias h (the Bellman equation h + rho = max_a [r + P h]). A periodic
  chain (two states that swap) makes plain RVI oscillate for ever, so we iterate on the
  *aperiodicity transform* P_tau = tau*P + (1-tau)*I, r_tau = tau*r (tau = 0.5): every state gets
  a self-loop, the chain becomes aperiodic, the optimal policies and the bias stay the same and
  the gain is scaled by tau, which we undo (Puterman 1994, section 8.5.4).

Every algorithm counts its *updates*: one per state value written (a sweep over S non-terminal
states is S updates, whatever the number of actions). It is a deterministic cost measure that
notebooks can print, unlike CPU time.

Backends: ``backend="numba"`` runs the sweeps compiled from ``rlbook/fast/dp.py``;
``backend="reference"`` runs the plain Python sweeps below. Both give bit-identical values.
``backend="auto"`` (the default, the same rule as ``rl.run``) takes numba when it is installed and
the reference otherwise, saying so once per process (``rl.ReferenceBackendWarning``,
``rlbook/scale.py``); an explicit ``backend="numba"`` without numba raises an ImportError that
says how to install it or use the reference.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from ._validate import check_choice, check_int, check_real
from .greedy import TIE_TOL, first_best
from .scale import note_reference_backend, numba_available
from .workers import call_stoppable, new_control
from .worlds.mdp import as_mdp, policy_matrix  # checks at the door, shared with the learners (as dp.* too)

__all__ = [
    "DPResult",
    "FiniteHorizonResult",
    "AverageRewardResult",
    "q_from_v",
    "policy_evaluation",
    "policy_improvement",
    "policy_iteration",
    "value_iteration",
    "finite_horizon",
    "average_reward",
    "exact_values",
]

# TIE_TOL (imported above from rlbook/greedy.py): the relative tolerance under which two Q values tie.
DEFAULT_RESIDUAL = 1e-6
DEFAULT_MAX_SWEEPS = 100_000
MAX_SWEEPS = 2**62  # the bound on max_sweeps: safe from overflow; long solves are stopped by interrupt
BACKENDS = ("auto", "numba", "reference")
_LOG_CHUNK = 10_000  # value iteration logs its history in chunks of this many sweeps


# ---------------------------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------------------------
@dataclass
class DPResult:
    """What a DP algorithm returns.

    ``V`` (S,) values, ``policy`` (S,) greedy actions (or the evaluated policy as given), ``Q`` (S, A)
    action values from ``V``; ``sweeps`` the total number of sweeps over the state space,
    ``iterations`` the policy-iteration iterations (value iteration: its sweeps; a lone evaluation:
    1), ``converged`` whether the stopping rule was met before a cap, ``updates`` the number of
    state values written. ``history`` maps names to numpy arrays, one entry per iteration (policy
    iteration) or per sweep (evaluation, value iteration); see each function for its keys.
    """

    V: np.ndarray
    policy: np.ndarray
    Q: np.ndarray
    sweeps: int = 0
    iterations: int = 0
    converged: bool = True
    updates: int = 0
    history: dict = field(default_factory=dict)


@dataclass
class FiniteHorizonResult(DPResult):
    """``finite_horizon``: ``policy`` has shape (horizon, S), ``policy[t, s]`` the action at time t
    (horizon - t steps to go); ``values`` (horizon + 1, S) with ``values[t]`` the optimal value of
    the remaining steps (``values[horizon] = 0``); ``V = values[0]`` and ``Q`` is for t = 0."""

    values: np.ndarray | None = None


@dataclass
class AverageRewardResult(DPResult):
    """``average_reward``: ``rho`` the optimal gain from the start distribution, ``gain`` (S,) the
    gain from each state (all equal on a unichain problem), ``h`` (S,) the relative values with
    ``h[reference_state] = 0`` (the bias, on a unichain problem; ``V`` is the same array), ``Q``
    the undiscounted r + P h."""

    rho: float = math.nan
    gain: np.ndarray | None = None
    h: np.ndarray | None = None


# ---------------------------------------------------------------------------------------------
# Input checks
# ---------------------------------------------------------------------------------------------
def _check_values(name, V, n_states) -> np.ndarray:
    try:
        arr = np.array(V, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of {n_states} numbers, got {type(V).__name__}") from None
    if arr.shape != (n_states,):
        raise ValueError(f"{name} must have shape ({n_states},), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers, got NaN or inf")
    return arr


def _check_common(gamma, residual, max_sweeps, change_threshold, backend):
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    residual = check_real("residual", residual, 0.0, None, low_open=True)  # inf allowed: one sweep
    max_sweeps = check_int("max_sweeps", max_sweeps, 1, MAX_SWEEPS)
    if change_threshold is None:
        change_threshold = residual
    change_threshold = check_real("change_threshold", change_threshold, 0.0, None)
    check_choice("backend", backend, BACKENDS)
    return gamma, residual, max_sweeps, change_threshold


def _tables(mdp):
    return mdp.next_state, mdp.prob, mdp.reward, mdp.n_outcomes, mdp.terminal


# ---------------------------------------------------------------------------------------------
# Full backups, greedy choice
# ---------------------------------------------------------------------------------------------
def q_from_v(mdp, V, gamma) -> np.ndarray:
    """Q(s, a) = sum_k prob[s,a,k] * (reward[s,a,k] + gamma * V[next_state[s,a,k]]), shape (S, A).

    Vectorised over all states and actions; the padded outcomes have probability 0 and add
    nothing. Outcomes are added in order k = 0, 1, ..., as the sweeps do, so the numbers agree.
    """
    mdp = as_mdp(mdp)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    V = _check_values("V", V, mdp.n_states)
    Q = np.zeros((mdp.n_states, mdp.n_actions))
    for k in range(mdp.next_state.shape[2]):
        Q += mdp.prob[:, :, k] * (mdp.reward[:, :, k] + gamma * V[mdp.next_state[:, :, k]])
    return Q


def _greedy(Q, old_policy=None) -> np.ndarray:
    """Lowest-index action among those within TIE_TOL (relative) of the best; keep ``old_policy``'s
    action where it is among them. The rule lives in :func:`rlbook.greedy.first_best`; this short
    name stays because the chapters print the functions that call it."""
    return first_best(Q, tol=TIE_TOL, keep=old_policy)


def policy_improvement(mdp, V, *, gamma, policy=None) -> np.ndarray:
    """The greedy deterministic policy pi'(s) = argmax_a Q(s, a) for the values ``V``.

    Ties (within 1e-12 relative) go to the lowest action index, or, if ``policy`` (the current
    deterministic policy) is given, to its action wherever that is among the best.
    """
    mdp = as_mdp(mdp)
    Q = q_from_v(mdp, V, gamma)
    old = None
    if policy is not None:
        pi = np.asarray(policy)
        if pi.ndim != 1:
            raise ValueError(f"policy must be a deterministic policy of shape ({mdp.n_states},), got shape {pi.shape}")
        policy_matrix(pi, mdp.n_states, mdp.n_actions)  # checks shape, dtype and range
        old = pi.astype(np.int64)
    return _greedy(Q, old)


# ---------------------------------------------------------------------------------------------
# Reference sweeps (plain Python, to be read). rlbook/fast/dp.py compiles the same lines.
# ---------------------------------------------------------------------------------------------
def evaluation_sweep(next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, V_read, threshold):
    """One sweep of eq. 2.5 over all states: V(s) <- sum_a pi(a|s) sum_k p (r + gamma V_read(s')).

    In place when ``V_read is V`` (Gauss-Seidel). Returns the largest change (the Bellman
    residual of this sweep) and how many states changed by more than ``threshold``.
    """
    max_change = 0.0
    n_changed = 0
    n_states, n_actions = pi.shape
    for s in range(n_states):
        if terminal[s]:
            continue  # absorbing, value 0 by definition
        v = 0.0
        for a in range(n_actions):
            w = pi[s, a]
            if w == 0.0:
                continue  # a deterministic policy backs up one action only
            q = 0.0
            for k in range(n_outcomes[s, a]):
                q += prob[s, a, k] * (reward[s, a, k] + gamma * V_read[next_state[s, a, k]])
            v += w * q
        change = abs(v - V[s])
        V[s] = v
        if change > max_change:
            max_change = change
        if change > threshold:
            n_changed += 1
    return max_change, n_changed


def evaluate(
    next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, residual, max_sweeps, in_place, threshold, control
):
    """Sweep until the Bellman residual is below ``residual`` or ``max_sweeps`` sweeps are done
    (or ``control[0]``, the stop flag, is set: the numba twin runs on a worker thread).

    Returns (sweeps, residual of the last sweep, number of updates that changed by > threshold).
    """
    V_old = V.copy()
    sweeps = 0
    max_change = np.inf
    value_changes = 0
    while sweeps < max_sweeps:
        if in_place:
            V_read = V
        else:
            V_old[:] = V  # Jacobi: every backup reads the previous sweep's values
            V_read = V_old
        max_change, n_changed = evaluation_sweep(
            next_state, prob, reward, n_outcomes, terminal, pi, gamma, V, V_read, threshold
        )
        sweeps += 1
        value_changes += n_changed
        if max_change < residual or control[0] != 0:
            break
    return sweeps, max_change, value_changes


def optimal_sweep(next_state, prob, reward, n_outcomes, terminal, gamma, V, V_read, greedy, threshold, tie_tol, q):
    """One value-iteration sweep: V(s) <- max_a Q(s, a), recording the greedy action in ``greedy``.

    ``q`` is scratch space of length A. Returns the largest change, how many states changed by
    more than ``threshold`` and how many greedy actions changed.
    """
    max_change = 0.0
    n_changed = 0
    policy_changes = 0
    n_states, n_actions = n_outcomes.shape
    for s in range(n_states):
        if terminal[s]:
            continue
        best = -np.inf
        for a in range(n_actions):
            qa = 0.0
            for k in range(n_outcomes[s, a]):
                qa += prob[s, a, k] * (reward[s, a, k] + gamma * V_read[next_state[s, a, k]])
            q[a] = qa
            if qa > best:
                best = qa
        # The greedy action: the lowest index among the (numerically) tied best.
        tol = tie_tol * max(1.0, abs(best))
        a_best = 0
        while q[a_best] < best - tol:
            a_best += 1
        if a_best != greedy[s]:
            greedy[s] = a_best
            policy_changes += 1
        change = abs(best - V[s])
        V[s] = best
        if change > max_change:
            max_change = change
        if change > threshold:
            n_changed += 1
    return max_change, n_changed, policy_changes


def iterate_values(
    next_state,
    prob,
    reward,
    n_outcomes,
    terminal,
    gamma,
    V,
    greedy,
    residual,
    in_place,
    threshold,
    tie_tol,
    max_change_log,
    value_changes_log,
    policy_changes_log,
    control,
):
    """Value-iteration sweeps until the residual is met or the logs (one slot per sweep) are full.
    Returns the number of sweeps done."""
    q = np.zeros(n_outcomes.shape[1])
    V_old = V.copy()
    sweeps = 0
    while sweeps < max_change_log.shape[0]:
        if in_place:
            V_read = V
        else:
            V_old[:] = V
            V_read = V_old
        max_change, n_changed, n_policy = optimal_sweep(
            next_state, prob, reward, n_outcomes, terminal, gamma, V, V_read, greedy, threshold, tie_tol, q
        )
        max_change_log[sweeps] = max_change
        value_changes_log[sweeps] = n_changed
        policy_changes_log[sweeps] = n_policy
        sweeps += 1
        if max_change < residual or control[0] != 0:
            break
    return sweeps


def _kernels(backend):
    """The two sweep loops of a backend, called with a fresh stop flag. The numba ones run on a
    worker thread so that Jupyter's interrupt stops them (``rlbook/workers.py``); the reference
    ones are plain Python, which the interrupt stops anyway. ``"auto"``: numba if it imports."""
    if backend == "auto":
        if numba_available():
            backend = "numba"
        else:
            note_reference_backend()
            backend = "reference"
    if backend == "reference":
        return (lambda *args: evaluate(*args, new_control()), lambda *args: iterate_values(*args, new_control()))
    from .fast import require_numba

    require_numba("backend='numba'")
    from .fast import dp as fast

    def stoppable(kernel):
        def call(*args):
            control = new_control()
            return call_stoppable(kernel, *args, control, control=control)

        return call

    return stoppable(fast.evaluate), stoppable(fast.iterate_values)


class NonConvergenceWarning(RuntimeWarning):
    """A solver stopped at its cap before its stopping rule was met; the message says why."""


def _stuck_states(mdp, pi=None) -> int:
    """How many non-terminal states can never reach a terminal one (under ``pi``, an (S, A) matrix
    of probabilities, or under any actions when ``pi`` is None)."""
    from .worlds.graph import _csr, bfs, reverse

    K = mdp.next_state.shape[2]
    valid = (np.arange(K)[None, None, :] < mdp.n_outcomes[:, :, None]) & (mdp.prob > 0)
    if pi is not None:
        valid &= pi[:, :, None] > 0
    src = np.broadcast_to(np.arange(mdp.n_states)[:, None, None], valid.shape)[valid]
    dist, _ = bfs(*reverse(*_csr(src, mdp.next_state[valid], mdp.n_states)), np.flatnonzero(mdp.terminal))
    return int(np.count_nonzero((dist < 0) & ~mdp.terminal))


def _warn_not_converged(what, mdp, pi, *, gamma, sweeps, last_change, residual, cap_name, cap, stopped=None):
    """Say why a solver hit its cap: gamma = 1 with states that never terminate, or plain slowness.
    ``stopped`` replaces the opening "stopped after ... sweeps (cap) without converging"."""
    stuck = _stuck_states(mdp, pi) if gamma == 1.0 and mdp.terminal.any() else 0
    if stuck:
        whose = "the policy" if pi is not None else "any policy"
        # When no policy at all can terminate from them, a better policy is no way out.
        if pi is not None and _stuck_states(mdp) < stuck:
            way_out = "a policy that terminates"
        else:
            way_out = "a world in which every state can reach a terminal (wall no cell off)"
        cause = (
            f"with gamma = 1, {whose} never reaches a terminal state from {stuck} state(s), so their "
            f"undiscounted values grow without bound (the last sweep changed a value by {last_change:.3g}). "
            f"Use gamma < 1, or {way_out}"
        )
    elif gamma == 1.0:
        cause = (
            f"with gamma = 1 a sweep need not contract, so the residual ({last_change:.3g}) may fall below "
            f"{residual:g} only slowly; use gamma < 1, a larger residual, or a larger {cap_name}"
        )
    else:
        cause = (
            f"the last sweep still changed a value by {last_change:.3g} (residual {residual:g}); "
            f"raise {cap_name} or the residual"
        )
    if stopped is None:
        stopped = f"stopped after {sweeps} sweeps ({cap_name}={cap}) without converging"
    warnings.warn(f"{what} {stopped}: {cause}.", NonConvergenceWarning, stacklevel=3)


# ---------------------------------------------------------------------------------------------
# The algorithms
# ---------------------------------------------------------------------------------------------
def _start_values(mdp, V0):
    V = np.zeros(mdp.n_states) if V0 is None else _check_values("V0", V0, mdp.n_states)
    V[mdp.terminal] = 0.0
    return V


def policy_evaluation(
    mdp,
    policy,
    *,
    gamma,
    residual=DEFAULT_RESIDUAL,
    max_sweeps=DEFAULT_MAX_SWEEPS,
    V0=None,
    in_place=True,
    change_threshold=None,
    backend="auto",
) -> DPResult:
    """Iterative policy evaluation (eq. 2.5), in place, stopped by the Bellman residual.

    ``policy``: (S,) actions or (S, A) probabilities. Sweeps until the largest change in a sweep
    is below ``residual`` (``converged=True``) or ``max_sweeps`` sweeps are done
    (``converged=False``: e.g. gamma = 1 and a policy that never reaches a terminal).
    ``history`` has one entry, the whole evaluation: ``sweeps``, ``max_change`` (the last sweep's
    residual) and ``value_changes`` (updates that moved a value by more than ``change_threshold``,
    default ``residual``).
    """
    mdp = as_mdp(mdp)
    gamma, residual, max_sweeps, threshold = _check_common(gamma, residual, max_sweeps, change_threshold, backend)
    pi = policy_matrix(policy, mdp.n_states, mdp.n_actions)
    V = _start_values(mdp, V0)
    evaluate_kernel, _ = _kernels(backend)
    sweeps, max_change, value_changes = evaluate_kernel(
        *_tables(mdp), pi, gamma, V, residual, max_sweeps, bool(in_place), threshold
    )
    n_live = int((~mdp.terminal).sum())
    history = {
        "sweeps": np.array([sweeps]),
        "max_change": np.array([max_change]),
        "value_changes": np.array([value_changes]),
    }
    if not max_change < residual:
        _warn_not_converged(
            "policy_evaluation",
            mdp,
            pi,
            gamma=gamma,
            sweeps=sweeps,
            last_change=max_change,
            residual=residual,
            cap_name="max_sweeps",
            cap=max_sweeps,
        )
    shown = np.asarray(policy)
    return DPResult(
        V=V,
        policy=shown.copy(),
        Q=q_from_v(mdp, V, gamma),
        sweeps=int(sweeps),
        iterations=1,
        converged=bool(max_change < residual),
        updates=int(sweeps) * n_live,
        history=history,
    )


def exact_values(mdp, policy, gamma) -> np.ndarray:
    """V^pi by one linear solve, (I - gamma P_pi) V = r_pi on the non-terminal states.

    The exact answer that iterative evaluation approaches (to check the bounds of eq. 2.6, or
    that a policy is optimal). It builds the dense (S, A, S) table, so it is for small MDPs only
    (a few thousand states). ``policy``: (S,) actions or (S, A) probabilities. With gamma = 1 the
    solve needs every non-terminal state to reach a terminal one under pi.
    """
    mdp = as_mdp(mdp)
    pi = policy_matrix(policy, mdp.n_states, mdp.n_actions)
    P, _ = mdp.dense()
    P_pi = np.einsum("sa,sat->st", pi, P)
    r_pi = np.einsum("sa,sa->s", pi, mdp.expected_reward())
    live = ~mdp.terminal
    V = np.zeros(mdp.n_states)
    V[live] = np.linalg.solve(np.eye(int(live.sum())) - gamma * P_pi[np.ix_(live, live)], r_pi[live])
    return V


def policy_iteration(
    mdp,
    *,
    gamma,
    residual=DEFAULT_RESIDUAL,
    max_iterations=10_000,
    policy0=None,
    eval_sweeps=None,
    max_sweeps=DEFAULT_MAX_SWEEPS,
    in_place=True,
    change_threshold=None,
    record_policies=False,
    backend="auto",
) -> DPResult:
    """Policy iteration (fig. 2.4): evaluate, improve, until the policy is stable.

    Each iteration evaluates the current policy in place, starting from the previous values, until
    the residual is met or ``eval_sweeps`` sweeps (default ``max_sweeps``) are done, then improves
    greedily. ``eval_sweeps=1`` (or ``residual=math.inf``) is the thesis's "infinitely large
    residual": one sweep per evaluation. It stops, ``converged=True``, when an improvement changes
    no action *and* the evaluation before it met the residual; with a capped evaluation the
    values may still be moving while the policy holds, which is why the thesis waited for the
    values too. ``policy0`` defaults to action 0 everywhere.

    With ``gamma=1`` a policy that never reaches a terminal from some state (a walled-off cell)
    has no finite values there, so no evaluation of it converges. Policy iteration then stops,
    ``converged=False``, with a NonConvergenceWarning that says so, as value iteration does at
    ``max_sweeps``: once the improvement keeps such a policy after it has been evaluated for
    ``max_sweeps`` sweeps in all.

    ``history`` (one entry per iteration): ``sweeps``, ``updates`` (state values written),
    ``value_changes`` (updates that moved a value by more than ``change_threshold``, default
    ``residual``; the thesis used 0.1), ``max_change`` (the residual of the last sweep),
    ``eval_converged``, ``policy_changes`` (actions the improvement changed) and ``cpu_time``
    (seconds of thread CPU time of the iteration: not reproducible, never print it in a notebook
    checked by nbval; ``updates`` is the deterministic cost). With ``record_policies=True`` also
    ``policy``, shape (iterations, S): the improved policy after each iteration, to run in the
    world as the thesis did after every iteration (figs. 2.5-2.6).
    """
    mdp = as_mdp(mdp)
    gamma, residual, max_sweeps, threshold = _check_common(gamma, residual, max_sweeps, change_threshold, backend)
    max_iterations = check_int("max_iterations", max_iterations, 1)
    eval_sweeps = max_sweeps if eval_sweeps is None else check_int("eval_sweeps", eval_sweeps, 1)
    S, A = mdp.n_states, mdp.n_actions
    if policy0 is None:
        policy = np.zeros(S, dtype=np.int64)
    else:
        if np.asarray(policy0).ndim != 1:
            raise ValueError(f"policy0 must be a deterministic policy of shape ({S},), got shape {np.shape(policy0)}")
        policy_matrix(policy0, S, A)
        policy = np.asarray(policy0, dtype=np.int64).copy()
    evaluate_kernel, _ = _kernels(backend)
    n_live = int((~mdp.terminal).sum())
    V = np.zeros(S)
    log = {
        key: []
        for key in ("sweeps", "updates", "value_changes", "max_change", "eval_converged", "policy_changes", "cpu_time")
    }
    if record_policies:
        log["policy"] = []
    converged = False
    diverged = None  # (iteration, sweeps) when the stable policy's evaluation cannot converge
    spent = 0  # sweeps spent evaluating the current policy, over the iterations that kept it
    for iteration in range(1, max_iterations + 1):
        t0 = time.thread_time()
        # Policy evaluation: V <- V^pi (up to the residual, or after eval_sweeps sweeps).
        pi = policy_matrix(policy, S, A)
        sweeps, max_change, value_changes = evaluate_kernel(
            *_tables(mdp), pi, gamma, V, residual, eval_sweeps, bool(in_place), threshold
        )
        eval_converged = bool(max_change < residual)
        # Policy improvement: pi'(s) = argmax_a Q(s, a), keeping pi(s) where it is still among the best.
        new_policy = _greedy(q_from_v(mdp, V, gamma), policy)
        changes = int(np.count_nonzero(new_policy != policy))
        for key, value in (
            ("sweeps", sweeps),
            ("updates", sweeps * n_live),
            ("value_changes", value_changes),
            ("max_change", max_change),
            ("eval_converged", eval_converged),
            ("policy_changes", changes),
            ("cpu_time", time.thread_time() - t0),
        ):
            log[key].append(value)
        if record_policies:
            log["policy"].append(new_policy)
        policy = new_policy
        if changes == 0 and eval_converged:
            converged = True
            break
        # The early stop value_iteration makes at max_sweeps: the policy is stable and has been
        # evaluated for max_sweeps sweeps without meeting the residual, with gamma = 1, and it
        # never terminates from some states (a walled-off cell). Its values there grow without
        # bound, so every further iteration would only repeat the same evaluation.
        spent = spent + sweeps
        if changes == 0 and gamma == 1.0 and spent >= max_sweeps and _stuck_states(mdp, pi):
            diverged = (iteration, spent)
            break
        if changes:
            spent = 0
    history = {key: np.array(values) for key, values in log.items()}
    if diverged is not None:
        _warn_not_converged(
            "policy_iteration",
            mdp,
            pi,
            gamma=gamma,
            sweeps=diverged[1],
            last_change=max_change,
            residual=residual,
            cap_name="max_sweeps",
            cap=max_sweeps,
            stopped=(
                f"stopped at iteration {diverged[0]} without converging: the policy is stable, but "
                f"{diverged[1]} sweeps (max_sweeps={max_sweeps}) of its evaluation did not meet the residual"
            ),
        )
    elif not converged:
        still = (
            "the policy still changed"
            if changes
            else f"the last evaluation did not meet the residual (change {max_change:.3g} >= {residual:g})"
        )
        warnings.warn(
            f"policy_iteration stopped after max_iterations={max_iterations} iterations without "
            f"converging: {still}. Raise max_iterations"
            + (
                ", or use gamma < 1 (with gamma = 1 a policy that never terminates has unbounded value)"
                if gamma == 1.0
                else ""
            ),
            NonConvergenceWarning,
            stacklevel=2,
        )
    return DPResult(
        V=V,
        policy=policy,
        Q=q_from_v(mdp, V, gamma),
        sweeps=int(history["sweeps"].sum()),
        iterations=len(history["sweeps"]),
        converged=converged,
        updates=int(history["updates"].sum()),
        history=history,
    )


def value_iteration(
    mdp,
    *,
    gamma,
    residual=DEFAULT_RESIDUAL,
    max_sweeps=DEFAULT_MAX_SWEEPS,
    V0=None,
    in_place=True,
    change_threshold=None,
    record_policies=False,
    backend="auto",
) -> DPResult:
    """Value iteration: sweep V(s) <- max_a Q(s, a) in place until the residual is below ``residual``.

    The greedy action is found inside the sweep, as the thesis describes (p.16). ``policy`` is the
    greedy policy of the final values. ``history`` (one entry per sweep): ``max_change``,
    ``value_changes`` (states whose value moved by more than ``change_threshold``, default
    ``residual``) and ``policy_changes`` (greedy actions that changed during the sweep, the
    first sweep compared with the greedy policy of ``V0``). With ``record_policies=True`` the
    sweeps run one call at a time and the history also holds ``policy`` (sweeps, S), the greedy
    policy after each sweep, and ``cpu_time`` per sweep (not reproducible; see policy_iteration).
    """
    mdp = as_mdp(mdp)
    gamma, residual, max_sweeps, threshold = _check_common(gamma, residual, max_sweeps, change_threshold, backend)
    _, iterate_kernel = _kernels(backend)
    V = _start_values(mdp, V0)
    greedy = _greedy(q_from_v(mdp, V, gamma))
    logs, policies, cpu = [], [], []
    done, converged = 0, False
    while done < max_sweeps and not converged:
        # The logs grow chunk by chunk, so a huge max_sweeps costs no memory up front; recording
        # the policy of every sweep needs one sweep per call.
        n = 1 if record_policies else min(_LOG_CHUNK, max_sweeps - done)
        chunk = (np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
        t0 = time.thread_time()
        sweeps = iterate_kernel(*_tables(mdp), gamma, V, greedy, residual, bool(in_place), threshold, TIE_TOL, *chunk)
        if record_policies:
            cpu.append(time.thread_time() - t0)
            policies.append(greedy.copy())
        logs.append(tuple(arr[:sweeps] for arr in chunk))
        done += sweeps
        converged = bool(chunk[0][sweeps - 1] < residual)
    history = {
        "max_change": np.concatenate([c[0] for c in logs]),
        "value_changes": np.concatenate([c[1] for c in logs]),
        "policy_changes": np.concatenate([c[2] for c in logs]),
    }
    if record_policies:
        history["policy"] = np.array(policies)
        history["cpu_time"] = np.array(cpu)
    if not converged:
        _warn_not_converged(
            "value_iteration",
            mdp,
            None,
            gamma=gamma,
            sweeps=done,
            last_change=history["max_change"][-1],
            residual=residual,
            cap_name="max_sweeps",
            cap=max_sweeps,
        )
    Q = q_from_v(mdp, V, gamma)
    n_live = int((~mdp.terminal).sum())
    return DPResult(
        V=V,
        policy=_greedy(Q),
        Q=Q,
        sweeps=done,
        iterations=done,
        converged=converged,
        updates=done * n_live,
        history=history,
    )


def finite_horizon(mdp, horizon, *, gamma=1.0) -> FiniteHorizonResult:
    """Optimal h-step values and the time-dependent optimal policy (the finite horizon model).

    Backward induction from V_h = 0:  Q_t(s, a) = sum_k p (r + gamma V_{t+1}(s')),
    V_t(s) = max_a Q_t(s, a), pi_t(s) = argmax_a Q_t(s, a), for t = h-1, ..., 0. The thesis's model
    is undiscounted (``gamma=1``). ``policy[t, s]`` is the action at time t, with ``horizon - t``
    steps to go: near the end the policy may take a different action in the same state.
    """
    mdp = as_mdp(mdp)
    horizon = check_int("horizon", horizon, 1)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    values = np.zeros((horizon + 1, mdp.n_states))
    policy = np.zeros((horizon, mdp.n_states), dtype=np.int64)
    Q0 = None
    for t in range(horizon - 1, -1, -1):
        Q = q_from_v(mdp, values[t + 1], gamma)
        policy[t] = _greedy(Q)
        values[t] = Q.max(axis=1)
        Q0 = Q
    return FiniteHorizonResult(
        V=values[0].copy(),
        policy=policy,
        Q=Q0,
        sweeps=horizon,
        iterations=horizon,
        converged=True,
        updates=horizon * int((~mdp.terminal).sum()),
        history={},
        values=values,
    )


def average_reward(
    mdp, *, residual=DEFAULT_RESIDUAL, max_sweeps=DEFAULT_MAX_SWEEPS, reference_state=0, tau=0.5
) -> AverageRewardResult:
    """Relative value iteration for the average reward model rho = lim E[(r_1 + ... + r_n) / n].

    On the aperiodicity transform (P_tau = tau P + (1-tau) I, r_tau = tau r; see the module
    docstring) repeat

        (T W)(s) = max_a [tau * sum_k p (r + W(s')) + (1 - tau) W(s)],
        g(s) = ((T W)(s) - W(s)) / tau,      W <- T W - (T W)(reference_state).

    min_s g(s) <= rho* <= max_s g(s) holds after every sweep, so it stops, ``converged=True``,
    once the span max g - min g is below ``residual``: then every gain estimate is within
    ``residual`` of rho*. On a multichain problem (closed classes with different gains, like the
    three loops of fig. 2.3) the span never closes; there it stops once g changes by less than
    ``residual`` in a sweep (after at least S sweeps, so the values have reached every state).
    ``gain`` is then g per state, and ``h`` grows with the sweeps where the gain differs from the
    reference state's (it is a bias only within the reference state's class).

    ``history`` (per sweep): ``span`` of g and ``max_change`` of g.
    """
    mdp = as_mdp(mdp)
    residual = check_real("residual", residual, 0.0, None, low_open=True)
    max_sweeps = check_int("max_sweeps", max_sweeps, 1, MAX_SWEEPS)
    reference_state = check_int("reference_state", reference_state, 0, mdp.n_states - 1)
    tau = check_real("tau", tau, 0.0, 1.0, low_open=True)
    W = np.zeros(mdp.n_states)
    g_old = None
    spans, moves = [], []
    converged = False
    sweeps = 0
    while sweeps < max_sweeps:
        TW = (tau * q_from_v(mdp, W, 1.0) + (1.0 - tau) * W[:, None]).max(axis=1)
        g = (TW - W) / tau
        W = TW - TW[reference_state]
        sweeps += 1
        span = float(g.max() - g.min())
        move = math.inf if g_old is None else float(np.abs(g - g_old).max())
        spans.append(span)
        moves.append(move)
        g_old = g
        if span < residual or (sweeps >= mdp.n_states and move < residual):
            converged = True
            break
    if not converged:
        warnings.warn(
            f"average_reward stopped after max_sweeps={max_sweeps} sweeps without converging: the gain "
            f"estimates still span {spans[-1]:.3g} and moved by {moves[-1]:.3g} in the last sweep "
            f"(residual {residual:g}). Raise max_sweeps, or lower tau if the chain is nearly periodic",
            NonConvergenceWarning,
            stacklevel=2,
        )
    Q = q_from_v(mdp, W, 1.0)
    gain = g_old
    return AverageRewardResult(
        V=W,
        policy=_greedy(Q),
        Q=Q,
        sweeps=sweeps,
        iterations=sweeps,
        converged=converged,
        updates=sweeps * mdp.n_states,
        history={"span": np.array(spans), "max_change": np.array(moves)},
        rho=float(mdp.start @ gain),
        gain=gain,
        h=W,
    )
