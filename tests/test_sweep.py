"""rl.sweep: a parameter grid through any Executor gives rl.run's numbers, in one tidy table."""

import _thread
import importlib
import math
import os
import threading
import time
from concurrent.futures import Executor, Future, ThreadPoolExecutor

import numpy as np
import pytest

import rlbook as rl
from rlbook.figures import ch4, ch6
from rlbook.results import RECORDS
from rlbook.workers import STOP_REQUESTED

CLIFF = rl.problems.load("sutton-cliff")
AGENTS = {
    "Q": rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
    "SARSA": rl.Sarsa(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
}
GRID = {"explore.epsilon": [0.05, 0.2], "alpha": [0.1, 0.5]}
SMALL = dict(episodes=12, runs=3, seed=7)


def same_numbers(a, b):
    """Every record and Q table equal (cpu_time is measured, so it is left out)."""
    for name in RECORDS + ("Q",):
        if name != "cpu_time":
            assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.episode_records.keys() == b.episode_records.keys()
    for name in a.episode_records:
        assert np.array_equal(a.episode_records[name], b.episode_records[name]), name
    assert (a.agent, a.world, a.seed) == (b.agent, b.world, b.seed)


def same_sweeps(a, b):
    assert list(a.results) == list(b.results)
    for key in a.results:
        same_numbers(a.results[key], b.results[key])


@pytest.fixture(scope="module")
def serial():
    with ThreadPoolExecutor(max_workers=2) as pool:
        return rl.sweep(CLIFF, AGENTS, grid=GRID, executor=pool, progress=False, **SMALL)


class Serial(Executor):
    """An executor that runs each task at once, in the calling thread, and counts them."""

    def __init__(self):
        self.submitted = 0

    def submit(self, fn, /, *args, **kwargs):
        self.submitted += 1
        future = Future()
        future.set_result(fn(*args, **kwargs))
        return future


# -- the numbers ---------------------------------------------------------------------------------
def test_every_point_is_rl_run_with_the_same_seed(serial):
    assert len(serial.results) == 2 * 2 * 2
    for (name, (epsilon, alpha)), res in serial.results.items():
        agent = AGENTS[name].replace(alpha=alpha, explore=rl.EpsilonGreedy(epsilon))
        same_numbers(res, rl.run(CLIFF, agent, **SMALL))
        assert res.agent == repr(agent)
    # the points really differ: the grid is applied, not ignored
    assert not np.array_equal(serial.result("Q", 0.05, 0.1).steps, serial.result("Q", 0.2, 0.5).steps)


def test_in_process_and_process_pool_agree(serial):
    same_sweeps(rl.sweep(CLIFF, AGENTS, grid=GRID, executor=Serial(), **SMALL), serial)
    same_sweeps(rl.sweep(CLIFF, AGENTS, grid=GRID, progress=False, **SMALL), serial)  # spawned processes


def test_dask_cluster_agrees_with_serial(serial):
    distributed = pytest.importorskip(
        "dask.distributed", reason="dask is not installed (pip install rlbook[cluster]): no cluster test"
    )
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            on_cluster = rl.sweep(CLIFF, AGENTS, grid=GRID, executor=client.get_executor(), progress=False, **SMALL)
    same_sweeps(on_cluster, serial)


def test_whole_strategies_and_reference_backend():
    grid = {"explore": [rl.EpsilonGreedy(0.1), rl.Boltzmann(2.0)], "explore.decay": [1.0, 0.99]}
    res = rl.sweep(CLIFF, {"Q": AGENTS["Q"]}, grid=grid, backend="reference", executor=Serial(), **SMALL)
    agent = AGENTS["Q"].replace(explore=rl.Boltzmann(2.0, decay=0.99))
    same_numbers(res.result("Q", rl.Boltzmann(2.0), 0.99), rl.run(CLIFF, agent, backend="reference", **SMALL))
    assert res.table["explore"][0] == repr(rl.EpsilonGreedy(0.1))


# -- the thesis's sweeps, one call each -------------------------------------------------------------
def test_epsilon_sweep_of_chapter_4_is_one_call():
    epsilons = (0.0, 0.1, 0.3)
    theirs = ch4.epsilon_sweep(epsilons, episodes=6, runs=3, seed=2, progress=False)
    ours = rl.sweep(
        ch4.ch4_world(),
        {"Q-learning": ch4.q_agent(rl.EpsilonGreedy(0.1))},
        grid={"explore.epsilon": epsilons},
        episodes=6,
        runs=3,
        seed=2,
        executor=Serial(),
    )
    for epsilon, res in zip(epsilons, theirs.results):
        same_numbers(ours.result("Q-learning", epsilon), res)
    summary = ours.summary("steps")
    mean, se = theirs.total("steps")
    np.testing.assert_array_equal(summary["mean"], mean)
    totals = [ours.result("Q-learning", e).steps.sum(axis=1) for e in epsilons]
    np.testing.assert_allclose(summary["se"], [t.std(ddof=1) / math.sqrt(3) for t in totals], rtol=1e-12)
    final_mean, _ = theirs.final("steps", last=2)
    final = ours.summary("steps", reduce="final", last=2)
    np.testing.assert_allclose(final["mean"], final_mean, rtol=1e-12)
    finals = [ours.result("Q-learning", e).steps[:, -2:].sum(axis=1) / 2 for e in epsilons]
    np.testing.assert_allclose(final["se"], [f.std(ddof=1) / math.sqrt(3) for f in finals], rtol=1e-12)


def test_temperature_sweep_of_chapter_4_is_one_call():
    temperatures = (0.3, 3.0)
    theirs = ch4.temperature_sweep(temperatures, episodes=5, runs=2, seed=4, progress=False)
    ours = rl.sweep(
        ch4.ch4_world(),
        {"Q-learning": ch4.q_agent(rl.Boltzmann(1.0))},
        grid={"explore.T": temperatures},
        episodes=5,
        runs=2,
        seed=4,
        executor=Serial(),
    )
    for T, res in zip(temperatures, theirs.results):
        same_numbers(ours.result("Q-learning", T), res)


def test_lambda_sweep_of_chapter_6_is_one_call():
    lams = (0.5, 0.9)
    theirs = ch6.lambda_sweep(lams=lams, episodes=4, runs=2, seed=1, n_jobs=1)
    sarsa = rl.SarsaLambda(**ch6.STANDARD, trace="replacing", explore=rl.MaxBoltzmann(**ch6.MAX_BOLTZMANN_6))
    ours = rl.sweep(
        rl.problems.load("random-15x15"),
        {"SARSA(lambda)": sarsa},
        grid={"lam": lams},
        episodes=4,
        runs=2,
        seed=1,
        executor=Serial(),
    )
    for lam in lams:
        same_numbers(ours.result("SARSA(lambda)", lam), theirs[f"lambda = {lam:g}"])
    assert ours.table["active_traces"].shape == (2 * 2 * 4,)  # the learner's extra record is a column


# -- the table, the summary, the plot --------------------------------------------------------------
def test_tidy_table_has_one_row_per_episode_and_rl_run_values(serial):
    table = serial.table
    n = 2 * 4 * 3 * 12  # agents x points x runs x episodes
    assert list(table) == [
        "explore.epsilon",
        "alpha",
        "agent",
        "run",
        "episode",
        *importlib.import_module("rlbook.sweep").TABLE_RECORDS,
    ]
    assert all(column.shape == (n,) for column in table.values())
    assert table["alpha"].dtype == np.float64 and table["steps"].dtype == np.int64
    rows = (table["agent"] == "SARSA") & (table["explore.epsilon"] == 0.2) & (table["alpha"] == 0.1)
    assert rows.sum() == 3 * 12
    expected = rl.run(CLIFF, AGENTS["SARSA"].replace(alpha=0.1, explore=rl.EpsilonGreedy(0.2)), **SMALL)
    for record in ("steps", "reward", "updates", "truncated"):
        np.testing.assert_array_equal(table[record][rows].reshape(3, 12), getattr(expected, record))
    np.testing.assert_array_equal(table["run"][rows], np.repeat(np.arange(3), 12))
    np.testing.assert_array_equal(table["episode"][rows], np.tile(np.arange(12), 3))
    # first name varies slowest, agents outermost
    assert table["agent"][0] == "Q" and table["agent"][-1] == "SARSA"
    assert table["explore.epsilon"][0] == 0.05 and table["alpha"][3 * 12] == 0.5


def test_agents_without_a_record_get_nan_there():
    agents = {"Q": AGENTS["Q"], "Dyna-Q": rl.DynaQ(alpha=0.5, gamma=1.0, n_planning=2)}
    res = rl.sweep(CLIFF, agents, grid={"gamma": [1.0]}, episodes=3, runs=2, executor=Serial())
    planning = res.table["planning_updates"]
    q_rows = res.table["agent"] == "Q"
    assert np.isnan(planning[q_rows]).all()
    np.testing.assert_array_equal(
        planning[~q_rows], res.result("Dyna-Q", 1.0).episode_records["planning_updates"].reshape(-1)
    )


def test_summary_is_mean_and_standard_error_over_runs(serial):
    summary = serial.summary("reward")
    assert list(summary) == ["explore.epsilon", "alpha", "agent", "mean", "se", "low", "high", "runs"]
    totals = serial.result("SARSA", 0.05, 0.5).reward.sum(axis=1).astype(float)
    i = 4 + 1  # SARSA's second point: epsilon 0.05, alpha 0.5
    assert (summary["agent"][i], summary["explore.epsilon"][i], summary["alpha"][i]) == ("SARSA", 0.05, 0.5)
    assert summary["mean"][i] == totals.mean()
    assert math.isclose(summary["se"][i], totals.std(ddof=1) / math.sqrt(3))
    low, high = rl.stats.interval(totals).low, rl.stats.interval(totals).high
    assert (summary["low"][i], summary["high"][i]) == (low, high)
    final = serial.summary("steps", reduce="final")  # default: the last tenth (here 1 episode)
    assert final["mean"][i] == serial.result("SARSA", 0.05, 0.5).steps[:, -1].mean()
    with pytest.raises(ValueError, match="reduce must be one of 'total', 'final'"):
        serial.summary("steps", reduce="mean")
    with pytest.raises(ValueError, match="name must be one of steps, reward"):
        serial.summary("speed")


def test_plot_has_labelled_axes_and_a_line_per_agent_and_other_parameter(serial):
    import matplotlib.pyplot as plt

    ax = serial.plot("steps", against="explore.epsilon")
    assert ax.get_xlabel() == "explore.epsilon"
    assert ax.get_ylabel() == "total steps per run (mean)"
    assert "no band: 3 runs are too few" in ax.get_title()  # the fixture's 3 runs
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["Q, alpha = 0.1", "Q, alpha = 0.5", "SARSA, alpha = 0.1", "SARSA, alpha = 0.5"]
    x, y = ax.get_lines()[0].get_data()
    np.testing.assert_array_equal(x, [0.05, 0.2])
    means = serial.summary("steps")["mean"]
    np.testing.assert_array_equal(y, [means[0], means[2]])  # Q at alpha 0.1, epsilon 0.05 then 0.2
    assert len(ax.collections) == 0  # 3 runs: too few for a band (the title says so)
    plt.close(ax.figure)
    with pytest.raises(ValueError, match="against must name the grid parameter"):
        serial.plot("steps")  # two numeric parameters: which one?
    with pytest.raises(ValueError, match="against must be one of the grid names"):
        serial.plot("steps", against="lam")


def test_to_pandas_is_the_table(serial):
    pd = pytest.importorskip("pandas", reason="pandas is not installed (not a dependency)")
    frame = serial.to_pandas()
    assert list(frame.columns) == list(serial.table)
    np.testing.assert_array_equal(frame["reward"].to_numpy(), serial.table["reward"])
    assert isinstance(frame, pd.DataFrame)


# -- refusals ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("grid", "error", "message"),
    [
        (
            {"epsilon": [0.1]},
            ValueError,
            r"Q has no grid name 'epsilon'; its valid names are: alpha, .*explore\.epsilon",
        ),
        ({"explore__epsilon": [0.1]}, ValueError, r"spelled with a dot, e\.g\. 'explore\.epsilon'"),
        ({"explore.T": [1.0]}, ValueError, r"EpsilonGreedy has no parameter 'T'; its valid grid names are: .*"),
        ({"alpha.x": [1.0]}, ValueError, r"Q has no grid name 'alpha\.x'"),
        ({"explore.epsilon": [0.1, 2.0]}, ValueError, r"Q at grid point \{'explore\.epsilon': 2\.0\}: epsilon must be"),
        ({"alpha": "0.1"}, TypeError, r"grid\['alpha'\] must be a list or tuple of values"),
        ({"alpha": []}, ValueError, r"grid\['alpha'\] has no values"),
        ({"alpha": [0.1, 0.1]}, ValueError, r"grid\['alpha'\] lists 0\.1 twice"),
        ({"alpha": np.zeros((2, 2))}, ValueError, r"1-D list of values"),
        ({}, TypeError, r"grid must be a non-empty dict"),
        ({1: [0.1]}, TypeError, r"grid names must be strings"),
    ],
)
def test_bad_grids_are_refused_before_anything_runs(grid, error, message):
    executor = Serial()
    with pytest.raises(error, match=message):
        rl.sweep(CLIFF, {"Q": AGENTS["Q"]}, grid=grid, episodes=2, executor=executor)
    assert executor.submitted == 0


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="episodes"):
        rl.sweep(CLIFF, AGENTS, grid=GRID, episodes=0, executor=Serial())
    with pytest.raises(TypeError, match="executor must be a concurrent.futures.Executor"):
        rl.sweep(CLIFF, AGENTS, grid=GRID, episodes=2, executor="dask")
    with pytest.raises(TypeError, match="agents must be a non-empty dict"):
        rl.sweep(CLIFF, AGENTS["Q"], grid=GRID, episodes=2)
    with pytest.raises(TypeError, match="world must be a GridWorld or an MDP"):
        rl.sweep("sutton-cliff", AGENTS, grid=GRID, episodes=2)
    with pytest.raises(TypeError, match="progress must be True, False or None"):
        rl.sweep(CLIFF, AGENTS, grid=GRID, episodes=2, executor=Serial(), progress="yes")


def test_numpy_values_and_lookups():
    res = rl.sweep(CLIFF, {"Q": AGENTS["Q"]}, grid={"alpha": np.array([0.25, 0.5])}, episodes=2, executor=Serial())
    assert res.points == [(0.25,), (0.5,)]
    assert res.result("Q", np.float64(0.5)) is res.results[("Q", (0.5,))]
    with pytest.raises(KeyError, match="no result for 'Q' at {'alpha': 0.3}"):
        res.result("Q", 0.3)


class Stalled(Executor):
    """An executor whose tasks never start: every future stays pending until cancelled."""

    def __init__(self, n_points=None):
        self.futures = []
        self.n_points, self.all_submitted = n_points, threading.Event()

    def submit(self, fn, /, *args, **kwargs):
        self.futures.append(Future())
        if len(self.futures) == self.n_points:
            self.all_submitted.set()
        return self.futures[-1]


@pytest.mark.parametrize("stop", [_thread.interrupt_main, STOP_REQUESTED.set], ids=["ctrl-c", "stop-button"])
def test_a_stop_cancels_the_points_not_started(stop, sigint_raises):
    """Ctrl-C (or the Simulator's Stop button) raises KeyboardInterrupt and cancels every pending point."""
    executor = Stalled(n_points=8)

    def stop_once_waiting():  # a first call in a fresh process may take a while before it submits
        executor.all_submitted.wait(60)
        time.sleep(0.3)  # and then sits waiting for its points
        stop()

    timer = threading.Thread(target=stop_once_waiting)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            rl.sweep(CLIFF, AGENTS, grid=GRID, episodes=2, executor=executor)
    finally:
        timer.join()
        STOP_REQUESTED.clear()
    assert len(executor.futures) == 8 and all(f.cancelled() for f in executor.futures)


def test_default_pool_refuses_a_part_defined_in_main(monkeypatch):
    """A spawned process cannot import a class from a notebook: refused up front, with the way out."""
    monkeypatch.setattr(rl.EpsilonGreedy, "__module__", "__main__")
    with pytest.raises(TypeError, match=r"Q: EpsilonGreedy is defined in __main__.*ThreadPoolExecutor"):
        rl.sweep(CLIFF, {"Q": AGENTS["Q"]}, grid={"alpha": [0.1]}, episodes=2)


def test_backend_numba_refuses_a_part_without_kernel_before_anything_runs():
    from toy_parts import Coin  # a reference-only strategy of the conformance suite

    executor = Serial()
    agent = AGENTS["Q"].replace(explore=Coin())
    with pytest.raises(ValueError, match="Coin has no numba kernel"):
        rl.sweep(CLIFF, {"Q": agent}, grid={"alpha": [0.1]}, episodes=2, backend="numba", executor=executor)
    assert executor.submitted == 0


FORK_SCRIPT = """
import multiprocessing, sys
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
import numpy as np
import rlbook as rl

world = rl.problems.load("sutton-cliff")
agent = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
rl.run(world, agent, episodes=5, runs=2, seed=0)       # the worker threads now exist in this process
grid = {"alpha": [0.2, 0.5]}
with ThreadPoolExecutor(2) as pool:
    threads = rl.sweep(world, {"Q": agent}, grid=grid, episodes=20, runs=3, seed=1, executor=pool)
with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork")) as pool:
    forked = rl.sweep(world, {"Q": agent}, grid=grid, episodes=20, runs=3, seed=1, executor=pool)
for alpha in grid["alpha"]:
    a, b = threads.result("Q", alpha), forked.result("Q", alpha)
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.Q, b.Q), alpha
print("same numbers")
"""


@pytest.mark.skipif(not hasattr(os, "fork"), reason="no fork on this platform")
def test_a_fork_started_pool_after_a_run_gives_the_thread_pools_numbers(tmp_path):
    """Forked children have none of the parent's worker threads: they must make their own, not
    queue work for threads that do not exist (this used to hang). Run apart, with a time limit."""
    import subprocess
    import sys

    script = tmp_path / "fork_sweep.py"
    script.write_text(FORK_SCRIPT)
    done = subprocess.run(
        [sys.executable, str(script)],
        capture_output=True,
        text=True,
        timeout=300,
        env=os.environ | {"RLBOOK_PROGRESS": "0"},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "same numbers"
