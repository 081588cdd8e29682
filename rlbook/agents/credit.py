r"""Credit assignment for prediction: n-step returns, the lambda-return and the thesis's sigmoidal
return (forward views), and TD(lambda) and TD(lambda, theta) with traces (backward views), offline
and online (thesis sec. 6.1-6.4, eqs. 6.3-6.25).

An episode is a list of steps ``(s, r, s2)``: from ``s`` the reward ``r`` led to ``s2``; after the
last step the episode has ended, so the value there is 0 whatever ``V`` says. With the values
``V`` frozen during the episode (*offline*), the forward and backward views are the same update
(the proof of sec. 6.3, eqs. 6.13-6.19): ``offline(episode, V, alpha, lambda_returns(...))`` and
``td_lambda(episode, V, alpha, lam, gamma)`` change V by the same amounts to rounding. For the
sigmoidal credit the backward view (eqs. 6.23-6.25) is exact against a return that gives the
Monte Carlo return the rest of the weight (``sigmoid_returns(..., tail="mc")``), without revisits;
against eq. 6.8 as printed (``tail="literal"``) it differs by alpha (1 - W) R^MC per visit, where
W is the sigmoidal weight the episode has room for (EQUATIONS.md sec. 0.3 and 2).

Two offline rules. By default (``sequential=False``) the increments of an episode are summed
against the frozen V, the thesis's offline update (sec. 6.3), which its forward-backward proof and
chapter 6 use. ``offline(..., sequential=True)`` is Sutton & Barto's offline lambda-return
algorithm (2nd ed., eq. 12.4, fig. 12.3): the same returns, applied one after another at the end of
the episode, each against the current V; it differs only on revisits, and unlike the frozen sum it
cannot overshoot for alpha <= 1. Its exact backward view is
``td_lambda(..., online=False, sequential=True)`` (accumulating traces).
"""

from __future__ import annotations

import numpy as np

from .traces import normalised_sigmoid_cad


def _arrays(episode, V):
    s = [step[0] for step in episode]
    r = np.array([step[1] for step in episode], dtype=float)
    nxt = [step[2] for step in episode]
    # The value after each step: V of the next state, and 0 after the last step (the episode ended).
    v_next = np.array([V[x] for x in nxt[:-1]] + [0.0])
    return s, r, v_next


def n_step_return(episode, V, t: int, n: int, gamma: float) -> float:
    """R^(n)_t = r_{t+1} + ... + gamma^(n-1) r_{t+n} + gamma^n V(s_{t+n}) (eq. 6.3); the Monte
    Carlo return once t + n reaches the end."""
    _, r, v_next = _arrays(episode, V)
    T = len(episode)
    n = min(n, T - t)
    g = sum(gamma**k * r[t + k] for k in range(n))
    return float(g + gamma**n * v_next[t + n - 1])


def lambda_cad(lam: float, n: int) -> np.ndarray:
    """The lambda-return's credit assignment distribution f(k) = (1 - lambda) lambda^(k-1), k = 1..n
    (fig 6.1)."""
    return np.array([(1 - lam) * lam ** (k - 1) for k in range(1, n + 1)])


def lambda_returns(episode, V, lam: float, gamma: float) -> np.ndarray:
    """R^lambda_t for every step t (eq. 6.5): (1 - lambda) sum_n lambda^(n-1) R^(n)_t over the
    n-step returns that still bootstrap, and lambda^(T-t-1) for the Monte Carlo return.

    Computed backwards in O(T) with the recursion R^lambda_t = r_{t+1} + gamma ((1 - lambda)
    V(s_{t+1}) + lambda R^lambda_{t+1}), where R^lambda of the last step is its reward (the value
    after it is 0); the same numbers as the sum over n-step returns, to rounding."""
    _, r, v_next = _arrays(episode, V)
    T = len(episode)
    out = np.zeros(T)
    if T == 0:
        return out
    out[T - 1] = r[T - 1]
    for t in range(T - 2, -1, -1):
        out[t] = r[t] + gamma * ((1 - lam) * v_next[t] + lam * out[t + 1])
    return out


def sigmoid_returns(episode, V, lam: float, theta: float, gamma: float, tail: str = "mc") -> np.ndarray:
    """The sigmoidal return of every step: sum_k G_hat(k - 1) R^(k)_t (eq. 6.8).

    ``tail="literal"``: eq. 6.8 as printed, whose weights sum to W < 1 in a short episode;
    ``tail="mc"``: the rest of the weight, 1 - sum_{j < T-t-1} G_hat(j), goes to the Monte Carlo
    return, as the lambda-return does, which is what the backward view implements."""
    G = normalised_sigmoid_cad(lam, theta)
    g_hat = lambda j: G[j] if j < G.size else 0.0  # noqa: E731
    T = len(episode)
    out = np.zeros(T)
    for t in range(T):
        left = T - t
        total = sum(g_hat(k - 1) * n_step_return(episode, V, t, k, gamma) for k in range(1, left))
        if tail == "mc":
            weight = 1.0 - sum(g_hat(j) for j in range(left - 1))
        elif tail == "literal":
            weight = g_hat(left - 1)
        else:
            raise ValueError(f"tail must be 'mc' or 'literal', got {tail!r}")
        out[t] = total + weight * n_step_return(episode, V, t, left, gamma)
    return out


def offline(episode, V, alpha: float, returns, sequential: bool = False) -> np.ndarray:
    """The offline forward-view update at the end of the episode, towards ``returns`` (one per step,
    computed by the caller with V as it was before the episode); returns the new values.

    ``sequential=False`` (the thesis, sec. 6.3): every increment alpha (R_t - V(s_t)) is taken
    against V as it was before the episode and their sum is added, so a state visited at steps
    t_1..t_k moves by alpha sum_i (R_{t_i} - V(s)). This is the update the backward view
    ``td_lambda(..., online=False)`` equals exactly (eqs. 6.13-6.19).

    ``sequential=True`` (Sutton & Barto 2nd ed., eq. 12.4 and fig. 12.3, the offline lambda-return
    algorithm): the increments are applied one after another, t = 0..T-1, each against the current
    V, V(s_t) <- V(s_t) + alpha (R_t - V(s_t)); the state ends at (1 - alpha)^k V(s) +
    sum_i alpha (1 - alpha)^(k-i) R_{t_i}. The two agree when no state is revisited. With k visits
    the frozen sum moves V(s) by k alpha times its mean error, past the mean return once alpha > 1/k
    and further from it than it started once alpha > 2/k (on the 19-state random walk it diverges
    for large alpha, see tests/test_credit.py); the sequential rule is a chain of convex steps for
    alpha <= 1 and cannot overshoot: V(s) stays between the least and the greatest of its old value
    and its returns. Its backward view is ``td_lambda(..., online=False, sequential=True)``."""
    V = np.array(V, dtype=float)
    if sequential:
        for t, (s, _, _) in enumerate(episode):
            V[s] += alpha * (returns[t] - V[s])
        return V
    delta = np.zeros_like(V)
    for t, (s, _, _) in enumerate(episode):
        delta[s] += alpha * (returns[t] - V[s])
    return V + delta


def td_lambda(
    episode, V, alpha: float, lam: float, gamma: float, *, online=False, trace="accumulating", sequential=False
):
    """TD(lambda), backward view (eqs. 6.9-6.11): e(s) decays by gamma lambda, the state just left
    gets e += 1 (``"accumulating"``) or e = 1 (``"replacing"``), and every state moves by
    alpha delta e(s). Offline: delta with V frozen, the changes applied at the end. Returns V.

    ``sequential=True`` (offline, accumulating traces only) is the exact backward view of
    ``offline(..., lambda_returns(...), sequential=True)``, the book's eq. 12.4: deltas still with V
    frozen, but at each visit to s its trace becomes e(s) = (1 - alpha) e(s) + 1 (after the decay;
    the dutch trace's form) and the change s has collected so far is scaled by (1 - alpha), so the
    i-th of k visits ends up weighted alpha (1 - alpha)^(k-i), as in the sequential forward rule."""
    if sequential and (online or trace != "accumulating"):
        raise ValueError("sequential=True is the offline rule with accumulating traces (online=False)")
    V = np.array(V, dtype=float)
    frozen = V.copy()
    e = np.zeros_like(V)
    change = np.zeros_like(V)
    for t, (s, r, s2) in enumerate(episode):
        read = V if online else frozen
        future = 0.0 if t == len(episode) - 1 else gamma * read[s2]
        delta = r + future - read[s]
        e *= gamma * lam
        if sequential:
            e[s] = (1.0 - alpha) * e[s] + 1.0
            change[s] *= 1.0 - alpha
        else:
            e[s] = e[s] + 1.0 if trace == "accumulating" else 1.0
        if online:
            V += alpha * delta * e
        else:
            change += alpha * delta * e
    return V if online else V + change


def td_lambda_theta(episode, V, alpha: float, lam: float, theta: float, gamma: float, *, online=False):
    """TD(lambda, theta), the thesis's backward view (eqs. 6.23-6.25): per state a credit trace e, a
    discount trace g and a timer phi. At each step every other visited state takes e -= G_hat(phi),
    g *= gamma, phi += 1; the state just left gets e = 1, g = 1, phi = 0; every state moves by
    alpha delta g(s) e(s). Offline or online as in ``td_lambda``. Returns V."""
    G = normalised_sigmoid_cad(lam, theta)
    V = np.array(V, dtype=float)
    frozen = V.copy()
    e, g = np.zeros_like(V), np.zeros_like(V)
    phi = np.zeros(V.size, dtype=np.int64)
    seen = np.zeros(V.size, dtype=bool)
    change = np.zeros_like(V)
    for t, (s, r, s2) in enumerate(episode):
        read = V if online else frozen
        future = 0.0 if t == len(episode) - 1 else gamma * read[s2]
        delta = r + future - read[s]
        for x in np.flatnonzero(seen):
            e[x] -= G[phi[x]] if phi[x] < G.size else 0.0
            g[x] *= gamma
            phi[x] += 1
        e[s], g[s], phi[s], seen[s] = 1.0, 1.0, 0, True
        if online:
            V += alpha * delta * g * e
        else:
            change += alpha * delta * g * e
    return V if online else V + change
