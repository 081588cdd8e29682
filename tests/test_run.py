"""The runner: per-run seeds, threads, truncation, records, files, and refusal of bad input."""

import math

import numpy as np
import pytest
from helpers import random_mdp

import rlbook as rl

FIELDS = ("steps", "reward", "updates", "truncated", "Q")


@pytest.fixture(scope="module")
def cliff():
    return rl.problems.load("sutton-cliff")


def test_run_r_does_not_depend_on_number_of_runs(cliff):
    agent = rl.Sarsa(alpha=0.5, explore=rl.EpsilonGreedy(0.1))
    three = rl.run(cliff, agent, episodes=40, runs=3, seed=5)
    seven = rl.run(cliff, agent, episodes=40, runs=7, seed=5)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(three, f), getattr(seven, f)[:3])
    # ... and different runs really differ.
    assert not np.array_equal(seven.steps[0], seven.steps[1])


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_threads_give_identical_results(cliff, backend):
    agent = rl.QLearning(alpha=0.5, explore=rl.EpsilonGreedy(0.2))
    serial = rl.run(cliff, agent, episodes=30, runs=4, seed=9, backend=backend)
    threaded = rl.run(cliff, agent, episodes=30, runs=4, seed=9, backend=backend, n_jobs=-1)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(serial, f), getattr(threaded, f))


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_episodes_stop_at_max_steps(backend):
    # A wall-hugging world where the goal can never be reached by a uniform agent in 50 steps.
    text = "S.........\n##########\n.........G"
    world = rl.GridWorld.from_text(text.replace("##########", "#########."), max_steps=50)
    res = rl.run(world, rl.Sarsa(explore=rl.Uniform()), episodes=20, runs=2, seed=0, backend=backend)
    assert res.truncated.any()
    assert np.all(res.steps[res.truncated] == 50)
    assert np.all(res.steps[~res.truncated] <= 50)
    # max_steps given to run overrides the world's bound.
    res = rl.run(world, rl.Sarsa(explore=rl.Uniform()), episodes=5, seed=0, backend=backend, max_steps=7)
    assert res.steps.max() == 7 and res.truncated.all()


def test_records_shapes_and_costs(cliff):
    res = rl.run(cliff, rl.QLearning(), episodes=25, runs=3, seed=0)
    assert res.steps.shape == res.reward.shape == res.cpu_time.shape == res.updates.shape == (3, 25)
    assert res.Q.shape == (3, 48, 4)
    assert np.all(res.updates == res.steps)  # one-step learners: one update per step
    assert np.all(res.cpu_time > 0) and np.all(np.isfinite(res.cpu_time))
    assert res.mean("steps").shape == (25,)
    np.testing.assert_allclose(res.mean("reward", cumulative=True)[-1], res.reward.sum(axis=1).mean())


def test_compare_uses_common_seeds(cliff):
    agent = rl.QLearning(alpha=0.5)
    cmp = rl.compare(cliff, {"a": agent, "b": rl.QLearning(alpha=0.5)}, episodes=20, runs=2, seed=4)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(cmp["a"], f), getattr(cmp["b"], f))
    assert cmp.names() == ["a", "b"]
    with pytest.raises(KeyError, match="'c'"):
        cmp["c"]


def test_save_load_round_trips_exactly(tmp_path, cliff):
    res = rl.run(cliff, rl.Sarsa(alpha=0.3, gamma=0.99), episodes=15, runs=2, seed=8)
    path = res.save(tmp_path / "sarsa")
    assert path.suffix == ".npz"
    back = rl.RunResult.load(path)
    assert back == res
    for f in FIELDS + ("cpu_time",):
        assert getattr(back, f).dtype == getattr(res, f).dtype
    cmp = rl.compare(cliff, {"SARSA": rl.Sarsa(), "Q": rl.QLearning()}, episodes=10, runs=2, seed=1)
    cmp.save(tmp_path / "cmp.npz")
    back = rl.Comparison.load(tmp_path / "cmp.npz")
    assert back == cmp and back.names() == ["SARSA", "Q"]
    with pytest.raises(ValueError, match="Comparison"):
        rl.RunResult.load(tmp_path / "cmp.npz")


@pytest.mark.parametrize(
    "make, kwargs, match",
    [
        (rl.Sarsa, {"alpha": 0.0}, r"alpha must be in \(0, 1\], got 0.0"),
        (rl.Sarsa, {"alpha": 1.5}, r"alpha .*1.5"),
        (rl.QLearning, {"alpha": math.nan}, r"alpha .*nan"),
        (rl.QLearning, {"alpha": "0.5"}, r"alpha must be a real number"),
        (rl.Sarsa, {"gamma": -0.1}, r"gamma must be in \[0, 1\], got -0.1"),
        (rl.Sarsa, {"gamma": 1.01}, r"gamma .*1.01"),
        (rl.Sarsa, {"q0": math.inf}, r"q0"),
        (rl.Sarsa, {"explore": rl.EpsilonGreedy}, r"explore must be a strategy instance"),
        (rl.Sarsa, {"explore": 0.1}, r"explore must be an exploration strategy"),
        (rl.EpsilonGreedy, {"epsilon": 1.5}, r"epsilon must be in \[0, 1\], got 1.5"),
        (rl.EpsilonGreedy, {"epsilon": -0.01}, r"epsilon"),
        (rl.EpsilonGreedy, {"epsilon": math.nan}, r"epsilon .*nan"),
    ],
)
def test_constructors_refuse_bad_values(make, kwargs, match):
    with pytest.raises((ValueError, TypeError), match=match):
        make(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"episodes": 0}, r"episodes must be an integer in \[1, inf\], got 0"),
        ({"episodes": 2.5}, r"episodes must be an integer"),
        ({"runs": 0}, r"runs must be an integer in \[1, inf\], got 0"),
        ({"seed": -1}, r"seed .*-1"),
        ({"backend": "cuda"}, r"backend must be one of 'auto', 'numba', 'reference', got 'cuda'"),
        ({"n_jobs": 0}, r"n_jobs"),
        ({"max_steps": 0}, r"max_steps .*0"),
    ],
)
def test_run_refuses_bad_values(cliff, kwargs, match):
    args = {"episodes": 5} | kwargs
    with pytest.raises((ValueError, TypeError), match=match):
        rl.run(cliff, rl.QLearning(), **args)


def test_run_refuses_bad_world_and_agents(cliff):
    with pytest.raises(TypeError, match="world must be"):
        rl.run("sutton-cliff", rl.QLearning(), episodes=5)
    with pytest.raises(TypeError, match="agent must be"):
        rl.run(cliff, rl.EpsilonGreedy(0.1), episodes=5)
    with pytest.raises(TypeError, match="agents must be a non-empty dict"):
        rl.compare(cliff, {}, episodes=5)
    with pytest.raises(TypeError, match=r"agents\['x'\] must be"):
        rl.compare(cliff, {"x": 3}, episodes=5)


def test_mdp_refuses_bad_tables():
    P = np.full((2, 1, 2), 0.5)
    with pytest.raises(ValueError, match=r"P\[0, 0, :\] must sum to 1"):
        rl.MDP(P * 0.9, np.zeros((2, 1, 2)))
    with pytest.raises(ValueError, match="P must have shape"):
        rl.MDP(np.ones((2, 1)), np.zeros((2, 1)))
    with pytest.raises(ValueError, match="R must contain only finite"):
        rl.MDP(P, np.full((2, 1, 2), np.nan))
    with pytest.raises(ValueError, match="terminal must have shape"):
        rl.MDP(P, np.zeros((2, 1)), terminal=np.array([True]))
    with pytest.raises(ValueError, match="start must put probability on at least one non-terminal"):
        rl.MDP(P, np.zeros((2, 1)), terminal=np.array([True, False]), start=0)


def test_dense_round_trip():
    mdp = random_mdp(3)
    P, R = mdp.dense()
    again = rl.MDP(P, R, terminal=mdp.terminal, start=mdp.start, max_steps=mdp.max_steps)
    np.testing.assert_allclose(again.dense()[0], P)
    np.testing.assert_allclose(again.expected_reward(), mdp.expected_reward())


def test_progress_bar_only_when_asked_or_long(cliff, capsys):
    rl.run(cliff, rl.QLearning(), episodes=20, progress=True)
    assert "ep" in capsys.readouterr().err
    rl.run(cliff, rl.QLearning(), episodes=20)  # quick: the default bar never appears
    assert capsys.readouterr().err == ""
    with pytest.raises(TypeError, match="progress must be True, False, None"):
        rl.run(cliff, rl.QLearning(), episodes=2, progress="yes")


@pytest.mark.parametrize("backend", ["reference", "numba"])
def test_progress_function_gets_the_episodes_done(cliff, backend):
    calls = []
    rl.run(cliff, rl.QLearning(), episodes=30, runs=3, backend=backend, progress=lambda d, t: calls.append((d, t)))
    assert calls and calls[-1] == (90, 90)  # it ends with every episode counted
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and {t for _, t in calls} == {90}
    if backend == "reference":  # one call per episode
        assert [d for d, _ in calls] == list(range(1, 91))

    # A progress function that raises stops the call with its error, the workers stopped first.
    def broken(done, total):
        raise RuntimeError("progress broke")

    with pytest.raises(RuntimeError, match="progress broke"):
        rl.run(cliff, rl.QLearning(), episodes=10**6, runs=2, backend=backend, n_jobs=2, progress=broken)
    assert rl.run(cliff, rl.QLearning(), episodes=3, backend=backend).episodes == 3
    calls.clear()
    rl.compare(
        cliff, {"a": rl.QLearning(), "b": rl.Sarsa()}, episodes=5, runs=2, progress=lambda d, t: calls.append((d, t))
    )
    assert calls[-1] == (20, 20)


def test_comparison_plots_the_update_count(cliff):
    # RunResult.curves() carries every per-episode record, so an updates panel is drawn from data.
    import matplotlib

    matplotlib.use("Agg")
    cmp = rl.compare(cliff, {"a": rl.QLearning(), "b": rl.Sarsa()}, episodes=5, runs=2, seed=0)
    fig = cmp.plot(panels=("updates", "cum_updates"))
    lines = fig.axes[0].get_lines()
    np.testing.assert_allclose(lines[0].get_ydata(), cmp["a"].mean("updates"))
    np.testing.assert_allclose(fig.axes[1].get_lines()[0].get_ydata(), cmp["a"].mean("updates", cumulative=True))
