"""The Simulator and the exercise checks survive any input a student gives (issue 12, part 4).

Fuzzed through the public API, as a student's clicks and cells would call it: ``rl.widgets.Simulator``
(``paint``, ``add_agent`` with random names and parameters, ``set_rewards``, ``set_slip``,
``new_problem``, run settings, and loads of garbage files) and every ``rl.check.*`` exercise check
(called with things that are not functions, and with functions that raise, loop forever, return
NaN, wrong types or wrong shapes, or change their inputs). Nothing may escape as a traceback: the
Simulator shows a ValueError/TypeError naming the problem in its status line and keeps a valid
state; a check returns a report whose failed criteria say why. Hypothesis draws the inputs (few
examples in ``make test``; ``RLBOOK_FUZZ=long`` for many, see tests/conftest.py).
"""

import inspect
import math
import numbers

import numpy as np
import pytest

import rlbook as rl
from rlbook.widgets.simulator.model import PAINT_KINDS, learner_groups

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

MAZE = "S....\n.##.#\n...#.\n#....\n.o..G"
LEARNERS = [name for names in learner_groups().values() for name in names]
STRATEGIES = [e.name for e in rl.registered("strategy")]

# Anything a student might type or compute: numbers good and bad, text, containers, arrays.
anything = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**12), 10**12),
    st.integers(-3, 12),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2.0, 2.0),
    st.text(max_size=6),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=6),
    st.tuples(st.integers(-2, 7), st.integers(-2, 7)),
    st.sampled_from([np.nan, np.inf, -np.inf, np.float32(0.5), np.int64(3), np.array([1, 2]), "inf", [], {}]),
)


def fresh():
    return rl.widgets.Simulator(rl.GridWorld(MAZE, name="fuzz maze"), episodes=2, runs=1, seed=0)


SIM = None
# What a refused input may show: our validation, or the file system's own word for a missing file.
CLEAR_ERRORS = ("ValueError", "TypeError", "FileNotFoundError", "IsADirectoryError", "NotADirectoryError")


def sim():
    """One Simulator for all examples of a test (building one draws three figures)."""
    global SIM
    if SIM is None:
        SIM = fresh()
    return SIM


def shown_cleanly(app, result):
    """The call returned (no exception); an error is shown as one ValueError/TypeError line, and
    the maze is still one the app can solve and draw."""
    if app.error is not None:
        assert result is None
        assert app.error.split(":")[0] in CLEAR_ERRORS, app.error
        assert "Traceback" not in app.error and "\n" not in app.error.strip()
        assert "<b>Error</b>" in app.status_html.value
    world = app.model.world
    assert isinstance(world, rl.GridWorld)
    assert np.isfinite(app.model.solve().V).all()


@given(
    row=anything,
    col=anything,
    kind=st.one_of(st.sampled_from(list(PAINT_KINDS)), anything),
    to=anything,
    reward=anything,
    strength=anything,
)
def test_painting_anything_anywhere(row, col, kind, to, reward, strength):
    app = sim()
    before = app.model.world.text
    out = app.paint(row, col, kind, to=to, reward=reward, strength=strength)
    shown_cleanly(app, out)
    if app.error is not None:
        assert app.model.world.text == before  # a refused change keeps the maze


@given(
    learner=st.one_of(st.sampled_from(LEARNERS), anything),
    name=st.one_of(st.none(), st.text(max_size=8), anything),
    params=st.dictionaries(
        st.sampled_from(["alpha", "gamma", "lam", "n_planning", "q0", "beta", "trace", "x"]), anything, max_size=3
    ),
    explore=st.one_of(st.none(), st.sampled_from(STRATEGIES), anything),
    explore_params=st.one_of(
        st.none(), st.dictionaries(st.sampled_from(["epsilon", "T", "decay", "floor", "y"]), anything, max_size=2)
    ),
)
def test_adding_any_agent(learner, name, params, explore, explore_params):
    app = sim()
    before = dict(app.model.agents)
    try:
        out = app.add_agent(learner, name, explore=explore, explore_params=explore_params, **params)
    except TypeError as error:  # only Python itself refusing the call: a non-str keyword
        assert "keywords must be strings" in str(error)
        return
    shown_cleanly(app, out)
    if out is None:
        assert app.model.agents == before
    else:
        assert app.model.agents[out].build() is not None  # what was accepted builds again
        app.remove_agent(out)


@given(
    rewards=st.dictionaries(
        st.sampled_from(["goal", "step", "wall", "obstacle", "abyss", "cliff", "second_goal", "nope"]),
        anything,
        max_size=3,
    ),
    slip=st.one_of(anything, st.lists(anything, max_size=6), st.lists(st.floats(0, 1), min_size=5, max_size=5)),
)
def test_any_rewards_and_slip(rewards, slip):
    app = sim()
    shown_cleanly(app, app.set_rewards(**rewards))
    shown_cleanly(app, app.set_slip(slip))
    app.set_slip(None)


@given(
    rows=anything,
    cols=anything,
    density=anything,
    seed=anything,
    actions=anything,
    topology=anything,
    max_gradient=anything,
)
def test_any_random_maze(rows, cols, density, seed, actions, topology, max_gradient):
    app = sim()
    out = app.new_problem(
        rows, cols, density=density, seed=seed, actions=actions, topology=topology, max_gradient=max_gradient
    )
    shown_cleanly(app, out)
    app.model.set_world(rl.GridWorld(MAZE, name="fuzz maze"))


@given(episodes=anything, runs=anything, seed=anything)
def test_any_run_settings(episodes, runs, seed):
    app = sim()
    if not app.model.agents:
        app.add_agent("QLearning")
    app.model.episodes, app.model.runs, app.model.seed = episodes, runs, seed
    ok = all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in (episodes, runs, seed))
    if ok and (episodes > 3 or runs > 2):  # a valid but long run: not what this test is about
        return
    out = app.run()
    shown_cleanly(app, out)
    assert (out is not None) == (ok and episodes >= 1 and runs >= 1 and seed >= 0)
    app.model.episodes, app.model.runs, app.model.seed = 2, 1, 0


@pytest.mark.parametrize("kind", ["results", "problem", "session"])
@given(
    data=st.one_of(st.binary(max_size=300), st.text(max_size=200).map(str.encode)),
    prefix=st.sampled_from([b"", b"PK\x03\x04", b"{", b"\x93NUMPY"]),
)
def test_loading_garbage_files(tmp_path_factory, kind, data, prefix):
    folder = tmp_path_factory.mktemp("garbage")
    stem = folder / "junk"
    for suffix in (".npz", ".json", ".txt", ".session.npz"):
        stem.with_name("junk" + suffix).write_bytes(prefix + data)
    app = sim()
    before = (app.model.world.text, dict(app.model.agents))
    load = {"results": app.load_results, "problem": app.load_problem_file, "session": app.load_session}[kind]
    out = load(stem)
    shown_cleanly(app, out)
    if out is None:
        assert (app.model.world.text, dict(app.model.agents)) == before


@pytest.mark.parametrize("path", [None, 3, 2.5, ["a"], b"\x00", "", "/", "/no/such/folder/x", "\x00bad"])
def test_loading_and_saving_bad_paths(path):
    app = sim()
    for action in (
        app.load_results,
        app.load_problem_file,
        app.load_session,
        app.save_problem,
        app.save_results,
        app.save_session,
        app.load_problem,
    ):
        shown_cleanly(app, action(path))


# -- the exercise checks ---------------------------------------------------------------------------
def _loops(*args, **kwargs):
    while True:
        pass


def _mutates(*args, **kwargs):
    for a in args:
        if isinstance(a, np.ndarray) and a.dtype.kind == "f":
            a[...] = np.nan
        elif isinstance(a, list):
            a.clear()
    return args[0] if args else None


class Hostile:
    """A value whose every use raises: the check must not trip over it."""

    def __getattr__(self, name):
        raise RuntimeError("hostile")

    def __float__(self):
        raise RuntimeError("hostile")

    def __eq__(self, other):
        raise RuntimeError("hostile")

    def __bool__(self):
        raise RuntimeError("hostile")

    def __len__(self):
        raise RuntimeError("hostile")

    def __iter__(self):
        raise RuntimeError("hostile")

    __hash__ = None


GARBAGE = {
    "not a function": 42,
    "None": None,
    "returns None": lambda *a, **k: None,
    "returns NaN": lambda *a, **k: math.nan,
    "returns inf": lambda *a, **k: math.inf,
    "returns text": lambda *a, **k: "text",
    "returns a wrong shape": lambda *a, **k: np.full((3, 7, 2), np.nan),
    "returns a dict": lambda *a, **k: {"a": 1},
    "returns a huge int": lambda *a, **k: 10**400,
    "returns a hostile value": lambda *a, **k: Hostile(),
    "raises": lambda *a, **k: 1 / 0,
    "raises SystemExit": lambda *a, **k: exit(),
    "wrong signature": lambda: 0,
    "mutates its inputs": _mutates,
    "loops forever": _loops,
}
CHECKS = [
    name
    for name in rl.check.__all__
    if inspect.isfunction(getattr(rl.check, name)) and "quiet" in inspect.signature(getattr(rl.check, name)).parameters
]


@pytest.fixture
def short_time_limit(monkeypatch):
    """A shorter time per case, so that the endless loops end quickly (the same code path)."""
    import importlib

    for module in ("rlbook.check", *(f"rlbook.check.ch{k}" for k in range(1, 8))):
        mod = importlib.import_module(module)
        if hasattr(mod, "TIME_LIMIT"):
            monkeypatch.setattr(mod, "TIME_LIMIT", 0.05)
    monkeypatch.setattr(rl.check.call, "__defaults__", (0.05,))


def test_every_check_is_fuzzed():
    assert len(CHECKS) >= 15 and "q_update" in CHECKS and "dyna_planning" in CHECKS


@pytest.mark.parametrize("check", CHECKS)
def test_a_check_gives_a_verdict_for_any_student_function(check, short_time_limit):
    fn = getattr(rl.check, check)
    n_args = sum(p.kind is p.POSITIONAL_OR_KEYWORD for p in inspect.signature(fn).parameters.values())
    assert n_args in (1, 2)
    with pytest.raises(TypeError, match="missing"):  # a wrong call of the check itself stays an error
        fn(quiet=True)
    for label, student in GARBAGE.items():
        report = fn(*([student] * n_args), quiet=True)
        assert isinstance(report, rl.check.Report), (check, label)
        assert not report.passed, (check, label)
        text = report.text()
        assert "Traceback" not in text and "FAIL" in text, (check, label, text)
        for c in report.criteria:
            assert c.passed or c.reason.strip(), (check, label)
        if label == "loops forever":
            assert "did not return within" in text, (check, text)
    rl.check.clear_history()


def test_the_verdicts_say_what_went_wrong(short_time_limit):
    def reasons(student):
        report = rl.check.q_update(student, quiet=True)
        assert not report.passed
        return [c.reason for c in report.criteria]

    assert reasons(lambda *a: Hostile())[0] == (
        "case 1: the check could not use what your function returned (RuntimeError: hostile)"
    )
    assert reasons(lambda *a: exit())[0] == "called exit() on case 1; return a value instead"
    assert reasons(_loops)[0] == "did not return within 0.05 s on case 1 (an endless loop?)"
    assert reasons(42)[0] == "raised TypeError: argument 1 must be your function, got int 42 on case 1"
    assert reasons(lambda *a: 1 / 0)[0] == "raised ZeroDivisionError: division by zero on case 1"
    # A check that breaks before its cases keeps its title (the exercise, for the class's export).
    episode = rl.check.q_learning_episode(42, quiet=True)
    assert episode.title.startswith("Exercise 1.2") and not episode.passed
    assert "argument 1 must be your function, got int 42" in episode.text()
    # A correct answer still passes through the guard.
    good = rl.check.q_update(
        lambda Q, s, a, r, s2, done, alpha, gamma: (
            Q[s][a] + alpha * ((r if done else r + gamma * max(Q[s2])) - Q[s][a])
        ),
        quiet=True,
    )
    assert good.passed and good.score == good.total == 2
    rl.check.clear_history()
