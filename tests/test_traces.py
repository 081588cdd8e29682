"""Eligibility traces and the sigmoidal credit assignment (thesis ch. 6): the forward and backward
views agree where the thesis's proofs say they do (and the measured gap where it approximates), the
Watkins cut, traces reset at every episode, truncation bootstraps, lambda = 0 equals the one-step
learners, and the active set equals a full sweep. Backend equality for every trace learner, trace
rule and strategy: test_conformance.py."""

import numpy as np
import pytest
from helpers import chain

import rlbook as rl
from rlbook.agents import credit
from rlbook.agents.traces import normalised_sigmoid_cad, sigmoid_cad


def random_episode(rng, n_states, T, revisits=True):
    states = rng.integers(0, n_states, size=T + 1) if revisits else rng.permutation(n_states)[: T + 1]
    return [(int(states[t]), float(rng.normal()), int(states[t + 1])) for t in range(T)]


def test_offline_td_lambda_equals_the_offline_lambda_return():
    # The proof of sec. 6.3 (eqs. 6.13-6.19), on random episodes with revisits, lambda in [0, 1].
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(300):
        episode = random_episode(rng, 7, int(rng.integers(1, 30)))
        V = rng.normal(size=7)
        gamma = float(rng.choice([1.0, rng.uniform(0.05, 1.0)]))
        lam = float(rng.choice([0.0, 1.0, rng.uniform()]))
        backward = credit.td_lambda(episode, V, 0.1, lam, gamma)
        forward = credit.offline(episode, V, 0.1, credit.lambda_returns(episode, V, lam, gamma))
        worst = max(worst, float(np.abs(backward - forward).max()))
    assert worst < 1e-12


def test_lambda_return_limits():
    rng = np.random.default_rng(1)
    episode = random_episode(rng, 6, 12)
    V = rng.normal(size=6)
    one_step = [credit.n_step_return(episode, V, t, 1, 0.9) for t in range(12)]
    mc = [credit.n_step_return(episode, V, t, 99, 0.9) for t in range(12)]
    np.testing.assert_allclose(credit.lambda_returns(episode, V, 0.0, 0.9), one_step, atol=1e-12)
    np.testing.assert_allclose(credit.lambda_returns(episode, V, 1.0, 0.9), mc, atol=1e-12)
    np.testing.assert_allclose(credit.lambda_cad(0.8, 200).sum(), 1.0, atol=1e-12)


@pytest.mark.parametrize("lam, theta", [(-1.0, 4.0), (-0.5, 4.0), (-0.5, 0.0), (-5.0, 4.0), (-0.1, 10.0)])
def test_the_sigmoidal_cad_is_normalised(lam, theta):
    G = normalised_sigmoid_cad(lam, theta)
    assert abs(G.sum() - 1.0) < 1e-14  # to rounding of a sum of hundreds of terms
    assert np.all(np.diff(G) <= 1e-18)  # decreasing: full credit first, then falling off
    raw = sigmoid_cad(lam, theta, int(theta) + 1)
    assert raw[int(theta)] == pytest.approx(0.5)  # the midpoint is at theta steps back


def test_normalisation_constants_match_the_reconstruction():
    # EQUATIONS.md (6.7): C_N = 4.511 (lambda=-1, theta=4), 4.699 (-0.5, 4), 1.647 (-0.5, 0).
    for lam, theta, c_n in [(-1.0, 4.0, 4.511), (-0.5, 4.0, 4.699), (-0.5, 0.0, 1.647)]:
        C = 1.0 / normalised_sigmoid_cad(lam, theta)[0] * sigmoid_cad(lam, theta, 1)[0]
        assert C == pytest.approx(c_n, abs=5e-4)


def test_td_lambda_theta_is_exact_against_the_tail_to_mc_return_without_revisits():
    rng = np.random.default_rng(2)
    for _ in range(200):
        T = int(rng.integers(1, 30))
        episode = random_episode(rng, 40, T, revisits=False)
        V = rng.normal(size=40)
        gamma = float(rng.choice([1.0, rng.uniform(0.05, 1.0)]))
        for lam, theta in [(-1.0, 4.0), (-0.5, 0.0), (-5.0, 4.0), (-0.1, 10.0)]:
            backward = credit.td_lambda_theta(episode, V, 0.1, lam, theta, gamma)
            forward = credit.offline(episode, V, 0.1, credit.sigmoid_returns(episode, V, lam, theta, gamma, tail="mc"))
            assert np.abs(backward - forward).max() < 1e-12


def test_against_eq_6_8_as_printed_the_gap_is_alpha_times_the_missing_mass_times_the_mc_return():
    # The derivation (6.20)->(6.21) hands the weight eq. 6.8 lacks, 1 - W, to the Monte Carlo return.
    rng = np.random.default_rng(3)
    lam, theta, gamma, alpha = -1.0, 4.0, 0.9, 0.1
    G = normalised_sigmoid_cad(lam, theta)
    for _ in range(100):
        T = int(rng.integers(1, 25))
        episode = random_episode(rng, 40, T, revisits=False)
        V = rng.normal(size=40)
        backward = credit.td_lambda_theta(episode, V, alpha, lam, theta, gamma)
        literal = credit.offline(
            episode, V, alpha, credit.sigmoid_returns(episode, V, lam, theta, gamma, tail="literal")
        )
        for t, (s, _, _) in enumerate(episode):
            left = T - t
            missing = 1.0 - G[:left].sum()
            mc = credit.n_step_return(episode, V, t, left, gamma)
            assert backward[s] - literal[s] == pytest.approx(alpha * missing * mc, abs=1e-12)


def test_the_missing_mass_pinned():
    # With 1, 2, 3 and 5 steps left (lambda = -1, theta = 4): 0.78, 0.57, 0.38 and 0.10 of the
    # weight are missing from eq. 6.8 (EQUATIONS.md sec. 0.3).
    G = normalised_sigmoid_cad(-1.0, 4.0)
    missing = [1.0 - G[:n].sum() for n in (1, 2, 3, 5)]
    np.testing.assert_allclose(missing, [0.78, 0.57, 0.38, 0.10], atol=0.006)


# -- the control learners ---------------------------------------------------------------------------
@pytest.mark.parametrize("trace", ["accumulating", "replacing", "aggressive"])
@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_lambda_zero_equals_the_one_step_learners(trace, backend):
    for world in (rl.problems.load("sutton-cliff", max_steps=300), rl.problems.load("maze-15x15", max_steps=300)):
        for traced, plain in ((rl.SarsaLambda, rl.Sarsa), (rl.QLambda, rl.QLearning)):
            a = traced(alpha=0.3, gamma=0.95, lam=0.0, trace=trace, explore=rl.EpsilonGreedy(0.2))
            b = plain(alpha=0.3, gamma=0.95, explore=rl.EpsilonGreedy(0.2))
            ra = rl.run(world, a, episodes=15, runs=2, seed=4, backend=backend)
            rb = rl.run(world, b, episodes=15, runs=2, seed=4, backend=backend)
            for field in ("steps", "reward", "updates", "truncated", "Q"):
                np.testing.assert_array_equal(getattr(ra, field), getattr(rb, field), err_msg=field)


def bump_world():
    """A corridor 0 - 1 - 2 - 3(G) with 2 actions: 0 = left (bumps at 0), 1 = right; reward -1 a step."""
    return rl.GridWorld.from_text("S..G", rewards={"step": -1.0, "goal": 0.0, "wall": -1.0}, max_steps=50)


def test_watkins_cut_on_a_hand_made_trajectory_with_ties():
    # Q-learning's rule, traced: the trace is cut after an exploratory action, never after a tied
    # greedy one. Drive QLambda's reference episode with a scripted strategy.
    from rlbook.agents.traces import q_lambda_episode

    world = bump_world().to_mdp()
    tables = world.tables(as_lists=True)
    learner = rl.QLambda(alpha=0.5, gamma=1.0, lam=1.0, trace="replacing")
    ws = learner.workspace(world)
    # Q with ties in state 1 between E (1) and S (2): choosing S there is greedy too.
    Q = np.zeros((world.n_states, world.n_actions))
    Q[1, 1] = Q[1, 2] = 1.0
    Q = Q.tolist()
    script = iter([1, 2, 3] + [None] * 50)  # E, then S (tied greedy), then W (exploratory), then greedy
    active_after = []

    class Scripted(rl.Strategy):
        pass

    def scripted(explore, Q_, s, rng, ctx):
        a = next(script)
        return int(np.argmax(Q_[s])) if a is None else a

    rl.register(select=scripted, kernel=None)(Scripted)
    explore = Scripted().workspace(world)
    from rlbook.agents import traces

    original = traces.update

    def spy(learner_ws, Q_, A, step):
        active_after.append(int(learner_ws.n_active[0]))
        return original(learner_ws, Q_, A, step)

    traces.update = spy
    try:
        ctx = type("C", (), {"episode": 0, "control": np.zeros(3, dtype=np.int64), "episode_extra": np.zeros(1)})
        q_lambda_episode(tables, ws, explore, Q, np.random.default_rng(0), ctx)
    finally:
        traces.update = original
    # Step 1: one trace. Step 2 (S, tied with E: greedy): traces kept, two. Step 3 (W, not greedy):
    # cut, only the new pair. Step 4 (greedy): kept, two.
    assert active_after[:4] == [1, 2, 1, 2]


def test_traces_are_zero_at_every_episode_start_and_truncation_bootstraps():
    # A chain of 5 states with one action, cut at 3 steps: with lambda = 1, step t of an episode
    # writes t + 1 values (its own trace and the earlier ones of this episode only).
    world = chain([1.0] * 5, max_steps=3)
    for learner in (rl.SarsaLambda, rl.QLambda, rl.SarsaLambdaTheta, rl.QLambdaTheta):
        kw = dict(lam=1.0) if learner in (rl.SarsaLambda, rl.QLambda) else dict(lam=-0.5, theta=10.0)
        res = rl.run(world, learner(alpha=0.5, gamma=1.0, q0=5.0, **kw), episodes=4, backend="reference")
        assert res.truncated.all()
        assert res.updates[0].tolist() == [6, 6, 6, 6], learner.__name__
    # Truncation: the third step (state 2 -> 3) is not terminal, so its target bootstraps on Q(3) = 5.
    one = rl.run(world, rl.QLambda(alpha=1.0, gamma=1.0, lam=0.0, q0=5.0), episodes=1, backend="reference")
    assert one.Q[0, 2, 0] == 1.0 + 5.0


def full_sweep_sarsa_lambda(world, learner, explore, Q, rng, ctx):
    """SARSA(lambda) with replacing traces as a sweep over every pair, with the same cutoff."""
    from rlbook.agents.core import sample_outcome, sample_start, step_size
    from rlbook.explore import select

    S, A = len(Q), len(Q[0])
    e = np.zeros((S, A))
    s = sample_start(world, rng)
    a = select(explore, Q, s, rng, ctx)
    total, updates = 0.0, 0
    for t in range(world.max_steps):
        k = 0 if world.n_outcomes[s][a] == 1 else sample_outcome(world.cum_prob, s, a, rng.random())
        s2, r = world.next_state[s][a][k], world.reward[s][a][k]
        total += r
        alpha = step_size(learner, s, a)
        if world.terminal[s2]:
            delta = r - Q[s][a]
        else:
            a2 = select(explore, Q, s2, rng, ctx)
            delta = r + learner.gamma * Q[s2][a2] - Q[s][a]
        e[s, a] = 1.0
        step = alpha * delta
        for x in range(S):
            for b in range(A):
                if e[x, b] > 0:
                    Q[x][b] += step * e[x, b]
                    updates += 1
        ctx.episode_extra[0] = 0.0
        if world.terminal[s2]:
            return t + 1, total, updates, False
        e *= learner.gamma * learner.lam
        e[e < learner.cutoff] = 0.0
        s, a = s2, a2
    return world.max_steps, total, updates, True


def test_the_active_set_gives_the_numbers_of_a_full_sweep():
    class FullSweep(rl.SarsaLambda):
        pass

    rl.register(episode=full_sweep_sarsa_lambda, kernel=None)(FullSweep)
    world = rl.problems.load("maze-15x15", max_steps=300)
    params = dict(alpha=0.2, gamma=0.95, lam=0.9, trace="replacing", cutoff=1e-4, explore=rl.EpsilonGreedy(0.1))
    sweep = rl.run(world, FullSweep(**params), episodes=8, runs=2, seed=5, backend="reference")
    active = rl.run(world, rl.SarsaLambda(**params), episodes=8, runs=2, seed=5, backend="numba")
    for field in ("steps", "reward", "updates"):
        np.testing.assert_array_equal(getattr(sweep, field), getattr(active, field), err_msg=field)
    np.testing.assert_allclose(sweep.Q, active.Q, rtol=0, atol=1e-12)  # the same sums, in another order
    assert active.episode_records["active_traces"].max() > 10


def test_skip_zero_saves_updates_and_changes_nothing_else():
    world = rl.problems.load("maze-15x15", max_steps=500)
    base = dict(alpha=0.2, gamma=1.0, lam=0.9, explore=rl.EpsilonGreedy(0.1))  # binary-like: many delta = 0
    plain = rl.run(world, rl.QLambda(**base), episodes=10, runs=2, seed=6)
    skip = rl.run(world, rl.QLambda(**base, skip_zero=True), episodes=10, runs=2, seed=6)
    np.testing.assert_array_equal(plain.Q, skip.Q)
    np.testing.assert_array_equal(plain.steps, skip.steps)
    assert skip.updates.sum() <= plain.updates.sum()


def test_sigmoidal_learners_refuse_accumulating_traces_with_the_reason():
    with pytest.raises(ValueError, match=r"replacing by construction \(eq. 6.24"):
        rl.SarsaLambdaTheta(trace="accumulating")
    with pytest.raises(ValueError, match="lam must be in"):
        rl.QLambdaTheta(lam=0.5)
    with pytest.raises(ValueError, match="lam must be in"):
        rl.SarsaLambda(lam=1.5)
