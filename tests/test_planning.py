"""Planning (thesis ch. 7): Dyna-Q with N = 0 and Prioritized Sweeping with N = 1 are Q-learning;
the priority queue agrees with a sorted-list model on random operations; more planning learns the
Dyna maze in fewer real steps; the sample model keeps the last outcome seen; bad settings are refused.
Backend equality and draw counts for every strategy: test_conformance.py."""

from types import SimpleNamespace

import numpy as np
import pytest

import rlbook as rl
from rlbook.agents import planning


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_no_planning_is_q_learning(backend):
    for world in (rl.problems.load("sutton-dyna-maze", max_steps=400), rl.problems.load("maze-15x15", max_steps=400)):
        params = dict(alpha=0.3, gamma=0.95, explore=rl.EpsilonGreedy(0.2))
        q = rl.run(world, rl.QLearning(**params), episodes=8, runs=2, seed=3, backend=backend)
        for agent in (rl.DynaQ(**params, n_planning=0), rl.PrioritizedSweeping(**params, n_planning=1)):
            res = rl.run(world, agent, episodes=8, runs=2, seed=3, backend=backend)
            for field in ("steps", "reward", "updates", "truncated", "Q"):
                np.testing.assert_array_equal(getattr(res, field), getattr(q, field), err_msg=field)
            assert res.episode_records["planning_updates"].sum() == 0


def test_updates_are_counted_apart():
    world = rl.problems.load("sutton-dyna-maze")
    res = rl.run(world, rl.DynaQ(n_planning=5), episodes=5, seed=0)
    np.testing.assert_array_equal(res.episode_records["real_updates"], res.steps)
    np.testing.assert_array_equal(res.episode_records["planning_updates"], 5 * res.steps)  # N + 1 updates a step
    np.testing.assert_array_equal(res.updates, 6 * res.steps)
    ps = rl.run(world, rl.PrioritizedSweeping(n_planning=5, eta=0.0), episodes=5, seed=0, step_records=True)
    np.testing.assert_array_equal(ps.episode_records["real_updates"], ps.steps)
    assert np.all(ps.updates <= 5 * ps.steps)  # at most N a step: fewer when the queue runs empty
    queue = ps.step_series("queue_length", 0)
    assert queue.size == ps.steps.sum() and queue.max() > 0


class SortedListQueue:
    """The model: a list of (priority, sequence, pair), highest priority first, then earliest."""

    def __init__(self, capacity):
        self.items, self.capacity, self.clock = [], capacity, 0

    def push(self, pair, priority):
        for i, (p, seq, q) in enumerate(self.items):
            if q == pair:
                if priority > p:
                    self.items[i] = (priority, seq, q)
                return
        if len(self.items) == self.capacity:
            last = min(self.items, key=lambda x: (x[0], -x[1]))
            if not priority > last[0]:
                return
            self.items.remove(last)
        self.items.append((priority, self.clock, pair))
        self.clock += 1

    def pop(self):
        best = max(self.items, key=lambda x: (x[0], -x[1]))
        self.items.remove(best)
        return best[2]


@pytest.mark.parametrize("capacity", [None, 1, 3, 7])
def test_the_priority_queue_agrees_with_a_sorted_list(capacity):
    rng = np.random.default_rng(capacity or 0)
    mdp = SimpleNamespace(n_states=6, n_actions=4, n_outcomes=np.ones((6, 4), dtype=np.int64))
    ws = rl.PrioritizedSweeping(capacity=capacity).arrays(mdp)
    q = SimpleNamespace(**ws)
    model = SortedListQueue(capacity or 24)
    for _ in range(2000):
        if rng.random() < 0.6 or not model.items:
            pair = int(rng.integers(24))
            priority = float(rng.choice([rng.integers(0, 4), rng.random()]))  # ties happen often
            planning.queue_push(q, pair, priority)
            model.push(pair, priority)
        else:
            assert planning.queue_pop(q) == model.pop()
        assert q.heap_n[0] == len(model.items)
        assert sorted(int(p) for p in q.heap_pair[: q.heap_n[0]]) == sorted(x[2] for x in model.items)
        assert all(q.heap_pos[q.heap_pair[i]] == i for i in range(q.heap_n[0]))


def steps_until_the_start_has_value(world, agent, seed, limit=60):
    """Real steps until the start state's value is positive (binary reward: the goal's value has
    reached the start)."""
    start = int(np.argmax(world.to_mdp().start))
    for episodes in range(1, limit + 1):
        res = rl.run(world, agent, episodes=episodes, seed=seed)
        if res.Q[0, start].max() > 0:
            return int(res.steps.sum())
    return 10**9


def test_prioritized_sweeping_with_eta_zero_reaches_the_start_in_fewer_real_steps():
    world = rl.problems.load("sutton-dyna-maze")
    params = dict(alpha=0.5, gamma=0.95, explore=rl.EpsilonGreedy(0.1))
    for seed in range(5):
        ps = steps_until_the_start_has_value(world, rl.PrioritizedSweeping(**params, n_planning=50, eta=0.0), seed)
        q = steps_until_the_start_has_value(world, rl.QLearning(**params), seed)
        assert ps < q, (seed, ps, q)


def test_more_planning_means_fewer_steps_in_early_episodes():
    # Sutton & Barto's fig 8.2: episodes 2-10 on the Dyna maze, 30 seeded runs.
    world = rl.problems.load("sutton-dyna-maze")
    early = {}
    for n in (0, 5, 50):
        res = rl.run(
            world,
            rl.DynaQ(alpha=0.1, gamma=0.95, explore=rl.EpsilonGreedy(0.1), n_planning=n),
            episodes=10,
            runs=30,
            seed=0,
        )
        early[n] = res.steps[:, 1:10].mean()
    assert early[0] > 2 * early[5] > 2 * early[50] * 0.9, early
    assert early[50] < 40


def test_the_sample_model_keeps_the_last_outcome_seen():
    mdp = SimpleNamespace(n_states=4, n_actions=2, n_outcomes=np.ones((4, 2), dtype=np.int64))
    ws = SimpleNamespace(**rl.DynaQ().arrays(mdp), gamma=1.0, alpha=1.0, beta=0.0)
    Q = [[0.0, 0.0], [5.0, 0.0], [7.0, 0.0], [0.0, 0.0]]
    terminal = [False, False, False, True]
    for s2, r in ((1, 0.0), (2, 1.0)):  # a stochastic action: first to 1, then to 2
        planning.note_taken(ws, 0, 0)
        planning.learn_model(ws, 0, 0, r, s2)
    assert ws.n_seen[0] == 1 and ws.n_taken[0] == 1  # listed once
    planning.model_update(ws, Q, terminal, 0, 0)
    assert Q[0][0] == 1.0 + 7.0  # planned from the last outcome, s2 = 2


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: rl.DynaQ(n_planning=-1), r"n_planning must be an integer in \[0,"),
        (lambda: rl.PrioritizedSweeping(n_planning=0), r"n_planning must be an integer in \[1,"),
        (lambda: rl.PrioritizedSweeping(eta=-0.1), r"eta must be in \[0, inf\]"),
        (lambda: rl.PrioritizedSweeping(capacity=0), r"capacity must be an integer in \[1, 2\*\*62\], got 0"),
        (lambda: rl.PrioritizedSweeping(capacity=2.5), "capacity must be an integer"),
    ],
)
def test_bad_settings_are_refused(make, match):
    with pytest.raises((ValueError, TypeError), match=match):
        make()


# -- Sutton & Barto's Prioritized Sweeping (rule="sutton-barto", their sec. 8.4) --------------------
def _chain():
    """0 -> 1 -> 2 (terminal), one action; the second step pays 1."""
    P = np.zeros((3, 1, 3))
    P[0, 0, 1] = P[1, 0, 2] = P[2, 0, 2] = 1.0
    R = np.zeros((3, 1, 3))
    R[1, 0, 2] = 1.0
    return rl.MDP(P, R, terminal=[False, False, True], name="chain")


@pytest.mark.parametrize("backend", ["numba", "reference"])
def test_the_books_sweeping_queues_the_real_pair_by_its_error(backend):
    # By hand, alpha 0.5, gamma 0.9, from Q = 0. The book's rule: step 0 -> 1 has error 0 and is not
    # queued (no update); step 1 -> 2 has error 1: Q(1) = 0.5, then its predecessor (0) has priority
    # 0 + 0.9 * 0.5 = 0.45: Q(0) = 0.225. Two updates, both from the queue. The thesis's rule updates
    # the real pair first whatever its error: the same values from three updates, two of them real.
    params = dict(alpha=0.5, gamma=0.9, n_planning=5, eta=1e-4, explore=rl.Greedy())
    book = rl.run(_chain(), rl.PrioritizedSweeping(**params, rule="sutton-barto"), episodes=1, backend=backend)
    thesis = rl.run(_chain(), rl.PrioritizedSweeping(**params), episodes=1, backend=backend)
    np.testing.assert_allclose(book.Q[0, :2, 0], [0.225, 0.5], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(book.Q, thesis.Q)
    assert (book.updates[0, 0], book.episode_records["real_updates"][0, 0]) == (2, 0)
    assert (thesis.updates[0, 0], thesis.episode_records["real_updates"][0, 0]) == (3, 2)


def test_the_books_sweeping_needs_five_times_fewer_updates_than_dyna_q():
    # Sutton & Barto's Example 8.4 reports 5-10x fewer updates than Dyna-Q on their maze; the
    # thesis's variant (the real pair first, every predecessor ever seen) about 3-4x. Counted as the
    # updates until the greedy path is within 1.2x of the shortest (14 steps): each run is re-run
    # with one episode more (the same seed gives the same first episodes) until it is. 20 runs.
    world = rl.problems.load("sutton-dyna-maze")
    mdp = world.to_mdp()
    start = int(np.flatnonzero(mdp.start)[0])

    def greedy_path_length(Q):
        s, n = start, 0
        while not mdp.terminal[s] and n < 100:
            s, n = mdp.next_state[s, int(np.argmax(Q[s])), 0], n + 1
        return n

    def updates_until_near_optimal(agent, runs=20):
        found = np.full(runs, np.inf)
        for episodes in range(1, 81):
            res = rl.run(world, agent, episodes=episodes, runs=runs, seed=1)
            for r in np.flatnonzero(np.isinf(found)):
                if greedy_path_length(res.Q[r]) <= 1.2 * 14:
                    found[r] = res.updates[r].sum()
            if np.all(np.isfinite(found)):
                break
        return np.median(found)

    params = dict(alpha=0.5, gamma=0.95, n_planning=5, explore=rl.EpsilonGreedy(0.1))
    dyna = updates_until_near_optimal(rl.DynaQ(**params))
    book = updates_until_near_optimal(rl.PrioritizedSweeping(**params, eta=1e-4, rule="sutton-barto"))
    thesis = updates_until_near_optimal(rl.PrioritizedSweeping(**params, eta=1e-4))
    assert dyna / book >= 5.0, (dyna, book)
    assert book < thesis < dyna, (book, thesis, dyna)


def test_the_sweeping_rule_is_a_declared_choice():
    assert "rule='sutton-barto'" in repr(rl.PrioritizedSweeping(rule="sutton-barto"))
    assert planning.PS_RULES.index("sutton-barto") == planning.SUTTON_BARTO
    with pytest.raises(ValueError, match="rule"):
        rl.PrioritizedSweeping(rule="book")
