"""Property-based tests (hypothesis): hostile input to every public door (issue 12, part 1).

The rules every test here checks: only a ValueError or TypeError may escape, and its message names
what was wrong; nothing crashes or hangs (runs are tiny, ``max_steps`` small); no accepted run has
NaN or inf in its Q table or records; a run that truly diverges stops with ``rl.DivergenceError``
naming the learner's parameters, identically on both backends.

Profiles (tests/conftest.py): 25 examples a test, derandomized, in ``make test``;
``RLBOOK_FUZZ=long`` runs 1000 a test with fresh random draws.
"""

from __future__ import annotations

import math
import warnings
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

pytest.importorskip("hypothesis")
from hypothesis import assume, event, given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import rlbook as rl  # noqa: E402
from rlbook import explore as ref_explore  # noqa: E402
from rlbook.agents.loop import generator  # noqa: E402
from rlbook.parts import Bool, Choice, Int, PartParam, Real  # noqa: E402
from rlbook.run import seed_streams  # noqa: E402
from rlbook.scale import numba_available  # noqa: E402
from rlbook.worlds.rewards import PRESETS  # noqa: E402

ENTRIES = rl.registered()
LEARNERS = [e.part for e in ENTRIES if e.role == "learner"]
STRATEGIES = [e.part for e in ENTRIES if e.role == "strategy"]
PARAMS = [(e.part, name) for e in ENTRIES for name in e.part.param_specs()]
needs_numba = pytest.mark.skipif(not numba_available(), reason="numba is not installed")


def refused(call, *names):
    """Call ``call()``; if it refuses, it must be with a ValueError or TypeError naming one of
    ``names``. Returns the result, or None when refused."""
    try:
        result = call()
    except (ValueError, TypeError) as error:
        event(f"refused: {type(error).__name__}")
        message = str(error)
        assert any(name in message for name in names), f"{type(error).__name__} names none of {names}: {message}"
        return None
    event("accepted")
    return result


# -- hostile values ---------------------------------------------------------------------------------
WEIRD = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -0.0, 10**30, -(10**30), 2**63]),
    st.integers(-(10**6), 10**6),
    st.booleans(),
    st.none(),
    st.text(max_size=4),
    st.lists(st.integers(0, 3), max_size=3),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    st.sampled_from([np.float64("nan"), np.float32(0.5), np.int64(3), np.bool_(True), np.array([1.0, 2.0])]),
    st.sampled_from([object(), {}, {"a": 1}, (1, 2), b"0.5"]),
)


def mostly(valid, bad=WEIRD):
    """Nine valid draws in ten, so that a call with several arguments still gets through often."""
    return st.integers(0, 9).flatmap(lambda k: bad if k == 0 else valid)


def inside(param):
    """Values a parameter's declaration accepts."""
    if isinstance(param, Real):
        lo = -1e12 if param.low is None else param.low
        hi = 1e12 if param.high is None else param.high
        values = st.floats(lo, hi, exclude_min=param.low_open, exclude_max=param.high_open, allow_nan=False)
        return st.one_of(values, st.sampled_from(param.also)) if param.also else values
    if isinstance(param, Int):
        lo = -(10**6) if param.low is None else param.low
        hi = lo + 10**6 if param.high is None else param.high
        return st.integers(lo, hi)
    if isinstance(param, Bool):
        return st.booleans()
    if isinstance(param, Choice):
        return st.sampled_from([c for c in param.choices if _accepts(param, c)])
    if isinstance(param, PartParam):
        return st.sampled_from(STRATEGIES).map(lambda cls: cls())
    raise AssertionError(f"no strategy for {param!r}")


def _accepts(param, value) -> bool:
    try:
        param.check(value)
    except ValueError:
        return False
    return True


def boundary(param):
    """Values at and just past a parameter's range ends."""
    out = []
    for end in (getattr(param, "low", None), getattr(param, "high", None)):
        if end is not None:
            out += [end, math.nextafter(end, -math.inf), math.nextafter(end, math.inf), end - 1, end + 1]
    return st.sampled_from(out or [0])


def any_value(param):
    return st.one_of(inside(param), boundary(param), WEIRD, st.sampled_from(STRATEGIES))


def check_accepted(param, value):
    """What an accepted value must look like once stored."""
    if isinstance(param, Real):
        assert isinstance(value, float) and math.isfinite(value)
        if value not in param.also:
            assert param.low is None or value > param.low or (value == param.low and not param.low_open)
            assert param.high is None or value < param.high or (value == param.high and not param.high_open)
    elif isinstance(param, Int) and value is not None:
        assert type(value) is int
        assert (param.low is None or value >= param.low) and (param.high is None or value <= param.high)
        assert -(2**63) <= value < 2**63  # the kernels' int64
    elif isinstance(param, Bool):
        assert type(value) is bool
    elif isinstance(param, Choice):
        assert value in param.choices


# -- learners and strategies ----------------------------------------------------------------------
@pytest.mark.parametrize(("cls", "name"), PARAMS, ids=[f"{c.__name__}.{n}" for c, n in PARAMS])
@given(data=st.data())
def test_every_parameter_accepts_its_range_and_refuses_the_rest_by_name(cls, name, data):
    param = cls.param_specs()[name]
    value = data.draw(any_value(param), label=name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a refusal is an exception, never a warning
        part = refused(lambda: cls(**{name: value}), name)
    if part is None:
        return
    stored = getattr(part, name)
    check_accepted(param, stored)
    assert part.replace() == part and hash(part.replace()) == hash(part)
    # The repr evaluates back to an equal part (floats print exactly).
    namespace = {c.__name__: c for c in LEARNERS + STRATEGIES}
    assert eval(repr(part), namespace) == part  # noqa: S307 - our own repr
    # Assigning later is checked like the constructor.
    refused(lambda: setattr(part, name, data.draw(any_value(param), label="again")), name)
    check_accepted(param, getattr(part, name))


@pytest.mark.parametrize("cls", LEARNERS + STRATEGIES, ids=lambda c: c.__name__)
@given(data=st.data())
def test_constructors_refuse_unknown_and_extra_arguments_by_name(cls, data):
    names = list(cls.param_specs())
    key = data.draw(st.text(min_size=1, max_size=6).filter(lambda k: k not in names), label="key")
    refused(lambda: cls(**{key: 1}), repr(key))
    n = data.draw(st.integers(len(names) + 1, len(names) + 3), label="n")
    refused(lambda: cls(*([0.5] * n)), "positional")


def valid_strategy():
    return st.sampled_from(STRATEGIES).flatmap(
        lambda cls: st.fixed_dictionaries({n: inside(p) for n, p in cls.param_specs().items()}).map(
            lambda kw: cls(**kw)
        )
    )


def valid_learner(classes=None, explore=None):
    def build(cls):
        specs = {n: inside(p) for n, p in cls.param_specs().items() if n != "explore"}
        specs["explore"] = explore if explore is not None else valid_strategy()
        if "n_planning" in specs:  # keep planning cheap: runs stay tiny
            specs["n_planning"] = st.integers(cls.param_specs()["n_planning"].low, 5)
        return st.fixed_dictionaries(specs).map(lambda kw: cls(**kw))

    return st.sampled_from(classes or LEARNERS).flatmap(build)


# -- schedules ------------------------------------------------------------------------------------
unit = st.floats(0.0, 1.0)


@given(value=st.floats(0.0, 1e6), decay=st.floats(0.0, 1.0, exclude_min=True), floor=unit, k=st.integers(0, 10**9))
def test_annealed_stays_between_floor_and_value_and_never_grows(value, decay, floor, k):
    got = ref_explore.annealed(value, decay, floor, k)
    assert math.isfinite(got)
    assert got == value if decay == 1.0 else got >= floor
    assert got <= max(value, floor)
    assert ref_explore.annealed(value, decay, floor, k + 1) <= got


@needs_numba
@given(value=st.floats(0.0, 1e6), decay=st.floats(0.0, 1.0, exclude_min=True), floor=unit, k=st.integers(0, 10**9))
def test_annealed_is_bit_identical_on_both_backends(value, decay, floor, k):
    from rlbook.fast import explore as fast_explore

    assert fast_explore.annealed(value, decay, floor, k) == ref_explore.annealed(value, decay, floor, k)


@given(alpha=st.floats(0.0, 1.0, exclude_min=True), beta=st.sampled_from([0.0, 0.5, 0.75, 1.0]), n=st.integers(1, 50))
def test_annealed_step_size_shrinks_with_visits_and_stays_in_range(alpha, beta, n):
    from types import SimpleNamespace

    from rlbook.agents.core import step_size

    learner = SimpleNamespace(alpha=alpha, beta=beta, visits=np.zeros((1, 1)))
    sizes = [step_size(learner, 0, 0) for _ in range(n)]
    assert all(0.0 <= a <= alpha for a in sizes)  # (a subnormal alpha may round to 0)
    assert all(b <= a for a, b in zip(sizes, sizes[1:]))
    if beta == 0.0:
        assert sizes == [alpha] * n


HUGE_Q = st.lists(
    st.one_of(st.floats(-1e308, 1e308), st.sampled_from([1.7976931348623157e308, -1.7976931348623157e308, 0.0])),
    min_size=1,
    max_size=8,
)
TEMPERATURE = st.one_of(st.floats(5e-324, 1e308), st.sampled_from([5e-324, 1e-300, 1e300, 1.0]))


@given(q=HUGE_Q, T=TEMPERATURE, seed=st.integers(0, 2**32))
def test_boltzmann_never_overflows_and_picks_a_best_action_when_cold(q, T, seed):
    weights = np.zeros(len(q))
    a = ref_explore.boltzmann_action(q, T, weights, np.random.default_rng(seed))
    assert 0 <= a < len(q)
    assert np.all(np.isfinite(weights)) and weights.max() == 1.0  # the best action weighs exactly 1
    best = max(q)
    if all(x == best or (best - x) / T > 800 for x in q):  # every other weight underflows to 0: greedy
        assert q[a] == best


_FAST = {}


def _fast_boltzmann():
    """The numba ``boltzmann_action`` drawing from a run's stream, compiled once."""
    if not _FAST:
        from numba import njit

        from rlbook.fast import core as fast_core
        from rlbook.fast import explore as fast_explore

        @njit
        def fast_choice(q, T, weights, state):
            return fast_explore.boltzmann_action(q, T, weights, fast_core.stream_of(state))

        _FAST["boltzmann"] = fast_choice
    return _FAST["boltzmann"]


@needs_numba
@given(q=HUGE_Q, T=TEMPERATURE, seed=st.integers(0, 2**32))
def test_boltzmann_chooses_the_same_action_on_both_backends(q, T, seed):
    fast_choice = _fast_boltzmann()
    state = seed_streams(seed, 1)[0]
    ref = ref_explore.boltzmann_action(q, T, np.zeros(len(q)), generator(state.copy()))
    fast = fast_choice(np.array(q), T, np.zeros(len(q)), state.copy())
    assert ref == fast


@pytest.mark.parametrize("cls", [rl.Boltzmann, rl.MaxBoltzmann], ids=lambda c: c.__name__)
@given(q=HUGE_Q, T=TEMPERATURE, seed=st.integers(0, 2**32))
def test_boltzmann_select_by_hand_takes_any_finite_table(cls, q, T, seed):
    strategy = cls(T=T)
    a = strategy.select([q], 0, np.random.default_rng(seed), episode=seed % 1000)
    assert 0 <= a < len(q)


# -- the map parser and the GridWorld options ------------------------------------------------------
MAP_CHARS = ".#SGgoAC^>v<123"
WORLD_NAMES = ("text", "teleports", "continuing")


def random_map():
    """Random maps, mostly well formed, some malformed (ragged rows, stray characters, tabs)."""
    cells = st.sampled_from(list(MAP_CHARS) + ["x", " ", "\t", "é"])
    rect = st.integers(1, 5).flatmap(
        lambda cols: st.lists(
            st.text(st.sampled_from(list(MAP_CHARS)), min_size=cols, max_size=cols), min_size=1, max_size=5
        )
    )
    ragged = st.lists(st.text(cells, max_size=6), max_size=5)
    # Well-formed maps: a start top left, a goal bottom right, mostly free cells between.
    inner = st.sampled_from(list("....." + MAP_CHARS[1:]))
    solvable = st.tuples(st.integers(1, 5), st.integers(2, 5)).flatmap(
        lambda shape: st.lists(inner, min_size=shape[0] * shape[1], max_size=shape[0] * shape[1]).map(
            lambda cells: (
                ["S" + "".join(cells[r * shape[1] + 1 : (r + 1) * shape[1]]) for r in range(shape[0] - 1)]
                + ["".join(cells[(shape[0] - 1) * shape[1] : shape[0] * shape[1] - 1]) + "G"]
            )
        )
    )
    broken = st.one_of(rect.map("\n".join), rect, ragged.map("\n".join), ragged, st.text(max_size=20), WEIRD)
    return st.one_of(solvable.map("\n".join), solvable, broken)


def check_mdp(world):
    mdp = world.to_mdp()
    tables = mdp.tables()
    n = tables.n_outcomes
    for s in range(mdp.n_states):
        for a in range(mdp.n_actions):
            k = n[s, a]
            assert k >= 1
            prob = np.diff(np.concatenate([[0.0], tables.cum_prob[s, a, :k]]))
            assert np.all(prob >= 0) and abs(prob.sum() - 1.0) < 1e-9  # (a slip of 1e-90 rounds away)
            assert np.all((0 <= tables.next_state[s, a, :k]) & (tables.next_state[s, a, :k] < mdp.n_states))
            assert np.all(np.isfinite(tables.reward[s, a, :k]))
    return mdp


@given(text=random_map(), continuing=st.booleans())
def test_from_text_parses_any_map_or_names_what_is_wrong(text, continuing):
    flat = "".join(text) if isinstance(text, list) and all(isinstance(row, str) for row in text) else text
    teleports = {d: ((0, 0), 1.0) for d in "123" if isinstance(flat, str) and d in flat}
    world = refused(lambda: rl.GridWorld.from_text(text, continuing=continuing, teleports=teleports), *WORLD_NAMES)
    if world is not None:
        check_mdp(world)
        assert rl.GridWorld.from_text(world.text, continuing=continuing, teleports=teleports).text == world.text


BASE_MAP = """
S.1..
.#.o.
..C.^
>...G
"""
ROWS, COLS = 4, 5


def slip_vector():
    probs = st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5).filter(lambda v: sum(v) > 0)
    good = st.one_of(
        probs.map(lambda v: [x / sum(v) for x in v]), probs.map(lambda v: [100 * x / sum(v) for x in v]), st.none()
    )
    return mostly(
        good, st.one_of(st.lists(st.one_of(st.floats(allow_nan=True, allow_infinity=True), WEIRD), max_size=6), WEIRD)
    )


def option_values():
    cell = st.tuples(st.integers(-1, ROWS), st.integers(-1, COLS))
    return {
        "actions": mostly(st.sampled_from([4, 8, None])),
        "slip": slip_vector(),
        "rewards": mostly(
            st.one_of(
                st.sampled_from([None, *PRESETS]),
                st.dictionaries(
                    st.sampled_from(["step", "goal", "wall", "cliff", "gradient"]), st.floats(-1e6, 1e6), max_size=3
                ),
            ),
            st.one_of(
                st.dictionaries(st.sampled_from(["step", "nope"]), WEIRD, min_size=1, max_size=2),
                st.sampled_from(["nope"]),
                WEIRD,
            ),
        ),
        "topology": mostly(
            st.one_of(
                st.none(),
                st.lists(st.lists(st.floats(-5, 5), min_size=COLS, max_size=COLS), min_size=ROWS, max_size=ROWS),
                st.lists(
                    st.text(st.sampled_from(list("0123456789")), min_size=COLS, max_size=COLS),
                    min_size=ROWS,
                    max_size=ROWS,
                ).map("\n".join),
            ),
            st.one_of(
                st.lists(st.lists(st.floats(allow_nan=True), min_size=1, max_size=COLS), min_size=1, max_size=ROWS),
                st.text(st.sampled_from(list("0123456789 \n")), max_size=30),
                WEIRD,
            ),
        ),
        "max_gradient": mostly(st.one_of(st.none(), st.floats(0.0, 2.0))),
        "max_steps": mostly(st.integers(1, 100)),
        "name": mostly(st.one_of(st.none(), st.text(max_size=5))),
        "wind": mostly(
            st.one_of(
                st.none(),
                st.lists(st.integers(0, 4), min_size=COLS, max_size=COLS),
                st.text(st.sampled_from(list("0123")), min_size=COLS, max_size=COLS),
            ),
            st.one_of(
                st.lists(st.integers(-1, 4), min_size=COLS, max_size=COLS),
                st.text(st.sampled_from(list("0123x")), max_size=COLS + 1),
                st.lists(WEIRD, max_size=COLS + 1),
                WEIRD,
            ),
        ),
        "wind_noise": mostly(st.booleans()),
        "teleports": mostly(
            st.fixed_dictionaries({"1": st.tuples(cell, st.floats(-100, 100))}),
            st.one_of(
                st.fixed_dictionaries({"1": st.tuples(cell, WEIRD)}),
                st.dictionaries(st.one_of(st.text(max_size=2), st.integers(0, 10)), WEIRD, max_size=2),
                st.none(),
                WEIRD,
            ),
        ),
        "continuing": mostly(st.booleans()),
    }


@given(data=st.data())
def test_gridworld_options_are_accepted_or_refused_by_name(data):
    values = option_values()
    chosen = data.draw(st.sets(st.sampled_from(sorted(values)), max_size=4), label="options")
    options = {name: data.draw(values[name], label=name) for name in sorted(chosen)}
    event(f"{len(options)} options")
    options.setdefault("teleports", {"1": ((0, 4), 5.0)})
    names = [*options, "rewards.", "teleport", "text", "topology"]
    world = refused(lambda: rl.GridWorld(BASE_MAP, **options), *names)
    if world is not None:
        mdp = check_mdp(world)
        assert mdp.n_actions == (8 if world.heights is not None else world.n_actions)
        again = refused(lambda: world.replace(**{k: v for k, v in options.items() if k != "teleports"}), *names)
        assert again is not None and again.text == world.text


# -- generators -----------------------------------------------------------------------------------
@given(rows=mostly(st.integers(-2, 9)), cols=mostly(st.integers(-2, 9)), seed=st.integers(0, 99))
def test_generated_mazes_parse_or_the_sizes_are_refused_by_name(rows, cols, seed):
    for make, kw in (
        (rl.generators.random_maze, {"density": 0.3}),
        (rl.generators.perfect_maze, {"loops": 0.2}),
    ):
        text = refused(lambda make=make, kw=kw: make(rows, cols, seed=seed, **kw), "rows", "cols", "start", "goal")
        if text is not None:
            check_mdp(rl.GridWorld.from_text(text))


@given(
    rows=mostly(st.integers(0, 6)),
    cols=mostly(st.integers(0, 6)),
    levels=mostly(st.integers(1, 12)),
    smoothness=mostly(st.integers(-1, 4)),
    tries=mostly(st.integers(0, 5)),
    density=mostly(st.floats(0.0, 1.0)),
)
def test_generator_options_are_bounded_or_refused_by_name(rows, cols, levels, smoothness, tries, density):
    names = ("rows", "cols", "levels", "smoothness")
    z = refused(lambda: rl.generators.random_heights(rows, cols, seed=0, levels=levels, smoothness=smoothness), *names)
    if z is not None:
        assert z.shape == (rows, cols) and z.min() >= 0 and z.max() < levels
    names = ("rows", "cols", "tries", "density", "start", "goal")
    text = refused(lambda: rl.generators.random_maze(rows, cols, density=density, tries=tries, seed=0), *names)
    if text is not None:
        check_mdp(rl.GridWorld.from_text(text))


# -- run, compare, sweep ---------------------------------------------------------------------------
LOOPING = """
S....
.##..
.#...
....G
"""


def tiny_world():
    """Small worlds, among them a looping maze with step rewards (gamma = 1 must stay finite)."""
    return st.builds(
        lambda text, slip, rewards, max_steps: rl.GridWorld(text, slip=slip, rewards=rewards, max_steps=max_steps),
        st.sampled_from([LOOPING, "S.G", "S.o\n.CG", "SA.\n..G"]),
        st.sampled_from([None, [2, 10, 76, 10, 2]]),
        st.sampled_from([None, "sutton", {"step": -1.0, "wall": -1.0}, {"step": -1e6, "goal": 1e6}]),
        st.integers(1, 40),
    )


def assert_finite(result):
    for name in ("Q", "reward", "cpu_time"):
        assert np.all(np.isfinite(getattr(result, name))), name
    assert np.all(result.steps >= 1) and np.all(result.updates >= 0)
    for name, values in result.episode_records.items():
        assert np.all(np.isfinite(values)), name


def run_or_diverge(world, agent, **kw):
    """A run that is accepted is finite; one that diverges says so by name."""
    try:
        result = rl.run(world, agent, **kw)
    except rl.DivergenceError as error:
        event("diverged")
        assert repr(agent) in str(error) and "diverged in run" in str(error)
        return error
    assert_finite(result)
    return result


@given(world=tiny_world(), agent=valid_learner(), episodes=st.integers(1, 3), runs=st.integers(1, 2))
def test_any_valid_agent_runs_finite_or_stops_with_divergence_error(world, agent, episodes, runs):
    run_or_diverge(world, agent, episodes=episodes, runs=runs, seed=1, backend="reference")


# The numba fuzz keeps to the default strategy so each learner compiles once (the conformance
# suite already compiles every pair); the values are the fuzzed ones, which do not recompile.
@needs_numba
@given(world=tiny_world(), agent=valid_learner(explore=st.builds(rl.EpsilonGreedy, unit)), runs=st.integers(1, 2))
def test_both_backends_agree_on_fuzzed_agents_including_divergence(world, agent, runs):
    kw = dict(episodes=3, runs=runs, seed=2)
    ref = run_or_diverge(world, agent, backend="reference", **kw)
    fast = run_or_diverge(world, agent, backend="numba", n_jobs=2, **kw)
    assert type(ref) is type(fast)
    if isinstance(ref, rl.DivergenceError):
        assert str(ref) == str(fast)
    else:
        for name in ("steps", "reward", "updates", "truncated", "Q"):
            np.testing.assert_array_equal(getattr(ref, name), getattr(fast, name), err_msg=name)


RUN_NAMES = ("episodes", "runs", "seed", "backend", "n_jobs", "max_steps", "step_records", "progress", "world", "agent")


@given(
    episodes=mostly(st.integers(0, 3)),
    runs=mostly(st.integers(0, 2)),
    seed=mostly(st.integers(-1, 2**70)),
    backend=mostly(st.sampled_from(["auto", "reference", "numpy"])),
    max_steps=mostly(st.one_of(st.none(), st.integers(0, 20))),
    step_records=mostly(st.one_of(st.booleans(), st.integers(-1, 10))),
    progress=mostly(st.just(False)),
)
def test_run_refuses_bad_arguments_by_name(episodes, runs, seed, backend, max_steps, step_records, progress):
    world = rl.GridWorld.from_text("S.G", max_steps=10)
    assume(not (isinstance(episodes, int) and isinstance(runs, int) and episodes * runs > 50))
    agent = rl.QLearning()
    kw = dict(episodes=episodes, runs=runs, seed=seed, backend=backend, max_steps=max_steps)
    kw |= dict(step_records=step_records, progress=progress)
    if backend == "auto":
        kw["backend"] = "reference"  # keep the fuzz off the compiler
    result = refused(lambda: rl.run(world, agent, **kw), *RUN_NAMES)
    if result is not None:
        assert_finite(result)
    refused(lambda: rl.run(episodes, agent, episodes=1), "world")
    refused(lambda: rl.run(world, episodes, episodes=1), "agent")


@given(
    agents=mostly(
        st.dictionaries(st.text(max_size=3), valid_learner(classes=[rl.Sarsa, rl.QLearning]), min_size=1, max_size=2),
        st.one_of(st.dictionaries(st.one_of(st.integers(), st.text(max_size=2)), WEIRD, max_size=2), WEIRD),
    ),
    episodes=mostly(st.integers(0, 3)),
)
def test_compare_runs_every_agent_or_names_what_is_wrong(agents, episodes):
    world = rl.GridWorld.from_text(LOOPING, rewards={"step": -1.0}, max_steps=20)
    out = refused(lambda: rl.compare(world, agents, episodes=episodes, backend="reference"), "agent", "episodes")
    if out is not None:
        for result in out.results.values() if hasattr(out, "results") else [out[n] for n in agents]:
            assert_finite(result)


@pytest.mark.skipif(not hasattr(rl, "sweep"), reason="rl.sweep is not there yet")
@given(
    grid=st.one_of(
        st.fixed_dictionaries({"alpha": st.lists(mostly(st.floats(0.05, 1.0)), min_size=1, max_size=2)}),
        st.fixed_dictionaries({"explore.epsilon": st.lists(mostly(unit), min_size=1, max_size=2)}),
        st.fixed_dictionaries({"alpha": st.lists(st.floats(0.05, 1.0), min_size=1, max_size=2)}),
        st.dictionaries(
            st.one_of(st.text(max_size=8), WEIRD.filter(lambda v: isinstance(v, (int, str)))), WEIRD, max_size=2
        ),
        WEIRD,
    )
)
def test_sweep_runs_its_grid_or_names_what_is_wrong(grid):
    world = rl.GridWorld.from_text("S..\n..G", max_steps=10)
    with ThreadPoolExecutor(1) as pool:
        out = refused(
            lambda: rl.sweep(world, {"q": rl.QLearning()}, grid=grid, episodes=2, executor=pool, backend="reference"),
            "grid",
            "alpha",
            "epsilon",
            "explore",
        )
    if out is not None:
        for result in out.results.values():
            assert_finite(result)


# -- divergence ----------------------------------------------------------------------------------
DIVERGING = rl.SarsaLambda(alpha=1.0, gamma=1.0, lam=1.0, trace="accumulating", explore=rl.EpsilonGreedy(0.5))
DIVERGE_WORLD = rl.GridWorld.from_text(LOOPING, max_steps=2000)


def expect_divergence(backend, **kw):
    with pytest.raises(rl.DivergenceError) as caught:
        rl.run(DIVERGE_WORLD, DIVERGING, episodes=200, runs=3, seed=0, backend=backend, **kw)
    error = caught.value
    message = str(error)
    assert isinstance(error, ValueError)
    assert message.startswith(repr(DIVERGING) + " diverged in run 0, episode ")
    assert "alpha=1.0" in message and "lam=1.0" in message and "trace='accumulating'" in message
    assert "lower alpha or lam, or use trace='replacing'" in message
    assert error.run == 0 and 0 < error.episode < 200
    return message


def test_accumulating_traces_diverge_with_a_named_error_on_the_reference_backend():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no NumPy overflow warnings on the way
        expect_divergence("reference")


@needs_numba
def test_divergence_is_found_at_the_same_episode_on_both_backends_and_any_n_jobs():
    ref = expect_divergence("reference")
    assert expect_divergence("numba") == ref
    assert expect_divergence("numba", n_jobs=2) == ref


def test_replacing_traces_on_the_same_problem_stay_finite():
    result = rl.run(DIVERGE_WORLD, DIVERGING.replace(trace="replacing"), episodes=50, runs=2, backend="reference")
    assert_finite(result)


@pytest.mark.parametrize("backend", ["reference", pytest.param("numba", marks=needs_numba)])
def test_a_return_that_overflows_is_a_divergence_too(backend):
    world = rl.GridWorld.from_text("S....G", rewards={"step": -1e308, "wall": -1e308}, max_steps=4)
    with pytest.raises(rl.DivergenceError, match=r"episode 0: the episode's return reached -inf"):
        rl.run(world, rl.QLearning(explore=rl.Greedy(), q0=1.0), episodes=3, backend=backend)


@pytest.mark.parametrize("backend", ["reference", pytest.param("numba", marks=needs_numba)])
def test_compare_raises_the_divergence_of_the_agent_that_diverged(backend):
    agents = {"fine": DIVERGING.replace(trace="replacing"), "bad": DIVERGING}
    with pytest.raises(rl.DivergenceError, match=r"trace='accumulating'\) diverged in run 0"):
        rl.compare(DIVERGE_WORLD, agents, episodes=200, runs=1, backend=backend)


@given(agent=valid_learner(classes=[rl.PrioritizedSweeping]).map(lambda a: a.replace(eta=0.0)))
def test_prioritized_sweeping_with_eta_zero_runs_finite(agent):
    world = rl.GridWorld.from_text(LOOPING, rewards={"step": -1.0}, max_steps=30)
    run_or_diverge(world, agent.replace(gamma=1.0), episodes=3, runs=1, backend="reference", step_records=True)


@given(
    lam=st.floats(0.99, 1.0),
    alpha=st.floats(0.01, 1.0),
    cls=st.sampled_from([rl.SarsaLambda, rl.QLambda]),
    trace=st.sampled_from(["accumulating", "replacing", "aggressive"]),
)
def test_traces_with_lambda_near_one_are_finite_or_diverge_by_name(lam, alpha, cls, trace):
    agent = cls(alpha=alpha, gamma=1.0, lam=lam, trace=trace, explore=rl.EpsilonGreedy(0.3))
    world = rl.GridWorld.from_text(LOOPING, rewards={"step": -1.0}, max_steps=200)
    out = run_or_diverge(world, agent, episodes=10, runs=1, backend="reference")
    if trace != "accumulating":
        assert isinstance(out, rl.RunResult)  # replacing traces never pass 1: alpha <= 1 cannot blow up


@pytest.mark.parametrize("cls", LEARNERS, ids=lambda c: c.__name__)
@given(
    explore=st.sampled_from([rl.Greedy(), rl.Boltzmann(T=1e-300), rl.Boltzmann(T=1e300), rl.MaxBoltzmann(0.9, T=1e-9)]),
    q0=st.sampled_from([0.0, 1e12, -1e12]),
)
def test_gamma_one_with_step_rewards_on_a_looping_maze_stays_finite(cls, explore, q0):
    # A greedy agent can circle forever: only max_steps ends the episode, and Q keeps falling.
    world = rl.GridWorld.from_text(LOOPING, rewards={"step": -1.0, "wall": -1.0}, max_steps=300)
    agent = cls(alpha=0.5, gamma=1.0, explore=explore, q0=q0)
    result = run_or_diverge(world, agent, episodes=3, runs=1, backend="reference")
    assert isinstance(result, rl.RunResult)
