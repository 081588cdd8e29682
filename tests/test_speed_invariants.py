"""What keeps the public call fast: no kernel compiled twice for the same types (issue 11, part 6),
one kernel call per worker for all runs, the same numbers however the runs are spread."""

import numpy as np
import pytest

import rlbook as rl
from rlbook.fast import loop


def _signatures_of(kernel, agent, world):
    """The run loop's signatures whose learner and strategy workspaces are this agent's."""
    from rlbook.fast.explore import for_kernel

    mdp = world.to_mdp()
    names = (type(agent.workspace(mdp)).__name__, type(for_kernel(agent.explore.workspace(mdp))).__name__)
    return [sig for sig in kernel.signatures if all(n in str(sig) for n in names)]


@pytest.mark.parametrize(
    "make",
    [
        lambda alpha: rl.QLearning(alpha=alpha, explore=rl.EpsilonGreedy(0.1)),
        lambda alpha: rl.Sarsa(alpha=alpha, explore=rl.Boltzmann(0.5)),
        lambda alpha: rl.SarsaLambda(alpha=alpha, lam=0.9),
    ],
    ids=["QLearning", "Sarsa-Boltzmann", "SarsaLambda"],
)
def test_a_learner_is_compiled_once_per_type_signature(make):
    world = rl.problems.load("maze-15x15")
    rl.run(world, make(0.5), episodes=2, runs=2, backend="numba")
    kernel = loop.run_runs_for(type(make(0.5)))
    before = _signatures_of(kernel, make(0.5), world)
    # Earlier tests may have compiled this pair for other table types (read-only or not): each
    # type signature is there once, and this world's is among them.
    assert before and len({str(sig) for sig in before}) == len(before), before
    compiled = len(kernel.overloads)
    # Other parameter values, more runs and episodes, several threads, another world of the same
    # table types: the same machine code, nothing compiled again.
    rl.run(world, make(0.1), episodes=3, runs=5, seed=4, backend="numba", n_jobs=-1)
    rl.run(rl.problems.load("sutton-cliff"), make(0.2), episodes=2, runs=1, backend="numba")
    assert _signatures_of(kernel, make(0.5), world) == before
    assert len(kernel.overloads) == compiled


def test_the_built_in_strategies_share_one_loop_per_learner():
    world = rl.problems.load("sutton-cliff")
    rl.run(world, rl.QLearning(alpha=0.5), episodes=1, backend="numba")
    n = len(loop.run_runs_for(rl.QLearning).overloads)
    # Every built-in strategy reaches the loop as the same ``Builtin`` type: nothing compiles again.
    for strategy in (
        rl.Greedy(),
        rl.Uniform(),
        rl.Boltzmann(0.5),
        rl.MaxBoltzmann(0.1, 0.5),
        rl.FrequencyBased(),
        rl.RecencyBased(),
        rl.ErrorBased(),
        rl.EpsilonGreedy(0.3, decay=0.99),
    ):
        rl.run(world, rl.QLearning(alpha=0.5, explore=strategy), episodes=2, backend="numba")
    assert len(loop.run_runs_for(rl.QLearning).overloads) == n


def test_the_kernels_release_the_gil():
    # Two worker threads can only run at once if the compiled loop lets go of the GIL.
    assert loop.run_runs_for(rl.SarsaLambda).targetoptions.get("nogil") is True
    assert loop.run_runs_uncached.targetoptions.get("nogil") is True


def test_runs_spread_over_threads_give_the_same_numbers_and_all_progress():
    world = rl.problems.load("sutton-cliff")
    agent = rl.QLearning(alpha=0.5, explore=rl.EpsilonGreedy(0.1))
    one = rl.run(world, agent, episodes=30, runs=20, seed=11, n_jobs=1)
    every = rl.run(world, agent, episodes=30, runs=20, seed=11, n_jobs=-1)
    np.testing.assert_array_equal(one.Q, every.Q)
    np.testing.assert_array_equal(one.steps, every.steps)
    np.testing.assert_array_equal(one.reward, every.reward)
    # Run r's numbers are run r's whatever the run count (the seeding is per run).
    first = rl.run(world, agent, episodes=30, runs=3, seed=11)
    np.testing.assert_array_equal(first.steps, one.steps[:3])


def test_seed_streams_are_cheap_and_exact_for_many_runs():
    from rlbook.run import seed_streams

    streams = seed_streams(123, 5000)
    child = np.random.SeedSequence(123).spawn(5000)[4321]
    state = np.random.PCG64(child).state["state"]
    assert int(streams[4321, 0]) | int(streams[4321, 1]) << 64 == state["state"]
    assert int(streams[4321, 2]) | int(streams[4321, 3]) << 64 == state["inc"]


def test_episode_times_are_seconds_that_add_up_to_the_call():
    # The loop times episodes with the cycle counter and turns ticks into seconds once per run.
    import time

    world = rl.problems.load("sutton-cliff")
    agent = rl.QLearning(alpha=0.5, explore=rl.EpsilonGreedy(0.1))
    rl.run(world, agent, episodes=1, backend="numba")
    t0 = time.perf_counter()
    res = rl.run(world, agent, episodes=300, runs=4, seed=2, backend="numba")
    wall = time.perf_counter() - t0
    assert np.all(res.cpu_time >= 0) and 0 < res.cpu_time.sum() <= wall
    long, short = res.cpu_time[res.steps > 100], res.cpu_time[res.steps < 20]
    assert long.size and short.size and long.mean() > 3 * short.mean()  # time follows the steps taken
