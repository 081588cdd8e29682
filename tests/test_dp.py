"""Dynamic programming (rlbook/dp.py): against linear solves, brute force and the thesis's examples."""

import itertools
import math

import numpy as np
import pytest

from rlbook import MDP, dp, greedy
from rlbook.dp import (
    NonConvergenceWarning,
    average_reward,
    finite_horizon,
    policy_evaluation,
    policy_improvement,
    policy_iteration,
    q_from_v,
    value_iteration,
)
from rlbook.worlds.examples import optimality_example


# ---------------------------------------------------------------------------------------------
# Helpers: random MDPs and exact answers by linear algebra
# ---------------------------------------------------------------------------------------------
def random_mdp(seed, n_states=6, n_actions=3, n_terminal=0, sparse=False):
    rng = np.random.default_rng(seed)
    P = rng.dirichlet(np.ones(n_states), size=(n_states, n_actions))
    if sparse:  # a few outcomes per action, like a grid world
        P[P < np.quantile(P, 0.6, axis=2, keepdims=True)] = 0.0
        P /= P.sum(axis=2, keepdims=True)
    R = rng.normal(size=(n_states, n_actions, n_states))
    terminal = np.zeros(n_states, dtype=bool)
    terminal[n_states - n_terminal :] = True
    return MDP(P, R, terminal=terminal)


def exact_values(mdp, policy, gamma):
    """Solve (I - gamma P_pi) V = r_pi, with V = 0 on terminal states."""
    pi = np.zeros((mdp.n_states, mdp.n_actions))
    policy = np.asarray(policy)
    if policy.ndim == 1:
        pi[np.arange(mdp.n_states), policy] = 1.0
    else:
        pi = policy
    P, _ = mdp.dense()
    r = mdp.expected_reward()
    P_pi = np.einsum("sa,sat->st", pi, P)
    r_pi = np.einsum("sa,sa->s", pi, r)
    live = ~mdp.terminal
    V = np.zeros(mdp.n_states)
    A = np.eye(live.sum()) - gamma * P_pi[np.ix_(live, live)]
    V[live] = np.linalg.solve(A, r_pi[live])
    return V


def brute_force_optimum(mdp, gamma):
    """V* and the set of optimal deterministic policies, by evaluating every deterministic policy."""
    results = []
    for actions in itertools.product(range(mdp.n_actions), repeat=mdp.n_states):
        results.append((np.array(actions), exact_values(mdp, actions, gamma)))
    V_star = np.max([V for _, V in results], axis=0)
    best = [pi for pi, V in results if np.allclose(V, V_star, atol=1e-9)]
    return V_star, best


def bound(gamma, eps):
    return 2 * gamma * eps / (1 - gamma)


# ---------------------------------------------------------------------------------------------
# Policy evaluation
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.99])
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("in_place", [True, False])
def test_policy_evaluation_matches_linear_solve(gamma, seed, in_place):
    mdp = random_mdp(seed, n_terminal=seed % 2)
    rng = np.random.default_rng(100 + seed)
    eps = 1e-8
    deterministic = rng.integers(mdp.n_actions, size=mdp.n_states)
    stochastic = rng.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states)
    for policy in (deterministic, stochastic):
        res = policy_evaluation(mdp, policy, gamma=gamma, residual=eps, in_place=in_place)
        assert res.converged
        assert res.history["max_change"][-1] < eps
        np.testing.assert_allclose(res.V, exact_values(mdp, policy, gamma), rtol=0, atol=bound(gamma, eps))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_exact_values_is_the_linear_solve_and_the_fixed_point_of_evaluation(seed):
    mdp = random_mdp(seed, n_terminal=1, sparse=True)
    rng = np.random.default_rng(200 + seed)
    for policy in (
        rng.integers(mdp.n_actions, size=mdp.n_states),
        rng.dirichlet(np.ones(mdp.n_actions), size=mdp.n_states),
    ):
        V = dp.exact_values(mdp, policy, 0.9)
        np.testing.assert_allclose(V, exact_values(mdp, policy, 0.9), atol=1e-12)  # the test's own solve
        assert V[mdp.terminal].tolist() == [0.0]
        # V is a fixed point of the Bellman equation for the policy
        pi = dp.policy_matrix(policy, mdp.n_states, mdp.n_actions)
        backed_up = np.einsum("sa,sa->s", pi, q_from_v(mdp, V, 0.9))
        np.testing.assert_allclose(backed_up[~mdp.terminal], V[~mdp.terminal], atol=1e-12)


def test_exact_values_checks_the_policy_and_takes_a_world():
    mdp = random_mdp(0)
    with pytest.raises(ValueError, match="policy actions must be integers in"):
        dp.exact_values(mdp, np.full(mdp.n_states, 7), 0.9)

    class World:
        def to_mdp(self):
            return mdp

    policy = np.zeros(mdp.n_states, dtype=np.int64)
    np.testing.assert_array_equal(dp.exact_values(World(), policy, 0.5), dp.exact_values(mdp, policy, 0.5))


def test_dp_ties_use_the_shared_greedy_rule():
    # One rule, kept in rlbook/greedy.py: DP's tolerance is that module's, and improvement agrees
    # with greedy.first_best on a table full of exact and near ties.
    assert dp.TIE_TOL is greedy.TIE_TOL
    mdp = random_mdp(4, n_states=8, n_actions=4)
    V = np.random.default_rng(4).integers(0, 2, size=8).astype(float)
    Q = q_from_v(mdp, V, 0.9)
    old = np.arange(8) % 4
    np.testing.assert_array_equal(policy_improvement(mdp, V, gamma=0.9), greedy.first_best(Q, tol=dp.TIE_TOL))
    np.testing.assert_array_equal(
        policy_improvement(mdp, V, gamma=0.9, policy=old), greedy.first_best(Q, tol=dp.TIE_TOL, keep=old)
    )


def test_in_place_evaluation_needs_fewer_sweeps_than_two_arrays():
    mdp = random_mdp(3, n_states=12, sparse=True)
    policy = np.zeros(mdp.n_states, dtype=np.int64)
    gauss_seidel = policy_evaluation(mdp, policy, gamma=0.95, residual=1e-8, in_place=True)
    jacobi = policy_evaluation(mdp, policy, gamma=0.95, residual=1e-8, in_place=False)
    assert gauss_seidel.sweeps < jacobi.sweeps


def test_gamma_one_episodic_evaluation_converges_and_improper_policy_is_capped():
    # A chain 0 -> 1 -> 2 -> 3 (terminal), reward -1 per step; action 1 stays put.
    S, A = 4, 2
    P = np.zeros((S, A, S))
    R = np.full((S, A, S), -1.0)
    for s in range(3):
        P[s, 0, s + 1] = 1.0
        P[s, 1, s] = 1.0
    P[3, :, 3] = 1.0
    mdp = MDP(P, R, terminal=np.array([False, False, False, True]))
    proper = policy_evaluation(mdp, np.zeros(S, dtype=np.int64), gamma=1.0, residual=1e-10)
    assert proper.converged
    np.testing.assert_allclose(proper.V, [-3, -2, -1, 0])
    with pytest.warns(NonConvergenceWarning):
        improper = policy_evaluation(mdp, np.ones(S, dtype=np.int64), gamma=1.0, residual=1e-10, max_sweeps=50)
    assert not improper.converged
    assert improper.sweeps == 50
    np.testing.assert_allclose(improper.V, [-50, -50, -50, 0])
    # Value and policy iteration solve it at gamma = 1 too (policy iteration from the proper policy).
    assert np.allclose(value_iteration(mdp, gamma=1.0).V, [-3, -2, -1, 0])
    pi = policy_iteration(mdp, gamma=1.0)
    assert pi.converged and list(pi.policy[:3]) == [0, 0, 0]

    # From an improper start (stay put in 0 and 1) policy iteration still finds the proper policy:
    # the diverging evaluation is what makes the improvement leave the self-loops.
    fixed = policy_iteration(mdp, gamma=1.0, policy0=np.array([1, 1, 0, 0]), max_sweeps=50)
    assert fixed.converged and list(fixed.policy[:3]) == [0, 0, 0]


@pytest.mark.timeout(120)
@pytest.mark.parametrize("backend", ["reference", "numba"])
def test_policy_iteration_stops_early_on_a_walled_off_cell_at_gamma_one(backend):
    # The top-right cell can reach no goal (issue 21): with gamma = 1 its value diverges under any
    # policy. value_iteration stops at max_sweeps with a warning naming gamma; policy iteration ran
    # max_iterations evaluations of max_sweeps sweeps each (minutes) and blamed max_iterations.
    from rlbook.worlds.grid import GridWorld

    world = GridWorld("S...#.\n.##.#.\n...#.#\n.....G")
    with pytest.warns(NonConvergenceWarning, match=r"with gamma = 1, the policy never reaches a terminal state"):
        res = policy_iteration(world, gamma=1.0, max_sweeps=500, max_iterations=200, backend=backend)
    assert not res.converged
    assert res.iterations < 20  # the policy is stable after a few iterations; it stops there
    assert res.history["policy_changes"][-1] == 0 and res.history["sweeps"][-1] == 500
    # The reachable part is solved: a shortest path from the start, each step -1 but the last (+1).
    steps = len(world.shortest_path()) - 1
    assert res.V[world.state_of(0, 0)] == -(steps - 1) + 1
    with pytest.warns(NonConvergenceWarning, match=r"gamma < 1"):
        other = policy_iteration(
            world, gamma=1.0, max_sweeps=500, backend="numba" if backend == "reference" else "reference"
        )
    np.testing.assert_array_equal(other.V, res.V)
    np.testing.assert_array_equal(other.policy, res.policy)
    assert other.iterations == res.iterations


def test_terminal_states_keep_value_zero():
    mdp = random_mdp(4, n_states=5, n_terminal=2)
    V0 = np.arange(5.0) + 1.0
    res = policy_evaluation(mdp, np.zeros(5, dtype=np.int64), gamma=0.9, V0=V0)
    assert np.all(res.V[mdp.terminal] == 0.0)
    assert np.all(value_iteration(mdp, gamma=0.9, V0=V0).V[mdp.terminal] == 0.0)
    assert np.all(policy_iteration(mdp, gamma=0.9).V[mdp.terminal] == 0.0)
    assert np.all(q_from_v(mdp, res.V, 0.9)[mdp.terminal] == 0.0)


# ---------------------------------------------------------------------------------------------
# Value iteration, policy iteration, brute force, the residual bound
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("gamma", [0.5, 0.9, 0.99])
@pytest.mark.parametrize("seed", range(4))
def test_value_and_policy_iteration_agree_on_random_mdps(gamma, seed):
    mdp = random_mdp(10 + seed, n_states=8, n_actions=3, n_terminal=seed % 2, sparse=seed >= 2)
    eps = 1e-9
    vi = value_iteration(mdp, gamma=gamma, residual=eps)
    pi = policy_iteration(mdp, gamma=gamma, residual=eps)
    assert vi.converged and pi.converged
    tol = bound(gamma, eps)
    np.testing.assert_allclose(vi.V, pi.V, rtol=0, atol=2 * tol)
    np.testing.assert_array_equal(vi.policy, pi.policy)
    # Both are optimal: the greedy policy's exact value is the optimum found by an LP-free check:
    # no single-state deviation improves it (the Bellman optimality equation holds).
    V = exact_values(mdp, pi.policy, gamma)
    Q = q_from_v(mdp, V, gamma)
    assert np.all(Q.max(axis=1) <= V + 1e-9)


@pytest.mark.parametrize("n_states", [2, 3])
@pytest.mark.parametrize("seed", range(5))
def test_brute_force_over_deterministic_policies(n_states, seed):
    mdp = random_mdp(50 + seed, n_states=n_states, n_actions=2)
    gamma = 0.9
    V_star, best = brute_force_optimum(mdp, gamma)
    for res in (
        value_iteration(mdp, gamma=gamma, residual=1e-10),
        policy_iteration(mdp, gamma=gamma, residual=1e-10),
        value_iteration(mdp, gamma=gamma, residual=1e-10, in_place=False),
    ):
        np.testing.assert_allclose(res.V, V_star, rtol=0, atol=bound(gamma, 1e-10))
        assert any(np.array_equal(res.policy, b) for b in best)


@pytest.mark.parametrize("eps", [0.05, 0.5, 2.0])
@pytest.mark.parametrize("seed", range(3))
def test_bellman_residual_bound(eps, seed):
    """Stopped at residual eps: ||V_k - V*|| and ||V^greedy - V*|| are both <= 2 gamma eps / (1 - gamma)."""
    gamma = 0.9
    mdp = random_mdp(70 + seed, n_states=3, n_actions=2)
    V_star, _ = brute_force_optimum(mdp, gamma)
    errors = []
    for in_place in (True, False):
        res = value_iteration(mdp, gamma=gamma, residual=eps, in_place=in_place)
        assert res.converged and res.history["max_change"][-1] < eps
        err_iterate = np.abs(res.V - V_star).max()
        err_policy = np.abs(exact_values(mdp, res.policy, gamma) - V_star).max()
        assert err_iterate <= bound(gamma, eps) + 1e-12
        assert err_policy <= bound(gamma, eps) + 1e-12
        errors.append(err_iterate)
    assert max(errors) > 1e-6  # the residual really stopped early: the bound was exercised


def test_policy_improvement_ties_and_keeping_the_current_action():
    # Two identical actions (plus float noise far below the tolerance on one of them).
    P = np.zeros((2, 2, 2))
    P[:, :, 1] = 1.0
    R = np.zeros((2, 2, 2))
    R[0, 0, 1] = 1.0
    R[0, 1, 1] = 1.0 + 1e-15
    mdp = MDP(P, R, terminal=np.array([False, True]))
    V = np.zeros(2)
    assert policy_improvement(mdp, V, gamma=0.9)[0] == 0
    assert policy_improvement(mdp, V, gamma=0.9, policy=np.array([1, 0]))[0] == 1
    # A real difference (1e-9) is respected.
    R[0, 1, 1] = 1.0 + 1e-9
    assert policy_improvement(MDP(P, R, terminal=np.array([False, True])), V, gamma=0.9)[0] == 1
    # Policy iteration started from the tied action keeps it and stops at once.
    res = policy_iteration(mdp, gamma=0.9, policy0=np.array([1, 0]))
    assert res.converged and res.policy[0] == 1 and res.iterations == 1


def test_policy_iteration_history_format():
    mdp = random_mdp(5, n_states=10, sparse=True)
    res = policy_iteration(mdp, gamma=0.95, residual=1e-8)
    h = res.history
    assert set(h) == {
        "sweeps",
        "updates",
        "value_changes",
        "max_change",
        "eval_converged",
        "policy_changes",
        "cpu_time",
    }
    assert all(len(v) == res.iterations for v in h.values())
    assert h["policy_changes"][-1] == 0 and h["eval_converged"][-1]
    assert h["policy_changes"][0] > 0
    assert res.sweeps == h["sweeps"].sum() and res.updates == h["updates"].sum() == res.sweeps * 10
    assert np.all(h["value_changes"] <= h["updates"])
    recorded = policy_iteration(mdp, gamma=0.95, residual=1e-8, record_policies=True).history["policy"]
    assert recorded.shape == (res.iterations, 10)
    np.testing.assert_array_equal(recorded[-1], res.policy)
    assert np.all((recorded[1:] != recorded[:-1]).sum(axis=1) == h["policy_changes"][1:])


@pytest.mark.parametrize("limit", [{"eval_sweeps": 1}, {"residual": math.inf}, {"eval_sweeps": 3}])
def test_policy_iteration_with_capped_evaluation(limit):
    mdp = random_mdp(6, n_states=8, sparse=True)
    exact = policy_iteration(mdp, gamma=0.9, residual=1e-10)
    capped = policy_iteration(mdp, gamma=0.9, **{"residual": 1e-10, **limit})
    assert capped.converged
    if "eval_sweeps" in limit:
        assert np.all(capped.history["sweeps"] <= limit["eval_sweeps"])
        np.testing.assert_array_equal(capped.policy, exact.policy)  # still optimal (a small residual)
    else:
        assert np.all(capped.history["sweeps"] == 1)  # an infinite residual: one sweep


def test_value_iteration_history_format():
    mdp = random_mdp(7, n_states=9)
    res = value_iteration(mdp, gamma=0.9, residual=1e-6)
    h = res.history
    assert set(h) == {"max_change", "value_changes", "policy_changes"}
    assert all(len(v) == res.sweeps for v in h.values())
    assert h["max_change"][-1] < 1e-6 <= h["max_change"][-2]
    assert res.updates == res.sweeps * 9 and res.iterations == res.sweeps
    assert h["policy_changes"][-1] == 0
    recorded = value_iteration(mdp, gamma=0.9, residual=1e-6, record_policies=True)
    np.testing.assert_array_equal(recorded.V, res.V)
    assert recorded.history["policy"].shape == (res.sweeps, 9) and len(recorded.history["cpu_time"]) == res.sweeps
    np.testing.assert_array_equal(recorded.history["policy_changes"], h["policy_changes"])
    with pytest.warns(NonConvergenceWarning):
        capped = value_iteration(mdp, gamma=0.9, residual=1e-12, max_sweeps=5)
    assert not capped.converged and capped.sweeps == 5


# ---------------------------------------------------------------------------------------------
# The two backends are twins
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("in_place", [True, False])
def test_reference_and_numba_backends_are_identical(in_place):
    mdp = random_mdp(8, n_states=15, n_actions=4, n_terminal=2, sparse=True)
    stochastic = np.random.default_rng(8).dirichlet(np.ones(4), size=15)
    a = policy_evaluation(mdp, stochastic, gamma=0.95, in_place=in_place, backend="numba")
    b = policy_evaluation(mdp, stochastic, gamma=0.95, in_place=in_place, backend="reference")
    np.testing.assert_array_equal(a.V, b.V)
    assert a.sweeps == b.sweeps
    for f in (value_iteration, policy_iteration):
        a = f(mdp, gamma=0.95, in_place=in_place, backend="numba")
        b = f(mdp, gamma=0.95, in_place=in_place, backend="reference")
        np.testing.assert_array_equal(a.V, b.V)
        np.testing.assert_array_equal(a.policy, b.policy)
        for key in a.history:
            if key != "cpu_time":
                np.testing.assert_array_equal(a.history[key], b.history[key])


# ---------------------------------------------------------------------------------------------
# Finite horizon and average reward
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("horizon", [1, 2, 3])
@pytest.mark.parametrize("seed", range(3))
def test_finite_horizon_against_brute_force(horizon, seed):
    mdp = random_mdp(90 + seed, n_states=2, n_actions=2)
    P, _ = mdp.dense()
    r = mdp.expected_reward()
    res = finite_horizon(mdp, horizon)
    assert res.policy.shape == (horizon, 2) and res.values.shape == (horizon + 1, 2)
    best = np.full(2, -np.inf)
    # Every time-dependent deterministic policy: one action per (time, state).
    for flat in itertools.product(range(2), repeat=2 * horizon):
        pol = np.array(flat).reshape(horizon, 2)
        total = np.zeros(2)
        reach = np.eye(2)  # reach[s0, s] = P(s_t = s | s_0 = s0)
        for t in range(horizon):
            total += reach @ r[np.arange(2), pol[t]]
            reach = reach @ P[np.arange(2), pol[t]]
        best = np.maximum(best, total)
        if np.array_equal(pol, res.policy):
            np.testing.assert_allclose(total, res.V, atol=1e-12)  # the returned policy earns V
    np.testing.assert_allclose(res.V, best, atol=1e-12)


def stationary_gain(mdp, policy):
    P, _ = mdp.dense()
    P_pi = P[np.arange(mdp.n_states), policy]
    r_pi = mdp.expected_reward()[np.arange(mdp.n_states), policy]
    w, v = np.linalg.eig(P_pi.T)
    d = np.real(v[:, np.argmin(np.abs(w - 1))])
    d /= d.sum()
    return float(d @ r_pi)


@pytest.mark.parametrize("seed", range(4))
def test_average_reward_gain_against_stationary_distribution(seed):
    mdp = random_mdp(110 + seed, n_states=3, n_actions=2)  # all P > 0: ergodic under every policy
    gains = {pi: stationary_gain(mdp, np.array(pi)) for pi in itertools.product(range(2), repeat=3)}
    rho_star = max(gains.values())
    res = average_reward(mdp, residual=1e-9)
    assert res.converged
    assert abs(res.rho - rho_star) < 1e-8
    np.testing.assert_allclose(res.gain, rho_star, atol=1e-8)
    assert abs(gains[tuple(res.policy)] - rho_star) < 1e-8
    assert res.h[0] == 0.0
    # The bias solves h + rho = max_a [r + P h].
    np.testing.assert_allclose(res.h + rho_star, res.Q.max(axis=1), atol=1e-7)


def test_average_reward_converges_on_a_periodic_chain():
    # Two states that swap for ever (period 2): reward 1 when leaving state 0, 0 when leaving state 1.
    P = np.zeros((2, 1, 2))
    P[0, 0, 1] = P[1, 0, 0] = 1.0
    R = np.zeros((2, 1, 2))
    R[0, 0, 1] = 1.0
    res = average_reward(MDP(P, R), residual=1e-10)
    assert res.converged
    assert abs(res.rho - 0.5) < 1e-9
    np.testing.assert_allclose(res.h, [0.0, -0.5], atol=1e-9)
    with pytest.warns(NonConvergenceWarning):
        with_tau_one = average_reward(MDP(P, R), residual=1e-10, tau=1.0, max_sweeps=200)
    assert not with_tau_one.converged  # without the aperiodicity transform RVI oscillates


# ---------------------------------------------------------------------------------------------
# Fig. 2.3: three optimality models, three choices
# ---------------------------------------------------------------------------------------------
def test_optimality_example_three_models_three_choices():
    mdp = optimality_example()
    start = mdp.state_names.index("start")
    assert start == 0 and mdp.start[0] == 1.0
    fh = finite_horizon(mdp, 4)
    np.testing.assert_allclose(fh.Q[start], [4.0, 0.0, 0.0])
    assert fh.policy[0, start] == 0  # +2 branch
    disc = value_iteration(mdp, gamma=0.9, residual=1e-10)
    np.testing.assert_allclose(disc.Q[start], [2 * 0.9**2 / 0.1, 10 * 0.9**5 / 0.1, 11 * 0.9**6 / 0.1], atol=1e-8)
    assert disc.policy[start] == 1  # +10 branch
    assert policy_iteration(mdp, gamma=0.9).policy[start] == 1
    avg = average_reward(mdp, residual=1e-9)
    assert avg.converged and avg.policy[start] == 2  # +11 branch
    assert abs(avg.rho - 11.0) < 1e-6
    names = mdp.state_names
    assert avg.gain[names.index("a2")] == pytest.approx(2.0)
    assert avg.gain[names.index("b5")] == pytest.approx(10.0)
    # KLM's own numbers for h = 5: +6, 0, 0.
    np.testing.assert_allclose(finite_horizon(mdp, 5).Q[start], [6.0, 0.0, 0.0])


# ---------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------
class HasToMdp:
    def __init__(self, mdp):
        self.mdp = mdp

    def to_mdp(self):
        return self.mdp


def test_accepts_anything_with_to_mdp():
    mdp = random_mdp(9, n_states=4)
    a = value_iteration(HasToMdp(mdp), gamma=0.9)
    b = value_iteration(mdp, gamma=0.9)
    np.testing.assert_array_equal(a.V, b.V)
    assert policy_evaluation(HasToMdp(mdp), np.zeros(4, dtype=np.int64), gamma=0.9).converged


BAD = [
    (value_iteration, {"gamma": -0.1}, ValueError, r"gamma must be in \[0, 1\], got -0.1"),
    (value_iteration, {"gamma": 1.5}, ValueError, r"gamma.*1.5"),
    (value_iteration, {"gamma": math.nan}, ValueError, r"gamma.*nan"),
    (value_iteration, {"gamma": "0.9"}, TypeError, r"gamma must be a real number"),
    (value_iteration, {"gamma": 0.9, "residual": 0.0}, ValueError, r"residual must be in \(0, inf\], got 0.0"),
    (value_iteration, {"gamma": 0.9, "residual": -1.0}, ValueError, r"residual.*-1"),
    (value_iteration, {"gamma": 0.9, "residual": math.nan}, ValueError, r"residual.*nan"),
    (
        value_iteration,
        {"gamma": 0.9, "max_sweeps": 0},
        ValueError,
        r"max_sweeps must be an integer in \[1, 2\*\*62\], got 0",
    ),
    (
        value_iteration,
        {"gamma": 0.9, "backend": "c"},
        ValueError,
        r"backend must be one of 'auto', 'numba', 'reference', got 'c'",
    ),
    (value_iteration, {"gamma": 0.9, "V0": np.zeros(3)}, ValueError, r"V0 must have shape \(4,\), got shape \(3,\)"),
    (value_iteration, {"gamma": 0.9, "V0": [0, 0, np.nan, 0]}, ValueError, r"V0 must contain only finite"),
    (value_iteration, {"gamma": 0.9, "change_threshold": -1.0}, ValueError, r"change_threshold"),
    (
        policy_iteration,
        {"gamma": 0.9, "max_iterations": 0},
        ValueError,
        r"max_iterations must be an integer in \[1, inf\], got 0",
    ),
    (
        policy_iteration,
        {"gamma": 0.9, "eval_sweeps": 0},
        ValueError,
        r"eval_sweeps must be an integer in \[1, inf\], got 0",
    ),
    (
        policy_iteration,
        {"gamma": 0.9, "policy0": np.array([0, 1, 2, 0])},
        ValueError,
        r"policy actions must be integers in \[0, 1\], got 2",
    ),
    (
        policy_iteration,
        {"gamma": 0.9, "policy0": np.full((4, 2), 0.5)},
        ValueError,
        r"policy0 must be a deterministic policy",
    ),
    (finite_horizon, {"horizon": 0}, ValueError, r"horizon must be an integer in \[1, inf\], got 0"),
    (finite_horizon, {"horizon": 2.5}, TypeError, r"horizon must be an integer"),
    (average_reward, {"residual": 0.0}, ValueError, r"residual must be in \(0, inf\], got 0.0"),
    (average_reward, {"reference_state": 4}, ValueError, r"reference_state must be an integer in \[0, 3\], got 4"),
    (average_reward, {"tau": 0.0}, ValueError, r"tau must be in \(0, 1\], got 0.0"),
    (
        average_reward,
        {"max_sweeps": 0},
        ValueError,
        r"max_sweeps must be an integer in \[1, 2\*\*62\], got 0",
    ),
]


@pytest.mark.parametrize("func, kwargs, error, message", BAD)
def test_bad_parameters_raise_with_name_value_and_range(func, kwargs, error, message):
    mdp = random_mdp(11, n_states=4, n_actions=2)
    with pytest.raises(error, match=message):
        func(mdp, **kwargs)


BAD_POLICIES = [
    (np.zeros(3, dtype=np.int64), ValueError, r"policy must have shape \(4,\).*got shape \(3,\)"),
    (np.array([0, 1, 2, 0]), ValueError, r"policy actions must be integers in \[0, 1\], got 2"),
    (np.array([0, -1, 0, 0]), ValueError, r"policy actions must be integers in \[0, 1\], got -1"),
    (np.array([0.0, 1.0, 0.0, 1.0]), TypeError, r"policy of shape \(4,\) must hold integer actions"),
    (np.full((4, 2), 0.6), ValueError, r"policy\[0, :\] must sum to 1"),
    (np.array([[1.5, -0.5]] * 4), ValueError, r"policy must hold probabilities >= 0"),
    (np.full((4, 3), 1 / 3), ValueError, r"policy must have shape \(4,\) or \(4, 2\), got shape \(4, 3\)"),
    (np.zeros((4, 2, 1)), ValueError, r"policy must have shape"),
]


@pytest.mark.parametrize("policy, error, message", BAD_POLICIES)
def test_bad_policies_raise(policy, error, message):
    mdp = random_mdp(12, n_states=4, n_actions=2)
    with pytest.raises(error, match=message):
        policy_evaluation(mdp, policy, gamma=0.9)


def test_not_an_mdp_raises():
    with pytest.raises(TypeError, match="mdp must be an rlbook MDP"):
        value_iteration(np.zeros((2, 2)), gamma=0.9)


def test_value_change_counts_on_a_chain():
    # 0 -> 1 -> 2 (terminal), reward 1 a step, gamma 1, in place in state order:
    # sweep 1 changes V0 by 1 and V1 by 1, sweep 2 changes V0 by 1, sweep 3 changes nothing.
    P = np.zeros((3, 1, 3))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    mdp = MDP(P, np.ones((3, 1, 3)), terminal=np.array([False, False, True]))
    policy = np.zeros(3, dtype=np.int64)
    for backend in ("numba", "reference"):
        half = policy_evaluation(mdp, policy, gamma=1.0, change_threshold=0.5, backend=backend)
        assert half.sweeps == 3 and half.history["value_changes"][0] == 3 and half.updates == 6
        one = policy_evaluation(mdp, policy, gamma=1.0, change_threshold=1.0, backend=backend)
        assert one.history["value_changes"][0] == 0  # "changed by more than" the threshold
        np.testing.assert_array_equal(half.V, [2.0, 1.0, 0.0])


def test_capped_policy_iteration_waits_for_the_values():
    # Start from an optimal policy: the first improvement changes nothing, but after one sweep the
    # values are still far from V*, so policy iteration must go on sweeping.
    mdp = random_mdp(13, n_states=3, n_actions=2)
    gamma, eps = 0.9, 1e-8
    V_star, best = brute_force_optimum(mdp, gamma)
    res = policy_iteration(mdp, gamma=gamma, residual=eps, eval_sweeps=1, policy0=best[0])
    assert res.converged and res.iterations > 10
    np.testing.assert_allclose(res.V, V_star, atol=bound(gamma, eps))
