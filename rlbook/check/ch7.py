"""Checks of exercise 7: Dyna-Q's planning loop and one reflection of Prioritized Sweeping.

Both functions work on plain Python structures, the ones the exercise describes:

* ``Q``: a list of rows, ``Q[s][a]``;
* ``model``: a dict ``{(s, a): (s2, r)}``, the last outcome seen of each pair taken (a sample model);
* Dyna-Q: ``seen``, the states observed so far in the order first seen, and ``taken``, a dict
  ``{s: [actions taken in s, in the order first taken]}``;
* Prioritized Sweeping: ``predecessors``, a dict ``{s: [(ps, pa), ...]}`` of the pairs seen to
  lead to s (the most recently found first), and ``queue``, a dict ``{(s, a): priority}``.

Each check first compares the student's function with the reference on many small random cases,
then runs it inside a whole episode loop (given by the check, the library's order of random draws)
and compares the episodes and the Q tables with ``rl.DynaQ`` or ``rl.PrioritizedSweeping`` on the
reference backend, seed for seed, to the last bit.
"""

from __future__ import annotations

import math

import numpy as np

from . import TIME_LIMIT, Fail, Report, call, criterion, num, show
from .cases import problem

__all__ = ["dyna_planning", "ps_reflection", "planning_learner", "sweeping_learner"]


# -- the references ----------------------------------------------------------------------------------
def _reference_dyna_planning(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    """n planning updates of Dyna-Q: each draws a previously observed state, then an action taken
    there (one ``rng.random()`` each), and applies Q-learning's update to the model's outcome."""
    for _ in range(n):
        s = seen[int(rng.random() * len(seen))]
        a = taken[s][int(rng.random() * len(taken[s]))]
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])


def _reference_ps_reflect(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    """One reflection of Prioritized Sweeping on the pair (s, a) just taken off the queue."""
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * (target - Q[s][a])
    best = max(Q[s])
    for ps, pa in predecessors.get(s, []):
        p = abs(model[ps, pa][1] + gamma * best - Q[ps][pa])
        if p > eta and p > queue.get((ps, pa), -math.inf):
            queue[ps, pa] = p


# -- plausible mistakes, to name them in a verdict ------------------------------------------------
def _uniform_pairs(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    pairs = [(s, a) for s in seen for a in taken[s]]
    for _ in range(n):
        s, a = pairs[int(rng.random() * len(pairs))]
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])


def _uniform_pairs_dict_order(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    pairs = list(model)
    for _ in range(n):
        s, a = pairs[int(rng.random() * len(pairs))]
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])


def _integers_draws(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    for _ in range(n):
        s = seen[int(rng.integers(len(seen)))]
        a = taken[s][int(rng.integers(len(taken[s])))]
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])


def _any_action(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    for _ in range(n):
        s = seen[int(rng.random() * len(seen))]
        a = int(rng.random() * len(Q[s]))
        if (s, a) not in model:
            continue
        s2, r = model[s, a]
        target = r if terminal[s2] else r + gamma * max(Q[s2])
        Q[s][a] += alpha * (target - Q[s][a])


def _no_alpha(Q, model, seen, taken, n, alpha, gamma, terminal, rng):
    _reference_dyna_planning(Q, model, seen, taken, n, 1.0, gamma, terminal, rng)


_DYNA_MISTAKES = (
    (
        (_uniform_pairs, _uniform_pairs_dict_order),
        " (you drew a pair uniformly among the observed pairs; Dyna-Q draws a state first, uniformly "
        "among the observed states, then one of the actions taken there)",
    ),
    (
        (_integers_draws,),
        " (draw with int(rng.random() * len(...)), one rng.random() for the state and one for the action: "
        "rng.integers draws other numbers)",
    ),
    (
        (_any_action,),
        " (draw the action among taken[s], the actions taken in s, not among all actions: the model knows "
        "nothing of the others)",
    ),
    ((_no_alpha,), " (each planning update moves Q only alpha of the way to its target)"),
)


def _signed_priority(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * (target - Q[s][a])
    for ps, pa in predecessors.get(s, []):
        p = model[ps, pa][1] + gamma * max(Q[s]) - Q[ps][pa]
        if p > eta and p > queue.get((ps, pa), -math.inf):
            queue[ps, pa] = p


def _abs_update(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * abs(target - Q[s][a])
    for ps, pa in predecessors.get(s, []):
        p = abs(model[ps, pa][1] + gamma * max(Q[s]) - Q[ps][pa])
        if p > eta and p > queue.get((ps, pa), -math.inf):
            queue[ps, pa] = p


def _overwrites(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * (target - Q[s][a])
    for ps, pa in predecessors.get(s, []):
        p = abs(model[ps, pa][1] + gamma * max(Q[s]) - Q[ps][pa])
        if p > eta:
            queue[ps, pa] = p


def _at_least_eta(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * (target - Q[s][a])
    for ps, pa in predecessors.get(s, []):
        p = abs(model[ps, pa][1] + gamma * max(Q[s]) - Q[ps][pa])
        if p >= eta and p > queue.get((ps, pa), -math.inf):
            queue[ps, pa] = p


def _old_values(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
    best = max(Q[s])
    s2, r = model[s, a]
    target = r if terminal[s2] else r + gamma * max(Q[s2])
    Q[s][a] += alpha * (target - Q[s][a])
    for ps, pa in predecessors.get(s, []):
        p = abs(model[ps, pa][1] + gamma * best - Q[ps][pa])
        if p > eta and p > queue.get((ps, pa), -math.inf):
            queue[ps, pa] = p


_PS_MISTAKES = (
    (
        _signed_priority,
        " (the priority is the size of the error, |delta|: a predecessor whose value is too high needs "
        "an update as much as one whose value is too low)",
    ),
    (_abs_update, " (the update uses the signed TD error delta; only the priority is |delta|)"),
    (
        _overwrites,
        " (a pair already in the queue keeps the higher of its two priorities: increase-key never lowers it)",
    ),
    (
        _at_least_eta,
        " (only priorities above eta enter the queue: p > eta, so with eta = 0 a pair without error stays out)",
    ),
    (_old_values, " (compute the predecessors' priorities with the values after the update of Q[s][a])"),
)


# -- random cases ----------------------------------------------------------------------------------
def _random_model(g, n_states, n_actions, n_pairs):
    """A sample model over ``n_pairs`` pairs with the bookkeeping of both algorithms, as a real run
    would have built it (pairs discovered in a random order)."""
    terminal = [False] * (n_states - 1) + [True]
    model, seen, taken, predecessors = {}, [], {}, {}
    order = g.permutation([(s, a) for s in range(n_states - 1) for a in range(n_actions)])
    for s, a in order[:n_pairs]:
        s, a = int(s), int(a)
        s2 = int(g.integers(n_states))
        r = float(g.choice([0.0, -1.0, 1.0, 0.5]))
        if s not in taken:
            seen.append(s)
            taken[s] = []
        taken[s].append(a)
        model[s, a] = (s2, r)
        predecessors.setdefault(s2, []).insert(0, (s, a))
    return model, seen, taken, predecessors, terminal


def _random_q(g, n_states, n_actions, live_terminal=False):
    """A random table. Its terminal state's row is 0, as in a run; with ``live_terminal`` it holds
    other values, which the target must ignore (the terminal rule: the target is r alone)."""
    Q = [[float(x) for x in np.round(g.normal(size=n_actions), 2)] for _ in range(n_states)]
    if not live_terminal:
        Q[-1] = [0.0] * n_actions
    return Q


def _into_terminal(model, terminal):
    return any(terminal[s2] for s2, _ in model.values())


def _copy_q(Q):
    return [list(row) for row in Q]


def _first_difference(got, want):
    for s, (row_g, row_w) in enumerate(zip(got, want)):
        for a, (x, y) in enumerate(zip(row_g, row_w)):
            if not math.isclose(x, y, rel_tol=1e-12, abs_tol=1e-12):
                return s, a, x, y
    return None


# -- exercise 7.1: Dyna-Q's planning loop -------------------------------------------------------------
def _dyna_cases(seeds, live_terminal=False):
    cases = []
    for seed in seeds:
        g = np.random.default_rng(seed)
        S, A = int(g.integers(4, 8)), int(g.integers(2, 5))
        n_pairs = int(g.integers(3, (S - 1) * A + 1))
        model, seen, taken, _, terminal = _random_model(g, S, A, n_pairs)
        cases.append(
            dict(
                Q=_random_q(g, S, A, live_terminal=live_terminal),
                model=model,
                seen=seen,
                taken=taken,
                terminal=terminal,
                n=int(g.integers(1, 12)),
                alpha=float(g.choice([0.1, 0.5])),
                gamma=float(g.choice([0.9, 1.0])),
                seed=int(seed),
            )
        )
    return cases


def _dyna_call(fn, c, i):
    Q = _copy_q(c["Q"])
    taken = {s: list(acts) for s, acts in c["taken"].items()}
    rng = np.random.default_rng(c["seed"])
    try:
        out = call(
            fn, (Q, dict(c["model"]), list(c["seen"]), taken, c["n"], c["alpha"], c["gamma"], c["terminal"], rng), i
        )
    except Fail as fail:
        if "KeyError" in str(fail):
            raise Fail(
                f"{fail} (plan only pairs the model has seen: draw the action among taken[s], the actions "
                "taken in s, not among all actions)"
            ) from None
        raise
    if isinstance(out, list) and len(out) == len(Q):
        Q = out  # returned a new table instead of changing Q: accept
    return Q, float(rng.random())


def dyna_planning(fn, *, quiet=False) -> Report:
    """Check ``fn(Q, model, seen, taken, n, alpha, gamma, terminal, rng)``: n planning updates of
    Dyna-Q. Each draws ``s = seen[int(rng.random() * len(seen))]``, then ``a =
    taken[s][int(rng.random() * len(taken[s]))]``, looks up ``(s2, r) = model[s, a]`` and moves
    ``Q[s][a]`` alpha of the way to ``r`` (s2 terminal) or ``r + gamma * max(Q[s2])``."""
    report = Report("Exercise 7.1 - Dyna-Q's planning loop")

    def run_case(i, c):
        got, next_draw = _dyna_call(fn, c, i)
        want = _copy_q(c["Q"])
        rng = np.random.default_rng(c["seed"])
        _reference_dyna_planning(
            want, c["model"], c["seen"], c["taken"], c["n"], c["alpha"], c["gamma"], c["terminal"], rng
        )
        where = f"case {i} (n={c['n']}, alpha={c['alpha']:g}, gamma={c['gamma']:g}, {len(c['seen'])} states seen)"
        diff = _first_difference(got, want)
        if diff is not None:
            s, a, x, y = diff
            hint = ""
            for variants, text in _DYNA_MISTAKES:
                for variant in variants:
                    other = _copy_q(c["Q"])
                    variant(
                        other,
                        c["model"],
                        c["seen"],
                        c["taken"],
                        c["n"],
                        c["alpha"],
                        c["gamma"],
                        c["terminal"],
                        np.random.default_rng(c["seed"]),
                    )
                    if _first_difference(got, other) is None:
                        hint = text
                        break
                if hint:
                    break
            raise Fail(f"{where}: after planning Q[{s}][{a}] = {num(x)}, expected {num(y)}{hint}")
        if next_draw != float(rng.random()):
            raise Fail(
                f"{where}: your Q table is right, but you drew a different number of random numbers "
                f"(two rng.random() per planning update: the state, then the action)"
            )

    # Cases 4 and 5: the terminal state's row of Q is not 0 and some planned pairs lead into it.
    visible = (
        _dyna_cases([1, 2, 3])
        + [c for c in _dyna_cases(range(30, 60), True) if _into_terminal(c["model"], c["terminal"])][:2]
    )
    # 4 hidden cases here and 2 below, in the grader-only grading/hidden.py
    criterion(report, "n planning updates, drawn and computed as Dyna-Q does", 2, (visible, 4), run_case)

    def episode_case(i, c):
        name, n, episodes, seed, kwargs = c
        _compare_with_library(
            i, name, n, episodes, seed, kwargs, _dyna_learner(fn), "DynaQ", "the Dyna-Q episode of rl.DynaQ"
        )

    visible = [("sutton-dyna-maze", 5, 3, 0, {}), ("maze-15x15", 3, 2, 1, dict(max_steps=300))]
    hidden = 2
    criterion(
        report,
        "inside a Dyna-Q episode: the same episodes and Q table as rl.DynaQ, seed for seed",
        2,
        (visible, hidden),
        episode_case,
    )
    return show(report, quiet)


_LEARNERS: dict = {}


def _student_class(kind, episode):
    """A learner class registered (reference only) with an episode function built on the student's
    code: a subclass of the library's learner, so it has the same parameters."""
    from ..agents import planning
    from ..parts import register

    if kind not in _LEARNERS:
        base = planning.DynaQ if kind == "DynaQ" else planning.PrioritizedSweeping
        _LEARNERS[kind] = type(f"Your{kind}", (base,), {"__doc__": "The learner exercise 7 checks."})
    return register(episode=episode, kernel=None)(_LEARNERS[kind])


def planning_learner(plan):
    """A Dyna-Q learner class whose planning loop is ``plan(Q, model, seen, taken, n, alpha, gamma,
    terminal, rng)``: rl.DynaQ's episode otherwise, registered for the reference backend. Build it
    like ``rl.DynaQ``: ``planning_learner(plan)(alpha=0.1, gamma=0.95, n_planning=5)``."""
    return _dyna_learner(plan)


def sweeping_learner(reflect):
    """A Prioritized Sweeping learner class whose reflections are ``reflect(Q, model, predecessors,
    queue, s, a, alpha, gamma, eta, terminal)``: rl.PrioritizedSweeping's episode otherwise
    (unbounded queue), registered for the reference backend."""
    return _ps_learner(reflect)


def _dyna_learner(plan):
    """rl.DynaQ's episode with the planning loop replaced by ``plan`` (Python structures)."""
    from ..agents.core import sample_outcome, sample_start
    from ..explore import observe, select

    store = {}

    def episode(world, learner, explore, Q, rng, ctx):
        if ctx.episode == 0:  # a new run: a new model
            store.update(model={}, seen=[], taken={})
        model, seen, taken = store["model"], store["seen"], store["taken"]
        next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
        s = sample_start(world, rng)
        total, real, planned = 0.0, 0, 0
        for t in range(world.max_steps):
            a = select(explore, Q, s, rng, ctx)
            k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
            s2, r = next_state[s][a][k], reward[s][a][k]
            total += r
            target = r if terminal[s2] else r + learner.gamma * max(Q[s2])
            delta = target - Q[s][a]
            Q[s][a] += learner.alpha * delta
            real += 1
            observe(explore, s, a, r, s2, learner.alpha * delta, ctx)
            if (s, a) not in model:
                if s not in taken:
                    seen.append(s)
                    taken[s] = []
                taken[s].append(a)
            model[s, a] = (s2, r)
            out = plan(Q, model, seen, taken, learner.n_planning, learner.alpha, learner.gamma, terminal, rng)
            if isinstance(out, list) and len(out) == len(Q) and out is not Q:
                Q[:] = out
            planned += learner.n_planning
            if terminal[s2]:
                ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
                return t + 1, total, real + planned, False
            s = s2
        ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
        return world.max_steps, total, real + planned, True

    return _student_class("DynaQ", episode)


def _compare_with_library(i, name, n, episodes, seed, kwargs, learner, kind, what):
    from ..agents.planning import DynaQ, PrioritizedSweeping
    from ..explore import EpsilonGreedy
    from ..run import run

    world = problem(name, **kwargs)
    params = dict(alpha=0.5, gamma=0.95, explore=EpsilonGreedy(0.1), n_planning=n)
    if kind == "PS":
        params["eta"] = 0.0
    ref_class = DynaQ if kind == "DynaQ" else PrioritizedSweeping
    mine = call(
        lambda: run(world, learner(**params), episodes=episodes, seed=seed, backend="reference", progress=False),
        (),
        i,
        limit=10 * TIME_LIMIT,
    )
    ref = run(world, ref_class(**params), episodes=episodes, seed=seed, backend="reference", progress=False)
    where = f"case {i} ({name}, N={n}, seed {seed})"
    for e in range(episodes):
        for field_name, unit in (("steps", "steps"), ("reward", "total reward"), ("updates", "value updates")):
            got, want = getattr(mine, field_name)[0, e], getattr(ref, field_name)[0, e]
            if got != want:
                raise Fail(f"{where}: episode {e + 1} has {num(got)} {unit}, expected {num(want)} as in {what}")
    diff = np.argwhere(mine.Q[0] != ref.Q[0])
    if diff.size:
        s, a = diff[0]
        raise Fail(
            f"{where}: after {episodes} episodes Q[{s}, {a}] = {num(mine.Q[0, s, a])}, expected {num(ref.Q[0, s, a])}"
        )


# -- exercise 7.2: one reflection of Prioritized Sweeping ------------------------------------------
def _ps_cases(seeds, live_terminal=False):
    cases = []
    for seed in seeds:
        g = np.random.default_rng(seed)
        S, A = int(g.integers(4, 8)), int(g.integers(2, 4))
        model, _, _, predecessors, terminal = _random_model(g, S, A, (S - 1) * A)  # every pair seen
        Q = _random_q(g, S, A, live_terminal=live_terminal)
        pairs = [p for p in model]
        if live_terminal:  # the pair reflected leads into the terminal state: its target is r alone
            pairs_in = [p for p in pairs if terminal[model[p][0]]]
            s, a = pairs_in[int(g.integers(len(pairs_in)))] if pairs_in else pairs[int(g.integers(len(pairs)))]
        else:
            s, a = pairs[int(g.integers(len(pairs)))]
        # Some predecessors of s are queued already, with high and with low priorities; never (s, a)
        # itself, which has just been taken off the queue.
        queue = {}
        for p in g.permutation(len(pairs))[: len(pairs) // 2]:
            if pairs[p] != (s, a):
                queue[pairs[p]] = float(np.round(g.choice([0.05, 0.3, 2.0, 5.0]), 2))
        cases.append(
            dict(
                Q=Q,
                model=model,
                predecessors=predecessors,
                queue=queue,
                s=s,
                a=a,
                alpha=float(g.choice([0.2, 0.5])),
                gamma=float(g.choice([0.9, 1.0])),
                eta=float(g.choice([0.0, 0.1, 0.5])),
                terminal=terminal,
            )
        )
    return cases


def _eta_zero_case():
    """Two predecessors without any error after the update, and eta = 0: both must stay out."""
    after = 0.9 * 0.75  # gamma * max Q[1] once Q[1][0] has moved from 0.5 to 0.75
    Q = [[after, 0.0], [0.5, after], [0.0, 0.0]]
    model = {(0, 0): (1, 0.0), (0, 1): (0, 0.0), (1, 0): (2, 1.0), (1, 1): (1, 0.0)}
    predecessors = {1: [(1, 1), (0, 0)], 0: [(0, 1)], 2: [(1, 0)]}
    return dict(
        Q=Q,
        model=model,
        predecessors=predecessors,
        queue={},
        s=1,
        a=0,
        alpha=0.5,
        gamma=0.9,
        eta=0.0,
        terminal=[False, False, True],
    )


def _ps_args(c):
    return (
        _copy_q(c["Q"]),
        dict(c["model"]),
        {k: list(v) for k, v in c["predecessors"].items()},
        dict(c["queue"]),
        c["s"],
        c["a"],
        c["alpha"],
        c["gamma"],
        c["eta"],
        c["terminal"],
    )


def _same_queue(got, want):
    return set(got) == set(want) and all(math.isclose(got[k], want[k], rel_tol=1e-12, abs_tol=1e-12) for k in want)


def _queue_text(q):
    return "{" + ", ".join(f"{k}: {num(v)}" for k, v in sorted(q.items())) + "}"


def ps_reflection(fn, *, quiet=False) -> Report:
    """Check ``fn(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal)``: one reflection
    of Prioritized Sweeping on the pair (s, a) just taken off the queue. Update ``Q[s][a]`` from the
    model with Q-learning's update (the signed TD error); then for every predecessor (ps, pa) of s,
    ``p = |r + gamma * max(Q[s]) - Q[ps][pa]|`` with ``r`` the predecessor's reward in the model,
    and if ``p > eta`` queue it with priority p, or raise its priority to p if it is queued lower
    (never lower it). Changes ``Q`` and ``queue`` in place."""
    report = Report("Exercise 7.2 - one reflection of Prioritized Sweeping")

    def run_case(i, c):
        args = _ps_args(c)
        call(fn, args, i)
        got_q, got_queue = args[0], args[3]
        want = _ps_args(c)
        _reference_ps_reflect(*want)
        want_q, want_queue = want[0], want[3]
        where = f"case {i} (pair {(c['s'], c['a'])}, alpha={c['alpha']:g}, gamma={c['gamma']:g}, eta={c['eta']:g})"

        def hint():
            for variant, text in _PS_MISTAKES:
                other = _ps_args(c)
                variant(*other)
                if _first_difference(got_q, other[0]) is None and _same_queue(got_queue, other[3]):
                    return text
            return ""

        diff = _first_difference(got_q, want_q)
        if diff is not None:
            s, a, x, y = diff
            raise Fail(f"{where}: Q[{s}][{a}] = {num(x)} after the reflection, expected {num(y)}{hint()}")
        if not _same_queue(got_queue, want_queue):
            extra = sorted(set(got_queue) - set(want_queue))
            missing = sorted(set(want_queue) - set(got_queue))
            wrong = sorted(
                k
                for k in set(got_queue) & set(want_queue)
                if not math.isclose(got_queue[k], want_queue[k], rel_tol=1e-12, abs_tol=1e-12)
            )
            if missing:
                what = f"pair {missing[0]} should be in the queue with priority {num(want_queue[missing[0]])}"
            elif extra:
                what = f"pair {extra[0]} should not be in the queue (you gave it {num(got_queue[extra[0]])})"
            else:
                k = wrong[0]
                what = f"pair {k} has priority {num(got_queue[k])}, expected {num(want_queue[k])}"
            raise Fail(f"{where}: {what}{hint()}")

    visible = _ps_cases([1, 2, 3, 4]) + [_eta_zero_case()] + _ps_cases([5, 6], live_terminal=True)
    hidden = 5  # 5 hidden cases here and 2 below, in the grader-only grading/hidden.py
    criterion(
        report,
        "one reflection: the signed update, then |delta| priorities with increase-key",
        2,
        (visible, hidden),
        run_case,
    )

    def episode_case(i, c):
        name, n, episodes, seed, kwargs = c
        try:
            _compare_with_library(i, name, n, episodes, seed, kwargs, _ps_learner(fn), "PS", "rl.PrioritizedSweeping")
        except Fail as fail:
            raise Fail(f"{fail}{_ps_diagnosis(fn, name, n, episodes, seed, kwargs)}") from None

    visible = [("sutton-dyna-maze", 5, 3, 0, {}), ("maze-15x15", 4, 2, 1, dict(max_steps=300))]
    hidden = 2
    criterion(
        report,
        "inside a Prioritized Sweeping episode: the same episodes and Q table as rl.PrioritizedSweeping",
        2,
        (visible, hidden),
        episode_case,
    )
    return show(report, quiet)


def _ps_diagnosis(fn, name, n, episodes, seed, kwargs):
    """Why a Prioritized Sweeping run differs: the run again, each reflection of the student's
    compared with the rule's on the same inputs. A different Q table or queue content is a wrong
    reflection; the same content with new pairs queued in another order changes which of two tied
    pairs comes out first (the pair queued first does)."""
    found = []

    def watched(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal):
        want_q, want_queue = _copy_q(Q), dict(queue)
        before = list(queue)
        _reference_ps_reflect(want_q, model, predecessors, want_queue, s, a, alpha, gamma, eta, terminal)
        fn(Q, model, predecessors, queue, s, a, alpha, gamma, eta, terminal)
        if not found:
            if _first_difference(Q, want_q) is not None or not _same_queue(queue, want_queue):
                found.append(
                    f" (a reflection of pair {(s, a)} differs from the rule inside the run: see the reflection "
                    "criterion above)"
                )
            elif [p for p in queue if p not in before] != [p for p in want_queue if p not in before]:
                found.append(
                    " (ties in the queue go to the pair queued first: your reflection queues new pairs in another "
                    "order than predecessors[s] lists them)"
                )

    try:
        from ..agents.planning import PrioritizedSweeping  # noqa: F401
        from ..explore import EpsilonGreedy
        from ..run import run

        params = dict(alpha=0.5, gamma=0.95, explore=EpsilonGreedy(0.1), n_planning=n, eta=0.0)
        call(
            lambda: run(problem(name, **kwargs), _ps_learner(watched)(**params), episodes=episodes, seed=seed,
                        backend="reference", progress=False),
            (),
            0,
            limit=10 * TIME_LIMIT,
        )  # fmt: skip
    except Fail:
        pass
    return found[0] if found else ""


def _ps_learner(reflect):
    """rl.PrioritizedSweeping's episode (unbounded queue) with each reflection done by ``reflect``;
    the queue is a dict, ties go to the pair queued first as in the library's heap."""
    from ..agents.core import sample_outcome, sample_start
    from ..explore import observe, select

    store = {}

    def number_new(queue, seq):
        """Give every pair new in the queue the next sequence number (in the order queued)."""
        for pair in queue:
            if pair not in seq:
                seq[pair] = store["clock"]
                store["clock"] += 1
        for pair in list(seq):
            if pair not in queue:
                del seq[pair]

    def episode(world, learner, explore, Q, rng, ctx):
        if ctx.episode == 0:
            store.update(model={}, predecessors={}, queue={}, seq={}, clock=0)
        model, predecessors, queue, seq = store["model"], store["predecessors"], store["queue"], store["seq"]
        next_state, cum_prob, reward, n_outcomes, terminal = world[:5]
        s = sample_start(world, rng)
        total, real, planned = 0.0, 0, 0
        for t in range(world.max_steps):
            a = select(explore, Q, s, rng, ctx)
            k = 0 if n_outcomes[s][a] == 1 else sample_outcome(cum_prob, s, a, rng.random())
            s2, r = next_state[s][a][k], reward[s][a][k]
            total += r
            model[s, a] = (s2, r)
            found = predecessors.setdefault(s2, [])
            if (s, a) not in found:
                found.insert(0, (s, a))  # the most recently found first, as the library's lists
            queue[s, a] = math.inf  # the real pair first, whatever its error
            number_new(queue, seq)
            for n in range(learner.n_planning):
                if not queue:
                    break
                top = max(queue, key=lambda p: (queue[p], -seq[p]))
                del queue[top]
                del seq[top]
                before = Q[top[0]][top[1]]
                reflect(
                    Q, model, predecessors, queue, top[0], top[1], learner.alpha, learner.gamma, learner.eta, terminal
                )
                number_new(queue, seq)
                if n == 0:
                    real += 1
                    observe(explore, s, a, r, s2, Q[s][a] - before, ctx)
                else:
                    planned += 1
            if terminal[s2]:
                ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
                return t + 1, total, real + planned, False
            s = s2
        ctx.episode_extra[0], ctx.episode_extra[1] = real, planned
        return world.max_steps, total, real + planned, True

    return _student_class("PS", episode)


# -- 7.4 an experiment: how much planning pays? (issue 20) ---------------------------------------------------
#: Exercise 7.4's experiment, fixed so that the check can re-run it.
EXPERIMENT_7 = dict(world="sutton-dyna-maze", alpha=0.1, gamma=0.95, epsilon=0.1, episodes=20, runs=10, seed=0,
                    planning=(5, 50))  # fmt: skip
_EXPERIMENT_7_KEYS = ("five_vs_none", "fifty_vs_five", "verdict_five", "verdict_fifty", "updates_ratio")
_VERDICTS_7 = ("fewer", "more", "undecided")
_RERUN_7: list = []


def _planning_numbers():
    """Exercise 7.4's numbers as the check computes them: the real steps of Dyna-Q(5) minus
    Q-learning's and of Dyna-Q(50) minus Dyna-Q(5) (Welch over the runs), and the ratio of the
    mean total updates of Dyna-Q(50) to Dyna-Q(5)."""
    if not _RERUN_7:
        from ..agents.onestep import QLearning
        from ..agents.planning import DynaQ
        from ..explore import EpsilonGreedy
        from ..run import compare

        e = EXPERIMENT_7
        few, many = e["planning"]
        settings = dict(alpha=e["alpha"], gamma=e["gamma"], explore=EpsilonGreedy(e["epsilon"]))
        agents = {
            "Q-learning": QLearning(**settings),
            f"Dyna-Q({few})": DynaQ(**settings, n_planning=few),
            f"Dyna-Q({many})": DynaQ(**settings, n_planning=many),
        }
        cmp = compare(problem(e["world"]), agents, episodes=e["episodes"], runs=e["runs"], seed=e["seed"],
                      progress=False)  # fmt: skip
        five = cmp.difference(f"Dyna-Q({few})", "Q-learning", metric="steps")
        fifty = cmp.difference(f"Dyna-Q({many})", f"Dyna-Q({few})", metric="steps")
        ratio = cmp[f"Dyna-Q({many})"].updates.sum(axis=1).mean() / cmp[f"Dyna-Q({few})"].updates.sum(axis=1).mean()
        _RERUN_7.append((five, fifty, float(ratio)))
    return _RERUN_7[0]


def planning_verdict(fn, *, quiet=False) -> Report:
    """Check ``fn()``, exercise 7.4's experiment on the Dyna maze (20 episodes, 10 runs from seed 0):
    ``five_vs_none`` and ``fifty_vs_five``, each ``(mean, low, high)``, the difference of the total real
    steps of Dyna-Q(5) minus Q-learning and of Dyna-Q(50) minus Dyna-Q(5) with Welch's 95 % interval;
    a verdict for each (``"fewer"``, ``"more"`` or ``"undecided"`` real steps for the first-named
    learner), and ``updates_ratio``, Dyna-Q(50)'s mean total updates over Dyna-Q(5)'s."""
    from .ch1 import _experiment_answer, _near

    report = Report("Exercise 7.4 - Experiment: how much planning pays?")
    answer = _experiment_answer(fn, _EXPERIMENT_7_KEYS, "my_planning_experiment")
    five, fifty, ratio = _planning_numbers()
    one = ([None], [])

    def interval(key, d, what):
        def run_case(i, _):
            got = answer[key]
            try:
                values = [float(x) for x in got]
            except (TypeError, ValueError):
                values = []
            if len(values) != 3 or not all(_near(g, w) for g, w in zip(values, (d.mean, d.low, d.high))):
                hint = " (the difference the other way round?)" if values and _near(values[0], -d.mean) else ""
                raise Fail(
                    f"{key} is {got!r}; re-running the comparison the check finds {num(d.mean)} "
                    f"[{num(d.low)}, {num(d.high)}] ({what}, total steps over the runs){hint}"
                )

        return run_case

    def verdicts(i, _):
        for key, d in (("verdict_five", five), ("verdict_fifty", fifty)):
            want = "undecided" if not d.excludes_zero else ("fewer" if d.mean < 0 else "more")
            if answer[key] != want:
                raise Fail(
                    f"{key} should be {want!r}: the interval [{num(d.low)}, {num(d.high)}] "
                    f"{'excludes' if d.excludes_zero else 'includes'} 0"
                )
        if not _near(answer["updates_ratio"], ratio):
            raise Fail(f"updates_ratio is {answer['updates_ratio']!r}; the check finds {num(ratio)}")

    criterion(report, "Dyna-Q(5) against Q-learning (re-run by the check)", 1, one,
              interval("five_vs_none", five, "Dyna-Q(5) minus Q-learning"))  # fmt: skip
    criterion(report, "Dyna-Q(50) against Dyna-Q(5) (re-run by the check)", 1, one,
              interval("fifty_vs_five", fifty, "Dyna-Q(50) minus Dyna-Q(5)"))  # fmt: skip
    criterion(report, "the verdicts follow from the intervals, and the cost in updates", 2, one, verdicts)
    return show(report, quiet)


__all__ += ["planning_verdict", "EXPERIMENT_7"]
