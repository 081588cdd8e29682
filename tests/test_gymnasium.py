"""Gymnasium interop (rlbook/worlds/gymnasium.py, gym_env.py): tables in both directions, checked against
independent oracles: a numpy value iteration over Gymnasium's own transition table, rlbook's own
copy of the cliff, Gymnasium's environment checker, and sampling frequencies.

Needs the optional extra (``pip install rlbook[gym]``); the tests that need gymnasium are skipped
without it, and the two that check how rlbook behaves without it always run.
"""

import pickle
import subprocess
import sys
import warnings

import numpy as np
import pytest

import rlbook as rl
from rlbook.worlds import MDP, GridWorld, examples, gym_env, problems

TABLES = ("next_state", "prob", "reward", "n_outcomes", "terminal", "start", "cum_prob")


@pytest.fixture
def gym():
    return pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install rlbook[gym])")


def raw_value_iteration(P, n_states, n_actions, gamma, tol=1e-13):
    """The oracle: value iteration straight over Gymnasium's P[s][a] = [(p, s', r, terminated)]."""
    V = np.zeros(n_states)
    while True:
        Q = np.array(
            [
                [sum(p * (r + gamma * (not done) * V[t]) for p, t, r, done in P[s][a]) for a in range(n_actions)]
                for s in range(n_states)
            ]
        )
        V_new = Q.max(axis=1)
        if np.max(np.abs(V_new - V)) < tol:
            return V_new, Q
        V = V_new


class TableEnv:
    """Builds a minimal Gymnasium env with a given P (the gymnasium module is passed in)."""

    @staticmethod
    def make(gym, P, n_states, n_actions, **attrs):
        env = gym.Env()
        env.observation_space = gym.spaces.Discrete(n_states)
        env.action_space = gym.spaces.Discrete(n_actions)
        if P is not None:
            env.P = P
        for key, value in attrs.items():
            setattr(env, key, value)
        return env


# -- without gymnasium ---------------------------------------------------------------------------
def test_import_rlbook_does_not_import_gymnasium():
    code = "import sys, rlbook; assert 'gymnasium' not in sys.modules, 'import rlbook imported gymnasium'"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_without_gymnasium_the_error_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "gymnasium", None)  # makes `import gymnasium` fail
    monkeypatch.setattr(gym_env, "_ENV_CLASS", [])
    with pytest.raises(ImportError, match=r"pip install rlbook\[gym\]"):
        rl.from_gymnasium(object())
    with pytest.raises(ImportError, match=r"pip install rlbook\[gym\]"):
        problems.load("sutton-cliff").to_gymnasium()
    with pytest.raises(ImportError, match=r"pip install rlbook\[gym\]"):
        examples.random_walk().to_gymnasium()


# -- Gymnasium -> rlbook -------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", ["FrozenLake-v1", "FrozenLake8x8-v1"])
@pytest.mark.parametrize("gamma", [0.9, 0.99])
def test_frozen_lake_dp_matches_value_iteration_on_the_raw_table(gym, env_id, gamma):
    env = gym.make(env_id, is_slippery=True)
    base = env.unwrapped
    mdp = rl.from_gymnasium(env)
    n_states, n_actions = base.observation_space.n, base.action_space.n
    # Terminal states are exactly the holes and the goal of the map; the start is its S.
    letters = base.desc.ravel()
    np.testing.assert_array_equal(mdp.terminal, np.isin(letters, [b"H", b"G"]))
    np.testing.assert_array_equal(mdp.start, (letters == b"S").astype(float))
    assert mdp.max_steps == env.spec.max_episode_steps
    assert mdp.name == env_id
    assert mdp.n_outcomes.max() == 3  # slippery: the three directions, walls merged into one outcome

    V_raw, Q_raw = raw_value_iteration(base.P, n_states, n_actions, gamma)
    result = rl.value_iteration(mdp, gamma=gamma, residual=1e-13)
    np.testing.assert_allclose(result.V, V_raw, rtol=0, atol=1e-10)
    np.testing.assert_allclose(result.Q, Q_raw, rtol=0, atol=1e-10)
    assert V_raw[0] > 0.005  # the goal is reachable, so the oracle is not trivially zero


def test_cliff_walking_is_rlbooks_sutton_cliff_on_every_visitable_state(gym):
    mdp = rl.from_gymnasium(gym.make("CliffWalking-v1"))
    ours = problems.load("sutton-cliff").to_mdp()
    # The same numbering (row-major), the same action order (N E S W = UP RIGHT DOWN LEFT), the
    # same rewards; only the rows of the cliff cells differ, which no episode ever visits.
    cliff = np.arange(37, 47)
    visitable = np.setdiff1d(np.arange(48), cliff)
    for name in ("next_state", "prob", "reward", "n_outcomes"):
        np.testing.assert_array_equal(getattr(mdp, name)[visitable], getattr(ours, name)[visitable], err_msg=name)
    np.testing.assert_array_equal(mdp.terminal, ours.terminal)
    np.testing.assert_array_equal(mdp.start, ours.start)
    assert np.flatnonzero(mdp.terminal).tolist() == [47]
    assert np.flatnonzero(mdp.start).tolist() == [36]


def test_q_learning_on_cliff_walking_learns_the_cliff_edge_path(gym):
    env = gym.make("CliffWalking-v1")
    mdp = rl.from_gymnasium(env)
    agent = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
    runs = 20
    res = rl.run(mdp, agent, episodes=300, runs=runs, seed=0)
    edge = [36, 24, *range(25, 36), 47]  # up, eleven steps east along the cliff, down: 13 steps
    optimal = 0
    for r in range(runs):
        path = rl.greedy_path(mdp, res.Q[r])
        optimal += path == edge
        # Follow the learned greedy policy in Gymnasium's own environment: -13, never the cliff.
        policy = res.greedy_policy(r)
        state, _ = env.reset(seed=r)
        total, done = 0.0, False
        while not done:
            state, reward, terminated, truncated, _ = env.step(int(policy[state]))
            total += reward
            done = terminated or truncated
        if path == edge:
            assert total == -13.0
    assert optimal >= 18, f"only {optimal} of {runs} runs learned the 13-step edge path"
    # While exploring, Q-learning still falls off the cliff now and then (Sutton & Barto fig 6.4).
    late = res.reward[:, -100:].mean()
    assert -100 < late < -13


def test_taxi_terminal_states_are_the_deliveries(gym):
    env = gym.make("Taxi-v4")
    base = env.unwrapped
    mdp = rl.from_gymnasium(env)
    delivered = []
    for s in range(500):
        row, col, passenger, dest = base.decode(s)
        if passenger == dest and (row, col) == base.locs[dest]:
            delivered.append(s)
    assert np.flatnonzero(mdp.terminal).tolist() == delivered
    np.testing.assert_array_equal(mdp.start, base.initial_state_distrib)
    # Values agree with the oracle wherever an episode can be (passenger not yet delivered); the
    # unvisitable "delivered elsewhere" states are where rlbook's state-terminal reading differs.
    V_raw, _ = raw_value_iteration(base.P, 500, 6, 0.9, tol=1e-10)
    V = rl.value_iteration(mdp, gamma=0.9, residual=1e-12).V
    visitable = [s for s in range(500) if base.decode(s)[2] != base.decode(s)[3]]
    np.testing.assert_allclose(V[visitable], V_raw[visitable], rtol=0, atol=1e-8)


def test_start_state_index_is_the_fallback_and_start_overrides(gym):
    env = gym.make("CliffWalking-v1")
    del env.unwrapped.initial_state_distrib  # an older CliffWalking has only start_state_index
    assert np.flatnonzero(rl.from_gymnasium(env).start).tolist() == [36]
    assert np.flatnonzero(rl.from_gymnasium(env, start=12).start).tolist() == [12]
    del env.unwrapped.start_state_index
    with pytest.raises(ValueError, match="start="):
        rl.from_gymnasium(env)


def test_non_tabular_environments_are_refused(gym):
    with pytest.raises(ValueError, match=r"Discrete observation space.*Box"):
        rl.from_gymnasium(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match=r"Discrete observation space.*Tuple"):
        rl.from_gymnasium(gym.make("Blackjack-v1"))
    with pytest.raises(ValueError, match=r"env.unwrapped.P.*Env has no P"):
        rl.from_gymnasium(TableEnv.make(gym, None, 3, 2))
    with pytest.raises(TypeError, match="env must be a gymnasium.Env, got dict"):
        rl.from_gymnasium({0: {0: [(1.0, 0, 0.0, True)]}})


def test_tables_rlbook_cannot_express_are_refused_naming_state_and_action(gym):
    # 0 -> 1 ends the episode, but 2 -> 1 does not: entering 1 would end it only sometimes.
    P = {
        0: {0: [(1.0, 1, 1.0, True)], 1: [(1.0, 2, 0.0, False)]},
        1: {0: [(1.0, 1, 0.0, True)], 1: [(1.0, 1, 0.0, True)]},
        2: {0: [(1.0, 0, 0.0, False)], 1: [(0.5, 1, 0.0, False), (0.5, 2, 0.0, False)]},
    }
    env = TableEnv.make(gym, P, 3, 2, initial_state_distrib=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"P\[2\]\[1\] enters state 1 with terminated=False.*P\[0\]\[0\]"):
        rl.from_gymnasium(env)
    # The same flag from a state no episode can visit (3 is never entered) is left alone.
    P[2][1] = [(0.5, 0, 0.0, False), (0.5, 2, 0.0, False)]
    P[3] = {0: [(1.0, 1, 5.0, False)], 1: [(1.0, 3, 0.0, False)]}
    env = TableEnv.make(gym, P, 4, 2, initial_state_distrib=[1.0, 0.0, 0.0, 0.0])
    mdp = rl.from_gymnasium(env)
    assert mdp.terminal.tolist() == [False, True, False, False]
    assert mdp.reward[0, 0, 0] == 1.0 and mdp.reward[3, 0, 0] == 5.0
    # A start state that is terminal.
    env = TableEnv.make(gym, P, 4, 2, initial_state_distrib=[0.5, 0.5, 0.0, 0.0])
    with pytest.raises(ValueError, match="state 1 is a start state but also terminal"):
        rl.from_gymnasium(env)
    # Malformed tables.
    bad = {0: {0: [(0.5, 0, 0.0, False)], 1: [(1.0, 0, 0.0, False)]}}
    with pytest.raises(ValueError, match=r"P\[0\]\[0\]: the probabilities must sum to 1, got 0.5"):
        rl.from_gymnasium(TableEnv.make(gym, bad, 1, 2, initial_state_distrib=[1.0]))
    bad = {0: {0: [(1.0, 4, 0.0, False)], 1: [(1.0, 0, 0.0, False)]}}
    with pytest.raises(ValueError, match=r"P\[0\]\[0\]: next_state must be a state number in \[0, 0\], got 4"):
        rl.from_gymnasium(TableEnv.make(gym, bad, 1, 2, initial_state_distrib=[1.0]))
    bad = {0: {0: [(1.0, 0, 0.0)], 1: [(1.0, 0, 0.0, False)]}}
    with pytest.raises(ValueError, match=r"P\[0\]\[0\] must hold \(prob, next_state, reward, terminated\)"):
        rl.from_gymnasium(TableEnv.make(gym, bad, 1, 2, initial_state_distrib=[1.0]))


# -- rlbook -> Gymnasium -> rlbook ---------------------------------------------------------------
def small_mdps():
    P = np.zeros((4, 2, 4))
    P[0, 0, [1, 2]] = [0.3, 0.7]
    P[0, 1, 0] = 1.0
    P[1, :, 3] = 1.0
    P[2, 0, [0, 3]] = [0.5, 0.5]
    P[2, 1, 2] = 1.0
    P[3, :, 3] = 1.0
    R = np.arange(32, dtype=float).reshape(4, 2, 4) - 10.0
    two_starts = MDP(P, R, terminal=np.array([False, False, False, True]), start=[0.25, 0.0, 0.75, 0.0], name="two")
    # State 2 is terminal but never entered: only its own terminated self-loops say so.
    P2 = np.zeros((3, 1, 3))
    P2[0, 0, 1] = P2[1, 0, 1] = P2[2, 0, 2] = 1.0
    lonely = MDP(P2, -np.ones((3, 1)), terminal=np.array([False, True, True]), name="lonely")
    return [two_starts, lonely, examples.random_walk(), examples.optimality_example()]


ROUND_TRIP = [
    problems.load("sutton-cliff"),
    problems.load("thesis-cliff"),  # slip, 21 terminal abyss cells
    problems.load("maze-15x15"),  # 8 actions with slip: five outcomes
    problems.load("sutton-windy", wind_noise=True),
    problems.load("sutton-teleport"),  # continuing: no terminal state
    GridWorld("S..\n.#.\nSgG", slip=[10, 10, 60, 10, 10], max_steps=77, name="tiny"),
    *small_mdps(),
]


@pytest.mark.parametrize("world", ROUND_TRIP, ids=lambda w: w.name)
def test_round_trip_keeps_the_tables_exactly(gym, world):
    original = world.to_mdp()
    back = rl.from_gymnasium(world.to_gymnasium())
    for name in TABLES:
        np.testing.assert_array_equal(getattr(back, name), getattr(original, name), err_msg=name)
    assert back.max_steps == original.max_steps
    assert back.name == original.name


@pytest.mark.parametrize(
    "world", [w for w in ROUND_TRIP if w.name in ("thesis-cliff", "sutton-windy", "two")], ids=lambda w: w.name
)
@pytest.mark.parametrize("render_mode", [None, "ansi"])
def test_gymnasiums_checker_passes(gym, world, render_mode):
    from gymnasium.utils.env_checker import check_env

    env = world.to_gymnasium(render_mode=render_mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    # The checker reports most problems as warnings; the only one allowed is that an env made
    # without gymnasium.make has no spec for it to test other render modes with.
    others = [str(w.message) for w in caught if "not having a spec" not in str(w.message)]
    assert others == []
    assert isinstance(env.observation_space, gym.spaces.Discrete) and env.observation_space.n == world.n_states
    assert isinstance(env.action_space, gym.spaces.Discrete) and env.action_space.n == world.to_mdp().n_actions


def test_seeded_resets_repeat_and_steps_follow_the_table(gym):
    world = GridWorld("S....\n.....\n....G", slip=[10, 10, 60, 10, 10])
    mdp = world.to_mdp()
    env = world.to_gymnasium()

    def episode(seed):
        state, _ = env.reset(seed=seed)
        states, rewards = [state], []
        for _ in range(50):
            state, reward, terminated, truncated, _ = env.step(1)
            states.append(state)
            rewards.append(reward)
            if terminated or truncated:
                break
        return states, rewards

    assert episode(5) == episode(5)
    assert len({str(episode(seed)) for seed in range(10)}) > 5  # and other seeds give other episodes
    # Outcome frequencies of one slippery state-action match its probabilities (4 sigma).
    s, a, n = world.state_of(1, 1), 0, 20_000
    counts = {}
    for i in range(n):
        if i % 1000 == 0:
            env.reset(seed=i)
        env.unwrapped.s = s
        t, *_ = env.step(a)
        counts[t] = counts.get(t, 0) + 1
    for k in range(mdp.n_outcomes[s, a]):
        p = mdp.prob[s, a, k]
        seen = counts.pop(int(mdp.next_state[s, a, k]), 0) / n
        assert abs(seen - p) < 4 * np.sqrt(p * (1 - p) / n) + 1e-12
    assert counts == {}


def test_episodes_terminate_on_terminal_states_and_truncate_at_max_steps(gym):
    world = GridWorld("S..G", max_steps=50)
    env = world.to_gymnasium(max_steps=2)
    env.reset(seed=0)
    assert env.step(1)[1:4] == (-1.0, False, False)
    assert env.step(1)[1:4] == (-1.0, False, True)  # the second step hits max_steps=2
    env = world.to_gymnasium()
    env.reset(seed=0)
    results = [env.step(1)[:4] for _ in range(3)]
    assert results[-1] == (3, world.to_mdp().reward[2, 1, 0], True, False)
    with pytest.raises(ValueError, match=r"action must be an integer in \[0, 3\], got 4"):
        env.step(4)
    with pytest.raises(ValueError, match="render_mode must be None or 'ansi', got 'human'"):
        world.to_gymnasium(render_mode="human")
    with pytest.raises(ValueError, match="max_steps must be an integer in"):
        world.to_gymnasium(max_steps=0)
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):
        world.to_gymnasium().step(0)


def test_ansi_render_draws_the_agent_on_the_map(gym):
    world = GridWorld("S.#\n..G")
    env = world.to_gymnasium(render_mode="ansi")
    env.reset(seed=0)
    assert env.render() == "@.#\n..G\n"
    env.step(2)  # S
    assert env.render() == "S.#\n@.G\n  (S)\n"
    mdp_env = examples.random_walk().to_gymnasium(render_mode="ansi")
    mdp_env.reset(seed=0)
    assert mdp_env.render() == "random-walk-5: state 3 (C)\n"
    mdp_env.step(0)
    assert mdp_env.render() in (
        "random-walk-5: state 2 (B) after action 0\n",
        "random-walk-5: state 4 (D) after action 0\n",
    )
    assert world.to_gymnasium().render() is None
    assert str(env) == "<RlbookEnv 'gridworld': 5 states, 4 actions>"


def test_the_env_pickles(gym):
    env = problems.load("sutton-cliff").to_gymnasium()
    env.reset(seed=0)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.s == env.s
    assert copy.step(0)[:4] == env.step(0)[:4]
