"""``rl.testing.check_part`` on parts registered outside the package (issue 18, item 5): a learner
written here, with its own reference function and numba kernel, passes every check; parts broken
in one way each (a kernel one draw off its reference, a parameter that takes a bad value, an
undocumented draw, a count of draws documented but never made, a terminal value written, a run
that depends on the runs before it) fail it,
with a message that names the part and the check.

The parts are registered for this module's tests only (the ``outside`` fixture) and removed after,
so no other test module sees them in the registry."""

import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("numba")
from numba import njit  # noqa: E402

import rlbook as rl  # noqa: E402
from rlbook.agents.core import sample_outcome, sample_start, stop_requested  # noqa: E402
from rlbook.explore import observe, select  # noqa: E402
from rlbook.fast import core as fast_core  # noqa: E402
from rlbook.fast import explore as fast_explore  # noqa: E402
from rlbook.fast import greedy as fast_greedy  # noqa: E402
from rlbook.greedy import max_value  # noqa: E402
from rlbook.parts import REGISTRY  # noqa: E402
from rlbook.testing import check_part, checks_for, parametrize_with_checks  # noqa: E402

pytestmark = pytest.mark.timeout(600)  # a cold compile of an outside kernel takes a minute at most


# -- an outside learner: Q-learning with its TD error clipped to [-clip, clip] ------------------------
LEAK = [0.0]  # what a careless learner keeps between runs


def clipped_q_episode(
    world, learner, explore, Q, rng, ctx, extra_draw=False, write_terminal=False, leak=False, walk_on=False
):
    next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
    alpha, gamma, clip = learner.alpha, learner.gamma, learner.clip
    s = sample_start(world, rng)
    if terminal[s] and not walk_on:  # started on a terminal state: over before it began
        ctx.episode_extra[0] = 0.0
        return 0, 0.0, 0, False
    if extra_draw:
        rng.random()
    total, updates, clipped = 0.0, 0, 0.0
    if leak:  # the return depends on how many episodes ran before, in any run or call
        LEAK[0] += 1.0
        total += LEAK[0]
    for t in range(world.max_steps):
        if stop_requested(ctx, t):
            break
        a = select(explore, Q, s, rng, ctx)
        k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
        s2, r = next_state[s][a][k], reward[s][a][k]
        total += r
        target = r if terminal[s2] else r + gamma * max_value(Q[s2])
        delta = min(clip, max(-clip, target - Q[s][a]))
        clipped += delta != target - Q[s][a]
        Q[s][a] += alpha * delta
        updates += 1
        observe(explore, s, a, r, s2, alpha * delta, ctx)
        if terminal[s2]:
            if write_terminal:
                Q[s2][0] += alpha * delta
            ctx.episode_extra[0] = clipped
            return t + 1, total, updates, False
        s = s2
    ctx.episode_extra[0] = clipped
    return world.max_steps, total, updates, True


def make_kernel(extra_draw):
    @njit(inline="always")
    def clipped_q_kernel(world, learner, explore, Q, rng, ctx):
        next_state, cum_prob, reward, n_outcomes, terminal = (
            world.next_state,
            world.cum_prob,
            world.reward,
            world.n_outcomes,
            world.terminal,
        )
        alpha, gamma, clip = learner.alpha, learner.gamma, learner.clip
        s = fast_core.sample_start(world, rng)
        if terminal[s]:
            ctx.episode_extra[0] = 0.0
            return 0, 0.0, 0, False
        if extra_draw:  # a constant to numba: compiled in or out
            rng.random()
        total, updates, clipped = 0.0, 0, 0.0
        for t in range(world.max_steps):
            if fast_core.stop_requested(ctx, t):
                break
            a = fast_explore.select(explore, Q, s, rng, ctx)
            k = 0 if n_outcomes[s, a] == 1 else fast_core.sample_outcome(cum_prob, s, a, rng.random())
            s2, r = next_state[s, a, k], reward[s, a, k]
            total += r
            target = r if terminal[s2] else r + gamma * fast_greedy.max_value(Q[s2])
            delta = min(clip, max(-clip, target - Q[s, a]))
            clipped += delta != target - Q[s, a]
            Q[s, a] += alpha * delta
            updates += 1
            fast_explore.observe(explore, s, a, r, s2, alpha * delta, ctx)
            if terminal[s2]:
                ctx.episode_extra[0] = clipped
                return t + 1, total, updates, False
            s = s2
        ctx.episode_extra[0] = clipped
        return world.max_steps, total, updates, True

    return clipped_q_kernel


class _Clipped(rl.Learner):
    """Q-learning with the TD error clipped; records per episode how many updates were clipped."""

    clip = rl.Real(0.5, 0.0, None, low_open=True, doc="the largest |TD error| an update uses")
    EPISODE_RECORDS = ("clipped",)


class ClippedQ(_Clipped):
    pass


class OffByOneDraw(_Clipped):
    """Its kernel draws once more an episode than its reference."""


class ExtraDraw(_Clipped):
    """Its reference draws once more an episode than ``expected_draws`` documents."""


class WritesTerminal(_Clipped):
    """Moves a terminal state's value."""


class WalksFromTerminal(_Clipped):
    """Takes steps from a terminal start state instead of ending the episode there."""


class Leaky(_Clipped):
    """Its returns depend on the episodes run before, in other runs and calls."""


class Lenient(rl.Real):
    """A declaration whose check lets everything through."""

    def check(self, value):
        return value


class TakesNaN(_Clipped):
    clip = Lenient(0.5, 0.0, None, low_open=True)


def draws_once_select(explore, Q, s, rng, ctx):
    return int(rng.random() * len(Q[s]))


class DrawsLess(rl.Strategy):
    """Documents one or two draws a select, but always draws one."""

    DRAWS = (1, 2)


def _episode(**flags):
    def episode(world, learner, explore, Q, rng, ctx):
        return clipped_q_episode(world, learner, explore, Q, rng, ctx, **flags)

    return episode


@pytest.fixture(scope="module")
def outside():
    """Register the outside parts as a student would, for this module only."""
    parts = {
        ClippedQ: dict(episode=clipped_q_episode, kernel=make_kernel(False)),
        OffByOneDraw: dict(episode=clipped_q_episode, kernel=make_kernel(True)),
        ExtraDraw: dict(episode=_episode(extra_draw=True), kernel=None),
        WritesTerminal: dict(episode=_episode(write_terminal=True), kernel=None),
        WalksFromTerminal: dict(episode=_episode(walk_on=True), kernel=None),
        Leaky: dict(episode=_episode(leak=True), kernel=None),
        TakesNaN: dict(episode=clipped_q_episode, kernel=None),
        DrawsLess: dict(select=draws_once_select, kernel=None),
    }
    for cls, functions in parts.items():
        rl.register(**functions)(cls)
    try:
        yield parts
    finally:
        for cls in parts:
            REGISTRY.pop(cls, None)


@pytest.mark.timeout(900)
def test_an_outside_learner_with_its_own_kernel_passes_every_check(outside):
    assert rl.parts.entry(ClippedQ).has_kernel
    # its kernel is its own (not the package's), and it runs on numba by default
    res = rl.run(rl.problems.load("sutton-cliff", max_steps=200), ClippedQ(clip=1.0), episodes=4, runs=2, seed=0)
    assert res.backend == "numba" and res.episode_records["clipped"].sum() > 0
    rl.testing.check_part(ClippedQ)  # with every built-in strategy
    check_part(ClippedQ(alpha=0.3, clip=2.0), partners=[rl.Boltzmann])  # an instance, its own values


def test_a_kernel_one_draw_off_its_reference_fails_the_backends_check(outside):
    with pytest.raises(AssertionError, match=r"^OffByOneDraw fails the 'backends' check with EpsilonGreedy: .*") as got:
        check_part(OffByOneDraw, partners=[rl.EpsilonGreedy])
    assert "reference vs numba" in str(got.value)
    # the same learner with the kernel of its reference passes
    check_part(ClippedQ, partners=[rl.EpsilonGreedy])


@pytest.mark.timeout(300)
@pytest.mark.parametrize(
    "part, check, message",
    [
        (TakesNaN, "params", r"TakesNaN\(clip=nan\) was accepted"),
        (
            ExtraDraw,
            "draws",
            r"drew \[\d+, \d+\] times in its runs; expected_draws\(steps, truncated, updates\) documents",
        ),
        (DrawsLess, "draws", r"DRAWS documents \(1, 2\) draws a select, but 600 selects drew \[1\] only"),
        (WritesTerminal, "terminal", r"a terminal state's value left 0"),
        (WalksFromTerminal, "terminal", r"starting on a terminal state \(reference\): no episode of 0 steps"),
        (Leaky, "invariance", r"\(reference\): runs=1 vs 5: reward"),
    ],
    ids=lambda x: x.__name__ if isinstance(x, type) else None,
)
def test_a_broken_part_fails_the_check_it_breaks(outside, part, check, message):
    partners = [rl.QLearning] if issubclass(part, rl.Strategy) else [rl.EpsilonGreedy]
    with pytest.raises(AssertionError, match=rf"(?s)^{part.__name__} fails the '{check}' check.*{message}"):
        check_part(part, partners=partners)
    # every check before it passes
    for before in checks_for(part, partners):
        if before.name == check:
            break
        before(part)


def test_the_checks_are_listed_cheap_ones_first_and_paired_with_the_other_role():
    names = [c.id for c in checks_for(rl.Sarsa, partners=[rl.Greedy, rl.Boltzmann])]
    assert names == [
        "params",
        "repr",
        "draws",
        "terminal-Greedy",
        "terminal-Boltzmann",
        "backends-Greedy",
        "backends-Boltzmann",
        "invariance-Greedy",
        "invariance-Boltzmann",
    ]
    strategy = {c.partner for c in checks_for(rl.Boltzmann) if c.partner is not None}
    # rlbook's own learners: not the classes rlbook.check registers around a student's code while
    # it grades, which depend on what this process has checked before.
    own = {e.part for e in rl.registered("learner") if e.part.__module__.split(".")[:2] != ["rlbook", "check"]}
    assert strategy == {p for p in own if p.__module__.startswith("rlbook.")}
    rl.check.ch5.student_learners(lambda *a: 0.0, lambda *a: 0.0)  # registers two student classes
    assert {c.partner for c in checks_for(rl.Boltzmann) if c.partner is not None} == strategy
    assert [c.id for c in checks_for(rl.Greedy, partners=())] == ["params", "repr", "draws"]
    with pytest.raises(TypeError, match="must be of the other role"):
        checks_for(rl.Sarsa, partners=[rl.QLearning])

    class Unregistered(rl.Strategy):
        pass

    with pytest.raises(TypeError, match="Unregistered is not registered"):
        checks_for(Unregistered)


def test_parametrize_with_checks_gives_one_readable_case_per_part_and_check():
    mark = parametrize_with_checks(
        [rl.QLearning, rl.Greedy], partners=lambda p: [rl.Uniform] if p is rl.QLearning else ()
    )
    argnames, pairs = mark.args
    assert argnames == ("part", "check")
    assert mark.kwargs["ids"] == [
        "QLearning-params",
        "QLearning-repr",
        "QLearning-draws",
        "QLearning-terminal-Uniform",
        "QLearning-backends-Uniform",
        "QLearning-invariance-Uniform",
        "Greedy-params",
        "Greedy-repr",
        "Greedy-draws",
    ]
    part, check = pairs[2]
    assert part is rl.QLearning and check.name == "draws"
    check(part)  # runs


@pytest.mark.timeout(120)
def test_rlbook_imports_and_lists_checks_without_pytest():
    code = (
        "import sys; sys.modules['pytest'] = None\n"  # import pytest now fails
        "import rlbook as rl\n"
        "assert 'rlbook.testing' not in sys.modules\n"
        "print(len(rl.testing.checks_for(rl.Sarsa)))\n"
        "try:\n"
        "    rl.testing.parametrize_with_checks([rl.Sarsa])\n"
        "except ImportError:\n"
        "    print('needs pytest')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=100, check=True).stdout
    n_strategies = len(rl.testing._builtin("strategy"))  # the fresh process registered no student's
    assert out.split() == [str(3 + 3 * n_strategies), "needs", "pytest"]


def test_the_terminal_check_can_fail_when_q0_is_one(outside):
    # The weakness it replaces: "some value is not 0" holds whenever q0 = 1, whatever the learner
    # did to its terminal values. Here the terminal values move, and the check says so.
    res = rl.run(rl.testing.WORLDS["random-mdp"](), WritesTerminal(q0=1.0), episodes=8, runs=3, seed=1)
    assert np.any(res.Q != 0)
    assert np.any(res.Q[:, -1] != 0)  # the terminal state (the random MDP's last)
    with pytest.raises(AssertionError, match="'terminal' check with Greedy"):
        checks_for(WritesTerminal, partners=[rl.Greedy])[3](WritesTerminal)
