"""The reference prediction code of rlbook.agents.credit (thesis sec. 6.1-6.4): the linear lambda-return
against its quadratic definition (eq. 6.5), and the two offline rules: the thesis's frozen sum
(sec. 6.3, the default) and Sutton & Barto's sequential offline lambda-return algorithm (2nd ed.,
eq. 12.4, fig. 12.3, ``sequential=True``) with its exact backward view, its no-overshoot property and
the book's 19-state random walk, where the frozen sum diverges (issue 19)."""

import numpy as np
import pytest

from rlbook.agents import credit


def random_episode(rng, n_states, T):
    states = rng.integers(0, n_states, size=T + 1)
    return [(int(states[t]), float(rng.normal()), int(states[t + 1])) for t in range(T)]


def quadratic_lambda_returns(episode, V, lam, gamma):
    # The old definition, kept as the oracle: eq. 6.5 summed over the n-step returns, O(T^2) of them.
    T = len(episode)
    out = np.zeros(T)
    for t in range(T):
        total = sum((1 - lam) * lam ** (n - 1) * credit.n_step_return(episode, V, t, n, gamma) for n in range(1, T - t))
        out[t] = total + lam ** (T - t - 1) * credit.n_step_return(episode, V, t, T - t, gamma)
    return out


# -- the lambda-return ---------------------------------------------------------------------------


def test_lambda_returns_equal_the_quadratic_definition():
    rng = np.random.default_rng(0)
    worst = 0.0
    for i in range(400):
        T = 1 + i % 40
        episode = random_episode(rng, 6, T)
        V = rng.normal(size=6)
        lam = float(rng.choice([0.0, 1.0, rng.uniform()]))
        gamma = float(rng.choice([1.0, rng.uniform(0.05, 1.0)]))
        fast = credit.lambda_returns(episode, V, lam, gamma)
        assert fast.shape == (T,)
        worst = max(worst, float(np.abs(fast - quadratic_lambda_returns(episode, V, lam, gamma)).max()))
    assert worst < 1e-12


def test_lambda_returns_by_hand():
    # Rewards 1, 2, 3; V(1) = -1, V(2) = 2; the value after the last step is 0 whatever V(0) says.
    # Backwards, lambda = 0.5, gamma = 0.9: G_2 = 3, G_1 = 2 + 0.9 (0.5 * 2 + 0.5 * 3) = 4.25,
    # G_0 = 1 + 0.9 (0.5 * -1 + 0.5 * 4.25) = 2.4625. By eq. 6.5: G_0 = 0.5 R1 + 0.25 R2 + 0.25 R3
    # with R1 = 1 - 0.9 = 0.1, R2 = 1 + 1.8 + 0.81 * 2 = 4.42, R3 = 1 + 1.8 + 0.81 * 3 = 5.23.
    episode = [(0, 1.0, 1), (1, 2.0, 2), (2, 3.0, 0)]
    V = np.array([7.0, -1.0, 2.0])
    np.testing.assert_allclose(credit.lambda_returns(episode, V, 0.5, 0.9), [2.4625, 4.25, 3.0], rtol=0, atol=1e-14)
    assert credit.lambda_returns([], V, 0.5, 0.9).shape == (0,)


# -- the two offline rules -----------------------------------------------------------------------


def test_sequential_and_frozen_offline_by_hand():
    # State 0 visited at steps 0 and 2, state 1 at step 1; Monte Carlo returns (lambda = 1) 3, 2, 2.
    episode = [(0, 1.0, 1), (1, 0.0, 0), (0, 2.0, 2)]
    V = np.array([1.0, 0.0, 0.0])
    G = credit.lambda_returns(episode, V, 1.0, 1.0)
    np.testing.assert_allclose(G, [3.0, 2.0, 2.0], atol=1e-15)
    # alpha = 0.5, one after another: V(0) = 1 + 0.5 (3 - 1) = 2, V(1) = 0.5 * 2 = 1,
    # V(0) = 2 + 0.5 (2 - 2) = 2. Frozen: V(0) = 1 + 0.5 (3 - 1) + 0.5 (2 - 1) = 2.5.
    np.testing.assert_allclose(credit.offline(episode, V, 0.5, G, sequential=True), [2.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(credit.offline(episode, V, 0.5, G), [2.5, 1.0, 0.0], atol=1e-15)
    # alpha = 1: the sequential rule ends at the last return; the frozen sum, 1 + 2 + 1 = 4, overshoots
    # both returns (alpha > 1/k with k = 2 visits).
    np.testing.assert_allclose(credit.offline(episode, V, 1.0, G, sequential=True), [2.0, 2.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(credit.offline(episode, V, 1.0, G), [4.0, 2.0, 0.0], atol=1e-15)
    # The backward views of both.
    np.testing.assert_allclose(credit.td_lambda(episode, V, 0.5, 1.0, 1.0, sequential=True), [2.0, 1.0, 0.0])
    np.testing.assert_allclose(credit.td_lambda(episode, V, 0.5, 1.0, 1.0), [2.5, 1.0, 0.0])
    assert V.tolist() == [1.0, 0.0, 0.0]  # the caller's values are not changed


def test_sequential_td_lambda_equals_the_sequential_offline_lambda_return():
    # The backward view of eq. 12.4: frozen deltas, e(s) = (1 - alpha) e(s) + 1 at a visit and the
    # change collected for s scaled by (1 - alpha). Exact for any alpha, with revisits.
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(300):
        episode = random_episode(rng, 5, int(rng.integers(1, 30)))
        V = rng.normal(size=5)
        gamma = float(rng.choice([1.0, rng.uniform(0.05, 1.0)]))
        lam = float(rng.choice([0.0, 1.0, rng.uniform()]))
        alpha = float(rng.choice([1.0, rng.uniform(0.0, 1.5)]))
        G = credit.lambda_returns(episode, V, lam, gamma)
        backward = credit.td_lambda(episode, V, alpha, lam, gamma, sequential=True)
        worst = max(worst, float(np.abs(backward - credit.offline(episode, V, alpha, G, sequential=True)).max()))
    assert worst < 1e-12


def test_sequential_equals_frozen_without_revisits():
    rng = np.random.default_rng(2)
    for _ in range(50):
        T = int(rng.integers(1, 9))
        states = rng.permutation(10)[: T + 1]
        episode = [(int(states[t]), float(rng.normal()), int(states[t + 1])) for t in range(T)]
        V = rng.normal(size=10)
        G = credit.lambda_returns(episode, V, 0.7, 0.9)
        np.testing.assert_allclose(
            credit.offline(episode, V, 0.8, G, sequential=True), credit.offline(episode, V, 0.8, G)
        )


@pytest.mark.parametrize("kwargs", [{"online": True}, {"trace": "replacing"}])
def test_sequential_td_lambda_is_offline_and_accumulating_only(kwargs):
    with pytest.raises(ValueError, match="sequential"):
        credit.td_lambda([(0, 1.0, 1)], np.zeros(2), 0.5, 0.5, 1.0, sequential=True, **kwargs)


def _outside(episode, V, new, G):
    """How far the new value of a visited state lies outside [min, max] of its old value and returns."""
    worst = 0.0
    for s in {step[0] for step in episode}:
        targets = [G[t] for t, step in enumerate(episode) if step[0] == s] + [V[s]]
        worst = max(worst, min(targets) - new[s], new[s] - max(targets))
    return worst


def test_the_sequential_rule_cannot_overshoot_for_alpha_up_to_one():
    rng = np.random.default_rng(3)
    worst_sequential = worst_frozen = 0.0
    for _ in range(300):
        episode = random_episode(rng, 4, int(rng.integers(2, 25)))  # 4 states: many revisits
        V = rng.normal(size=4)
        lam = float(rng.choice([0.0, 1.0, rng.uniform()]))
        gamma = float(rng.choice([1.0, rng.uniform(0.05, 1.0)]))
        alpha = float(rng.choice([1.0, rng.uniform(0.0, 1.0)]))
        G = credit.lambda_returns(episode, V, lam, gamma)
        new = credit.offline(episode, V, alpha, G, sequential=True)
        visited = {step[0] for step in episode}
        assert all(new[s] == V[s] for s in range(4) if s not in visited)
        worst_sequential = max(worst_sequential, _outside(episode, V, new, G))
        worst_frozen = max(worst_frozen, _outside(episode, V, credit.offline(episode, V, alpha, G), G))
    assert worst_sequential < 1e-12
    assert worst_frozen > 1.0  # the same check catches the frozen sum


# -- Sutton & Barto fig. 12.3: the 19-state random walk ------------------------------------------

TRUE_VALUES = np.arange(-9, 10) / 10  # states 1..19


def random_walk(rng):
    """One episode of the 19-state random walk: start in state 10, step left or right with equal
    probability, -1 for reaching state 0, +1 for reaching state 20, 0 otherwise."""
    s, episode = 10, []
    while s not in (0, 20):
        s2 = s + (1 if rng.random() < 0.5 else -1)
        episode.append((s, -1.0 if s2 == 0 else 1.0 if s2 == 20 else 0.0, s2))
        s = s2
    return episode


def fig_12_3_error(lam, alpha, sequential, runs=20, episodes=10):
    """The book's measure: the RMS error over the 19 states at the end of each episode, averaged
    over the first 10 episodes and over the runs; V starts at 0, gamma = 1."""
    errors = []
    for seed in range(runs):
        rng = np.random.default_rng(seed)
        V = np.zeros(21)
        for _ in range(episodes):
            episode = random_walk(rng)
            V = credit.offline(episode, V, alpha, credit.lambda_returns(episode, V, lam, 1.0), sequential=sequential)
            errors.append(np.sqrt(np.mean((V[1:20] - TRUE_VALUES) ** 2)))
    return float(np.mean(errors))


def test_fig_12_3_the_sequential_rule_learns_and_the_frozen_sum_diverges():
    cases = [(lam, alpha) for lam in (0.0, 0.4, 0.8) for alpha in (0.5, 1.0)]
    sequential = {c: fig_12_3_error(*c, sequential=True) for c in cases}
    frozen = {c: fig_12_3_error(*c, sequential=False) for c in cases}
    # The book's curves lie in about 0.25-0.55 here; measured 0.27-0.40.
    for c in cases:
        assert 0.2 < sequential[c] < 0.5, (c, sequential[c])
    # The shape of the figure: at alpha = 0.5 larger lambda is better, and lambda = 0.8 gets worse by alpha = 1.
    assert sequential[0.8, 0.5] < sequential[0.4, 0.5] < sequential[0.0, 0.5]
    assert sequential[0.8, 1.0] > sequential[0.8, 0.5] + 0.05
    # The frozen sum (the thesis's offline rule) on the same episodes: the middle states are visited
    # many times per episode, so alpha k >> 2 and it blows up, already from alpha = 0.5 (issue 19).
    for c in cases:
        assert frozen[c] > 1.0, (c, frozen[c])
    for lam in (0.0, 0.4, 0.8):
        assert frozen[lam, 1.0] > 100 * frozen[lam, 0.5]
