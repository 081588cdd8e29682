"""One suite for every registered part (DESIGN.md principle 8), as scikit-learn's
``parametrize_with_checks`` runs one suite on every estimator.

For every registered learner, with every registered strategy that has a kernel: both backends give
identical records, extra records, Q tables and final random-stream states on several worlds,
seeds and parameters; terminal values stay 0; run r's numbers do not depend on how many runs were
asked for or how runs were spread over worker threads. For every part: the documented number of
draws, errors naming bad parameters, and repr round trips. The toy parts of ``tests/toy_parts.py``
are registered too, so they are tested here like the built-in ones.
"""

import math

import numpy as np
import pytest
import toy_parts  # noqa: F401 - registers the toy parts
from helpers import random_mdp

import rlbook as rl
from rlbook.agents import loop as reference_loop
from rlbook.parts import PartParam, registered
from rlbook.run import new_records, seed_streams
from rlbook.workers import new_control

LEARNERS = [e.part for e in registered("learner")]
STRATEGIES = [e.part for e in registered("strategy")]
KERNEL_STRATEGIES = [e.part for e in registered("strategy") if e.has_kernel]
NAMESPACE = {**vars(rl), **vars(toy_parts)}


def variants(cls):
    """Two parameter sets of a part: its defaults, and every numeric parameter moved inside its range."""
    other = {}
    for name, p in cls.param_specs().items():
        if isinstance(p, rl.Real):
            lo = p.low if p.low is not None else -1.0
            hi = p.high if p.high is not None else lo + 2.0
            value = lo + 0.37 * (hi - lo)
            other[name] = value if value != p.default else lo + 0.61 * (hi - lo)
        elif isinstance(p, rl.Int):
            other[name] = (p.low or 0) + 1
        elif isinstance(p, rl.Choice):
            other[name] = p.choices[-1]
    return [{}, other]


def make(learner_cls, strategy_cls, which=0, **extra):
    strategy = strategy_cls(**variants(strategy_cls)[which])
    return learner_cls(**(variants(learner_cls)[which] | extra), explore=strategy)


WORLDS = {
    "cliff": lambda: rl.problems.load("sutton-cliff", max_steps=300),
    "maze-slip": lambda: rl.problems.load("maze-15x15", max_steps=300),
    "random-mdp": lambda: random_mdp(4),
}


def both_backends(world, agent, episodes, runs, seed, step_cap=0):
    """Run the reference loop and the kernel on the same inputs; return both (records, Q, streams)."""
    from rlbook.fast import loop as fast_loop

    mdp = world.to_mdp()
    out = {}
    for backend in ("reference", "numba"):
        tables = mdp.tables(as_lists=backend == "reference")
        streams = seed_streams(seed, runs)
        Q = np.empty((runs, mdp.n_states, mdp.n_actions))
        Q[:] = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
        records = new_records(runs, episodes, agent, step_cap)
        lw, ew = agent.workspace(mdp), agent.explore.workspace(mdp)
        ew_now = agent.explore.workspace(mdp)
        if backend == "numba":
            from rlbook.fast.explore import for_kernel

            ew, ew_now = for_kernel(ew), for_kernel(ew_now)
        control = new_control(1)
        args = (tables, agent.workspace(mdp), lw, ew_now, ew, Q, streams, records, control, 0)
        if backend == "reference":
            # The reference loop gives its Generators back through a hook: record their final states.
            finals = {}
            original = reference_loop.generator

            def tracked(state, _finals=finals, original=original):
                g = original(state)
                _finals[len(_finals)] = g
                return g

            reference_loop.generator = tracked
            try:
                reference_loop.run_runs(*args)
            finally:
                reference_loop.generator = original
            for r, g in finals.items():
                st = g.bit_generator.state["state"]
                mask = (1 << 64) - 1
                streams[r] = (st["state"] & mask, st["state"] >> 64, st["inc"] & mask, st["inc"] >> 64)
        else:
            from rlbook.run import _uses_outside_kernels

            kernel = (
                fast_loop.run_runs_uncached if _uses_outside_kernels(agent) else fast_loop.run_runs_for(type(agent))
            )
            kernel(*args)
        out[backend] = (records, Q, streams)
    return out


@pytest.mark.parametrize("world_name", list(WORLDS))
@pytest.mark.parametrize("strategy_cls", KERNEL_STRATEGIES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("learner_cls", LEARNERS, ids=lambda c: c.__name__)
def test_backends_identical(learner_cls, strategy_cls, world_name):
    world = WORLDS[world_name]()
    cases = [(make(learner_cls, strategy_cls, which, q0=0.5 * which), seed) for which, seed in ((0, 0), (1, 7))]
    trace = learner_cls.param_specs().get("trace")
    if trace is not None:  # every trace rule the learner takes
        cases += [
            (make(learner_cls, strategy_cls, 1, trace=rule), 3)
            for rule in trace.choices
            if rule != "accumulating" or learner_cls.param_specs()["trace"].__class__ is rl.Choice
        ]
    for agent, seed in cases:
        got = both_backends(world, agent, episodes=6, runs=2, seed=seed, step_cap=50)
        (rec_a, Q_a, st_a), (rec_b, Q_b, st_b) = got["reference"], got["numba"]
        for field in rec_a._fields:
            if field != "cpu_time":
                np.testing.assert_array_equal(getattr(rec_a, field), getattr(rec_b, field), err_msg=field)
        np.testing.assert_array_equal(Q_a, Q_b)
        np.testing.assert_array_equal(st_a, st_b, err_msg="the backends drew different numbers of draws")
        assert rec_a.steps.sum() > 0
        # The public call gives the same numbers as the loops called directly.
        res = rl.run(world, agent, episodes=6, runs=2, seed=seed, backend="numba", step_records=50)
        np.testing.assert_array_equal(res.Q, Q_a)
        np.testing.assert_array_equal(res.steps, rec_a.steps)


class CountingGenerator:
    """Wraps a Generator and counts its random() draws."""

    def __init__(self, generator):
        self.generator, self.count = generator, 0

    def random(self):
        self.count += 1
        return self.generator.random()


@pytest.mark.parametrize("learner_cls", LEARNERS, ids=lambda c: c.__name__)
def test_learner_draws_one_select_per_step(learner_cls, monkeypatch):
    # On a deterministic world with one start state, every draw is the strategy's: with
    # LeastTried (exactly one draw a select) a one-step learner draws once per step.
    world = rl.problems.load("sutton-cliff", max_steps=200)
    counters = []

    def counting(state, original=reference_loop.generator):
        counters.append(CountingGenerator(original(state)))
        return counters[-1]

    monkeypatch.setattr(reference_loop, "generator", counting)
    agent = learner_cls(explore=toy_parts.LeastTried())
    res = rl.run(world, agent, episodes=5, runs=2, seed=3, backend="reference")
    expected = [learner_cls.expected_draws(res.steps[r], res.truncated[r], res.updates[r]) for r in range(2)]
    assert [c.count for c in counters] == expected


@pytest.mark.parametrize("strategy_cls", STRATEGIES, ids=lambda c: c.__name__)
def test_strategy_draws_as_documented(strategy_cls):
    rng = np.random.default_rng(0)
    for params in variants(strategy_cls):
        strategy = strategy_cls(**params)
        seen = set()
        for _ in range(300):
            Q = rng.permutation(6).astype(float)[None, :].repeat(3, axis=0)  # no ties
            counter = CountingGenerator(np.random.default_rng(int(rng.integers(1 << 30))))
            a = strategy.select(Q, 1, counter)
            assert 0 <= a < 6
            seen.add(counter.count)
        assert seen <= set(strategy_cls.DRAWS), (params, seen)


@pytest.mark.parametrize("strategy_cls", KERNEL_STRATEGIES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("learner_cls", LEARNERS, ids=lambda c: c.__name__)
def test_terminal_values_stay_zero(learner_cls, strategy_cls):
    world = rl.problems.load("maze-15x15", max_steps=300)
    mdp = world.to_mdp()
    res = rl.run(world, make(learner_cls, strategy_cls, q0=1.0), episodes=5, runs=2, seed=1)
    assert np.all(res.Q[:, mdp.terminal] == 0.0)
    # q0 = 1 everywhere else: the learner moved some of those values (so the terminal ones had the chance to move too)
    assert np.any(res.Q[:, ~mdp.terminal] != 1.0)


@pytest.mark.parametrize("strategy_cls", KERNEL_STRATEGIES, ids=lambda c: c.__name__)
@pytest.mark.parametrize("learner_cls", LEARNERS, ids=lambda c: c.__name__)
def test_runs_do_not_depend_on_run_count_or_threads(learner_cls, strategy_cls):
    world = rl.problems.load("sutton-cliff", max_steps=300)
    agent = make(learner_cls, strategy_cls)
    five = rl.run(world, agent, episodes=8, runs=5, seed=2, backend="numba")
    one = rl.run(world, agent, episodes=8, runs=1, seed=2, backend="numba")
    np.testing.assert_array_equal(one.steps[0], five.steps[0])
    np.testing.assert_array_equal(one.Q[0], five.Q[0])
    for n_jobs in (2, 3):
        spread = rl.run(world, agent, episodes=8, runs=5, seed=2, backend="numba", n_jobs=n_jobs)
        for field in ("steps", "reward", "updates", "truncated", "Q"):
            np.testing.assert_array_equal(getattr(spread, field), getattr(five, field), err_msg=field)
        for name in five.episode_records:
            np.testing.assert_array_equal(spread.episode_records[name], five.episode_records[name])


@pytest.mark.parametrize("cls", LEARNERS + STRATEGIES, ids=lambda c: c.__name__)
def test_bad_parameters_are_refused_by_name(cls):
    for name, spec in cls.param_specs().items():
        for bad in spec.bad_values():
            with pytest.raises((ValueError, TypeError), match=name):
                cls(**{name: bad})
            part = cls()
            with pytest.raises((ValueError, TypeError), match=name):
                setattr(part, name, bad)
    with pytest.raises(TypeError, match="has no parameter 'no_such_parameter'"):
        cls(no_such_parameter=1)


@pytest.mark.parametrize("cls", LEARNERS + STRATEGIES, ids=lambda c: c.__name__)
def test_repr_round_trip(cls):
    for params in variants(cls):
        part = cls(**params)
        again = eval(repr(part), NAMESPACE)
        assert again == part and hash(again) == hash(part)
        assert list(part.get_params()) == list(cls.param_specs())
        if params:
            assert part != cls()
        assert part.replace() == part
        for name, spec in cls.param_specs().items():
            if isinstance(spec, PartParam):
                continue
            value = getattr(part, name)
            assert value is None or isinstance(value, (int, float, str)), (name, value)
            assert not (isinstance(value, float) and math.isnan(value))
