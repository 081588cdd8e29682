"""Registering a part is all it takes (DESIGN.md principle 8), and the registry refuses what it
cannot run: a part without a kernel on numba, an unregistered part, a kernel name that does not
exist. Also the extra-records channel end to end, with the toy learner of ``toy_parts.py``."""

import numpy as np
import pytest
import toy_parts

import rlbook as rl
from rlbook.parts import registered


def test_toy_parts_are_registered_and_run_on_numba_by_default():
    names = [e.name for e in registered()]
    assert {"VisitQ", "LeastTried", "Coin", "Sarsa", "QLearning", "EpsilonGreedy"} <= set(names)
    world = rl.problems.load("sutton-cliff", max_steps=500)
    agent = toy_parts.VisitQ(beta=0.7, gamma=1.0, explore=toy_parts.LeastTried())
    res = rl.run(world, agent, episodes=10, runs=3, seed=4)
    assert res.backend == "numba"
    ref = rl.run(world, agent, episodes=10, runs=3, seed=4, backend="reference")
    assert ref.backend == "reference"
    np.testing.assert_array_equal(res.Q, ref.Q)
    np.testing.assert_array_equal(res.episode_records["max_delta"], ref.episode_records["max_delta"])
    # VisitQ updates once a step, terminal steps included.
    np.testing.assert_array_equal(res.updates, res.steps)


def test_a_part_without_kernel_runs_on_the_reference_only():
    world = rl.problems.load("sutton-cliff", max_steps=200)
    agent = rl.QLearning(explore=toy_parts.Coin(0.3))
    res = rl.run(world, agent, episodes=3, seed=0)  # backend="auto"
    assert res.backend == "reference" and res.steps.sum() > 0
    with pytest.raises(ValueError, match=r"Coin has no numba kernel; run it with backend='reference'"):
        rl.run(world, agent, episodes=3, backend="numba")
    with pytest.raises(ValueError, match="Coin has no numba kernel"):
        rl.compare(world, {"fine": rl.QLearning(), "coin": agent}, episodes=3, backend="numba")


def test_unregistered_parts_and_bad_registrations_are_refused():
    class Mine(rl.Strategy):
        pass

    with pytest.raises(TypeError, match=r"Mine is not registered: decorate the class with @rl.register"):
        rl.run(rl.problems.load("sutton-cliff"), rl.QLearning(explore=Mine()), episodes=1)

    def my_select(explore, Q, s, rng, ctx):
        return 0

    with pytest.raises(ImportError, match=r"rlbook.fast.explore defines no kernel named 'no_such_kernel'"):
        rl.register(select=my_select, kernel="rlbook.fast.explore:no_such_kernel")(type("Typo", (rl.Strategy,), {}))
    with pytest.raises(TypeError, match="lives outside rlbook"):
        rl.register(select=my_select, kernel="my_select")(type("Outside", (rl.Strategy,), {}))
    with pytest.raises(TypeError, match=r"needs select .*missing \['select'\]"):
        rl.register(episode=my_select)(type("Wrong", (rl.Strategy,), {}))
    with pytest.raises(TypeError, match="takes a Learner or Strategy subclass"):
        rl.register(select=my_select)(int)


def test_a_subclass_of_a_registered_part_inherits_its_registration():
    class MySarsa(rl.Sarsa):
        """SARSA under another name."""

    class MyGreedy(rl.EpsilonGreedy):
        pass

    world = rl.problems.load("sutton-cliff", max_steps=300)
    mine = MySarsa(alpha=0.4, explore=MyGreedy(0.2))
    theirs = rl.Sarsa(alpha=0.4, explore=rl.EpsilonGreedy(0.2))
    for backend in ("reference", "numba"):
        a = rl.run(world, mine, episodes=8, runs=2, seed=5, backend=backend, progress=False)
        b = rl.run(world, theirs, episodes=8, runs=2, seed=5, backend=backend, progress=False)
        np.testing.assert_array_equal(a.Q, b.Q)
        np.testing.assert_array_equal(a.steps, b.steps)
    assert "MySarsa" not in [e.name for e in registered()]  # inherited, not registered twice


def test_a_one_step_learner_is_a_target_and_its_twin():
    """toy_parts.MixedTarget gives only a target (and its kernel); the shared episode does the
    rest, on both backends alike. Its first update from a Q table of zeros is hand-derivable:
    on the cliff a step costs -1 (or -100 into the cliff), so Q(start, a) = alpha * r exactly."""
    world = rl.problems.load("sutton-cliff", max_steps=200)
    agent = toy_parts.MixedTarget(alpha=0.5, gamma=0.9, explore=rl.EpsilonGreedy(0.1))
    ref = rl.run(world, agent, episodes=12, runs=2, seed=2, backend="reference", progress=False)
    fast = rl.run(world, agent, episodes=12, runs=2, seed=2, backend="numba", progress=False)
    np.testing.assert_array_equal(ref.Q, fast.Q)
    np.testing.assert_array_equal(ref.reward, fast.reward)
    one = rl.run(world, agent, episodes=1, runs=1, seed=2, max_steps=1, backend="reference", progress=False)
    moved = one.Q[0][one.Q[0] != 0]
    assert moved.tolist() in ([-0.5], [-50.0])


def test_extra_records_per_episode_and_per_step():
    world = rl.problems.load("sutton-cliff", max_steps=100)
    agent = toy_parts.VisitQ(explore=rl.EpsilonGreedy(0.2))
    plain = rl.run(world, agent, episodes=6, runs=2, seed=1)
    assert plain.step_records == {} and plain.episode_records["max_delta"].shape == (2, 6)
    assert np.all(plain.episode_records["max_delta"] > 0)
    full = rl.run(world, agent, episodes=6, runs=2, seed=1, step_records=True)
    for r in range(2):
        states = full.step_series("state", r)
        assert states.size == full.steps[r].sum()  # one entry per step
        assert states[0] == world.to_mdp().start.argmax()
    assert not full.step_series_cut("state").any()
    capped = rl.run(world, agent, episodes=6, runs=2, seed=1, step_records=10)
    assert capped.step_series("state", 0).size == 10 and capped.step_series_cut("state").all()
    np.testing.assert_array_equal(capped.step_series("state", 1), full.step_series("state", 1)[:10])
    # Every episode sees the run's global episode index, however the runs are spread over threads.
    spread = rl.run(world, agent, episodes=6, runs=3, seed=1, n_jobs=2)
    assert np.all(spread.episode_records["episode_index"] == np.arange(6))
    # The channel changes no other number.
    np.testing.assert_array_equal(full.Q, plain.Q)
    with pytest.raises(ValueError, match="no per-step series 'queue'"):
        full.step_series("queue")


def test_extra_records_are_saved_plotted_and_compared(tmp_path):
    world = rl.problems.load("sutton-cliff", max_steps=100)
    res = rl.run(world, toy_parts.VisitQ(), episodes=5, runs=2, seed=0, step_records=True)
    again = rl.RunResult.load(res.save(tmp_path / "r"))
    assert again == res
    np.testing.assert_array_equal(again.step_series("state", 1), res.step_series("state", 1))
    changed = rl.RunResult.load(res.save(tmp_path / "r"))
    changed.episode_records["max_delta"][0, 0] += 1.0
    assert changed != res
    assert res.mean("max_delta").shape == (5,)
    assert "updates" in res.curves() and "max_delta" in res.curves()


def test_the_signature_is_the_declaration():
    """help(), inspect and tab completion see the declared parameters, in order, with their defaults."""
    import inspect

    for entry in rl.registered("learner") + rl.registered("strategy"):
        part = entry.part
        sig = inspect.signature(part)
        assert list(sig.parameters) == list(part.param_specs()), part.__name__
        made = part()
        for name, p in sig.parameters.items():
            assert repr(p.default) == repr(getattr(made, name)), (part.__name__, name)
    assert str(inspect.signature(rl.EpsilonGreedy)).startswith("(epsilon=0.1")


# -- friendly refusals --------------------------------------------------------------------------------
def _alloc_target(learner, explore, Q, r, s2, a2, ctx):
    return r + learner.gamma * max(Q[s2])


def test_a_kernel_that_allocates_gets_a_short_message_that_says_what_to_change():
    from numba import njit

    from rlbook.agents.onestep import OneStepLearner, one_step_episode
    from rlbook.fast import onestep as fast_onestep

    @njit(inline="always")
    def allocating_target(learner, explore, Q, r, s2, a2, ctx):
        row = np.zeros(Q.shape[1])  # not allowed inside the run loop
        row[:] = Q[s2]
        return r + learner.gamma * row.max()

    @rl.register(
        episode=one_step_episode,
        target=_alloc_target,
        kernel={"episode": fast_onestep.one_step_episode, "target": allocating_target},
    )
    class Allocating(OneStepLearner):
        pass

    world = rl.problems.load("sutton-cliff")
    with pytest.raises(TypeError) as caught:
        rl.run(world, Allocating(), episodes=1, backend="numba", progress=False)
    message = str(caught.value)
    assert "Allocating allocates an array (at " in message and "test_registry.py, line" in message
    assert "ARRAYS and arrays(mdp)" in message and len(message.splitlines()) == 1
    assert "Only accept returning of array" in caught.value.numba_message


def test_a_kernel_dict_must_cover_every_registered_function():
    from rlbook.agents.onestep import OneStepLearner, one_step_episode
    from rlbook.fast import onestep as fast_onestep

    with pytest.raises(TypeError, match=r"kernel= gives no kernel for 'target'"):
        rl.register(episode=one_step_episode, target=_alloc_target, kernel={"episode": fast_onestep.one_step_episode})(
            type("HalfKernel", (OneStepLearner,), {})
        )


def test_a_learner_refuses_a_strategy_without_the_role_it_needs():
    world = rl.problems.load("sutton-cliff")
    with pytest.raises(TypeError, match=r"ExpectedSarsa needs its strategy's policy .* LeastTried does not register"):
        rl.run(world, rl.ExpectedSarsa(explore=toy_parts.LeastTried()), episodes=1, progress=False)
    partners = {c.partner for c in rl.testing.checks_for(rl.ExpectedSarsa, [toy_parts.LeastTried, rl.Greedy])}
    assert partners == {None, rl.Greedy}
