"""Checks any part can run: the conformance suite of one learner or strategy, as scikit-learn's
``check_estimator`` / ``parametrize_with_checks`` do for estimators.

A part you register (``@rl.register``, ``rlbook/parts.py``) promises what every built-in part keeps::

    import rlbook as rl
    rl.testing.check_part(MyLearner)        # raises AssertionError naming the part and the check

or, in a pytest module, one test per part and check::

    @rl.testing.parametrize_with_checks([MyLearner, MyStrategy])
    def test_my_parts(part, check):
        check(part)

The checks (``checks_for(part)`` lists them, cheap ones first):

* ``params``: every declared parameter refuses each of its ``bad_values()`` (in the constructor and
  on assignment) with an error that names it; an unknown keyword is refused.
* ``repr``: ``repr`` evaluates back to an equal part with the same hash; ``replace()`` is a copy.
* ``draws``: a learner makes exactly ``expected_draws(steps, truncated, updates)`` draws a run (with
  ``rl.Uniform``, whose every select draws once, on a deterministic world with one start state); a
  strategy's select on a Q row without ties draws one of its ``DRAWS`` counts, and every documented
  count occurs.
* ``terminal`` (with each partner): terminal values stay exactly 0 on both backends, while episodes
  did reach a terminal state and some other value moved from ``q0``.
* ``backends`` (with each partner): the reference and the numba kernel give identical records, extra
  records, Q tables, the parts' kept ``FINAL_STATE`` arrays and final random-stream states, on a
  cliff walk, a slippery maze and a random MDP, over several parameter sets and seeds; the public
  ``rl.run`` gives the same numbers. A part registered with ``kernel=None`` runs on the reference
  only (the check then only runs it).
* ``invariance`` (with each partner): run ``r``'s numbers do not depend on how many runs were asked
  for, on ``n_jobs`` (worker threads), or on running the runs in chunks of separate loop calls.

A learner's partners are the built-in strategies, a strategy's the built-in learners (``partners=``
chooses others; ``partners=()`` leaves the paired checks out).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .parts import Bool, Choice, Int, PartParam, Real, entry, missing_roles, registered

__all__ = ["Check", "check_part", "checks_for", "parametrize_with_checks", "random_mdp", "WORLDS"]

EPISODES, RUNS = 8, 3  # the backends check: every record of 8 episodes x 3 runs, per world and case
STEP_CAP = 50  # per-step records kept per run in the backends check


# -- worlds --------------------------------------------------------------------------------------------
def random_mdp(seed, n_states=8, n_actions=3, width=3, max_steps=300, terminal_start=False):
    """A random episodic MDP: each action has up to ``width`` outcomes, the last state terminal.
    ``terminal_start``: the start is uniform over every state, the terminal one included."""
    from .worlds import MDP

    rng = np.random.default_rng(seed)
    P = np.zeros((n_states, n_actions, n_states))
    for s in range(n_states):
        for a in range(n_actions):
            targets = rng.choice(n_states, size=rng.integers(1, width + 1), replace=False)
            P[s, a, targets] = rng.dirichlet(np.ones(targets.size))
    R = rng.normal(size=(n_states, n_actions, n_states)).round(2)
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = True
    start = np.full(n_states, 1 / n_states) if terminal_start else np.r_[np.full(n_states - 1, 1 / (n_states - 1)), 0.0]
    return MDP(P, R, terminal=terminal, start=start, max_steps=max_steps, name=f"random-{seed}")


def _problem(name):
    def load():
        from .worlds import problems

        return problems.load(name, max_steps=300)

    return load


# A deterministic cliff walk (one start state), a slippery maze, and a random MDP with several outcomes.
WORLDS = {"cliff": _problem("sutton-cliff"), "maze-slip": _problem("maze-15x15"), "random-mdp": lambda: random_mdp(4)}
# The backends check also runs on a random MDP that starts on its terminal state an eighth of the time.
BACKEND_WORLDS = {**WORLDS, "terminal-starts": lambda: random_mdp(5, terminal_start=True)}


# -- parameter sets ------------------------------------------------------------------------------------
def _cls(part) -> type:
    return part if isinstance(part, type) else type(part)


def _own_params(part) -> dict:
    """An instance's parameters (its strategy slot left out: the paired checks choose the partner)."""
    if isinstance(part, type):
        return {}
    specs = part.param_specs()
    return {k: v for k, v in part.get_params().items() if not isinstance(specs[k], PartParam)}


def variants(part) -> list[dict]:
    """Two parameter sets of a part: its defaults (an instance: its own values), and every declared
    number moved inside its range, every flag flipped, every choice at its last accepted option."""
    cls = _cls(part)
    other = {}
    for name, p in cls.param_specs().items():
        if isinstance(p, Real):
            lo = p.low if p.low is not None else -1.0
            hi = p.high if p.high is not None else lo + 2.0
            value = lo + 0.37 * (hi - lo)
            other[name] = value if value != p.default else lo + 0.61 * (hi - lo)
        elif isinstance(p, Int):
            other[name] = (p.low or 0) + 1
        elif isinstance(p, Bool):
            other[name] = not p.default
        elif isinstance(p, Choice):
            other[name] = [c for c in p.choices if _accepts(p, c)][-1]
    return [_own_params(part), other]


def _accepts(param, value) -> bool:
    try:
        param.check(value)
    except (ValueError, TypeError):
        return False
    return True


def _choice_cases(part) -> list[dict]:
    """One parameter set per option of every choice the part declares and accepts (a declaration may
    refuse some of its listed choices, as the sigmoidal learners refuse ``trace="accumulating"``),
    besides the one ``variants`` takes."""
    specs, taken = _cls(part).param_specs(), variants(part)[1]
    return [
        {n: c} for n, p in specs.items() if isinstance(p, Choice) for c in p.choices if c != taken[n] and _accepts(p, c)
    ]


def _pair(part, partner):
    """(learner class, strategy class) for a part and its partner, whichever role each has."""
    return (part, partner) if entry(part).role == "learner" else (partner, part)


def _agent(learner, strategy, which=0, learner_extra=None, strategy_extra=None):
    explore = _cls(strategy)(**(variants(strategy)[which] | (strategy_extra or {})))
    return _cls(learner)(**(variants(learner)[which] | (learner_extra or {})), explore=explore)


def _has_kernels(agent) -> bool:
    return all(entry(p).has_kernel for p in agent.parts())


def _builtin(role) -> list[type]:
    """rlbook's own parts of one role; not the classes ``rlbook.check`` registers around a student's
    code while it grades (those come and go with the exercises a process has checked)."""
    return [e.part for e in registered(role) if _own(e.part)]


def _own(part) -> bool:
    return part.__module__.startswith("rlbook.") and not part.__module__.startswith("rlbook.check")


def _namespace(part) -> dict:
    """Names a repr may use: rlbook's, every registered part's, and those of the part's own module."""
    import sys

    import rlbook

    module = sys.modules.get(_cls(part).__module__)
    return {**vars(rlbook), **{e.name: e.part for e in registered()}, **(vars(module) if module else {})}


# -- running the loops directly ---------------------------------------------------------------------
class CountingGenerator:
    """Wraps a Generator and counts its ``random()`` draws (the only draw a part's code makes)."""

    def __init__(self, generator):
        self.generator, self.count = generator, 0

    def random(self):
        self.count += 1
        return self.generator.random()


@contextlib.contextmanager
def _generators(wrap=None):
    """While active, every Generator the reference loop makes for a run is kept (in run order), wrapped
    by ``wrap`` if given: the draws check counts them, the backends check reads their final states."""
    from .agents import loop as reference_loop

    made = []
    original = reference_loop.generator

    def tracked(state):
        g = original(state)
        made.append(wrap(g) if wrap is not None else g)
        return made[-1]

    reference_loop.generator = tracked
    try:
        yield made
    finally:
        reference_loop.generator = original


def _loop(mdp, agent, backend, streams, episodes, step_cap=0):
    """Run the reference loop or the kernel on the given per-run streams (one worker) and return
    (records, Q, streams after the run): what ``rl.run`` computes, without its choices."""
    from .agents import loop as reference_loop
    from .run import _uses_outside_kernels, new_records
    from .workers import new_control

    runs = len(streams)
    streams = np.array(streams, copy=True)
    tables = mdp.tables(as_lists=backend == "reference")
    Q = np.empty((runs, mdp.n_states, mdp.n_actions))
    Q[:] = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
    records = new_records(runs, episodes, agent, step_cap)
    lw, lw0 = agent.workspace(mdp), agent.workspace(mdp)
    ew, ew0 = agent.explore.workspace(mdp), agent.explore.workspace(mdp)
    kept_ew = ew0
    if backend != "reference":
        from .fast.explore import for_kernel

        kept_ew = for_kernel(ew0)
    records = records._replace(
        learner_final=reference_loop.final_storage(lw0, type(agent).FINAL_STATE, runs),
        explore_final=reference_loop.final_storage(kept_ew, type(agent.explore).FINAL_STATE, runs),
    )
    control = new_control(1)
    if backend == "reference":
        with _generators() as made:
            reference_loop.run_runs(tables, lw, lw0, ew, ew0, Q, streams, records, control, 0)
        mask = (1 << 64) - 1
        for r, g in enumerate(made):
            st = g.bit_generator.state["state"]
            streams[r] = (st["state"] & mask, st["state"] >> 64, st["inc"] & mask, st["inc"] >> 64)
    else:
        from .fast import loop as fast_loop
        from .fast.explore import for_kernel

        kernel = fast_loop.run_runs_uncached if _uses_outside_kernels(agent) else fast_loop.run_runs_for(type(agent))
        kernel(tables, lw, lw0, for_kernel(ew), for_kernel(ew0), Q, streams, records, control, 0)
    return records, Q, streams


_FINAL = ("learner_final", "explore_final")


def _kept(records, rows=slice(None)) -> dict:
    """The final-state arrays a loop kept (name -> rows of them), learner's and strategy's."""
    return {
        n: a[rows]
        for field in _FINAL
        for n, a in zip(getattr(records, field)._fields, getattr(records, field))
        if isinstance(a, np.ndarray) and a.shape[0] > 0
    }


def _same_records(a, b, what, rows=slice(None)):
    """Records (of ``_loop``) equal field by field, CPU time aside, the kept final state included;
    ``rows``: the runs of ``b`` that ``a`` holds."""
    for field in a._fields:
        if field not in ("cpu_time", *_FINAL):
            np.testing.assert_array_equal(getattr(a, field), getattr(b, field)[rows], err_msg=f"{what}: {field}")
    kept_a, kept_b = _kept(a), _kept(b, rows)
    assert list(kept_a) == list(kept_b), f"{what}: final state {list(kept_a)} vs {list(kept_b)}"
    for name in kept_a:
        np.testing.assert_array_equal(kept_a[name], kept_b[name], err_msg=f"{what}: final state {name}")


def _same_results(a, b, what, fields=("steps", "reward", "updates", "truncated", "Q")):
    """RunResults (of ``rl.run``) equal: records, Q, extra records, per-step series."""
    for field in fields:
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=f"{what}: {field}")
    assert list(a.episode_records) == list(b.episode_records), f"{what}: extra records"
    for name in a.episode_records:
        np.testing.assert_array_equal(a.episode_records[name], b.episode_records[name], err_msg=f"{what}: {name}")
    for name in a.step_records:
        for k, (x, y) in enumerate(zip(a.step_records[name], b.step_records[name])):
            np.testing.assert_array_equal(x, y, err_msg=f"{what}: step series {name} [{k}]")
    assert list(a.final_state) == list(b.final_state), f"{what}: final state"
    for name in a.final_state:
        np.testing.assert_array_equal(a.final_state[name], b.final_state[name], err_msg=f"{what}: final {name}")


# -- the checks ----------------------------------------------------------------------------------------
def check_params(part, partner=None):
    """Every declared parameter refuses its ``bad_values()`` by name, in the constructor and on
    assignment; an unknown keyword is refused."""
    cls = _cls(part)

    def refused(call, name, what):
        try:
            call()
        except (ValueError, TypeError) as error:
            assert name in str(error), f"{what} was refused, but the message does not name {name!r}: {error}"
            return
        raise AssertionError(f"{what} was accepted")

    for name, spec in cls.param_specs().items():
        for bad in spec.bad_values():
            refused(lambda name=name, bad=bad: cls(**{name: bad}), name, f"{cls.__name__}({name}={bad!r})")
            made = cls()
            refused(lambda made=made, name=name, bad=bad: setattr(made, name, bad), name, f"setting {name} = {bad!r}")
    refused(lambda: cls(no_such_parameter=1), "has no parameter 'no_such_parameter'", "an unknown keyword")


def check_repr(part, partner=None):
    """``repr`` evaluates back to an equal part (same hash), parameters are plain values in
    declaration order, ``replace()`` copies."""
    cls = _cls(part)
    namespace = _namespace(part)
    for params in variants(part):
        made = cls(**params)
        text = repr(made)
        try:
            again = eval(text, namespace)
        except Exception as error:
            raise AssertionError(f"repr {text} does not evaluate: {type(error).__name__}: {error}") from error
        assert again == made, f"repr {text} evaluates to an unequal part {again!r}"
        assert hash(again) == hash(made), f"repr {text}: the copy's hash differs"
        assert list(made.get_params()) == list(cls.param_specs()), "get_params() is not in declaration order"
        if params and params != _own_params(cls()):
            assert made != cls(), f"{text} equals the default {cls()!r}"
        assert made.replace() == made, f"{text}.replace() differs from it"
        for name, spec in cls.param_specs().items():
            if isinstance(spec, PartParam):
                continue
            value = getattr(made, name)
            assert value is None or isinstance(value, (int, float, str)), f"{name} = {value!r} is not a plain value"
            assert not (isinstance(value, float) and math.isnan(value)), f"{name} is NaN"


def check_draws(part, partner=None):
    """Exact draw counts: a learner's run draws ``expected_draws(...)``; a strategy's selects draw
    its ``DRAWS`` counts, each of them."""
    if entry(part).role == "learner":
        _check_learner_draws(part)
    else:
        _check_strategy_draws(part)


def _check_learner_draws(part):
    # On a deterministic world with one start state every draw is the learner's or its strategy's:
    # with Uniform (exactly one draw a select) the count is the learner's documented one.
    from .explore import Uniform
    from .run import run

    assert Uniform.DRAWS == (1,), "rl.Uniform no longer draws exactly once a select"
    world = WORLDS["cliff"]()
    cls = _cls(part)
    for which, params in enumerate(variants(part)):
        agent = cls(**params, explore=Uniform())
        with _generators(CountingGenerator) as counters:
            res = run(world, agent, episodes=5, runs=2, seed=3 + which, backend="reference")
        expected = [cls.expected_draws(res.steps[r], res.truncated[r], res.updates[r]) for r in range(2)]
        got = [c.count for c in counters]
        assert got == expected, (
            f"{agent!r} drew {got} times in its runs; expected_draws(steps, truncated, updates) documents {expected}"
        )


def _check_strategy_draws(part):
    cls = _cls(part)
    documented = tuple(cls.DRAWS)
    assert documented, f"{cls.__name__}.DRAWS is empty: declare the possible numbers of draws of one select"
    rng = np.random.default_rng(0)
    seen = set()
    for params in variants(part):
        strategy = cls(**params)
        for i in range(300):
            Q = rng.permutation(6).astype(float)[None, :].repeat(3, axis=0)  # no ties
            episode = int(rng.integers(0, 4)) if i % 2 else int(rng.integers(0, 1000))
            counter = CountingGenerator(np.random.default_rng(int(rng.integers(1 << 30))))
            a = strategy.select(Q, 1, counter, episode=episode)
            assert 0 <= a < 6, f"{strategy!r} selected action {a} of 6"
            assert counter.count in documented, (
                f"{strategy!r} drew {counter.count} times in one select (episode {episode}); "
                f"DRAWS documents {documented}"
            )
            seen.add(counter.count)
    assert seen == set(documented), (
        f"{cls.__name__}.DRAWS documents {documented} draws a select, but 600 selects drew {sorted(seen)} only"
    )


def _terminal_zero(Q, mdp, where):
    bad = np.argwhere(Q[:, mdp.terminal] != 0.0)
    assert bad.size == 0, f"{where}: a terminal state's value left 0: Q = {Q[:, mdp.terminal][tuple(bad[0])]}"


def check_terminal(part, partner):
    """Terminal values stay exactly 0 from q0 = 1, in runs that reach terminal states and move the
    other values: on the kernel (the reference where there is none) on a maze and a random MDP, and
    on the reference on the random MDP too (the backends check also looks at its every run)."""
    from .run import run

    learner, strategy = _pair(part, partner)
    agent = _agent(learner, strategy, 0, {"q0": 1.0})
    fast = "numba" if _has_kernels(agent) else "reference"
    for name, backends in (("maze-slip", {fast}), ("random-mdp", {fast, "reference"})):
        world = WORLDS[name]()
        mdp = world.to_mdp()
        for backend in sorted(backends):
            res = run(world, agent, episodes=EPISODES, runs=RUNS, seed=1, backend=backend)
            where = f"{agent!r} on {name} ({backend})"
            _terminal_zero(res.Q, mdp, where)
            assert np.any(res.Q[:, ~mdp.terminal] != 1.0), f"{where}: no value moved from q0 = 1"
            if name == "random-mdp":
                assert not res.truncated.all(), f"{where}: no episode reached a terminal state"
    # An episode that starts on a terminal state is over before it begins (Sutton & Barto's T = 0):
    # no step, no update, no reward, not truncated, on each backend (the backends check compares them).
    world = random_mdp(5, terminal_start=True)
    for backend in sorted({fast, "reference"}):
        res = run(world, agent, episodes=3 * EPISODES, runs=RUNS, seed=2, backend=backend)
        where = f"{agent!r} starting on a terminal state ({backend})"
        empty = res.steps == 0
        assert empty.any(), f"{where}: no episode of 0 steps, though an eighth of the starts are terminal"
        assert not res.updates[empty].any(), f"{where}: an episode of 0 steps made updates: {res.updates[empty]}"
        assert not res.reward[empty].any(), f"{where}: an episode of 0 steps has a reward"
        assert not res.truncated[empty].any(), f"{where}: an episode of 0 steps is marked truncated"


def check_backends(part, partner):
    """Reference and kernel agree exactly: records, extra records, Q, final stream states."""
    from .run import run, seed_streams

    learner, strategy = _pair(part, partner)
    cases = [(0, 0, {"q0": 0.0}, {}), (1, 7, {"q0": 0.5}, {})]
    cases += [(1, 3, extra, {}) for extra in _choice_cases(learner)]
    cases += [(1, 5, {}, extra) for extra in _choice_cases(strategy)]
    for name, make_world in BACKEND_WORLDS.items():
        world = make_world()
        mdp = world.to_mdp()
        for which, seed, learner_extra, strategy_extra in cases[:1] if name == "terminal-starts" else cases:
            agent = _agent(learner, strategy, which, learner_extra, strategy_extra)
            where = f"{agent!r} on {name}, seed {seed}"
            streams = seed_streams(seed, RUNS)
            rec_a, Q_a, st_a = _loop(mdp, agent, "reference", streams, EPISODES, STEP_CAP)
            assert rec_a.steps.sum() > 0, f"{where}: no steps taken"
            assert np.all(np.isfinite(Q_a)), f"{where}: Q is not finite"
            _terminal_zero(Q_a, mdp, where)
            if not _has_kernels(agent):  # registered with kernel=None: the reference is all there is
                res = run(world, agent, episodes=EPISODES, runs=RUNS, seed=seed, step_records=STEP_CAP)
                assert res.backend == "reference", f"{where}: backend='auto' ran {res.backend!r}"
                np.testing.assert_array_equal(res.Q, Q_a, err_msg=f"{where}: rl.run differs from the loop")
                continue
            rec_b, Q_b, st_b = _loop(mdp, agent, "numba", streams, EPISODES, STEP_CAP)
            _same_records(rec_a, rec_b, f"{where}: reference vs numba")
            np.testing.assert_array_equal(Q_a, Q_b, err_msg=f"{where}: reference vs numba: Q")
            np.testing.assert_array_equal(
                st_a, st_b, err_msg=f"{where}: the backends made different numbers of draws (final stream states)"
            )
            # The public call gives the same numbers as the loops called directly.
            res = run(world, agent, episodes=EPISODES, runs=RUNS, seed=seed, backend="numba", step_records=STEP_CAP)
            np.testing.assert_array_equal(res.Q, Q_a, err_msg=f"{where}: rl.run differs from the loop: Q")
            np.testing.assert_array_equal(
                res.steps, rec_a.steps, err_msg=f"{where}: rl.run differs from the loop: steps"
            )


def check_invariance(part, partner):
    """Run r's numbers depend on r's stream only: not on the run count, n_jobs, or chunking."""
    from .run import run, seed_streams

    learner, strategy = _pair(part, partner)
    world = WORLDS["cliff"]()
    mdp = world.to_mdp()
    for which in (0, 1):
        agent = _agent(learner, strategy, which)
        backend = "numba" if _has_kernels(agent) else "reference"
        where = f"{agent!r} ({backend})"

        def go(runs, n_jobs=1, agent=agent, backend=backend):
            return run(
                world,
                agent,
                episodes=EPISODES,
                runs=runs,
                seed=2,
                backend=backend,
                n_jobs=n_jobs,
                step_records=STEP_CAP,
            )

        five = go(5)
        assert five.steps.sum() > 0, f"{where}: no steps taken"
        for runs in (1, 3):
            fewer = go(runs)
            for field in ("steps", "reward", "updates", "truncated", "Q"):
                np.testing.assert_array_equal(
                    getattr(fewer, field), getattr(five, field)[:runs], err_msg=f"{where}: runs={runs} vs 5: {field}"
                )
            for name in five.episode_records:
                np.testing.assert_array_equal(
                    fewer.episode_records[name],
                    five.episode_records[name][:runs],
                    err_msg=f"{where}: runs={runs}: {name}",
                )
            for name in five.final_state:
                np.testing.assert_array_equal(
                    fewer.final_state[name],
                    five.final_state[name][:runs],
                    err_msg=f"{where}: runs={runs}: final {name}",
                )
        for n_jobs in (2, 3, -1):
            _same_results(go(5, n_jobs), five, f"{where}: n_jobs={n_jobs} vs 1")
        # Chunks: runs 0-1 and 2-4 as two separate loop calls give the rows of one call of 5.
        streams = seed_streams(2, 5)
        whole = _loop(mdp, agent, backend, streams, EPISODES, STEP_CAP)
        for lo, hi in ((0, 2), (2, 5)):
            rec, Q, st = _loop(mdp, agent, backend, streams[lo:hi], EPISODES, STEP_CAP)
            _same_records(rec, whole[0], f"{where}: runs {lo}-{hi - 1} alone", slice(lo, hi))
            np.testing.assert_array_equal(Q, whole[1][lo:hi], err_msg=f"{where}: runs {lo}-{hi - 1} alone: Q")
            np.testing.assert_array_equal(st, whole[2][lo:hi], err_msg=f"{where}: runs {lo}-{hi - 1} alone: streams")
        np.testing.assert_array_equal(whole[1], five.Q, err_msg=f"{where}: the loop differs from rl.run")


# name -> (function, whether it runs once per partner); the order check_part runs them in.
CHECKS: dict[str, tuple[Callable, bool]] = {
    "params": (check_params, False),
    "repr": (check_repr, False),
    "draws": (check_draws, False),
    "terminal": (check_terminal, True),
    "backends": (check_backends, True),
    "invariance": (check_invariance, True),
}


@dataclass(frozen=True)
class Check:
    """One check of one part, paired with one partner or none: ``check(part)`` runs it and raises an
    AssertionError that names the part, the check and the partner."""

    name: str
    partner: type | None = None

    @property
    def id(self) -> str:
        return self.name if self.partner is None else f"{self.name}-{self.partner.__name__}"

    def __call__(self, part) -> None:
        function = CHECKS[self.name][0]
        label = _cls(part).__name__ if isinstance(part, type) else repr(part)
        with_ = "" if self.partner is None else f" with {self.partner.__name__}"
        try:
            function(part, self.partner)
        except Exception as error:
            text = str(error).strip() if isinstance(error, AssertionError) else f"{type(error).__name__}: {error}"
            raise AssertionError(f"{label} fails the {self.name!r} check{with_}: {text}") from error

    def __repr__(self):
        return f"<check {self.id}>"


def checks_for(part, partners=None) -> list[Check]:
    """The checks of one registered part (class or instance), in the order ``check_part`` runs them.

    ``partners``: the parts of the other role the paired checks run with; by default the built-in
    strategies for a learner, the built-in learners for a strategy; ``()`` leaves them out."""
    role = entry(part).role  # a TypeError that says how to register an unregistered part
    if partners is None:
        partners = _builtin("strategy" if role == "learner" else "learner")
    partners = [_cls(p) for p in partners]
    for p in partners:
        if entry(p).role == role:
            raise TypeError(f"partners of the {role} {_cls(part).__name__} must be of the other role, got {p.__name__}")
    # A learner that needs a strategy role (Expected SARSA: policy) pairs only with strategies
    # that have it; rl.run refuses the others by name (rlbook/parts.py, check_roles).
    cls = _cls(part)
    partners = [p for p in partners if not (missing_roles(cls, p) if role == "learner" else missing_roles(p, cls))]
    checks = []
    for name, (_, paired) in CHECKS.items():
        checks += [Check(name, p) for p in partners] if paired else [Check(name)]
    return checks


def check_part(part, partners=None) -> None:
    """Run every check of ``checks_for(part, partners)``; the first failure raises an AssertionError
    naming the part and the check."""
    for check in checks_for(part, partners):
        check(part)


def parametrize_with_checks(parts, partners=None):
    """A ``pytest.mark.parametrize`` over ``("part", "check")``, one test per part and check, with
    ids such as ``Sarsa-backends-EpsilonGreedy``::

        @rl.testing.parametrize_with_checks([MyLearner])
        def test_my_learner(part, check):
            check(part)

    ``partners``: as in ``checks_for``, or a function of the part giving them."""
    import pytest

    pairs = []
    for part in parts:
        chosen = partners(part) if callable(partners) else partners
        pairs += [(part, check) for check in checks_for(part, chosen)]
    ids = [f"{_cls(part).__name__}-{check.id}" for part, check in pairs]
    return pytest.mark.parametrize(("part", "check"), pairs, ids=ids)
