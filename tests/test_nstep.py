"""n-step SARSA (rlbook/agents/nstep.py, S&B sec. 7.2): n = 1 is SARSA to the last bit, hand-derived
values on a chain, a cut episode's waiting pairs. Backends and draws for every strategy:
test_conformance.py."""

import numpy as np
import pytest

import rlbook as rl

pytestmark = pytest.mark.timeout(600)


def chain(max_steps=100):
    """0 -> 1 -> 2 -> 3 (terminal), one action, reward 1 a step."""
    P, R = np.zeros((4, 1, 4)), np.zeros((4, 1, 4))
    for s in range(3):
        P[s, 0, s + 1], R[s, 0, s + 1] = 1.0, 1.0
    P[3, 0, 3] = 1.0
    return rl.MDP(P, R, terminal=[False, False, False, True], max_steps=max_steps, name="chain")


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_one_step_is_sarsa_to_the_last_bit(backend):
    for name in ("sutton-cliff", "maze-15x15"):
        world = rl.problems.load(name, max_steps=300)
        kw = dict(alpha=0.3, gamma=0.9, explore=rl.EpsilonGreedy(0.1))
        sarsa = rl.run(world, rl.Sarsa(**kw), episodes=10, runs=2, seed=1, backend=backend)
        one = rl.run(world, rl.NStepSarsa(n=1, **kw), episodes=10, runs=2, seed=1, backend=backend)
        for field in ("steps", "reward", "updates", "truncated", "Q"):
            np.testing.assert_array_equal(getattr(one, field), getattr(sarsa, field), err_msg=f"{name}: {field}")


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_two_step_returns_by_hand(backend):
    # gamma 0.5, alpha 1, n = 2. Episode 1: Q(0) = 1 + 0.5 + 0.25 Q(2) = 1.5, then the end at T = 3:
    # Q(1) = 1 + 0.5 = 1.5 and Q(2) = 1. Episode 2: Q(0) = 1.5 + 0.25 * 1 = 1.75, the rest as before.
    agent = rl.NStepSarsa(n=2, alpha=1.0, gamma=0.5, explore=rl.Greedy())
    res = rl.run(chain(), agent, episodes=2, backend=backend)
    np.testing.assert_array_equal(res.Q[0, :, 0], [1.75, 1.5, 1.0, 0.0])
    assert res.steps.tolist() == [[3, 3]] and res.updates.tolist() == [[3, 3]]
    # Cut after 2 steps: Q(0) = 1.5 from its full two-step return; the waiting pair (1) then takes
    # the reward up to the cut and bootstraps on the pair it was cut at: 1 + 0.5 Q(2) = 1.
    cut = rl.run(chain(max_steps=2), agent, episodes=1, backend=backend)
    np.testing.assert_array_equal(cut.Q[0, :, 0], [1.5, 1.0, 0.0, 0.0])
    assert cut.truncated.all() and cut.updates.tolist() == [[2]]


def test_more_steps_of_return_learn_a_sparse_reward_faster():
    # S&B fig 7.4's point: where only the goal pays, one episode teaches n pairs instead of one.
    # The Dyna maze, 30 seeded runs, first 20 episodes: n = 4 takes about 0.57 of SARSA's steps.
    world = rl.problems.load("sutton-dyna-maze")
    kw = dict(alpha=0.1, gamma=0.95, explore=rl.EpsilonGreedy(0.1))
    one = rl.run(world, rl.NStepSarsa(n=1, **kw), episodes=20, runs=30, seed=0)
    four = rl.run(world, rl.NStepSarsa(n=4, **kw), episodes=20, runs=30, seed=0)
    assert four.steps.mean() < 0.75 * one.steps.mean(), (four.steps.mean(), one.steps.mean())
