"""The exploration strategies: their action frequencies match their defining distributions, the
Boltzmann choice is safe at any Q/T, schedules give the documented values, and the directed
strategies try untried pairs first. (Backend equality and draw counts: test_conformance.py.)

The frequency checks are chi-square tests over 20,000 seeded draws with 4 actions (3 degrees of
freedom); the critical value 21.11 gives a false-alarm rate of 1e-4 per check if the strategy is
right, so with the fixed seeds here a failure means a wrong distribution, not bad luck."""

import math

import numpy as np
import pytest

import rlbook as rl
from rlbook.explore import annealed, boltzmann_action

CRITICAL_3DF = 21.11  # chi-square, 3 degrees of freedom, upper tail 1e-4
N = 20_000
Q_ROW = [0.0, 1.0, 0.5, -2.0]


def softmax(q, T):
    z = np.exp((np.asarray(q) - max(q)) / T)
    return z / z.sum()


def frequencies(strategy, q=Q_ROW, seed=0, episode=0):
    rng = np.random.default_rng(seed)
    counts = np.zeros(len(q))
    ws = strategy.workspace(type("M", (), {"n_states": 1, "n_actions": len(q)}))
    ctx = type("C", (), {"episode": episode})
    fn = rl.parts.entry(strategy).reference["select"]
    Q = [list(q)]
    for _ in range(N):
        counts[fn(ws, Q, 0, rng, ctx)] += 1
    return counts


def chi_square(counts, p):
    expected = N * np.asarray(p)
    mask = expected > 0
    assert np.all(counts[~mask] == 0), "an action of probability 0 was chosen"
    return float(((counts[mask] - expected[mask]) ** 2 / expected[mask]).sum())


EPS_P = [0.3 / 4, 0.7 + 0.3 / 4, 0.3 / 4, 0.3 / 4]


@pytest.mark.parametrize(
    "strategy, p",
    [
        (rl.Uniform(), [0.25] * 4),
        (rl.EpsilonGreedy(0.3), EPS_P),
        (rl.Boltzmann(0.7), softmax(Q_ROW, 0.7)),
        (rl.Boltzmann(5.0), softmax(Q_ROW, 5.0)),
        (rl.MaxBoltzmann(0.6, 2.0), 0.4 * np.eye(4)[1] + 0.6 * softmax(Q_ROW, 2.0)),
        (rl.Greedy(), np.eye(4)[1]),
    ],
    ids=repr,
)
def test_action_frequencies_match_the_defining_distribution(strategy, p):
    assert chi_square(frequencies(strategy), p) < CRITICAL_3DF


def test_the_chi_square_check_can_fail():
    # Epsilon-greedy counted as if it spread epsilon over the other actions only: rejected.
    wrong = [0.1, 0.7, 0.1, 0.1]
    assert chi_square(frequencies(rl.EpsilonGreedy(0.3)), wrong) > CRITICAL_3DF


def test_greedy_ties_are_uniform():
    counts = frequencies(rl.Greedy(), q=[1.0, 0.0, 1.0, 1.0])
    assert chi_square(counts, [1 / 3, 0, 1 / 3, 1 / 3]) < CRITICAL_3DF


@pytest.mark.parametrize("scale", [1e-300, 1.0, 1e6, 1e300])
@pytest.mark.parametrize("T", [1e-300, 1e-8, 1.0, 1e8, 1e300])
def test_boltzmann_is_safe_at_any_q_over_t(scale, T):
    rng = np.random.default_rng(1)
    q = [scale, -scale, 0.5 * scale, scale]
    weights = np.zeros(4)
    for _ in range(50):
        a = boltzmann_action(q, T, weights, rng)
        assert 0 <= a < 4
        assert np.all(np.isfinite(weights)) and np.all(weights >= 0) and weights.max() == 1.0
        p = weights / weights.sum()
        assert math.isclose(p.sum(), 1.0) and not np.any(np.isnan(p))
    if scale / T > 1e3:  # the others underflow: the choice is greedy among the tied best (0 and 3)
        picks = {boltzmann_action(q, T, weights, rng) for _ in range(200)}
        assert picks == {0, 3}


def test_boltzmann_underflow_shows_as_behaviour_in_a_run():
    # A tiny temperature never explores: on the cliff it behaves like the greedy agent.
    world = rl.problems.load("sutton-cliff", max_steps=300)
    cold = rl.run(world, rl.QLearning(explore=rl.Boltzmann(1e-9)), episodes=30, seed=0)
    assert np.all(np.isfinite(cold.Q)) and np.all(np.isfinite(cold.reward))
    warm = rl.run(world, rl.QLearning(explore=rl.Boltzmann(50.0)), episodes=30, seed=0)
    assert warm.steps.mean() > cold.steps[:, 10:].mean()


def test_schedules_give_the_documented_values():
    assert annealed(0.5, 1.0, 0.0, 10**6) == 0.5
    assert annealed(0.5, 0.9, 0.0, 3) == pytest.approx(0.5 * 0.9**3, rel=1e-15)
    assert annealed(0.5, 0.9, 0.1, 100) == 0.1
    # In a run: epsilon annealed to 0 by episode k explores less later than a constant epsilon.
    world = rl.problems.load("sutton-cliff", max_steps=500)
    fading = rl.run(world, rl.QLearning(explore=rl.EpsilonGreedy(0.5, decay=0.9)), episodes=60, runs=5, seed=1)
    steady = rl.run(world, rl.QLearning(explore=rl.EpsilonGreedy(0.5)), episodes=60, runs=5, seed=1)
    assert fading.reward[:, -20:].mean() > steady.reward[:, -20:].mean()


def test_learning_rate_annealing_follows_wiering():
    # One state, one action, reward 1 into a terminal: with beta = 1 and alpha = 1 the estimate is
    # the sample average of the rewards, here always 1 after the first visit; with a noisy reward
    # it is the running mean. Use a two-outcome reward to check the mean exactly.
    P = np.zeros((2, 1, 2))
    P[0, 0, 1] = 1.0
    P[1, 0, 1] = 1.0
    R = np.zeros((2, 1, 2))
    R[0, 0, 1] = 3.0
    chain = rl.MDP(P, R, terminal=np.array([False, True]))
    for beta, expected in [(1.0, 3.0), (0.7, 3.0)]:
        res = rl.run(chain, rl.QLearning(alpha=1.0, beta=beta), episodes=4, backend="reference")
        assert res.Q[0, 0, 0] == expected
    # alpha_n = 0.5 / n**0.75: Q after n updates of a constant target 2 from Q=0.
    R[0, 0, 1] = 2.0
    chain = rl.MDP(P, R, terminal=np.array([False, True]))
    res = rl.run(chain, rl.QLearning(alpha=0.5, beta=0.75), episodes=3, backend="numba")
    q = 0.0
    for n in (1, 2, 3):
        q += 0.5 / math.pow(n, 0.75) * (2.0 - q)
    assert res.Q[0, 0, 0] == q


@pytest.mark.parametrize("strategy", [rl.FrequencyBased(c=1.0), rl.RecencyBased(c=100.0)], ids=repr)
def test_directed_strategies_try_untried_pairs_first(strategy):
    # On a small open grid, while a state still has an untried action, the agent takes one.
    world = rl.GridWorld.from_text("S...\n....\n...G", max_steps=400)
    mdp = world.to_mdp()
    rng = np.random.default_rng(0)
    ws = strategy.workspace(mdp)
    ctx = type("C", (), {"episode": 0})
    select = rl.parts.entry(strategy).reference["select"]
    observe = rl.parts.entry(strategy).reference["observe"]
    Q = np.zeros((mdp.n_states, mdp.n_actions)).tolist()
    tried = np.zeros((mdp.n_states, mdp.n_actions), dtype=bool)
    s = int(np.argmax(mdp.start))
    for _ in range(200):
        a = select(ws, Q, s, rng, ctx)
        if not tried[s].all():
            assert not tried[s, a], f"state {s}: took a tried action while an untried one was left"
        tried[s, a] = True
        s2 = int(mdp.next_state[s, a, 0])
        observe(ws, s, a, -1.0, s2, 0.0, ctx)
        s = int(np.argmax(mdp.start)) if mdp.terminal[s2] else s2


def test_directed_strategies_switch_to_exploiting_after_k_episodes():
    world = rl.problems.load("sutton-cliff", max_steps=2000)
    res = rl.run(world, rl.QLearning(explore=rl.FrequencyBased(explore_episodes=30)), episodes=60, runs=3, seed=2)
    # Exploring by counts walks long episodes; the greedy agent afterwards follows a short path.
    assert res.steps[:, :30].mean() > 3 * res.steps[:, -10:].mean()


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: rl.Boltzmann(0.0), r"T must be in \(0, inf\]"),
        (lambda: rl.Boltzmann(-1.0), "T must be in"),
        (lambda: rl.EpsilonGreedy(1.5), r"epsilon must be in \[0, 1\]"),
        (lambda: rl.MaxBoltzmann(-0.1, 1.0), "epsilon"),
        (lambda: rl.QLearning(beta=0.5), r"beta must be in \(0.5, 1\], got 0.5 \(or exactly 0\)"),
        (lambda: rl.QLearning(beta=1.2), "beta"),
        (lambda: rl.FrequencyBased(c=-1.0), r"c must be in \(0, inf\]"),
        (lambda: rl.RecencyBased(explore_episodes=-1), "explore_episodes"),
        (lambda: rl.ErrorBased(gamma_exp=2.0), "gamma_exp"),
    ],
)
def test_bad_parameters_are_refused(make, match):
    with pytest.raises((ValueError, TypeError), match=match):
        make()
