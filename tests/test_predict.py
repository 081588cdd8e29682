"""rl.predict (rlbook/predict.py): the prediction methods on both backends, by hand, against the book.

Backends are compared exactly (assert_array_equal), every method, on the 19-state walk and on a small
random MDP with several actions per state, a stochastic policy, a terminal start and truncation.
The book's figures: S&B fig 7.2 (n-step TD) and fig 12.3 (the offline lambda-return).
"""

import inspect
import time

import numpy as np
import pytest

import rlbook as rl
from rlbook.agents import credit
from rlbook.agents.loop import generator
from rlbook.agents.prediction import generate_episode, policy_tables, run_prediction
from rlbook.predict import true_values
from rlbook.run import seed_streams

pytestmark = pytest.mark.timeout(600)

ALPHAS = np.round(np.arange(0.05, 1.0001, 0.05), 2)


def walk19():
    return rl.problems.load("random-walk-19")


def random_mdp(seed=0, S=6, A=3, max_steps=10_000):
    """Several actions, sparse stochastic outcomes (revisits), a start on every state (one terminal)."""
    rng = np.random.default_rng(seed)
    P = rng.random((S, A, S)) * (rng.random((S, A, S)) < 0.5)
    P[:, :, S - 1] += 0.3
    P /= P.sum(axis=2, keepdims=True)
    R = rng.normal(size=(S, A, S)).round(2)
    terminal = np.zeros(S, dtype=bool)
    terminal[S - 1] = True
    pi = rng.random((S, A))
    pi[0] = 0.0
    pi[0, A - 1] = 1.0  # one state whose policy has a single action (no draw there)
    pi /= pi.sum(axis=1, keepdims=True)
    mdp = rl.MDP(P, R, terminal=terminal, start=np.full(S, 1.0 / S), max_steps=max_steps, name="random-mdp")
    return mdp, pi


def chain(rewards=(1.0, 2.0)):
    """s0 -> s1 -> s2 (terminal), deterministic, one action."""
    P = np.zeros((3, 1, 3))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    R = np.zeros((3, 1, 3))
    R[0, 0, 1], R[1, 0, 2] = rewards
    return rl.MDP(P, R, terminal=np.array([False, False, True]), name="chain")


METHODS = [
    rl.TD(0.3),
    rl.TD(0.2, n=3),
    rl.TD(0.1, n=50),
    rl.MonteCarlo(),
    rl.MonteCarlo(0.3, first_visit=False),
    rl.MonteCarlo(None, first_visit=False),
    rl.TDLambda(0.2, 0.8),
    rl.TDLambda(0.2, 0.8, trace="replacing"),
    rl.LambdaReturn(0.4, 0.8),
    rl.LambdaReturn(0.6, 0.9, offline="frozen"),
    rl.TrueOnlineTD(0.2, 0.8),
]


def replay(mdp, pi, seed, runs, episodes):
    """The episodes rl.predict generated, run by run: (states, rewards) lists."""
    only, cum = (x.tolist() for x in policy_tables(pi))
    tables = mdp.tables(as_lists=True)
    out = []
    for state in seed_streams(seed, runs):
        rng = generator(state)
        out.append([generate_episode(tables, only, cum, rng) for _ in range(episodes)])
    return out


def triples(states, rewards):
    return [(states[t], rewards[t], states[t + 1]) for t in range(len(rewards))]


# ---------------------------------------------------------------------------------------------
# Twin backends
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("method", METHODS, ids=repr)
def test_backends_identical_on_the_19_state_walk(method):
    a = rl.predict(walk19(), method, episodes=12, runs=7, seed=3, backend="numba")
    b = rl.predict(walk19(), method, episodes=12, runs=7, seed=3, backend="reference")
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(a.rms, b.rms)
    for name in ("steps", "truncated", "updates"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    assert a.backend == "numba" and b.backend == "reference"


@pytest.mark.parametrize("max_steps", [10_000, 4])
@pytest.mark.parametrize("method", METHODS, ids=repr)
def test_backends_identical_on_a_random_mdp_with_a_stochastic_policy(method, max_steps):
    mdp, pi = random_mdp(max_steps=max_steps)
    V0 = np.linspace(-1, 1, mdp.n_states)
    kw = dict(policy=pi, gamma=0.9, V0=V0, episodes=40, runs=5, seed=11)
    a = rl.predict(mdp, method, backend="numba", **kw)
    b = rl.predict(mdp, method, backend="reference", **kw)
    np.testing.assert_array_equal(a.V, b.V)
    np.testing.assert_array_equal(a.updates, b.updates)
    np.testing.assert_array_equal(a.steps, b.steps)
    assert (a.steps == 0).any()  # starts on the terminal state
    assert a.truncated.any() == (max_steps == 4)
    assert np.all(a.V[:, :, mdp.terminal] == 0.0)


@pytest.mark.timeout(900)
def test_long_episodes_grow_the_kernel_buffers():
    # A walk of 201 states: episodes of thousands of steps, beyond the kernel's first 1024.
    n = 201
    S = n + 2
    P = np.zeros((S, 1, S))
    for s in range(1, n + 1):
        P[s, 0, s - 1] = P[s, 0, s + 1] = 0.5
    P[0, 0, 0] = P[S - 1, 0, S - 1] = 1.0
    R = np.zeros((S, 1, S))
    R[n, 0, n + 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[[0, S - 1]] = True
    mdp = rl.MDP(P, R, terminal=terminal, start=(n + 1) // 2)
    for method in (rl.LambdaReturn(0.1, 0.9), rl.TD(0.1, n=8)):
        a = rl.predict(mdp, method, episodes=3, runs=2, seed=0, backend="numba")
        b = rl.predict(mdp, method, episodes=3, runs=2, seed=0, backend="reference")
        assert a.steps.max() > 1024
        np.testing.assert_array_equal(a.V, b.V)


# ---------------------------------------------------------------------------------------------
# By hand: s0 -(1)-> s1 -(2)-> end, gamma = 0.5, alpha = 0.5, V0 = (0.5, 1.0)
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "method, expected",
    [
        # delta0 = 1 + 0.5 * 1 - 0.5 = 1, V0 = 1; delta1 = 2 - 1 = 1, V1 = 1.5
        (rl.TD(0.5), [1.0, 1.5]),
        # G0 = 1 + 0.5 * 2 = 2: V0 = 0.5 + 0.5 * 1.5; G1 = 2: V1 = 1 + 0.5 * 1
        (rl.TD(0.5, n=2), [1.25, 1.5]),
        (rl.MonteCarlo(0.5), [1.25, 1.5]),
        (rl.MonteCarlo(), [2.0, 2.0]),  # sample averages: the return itself
        # e = (1, 0): V0 = 0.5 + 0.5 * 1; then e = (0.25, 1), delta1 = 1: V0 += 0.125, V1 += 0.5
        (rl.TDLambda(0.5, 0.5), [1.125, 1.5]),
        (rl.TDLambda(0.5, 0.5, trace="replacing"), [1.125, 1.5]),
        # z = (1, 0), step 0.5 (1 + 0.5 - 0) = 0.75, minus 0.5 (0.5 - 0): V0 = 1; v_old = 1;
        # z = (0.25, 1), step 0.5 (1 + 1 - 1) = 0.5: V0 = 1.125, V1 = 1.5 - 0.5 (1 - 1)
        (rl.TrueOnlineTD(0.5, 0.5), [1.125, 1.5]),
        # R1 = 2, R0 = 1 + 0.5 (0.5 * 1 + 0.5 * 2) = 1.75: V0 = 0.5 + 0.5 * 1.25, V1 = 1.5
        (rl.LambdaReturn(0.5, 0.5), [1.125, 1.5]),
        (rl.LambdaReturn(0.5, 0.5, offline="frozen"), [1.125, 1.5]),
    ],
    ids=repr,
)
def test_two_step_chain_by_hand(method, expected):
    for backend in ("numba", "reference"):
        res = rl.predict(chain(), method, episodes=1, gamma=0.5, V0=[0.5, 1.0, 7.0], truth=[0, 0, 0], backend=backend)
        np.testing.assert_allclose(res.V[0, 1], [*expected, 0.0], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(res.V[0, 0], [0.5, 1.0, 0.0])  # the terminal's V0 is set to 0
        assert res.steps[0, 0] == 2 and not res.truncated.any()


def test_sequential_and_frozen_lambda_return_differ_on_a_revisit_by_hand():
    # s0 -(1)-> s0 -(0)-> end, gamma = 1, lambda = 1 (returns 1 and 0), alpha = 1, V(s0) = 0:
    # sequential: V = 0 + (1 - 0) = 1, then 1 + (0 - 1) = 0; frozen: 0 + (1 - 0) + (0 - 0) = 1.
    states, rewards = [0, 0, 1], [1.0, 0.0]
    for rule, expected in (("sequential", 0.0), ("frozen", 1.0)):
        V = [0.0, 0.0]
        rl.LambdaReturn(1.0, 1.0, offline=rule).learn(states, rewards, V, 1.0, None)
        assert V == [expected, 0.0]
    # first-visit MC learns only from G0 = 1; every-visit MC's sample average is (1 + 0) / 2
    V = [0.0, 0.0]
    rl.MonteCarlo().learn(states, rewards, V, 1.0, [0, 0])
    assert V == [1.0, 0.0]
    V = [0.0, 0.0]
    rl.MonteCarlo(first_visit=False).learn(states, rewards, V, 1.0, [0, 0])
    assert V == [0.5, 0.0]


# ---------------------------------------------------------------------------------------------
# Equivalences
# ---------------------------------------------------------------------------------------------
def test_td0_and_monte_carlo_are_predict_with_the_same_generator():
    mdp, pi = random_mdp(max_steps=6)
    res = rl.predict(mdp, rl.TD(0.3), policy=pi, gamma=0.9, episodes=30, runs=3, seed=5)
    mc = rl.predict(mdp, rl.MonteCarlo(first_visit=False), policy=pi, gamma=0.9, episodes=30, runs=3, seed=5)
    for r, state in enumerate(seed_streams(5, 3)):
        old = rl.td0(mdp, pi, alpha=0.3, gamma=0.9, episodes=30, seed=generator(state))
        np.testing.assert_array_equal(old.history, res.V[r])
        np.testing.assert_array_equal(old.steps, res.steps[r])
        old = rl.monte_carlo(mdp, pi, gamma=0.9, episodes=30, seed=generator(state), first_visit=False)
        np.testing.assert_array_equal(old.history, mc.V[r])
        assert old.updates == mc.updates[r].sum()


def test_lambda_return_and_td_lambda_equal_the_credit_module_episode_by_episode():
    mdp, pi = random_mdp(seed=4)
    kw = dict(policy=pi, gamma=0.9, episodes=25, runs=3, seed=8)
    results = {
        "sequential": rl.predict(mdp, rl.LambdaReturn(0.5, 0.7), **kw),
        "frozen": rl.predict(mdp, rl.LambdaReturn(0.5, 0.7, offline="frozen"), **kw),
        "accumulating": rl.predict(mdp, rl.TDLambda(0.5, 0.7), **kw),
        "replacing": rl.predict(mdp, rl.TDLambda(0.5, 0.7, trace="replacing"), **kw),
    }
    checked = 0
    for r, episodes in enumerate(replay(mdp, pi, 8, 3, 25)):
        for e, (states, rewards) in enumerate(episodes):
            if not rewards:
                continue
            ep = triples(states, rewards)
            for rule, res in results.items():
                before = res.V[r, e]
                if rule in ("sequential", "frozen"):
                    returns = credit.lambda_returns(ep, before, 0.7, 0.9)
                    want = credit.offline(ep, before, 0.5, returns, sequential=rule == "sequential")
                else:
                    want = credit.td_lambda(ep, before, 0.5, 0.7, 0.9, online=True, trace=rule)
                np.testing.assert_array_equal(res.V[r, e + 1], want)
                checked += 1
    assert checked > 200
    # the sequential rule is also credit's exact backward view (td_lambda(sequential=True)), to rounding
    res = results["sequential"]
    states, rewards = replay(mdp, pi, 8, 1, 3)[0][2]
    ep = triples(states, rewards)
    np.testing.assert_allclose(res.V[0, 3], credit.td_lambda(ep, res.V[0, 2], 0.5, 0.7, 0.9, sequential=True))


def online_lambda_return(states, rewards, V, alpha, lam, gamma):
    """S&B sec. 12.4's online lambda-return algorithm, tabular, by its definition: for every horizon h
    redo the updates t < h towards the truncated lambda-returns G^lambda_{t:h}, whose n-step returns
    bootstrap from the weights of horizon t + n - 1 (theta_k = w^k_k, theta_0 the episode's start)."""
    T = len(rewards)
    w0 = np.array(V, dtype=float)
    theta = [w0.copy()]

    def n_step(t, n):
        g = sum(gamma**k * rewards[t + k] for k in range(n))
        return g + gamma**n * theta[t + n - 1][states[t + n]]

    for h in range(1, T + 1):
        w = w0.copy()
        for t in range(h):
            target = (1 - lam) * sum(lam ** (n - 1) * n_step(t, n) for n in range(1, h - t)) + lam ** (
                h - t - 1
            ) * n_step(t, h - t)
            w[states[t]] += alpha * (target - w[states[t]])
        theta.append(w)
    return theta[-1]


@pytest.mark.parametrize("lam", [0.0, 0.6, 1.0])
def test_true_online_td_is_the_online_lambda_return(lam):
    mdp, pi = random_mdp(seed=2, max_steps=12)
    res = rl.predict(mdp, rl.TrueOnlineTD(0.3, lam), policy=pi, gamma=0.9, episodes=15, runs=2, seed=1)
    for r, episodes in enumerate(replay(mdp, pi, 1, 2, 15)):
        for e, (states, rewards) in enumerate(episodes):
            want = online_lambda_return(states, rewards, res.V[r, e], 0.3, lam, 0.9)
            np.testing.assert_allclose(res.V[r, e + 1], want, rtol=0, atol=1e-12)


def test_true_online_td_at_lambda_0_is_td0_and_at_lambda_1_every_visit_mc():
    for world, pi, gamma in ((walk19(), None, 1.0), (*random_mdp(seed=3), 0.9)):
        kw = dict(policy=pi, gamma=gamma, episodes=30, runs=4, seed=6)
        np.testing.assert_allclose(
            rl.predict(world, rl.TrueOnlineTD(0.3, 0.0), **kw).V, rl.predict(world, rl.TD(0.3), **kw).V, atol=1e-12
        )
        # lambda = 1, a small and a large alpha: the same values at each episode's end as MC
        for alpha in (0.01, 0.5):
            np.testing.assert_allclose(
                rl.predict(world, rl.TrueOnlineTD(alpha, 1.0), **kw).V,
                rl.predict(world, rl.MonteCarlo(alpha, first_visit=False), **kw).V,
                atol=1e-12,
            )


def test_td_n1_is_td0_and_large_n_is_constant_alpha_mc():
    mdp, pi = random_mdp(seed=5)
    kw = dict(policy=pi, gamma=0.8, episodes=20, runs=3, seed=2)
    one = rl.predict(mdp, rl.TD(0.2, n=1), **kw)
    np.testing.assert_array_equal(one.V, rl.predict(mdp, rl.TD(0.2), **kw).V)
    # n beyond every episode: each update's target is the Monte Carlo return, but V(s_tau) is
    # updated in step order with returns that do not bootstrap: every-visit constant-alpha MC
    long = rl.predict(mdp, rl.TD(0.2, n=10_000), **kw)
    mc = rl.predict(mdp, rl.MonteCarlo(0.2, first_visit=False), **kw)
    np.testing.assert_allclose(long.V, mc.V, atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Truth and RMS
# ---------------------------------------------------------------------------------------------
def test_truth_is_the_exact_v_pi():
    np.testing.assert_allclose(
        rl.predict(walk19(), rl.TD(0.1), episodes=1).truth[1:-1], np.arange(-9, 10) / 10, atol=1e-14
    )
    five = rl.problems.load("random-walk-5")
    np.testing.assert_allclose(
        rl.predict(five, rl.TD(0.1), episodes=1).truth, np.r_[0, np.arange(1, 6) / 6, 0], atol=1e-14
    )
    mdp, pi = random_mdp()
    V = rl.predict(mdp, rl.TD(0.1), policy=pi, gamma=0.9, episodes=1).truth
    dp = rl.policy_evaluation(mdp, pi, gamma=0.9, residual=1e-13).V
    np.testing.assert_allclose(V, dp, atol=1e-10)
    np.testing.assert_allclose(true_values(mdp, pi, gamma=0.9), V)


def test_rms_is_over_the_non_terminal_states_after_each_episode():
    res = rl.predict(walk19(), rl.TD(0.2, n=2), episodes=5, runs=3, seed=0)
    assert res.V.shape == (3, 6, 21) and res.rms.shape == (3, 5)
    want = np.sqrt(np.mean((res.V[:, 1:, 1:-1] - np.arange(-9, 10) / 10) ** 2, axis=2))
    np.testing.assert_allclose(res.rms, want, rtol=1e-14)
    assert res.mean_rms() == pytest.approx(want.mean())
    np.testing.assert_allclose(res.rms_curve(), want.mean(axis=0))
    assert res.final_rms() == pytest.approx(want[:, -1].mean())
    assert res.rms_se() > 0 and res.final.shape == (3, 21)
    # V = 0 before learning: the RMS of the truth itself; the errors fall as TD learns
    assert np.sqrt(np.mean((np.arange(-9, 10) / 10) ** 2)) == pytest.approx(0.5477, abs=1e-4)
    assert res.rms_curve()[-1] < 0.5477
    # a given truth is used as it stands (terminal entries ignored)
    mine = rl.predict(walk19(), rl.TD(0.2, n=2), episodes=5, runs=3, seed=0, truth=np.full(21, 5.0))
    np.testing.assert_allclose(mine.rms, np.sqrt(np.mean((res.V[:, 1:, 1:-1] - 5.0) ** 2, axis=2)))
    assert "TD(alpha=0.2, n=2)" in repr(res) and "random-walk-19" in repr(res)


def test_run_r_draws_the_same_numbers_whatever_the_number_of_runs():
    a = rl.predict(walk19(), rl.TDLambda(0.2, 0.9), episodes=4, runs=2, seed=9)
    b = rl.predict(walk19(), rl.TDLambda(0.2, 0.9), episodes=4, runs=5, seed=9)
    np.testing.assert_array_equal(a.V, b.V[:2])
    assert not np.array_equal(b.V[0], b.V[1])


def test_draw_order_one_draw_per_action_choice_and_per_stochastic_outcome():
    # deterministic outcomes, one start, a stochastic policy in every state: one draw per step
    S, A = 4, 2
    P = np.zeros((S, A, S))
    for s in range(S - 1):
        P[s, 0, s + 1] = 1.0
        P[s, 1, s] = 1.0
    P[S - 1, :, S - 1] = 1.0
    mdp = rl.MDP(P, np.ones((S, A, S)), terminal=np.arange(S) == S - 1)
    pi = np.full((S, A), 0.5)
    only, cum = (x.tolist() for x in policy_tables(pi))
    rng = np.random.default_rng(3)
    _, steps, _, _ = run_prediction(mdp.tables(as_lists=True), only, cum, rl.TD(0.1), 1.0, 6, rng, np.zeros(S))
    reference = np.random.default_rng(3)
    reference.random(int(steps.sum()))
    assert rng.random() == reference.random()
    # the same walk with a deterministic policy draws nothing
    only, cum = (x.tolist() for x in policy_tables(np.eye(A)[np.zeros(S, dtype=int)]))
    rng = np.random.default_rng(3)
    before = rng.bit_generator.state
    run_prediction(mdp.tables(as_lists=True), only, cum, rl.MonteCarlo(), 1.0, 3, rng, np.zeros(S))
    assert rng.bit_generator.state == before


def test_a_start_on_a_terminal_state_is_an_episode_of_zero_steps():
    P = np.zeros((2, 1, 2))
    P[0, 0, 1] = P[1, 0, 1] = 1.0
    mdp = rl.MDP(P, np.ones((2, 1, 2)), terminal=np.array([False, True]), start=[0.5, 0.5])
    for method in METHODS:
        for backend in ("numba", "reference"):
            res = rl.predict(mdp, method, episodes=40, seed=1, backend=backend)
            zero = res.steps[0] == 0
            assert zero.any() and (res.steps[0][~zero] == 1).all()
            assert (res.updates[0][zero] == 0).all()
            np.testing.assert_array_equal(res.V[0, 1:][zero], res.V[0, :-1][zero])


# ---------------------------------------------------------------------------------------------
# The book's figures
# ---------------------------------------------------------------------------------------------
@pytest.mark.timeout(900)
def test_fig_7_2_n_step_td_on_the_19_state_walk():
    walk = walk19()
    rl.predict(walk, rl.TD(0.5), episodes=1, backend="numba")  # compile (or load) first
    start = time.perf_counter()
    best = {}
    for n in (1, 2, 4, 8, 16):
        errors = [rl.predict(walk, rl.TD(a, n=n), episodes=10, runs=100, seed=0).mean_rms() for a in ALPHAS]
        best[n] = (min(errors), ALPHAS[int(np.argmin(errors))])
    print(f"fig 7.2 sweep (5 n x {ALPHAS.size} alphas x 100 runs x 10 episodes): {time.perf_counter() - start:.2f} s")
    print({n: (round(e, 4), a) for n, (e, a) in best.items()})
    lowest = min(best, key=lambda n: best[n][0])
    assert lowest in (4, 8)
    assert best[lowest][0] < best[1][0] - 0.03 and best[lowest][0] < best[16][0] - 0.02
    assert 0.24 <= best[lowest][0] <= 0.30
    assert best[1][1] > best[4][1] > best[16][1]  # the best alpha falls as n grows


@pytest.mark.timeout(900)
def test_fig_12_3_offline_lambda_return_on_the_19_state_walk():
    walk = walk19()
    start = time.perf_counter()
    best, worst = {}, {}
    for lam in (0.0, 0.4, 0.8, 0.9, 0.95, 0.975, 0.99, 1.0):
        errors = [rl.predict(walk, rl.LambdaReturn(a, lam), episodes=10, runs=100, seed=0).mean_rms() for a in ALPHAS]
        assert np.all(np.isfinite(errors)), lam  # the sequential rule cannot overshoot for alpha <= 1
        best[lam], worst[lam] = min(errors), max(errors)
    took = time.perf_counter() - start
    print(f"fig 12.3 sweep (8 lambdas x {ALPHAS.size} alphas x 100 runs x 10 episodes): {took:.2f} s")
    print({lam: round(e, 4) for lam, e in best.items()})
    lowest = min(best, key=best.get)
    assert lowest in (0.8, 0.9)
    assert 0.24 <= best[lowest] <= 0.30
    assert max(worst.values()) < 1.0
    # the thesis's frozen rule overshoots on revisits: at alpha = 1 it is far off, or diverges
    frozen = rl.predict(walk, rl.LambdaReturn(1.0, 0.8, offline="frozen"), episodes=10, runs=100, seed=0)
    assert not np.isfinite(frozen.mean_rms()) or frozen.mean_rms() > 1.0


# ---------------------------------------------------------------------------------------------
# Inputs
# ---------------------------------------------------------------------------------------------
def test_methods_validate_their_parameters_and_repr_evaluates_back():
    from rlbook.fast import prediction as kernel

    kinds = (kernel.TD, kernel.MONTE_CARLO, kernel.TD_LAMBDA, kernel.LAMBDA_RETURN, kernel.TRUE_ONLINE)
    assert kinds == tuple(m.KIND for m in (rl.TD, rl.MonteCarlo, rl.TDLambda, rl.LambdaReturn, rl.TrueOnlineTD))
    names = {"TD": rl.TD, "MonteCarlo": rl.MonteCarlo, "TDLambda": rl.TDLambda}
    names |= {"LambdaReturn": rl.LambdaReturn, "TrueOnlineTD": rl.TrueOnlineTD}
    for method in METHODS:
        assert eval(repr(method), names) == method
    assert repr(rl.TD(0.5)) == "TD(alpha=0.5, n=1)"
    assert repr(rl.MonteCarlo()) == "MonteCarlo(alpha=None, first_visit=True)"
    assert rl.LambdaReturn(0.1, 0.5).offline == "sequential"
    for make, message in [
        (lambda: rl.TD(), r"TD\(\) needs alpha"),
        (lambda: rl.TDLambda(0.1), r"TDLambda\(\) needs lam"),
        (lambda: rl.TrueOnlineTD(lam=0.5), r"needs alpha"),
        (lambda: rl.TD(0.1, m=2), r"TD has no parameter 'm'"),
    ]:
        with pytest.raises(TypeError, match=message):
            make()
    for make, message in [
        (lambda: rl.TD(0.0), r"alpha must be in \(0, 1\], got 0.0"),
        (lambda: rl.TD(0.1, n=0), r"n must be an integer in \[1, "),
        (lambda: rl.MonteCarlo(1.5), r"alpha must be in \(0, 1\], got 1.5"),
        (lambda: rl.TDLambda(0.1, 1.2), r"lam must be in \[0, 1\], got 1.2"),
        (lambda: rl.TDLambda(0.1, 0.5, trace="dutch"), r"trace must be one of 'accumulating', 'replacing'"),
        (lambda: rl.LambdaReturn(0.1, 0.5, offline="online"), r"offline must be one of 'sequential', 'frozen'"),
    ]:
        with pytest.raises(ValueError, match=message):
            make()
    with pytest.raises(TypeError, match="first_visit must be True or False"):
        rl.MonteCarlo(first_visit=1)
    assert str(inspect.signature(rl.TD)) == "(alpha, n=1)"
    assert str(inspect.signature(rl.MonteCarlo)) == "(alpha=None, first_visit=True)"


def test_predict_refuses_bad_inputs_clearly():
    mdp, pi = random_mdp()
    with pytest.raises(ValueError, match=r"policy is needed: state 0 of 'random-mdp' has 3 actions"):
        rl.predict(mdp, rl.TD(0.1), episodes=2)
    with pytest.raises(TypeError, match="method must be a prediction method"):
        rl.predict(mdp, rl.Sarsa(), policy=pi, episodes=2)
    with pytest.raises(TypeError, match="got the class itself"):
        rl.predict(mdp, rl.TD, policy=pi, episodes=2)
    for kwargs, error, message in [
        ({"episodes": 0}, ValueError, r"episodes must be an integer in \[1, "),
        ({"runs": 0}, ValueError, r"runs must be an integer in \[1, "),
        ({"seed": -1}, ValueError, r"seed must be an integer in \[0, "),
        ({"gamma": 1.5}, ValueError, r"gamma must be in \[0, 1\], got 1.5"),
        ({"V0": np.zeros(2)}, ValueError, r"V0 must be 6 finite numbers"),
        ({"truth": [np.nan] * 6}, ValueError, r"truth must be 6 finite numbers"),
        ({"backend": "gpu"}, ValueError, r"backend must be one of 'auto', 'numba', 'reference'"),
        ({"policy": np.ones((6, 2))}, ValueError, r"policy must have shape"),
        ({"runs": 10**6, "episodes": 10**4}, ValueError, r"would take over 1 GiB"),
    ]:
        with pytest.raises(error, match=message):
            rl.predict(mdp, rl.TD(0.1), **({"policy": pi, "episodes": 2} | kwargs))
    # gamma = 1 and a policy that can stay forever: V^pi is not finite
    P = np.zeros((2, 1, 2))
    P[0, 0, 0] = P[1, 0, 1] = 1.0
    loop = rl.MDP(P, np.ones((2, 1, 2)), terminal=np.array([False, True]), max_steps=5)
    with pytest.raises(ValueError, match="not finite under this policy"):
        rl.predict(loop, rl.TD(0.1), episodes=1)
    res = rl.predict(loop, rl.TD(0.1), episodes=2, truth=[0.0, 0.0])  # with a truth given, it runs
    assert res.truncated.all() and res.steps.max() == 5


def test_the_two_walks_are_problems():
    for name, n, left in (("random-walk-5", 5, 0.0), ("random-walk-19", 19, -1.0)):
        walk = rl.problems.load(name)
        assert walk.n_states == n + 2 and walk.n_actions == 1 and walk.name == name
        assert walk.terminal[0] and walk.terminal[-1] and walk.terminal.sum() == 2
        assert walk.start[(n + 1) // 2] == 1.0
        assert walk.expected_reward()[1, 0] == left / 2 and walk.expected_reward()[n, 0] == 0.5
        info = rl.problems.info(name)
        assert "S&B" in info["figures"] and not info["grid"]


def test_a_stop_request_interrupts_the_numba_runs():
    from rlbook import workers

    walk = walk19()
    rl.predict(walk, rl.TD(0.1), episodes=1, backend="numba")  # compiled
    workers.STOP_REQUESTED.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            rl.predict(walk, rl.TD(0.1, n=64), episodes=2000, runs=50, seed=0, backend="numba")
    finally:
        workers.STOP_REQUESTED.clear()
    # ... and the next call runs as if nothing happened
    a = rl.predict(walk, rl.TD(0.1), episodes=3, runs=2, seed=0, backend="numba")
    np.testing.assert_array_equal(a.V, rl.predict(walk, rl.TD(0.1), episodes=3, runs=2, seed=0, backend="reference").V)
