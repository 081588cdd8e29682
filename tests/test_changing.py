"""Worlds that change during a run (rlbook/worlds/changing.py) and Dyna-Q+ (S&B sec. 8.3)."""

from types import SimpleNamespace

import numpy as np
import pytest

import rlbook as rl
from rlbook.worlds.changing import PhaseSwitch

pytestmark = pytest.mark.timeout(600)

OPEN = "S...G"
CLOSED = "S..#G"  # the goal cannot be reached


def corridor(switch, max_steps=200):
    # continuing=True lets the closed phase have an unreachable goal (its own map alone is refused)
    worlds = [rl.GridWorld(text, rewards="binary", max_steps=max_steps, continuing=True) for text in (OPEN, CLOSED)]
    return rl.ChangingWorld([(0, worlds[0]), (switch, worlds[1])])


def test_the_tables_switch_after_the_given_number_of_real_steps():
    agent = rl.QLearning(explore=rl.Uniform())
    # Two steps take the agent at most two cells right: the wall then stands between it and the
    # goal, in this episode and every later one, so every episode is cut at max_steps.
    closed_early = rl.run(corridor(2), agent, episodes=5, runs=4, seed=0)
    assert closed_early.backend == "reference"
    assert closed_early.truncated.all() and (closed_early.steps == 200).all()
    # Closed late, the random walk reaches the goal in most of the first episodes of every run
    # (each run starts in the first phase again).
    closed_late = rl.run(corridor(10**6), agent, episodes=5, runs=4, seed=0)
    assert not closed_late.truncated[:, 0].all() and closed_late.truncated.mean() < 0.5
    # The phases share their states: Q carries over and has the first phase's shape.
    assert closed_early.Q.shape == closed_late.Q.shape == (4, 5, 4)


def test_the_switch_counts_each_runs_steps_and_starts_every_run_in_the_first_phase():
    tables = SimpleNamespace(next_state=[[[0]]], cum_prob=[[[1.0]]], reward=[[[0.0]]], n_outcomes=[[1]])
    phases = [(0, SimpleNamespace(next_state=[[[0]]], cum_prob=[[[1.0]]], reward=[[[0.0]]], n_outcomes=[[1]]))]
    phases.append((3, SimpleNamespace(next_state=[[[0]]], cum_prob=[[[1.0]]], reward=[[[5.0]]], n_outcomes=[[1]])))
    switch = PhaseSwitch(tables, phases)
    seen = []
    for episode, steps in ((0, 2), (1, 3), (0, 2)):  # a run of two episodes (2 + 3 steps), then a new run
        for t in range(steps):
            switch(SimpleNamespace(episode=episode), t)
            seen.append(tables.reward[0][0][0])
    # steps 1-3 read the first phase, steps 4-5 the second; the new run starts in the first again
    assert seen == [0.0, 0.0, 0.0, 5.0, 5.0, 0.0, 0.0]


def test_a_changing_world_is_refused_on_the_numba_backend_and_checked():
    with pytest.raises(ValueError, match="reference backend only"):
        rl.run(corridor(5), rl.QLearning(), episodes=1, backend="numba")
    a, b = (rl.GridWorld(text, rewards="binary", continuing=True) for text in (OPEN, CLOSED))
    with pytest.raises(ValueError, match="step 0"):
        rl.ChangingWorld([(1, a), (5, b)])
    with pytest.raises(ValueError, match="increase"):
        rl.ChangingWorld([(0, a), (0, b)])
    with pytest.raises(ValueError, match="shape"):
        rl.ChangingWorld([(0, a), (5, rl.GridWorld("S..G", rewards="binary"))])
    with pytest.raises(ValueError, match="only walls may change"):
        rl.ChangingWorld([(0, a), (5, rl.GridWorld("S.G..", rewards="binary"))])
    with pytest.raises(TypeError, match="pair"):
        rl.ChangingWorld([(0, a), b])


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_dyna_q_plus_plans_untried_actions_with_a_bonus(backend):
    # One real step from Q = 0 in the corridor, then planning: every planned pair is in the start
    # state (the only observed one), and untried actions lead back to it with reward 0 plus
    # kappa sqrt(1): so each of the 4 actions' values can only rise above 0 through the bonus.
    world = rl.GridWorld(OPEN, rewards="binary", max_steps=1)
    agent = rl.DynaQPlus(alpha=1.0, gamma=0.5, n_planning=50, kappa=0.01, explore=rl.Greedy())
    res = rl.run(world, agent, episodes=1, backend=backend)
    Q0 = res.Q[0, 0]
    assert np.all(Q0 > 0) and np.all(Q0 < 0.01 / (1 - 0.5) + 1e-12), Q0
    plain = rl.run(world, rl.DynaQ(alpha=1.0, gamma=0.5, n_planning=50, explore=rl.Greedy()), episodes=1)
    assert np.all(plain.Q == 0)


def test_dyna_q_plus_finds_the_new_way_in_the_blocking_maze_sooner_than_dyna_q():
    # S&B fig 8.4: reward collected in the first 3000 real steps, the way closing at step 1000.
    # 5 seeded runs: Dyna-Q+ about 140 goals, Dyna-Q about 55.
    world = rl.problems.load("sutton-blocking-maze")
    totals = {}
    for name, agent in {
        "Dyna-Q": rl.DynaQ(alpha=1.0, gamma=0.95, n_planning=10),
        "Dyna-Q+": rl.DynaQPlus(alpha=1.0, gamma=0.95, n_planning=10, kappa=1e-3),
    }.items():
        res = rl.run(world, agent, episodes=300, runs=5, seed=0)
        ends = np.cumsum(res.steps, axis=1)
        assert (ends[:, -1] >= 3000).all()
        totals[name] = float(((ends <= 3000) & ~res.truncated).sum(axis=1).mean())
    assert totals["Dyna-Q+"] > 1.5 * totals["Dyna-Q"], totals
