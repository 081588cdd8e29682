"""The small hand-made examples of chapter 2: fig. 2.3 (three optimality models), fig. 2.8
(batch TD against batch Monte Carlo) and Sutton & Barto's random walk (online TD against Monte
Carlo).

``optimality_example()`` rebuilds the MDP of Kaelbling, Littman & Moore (1996, fig. 3), which the
thesis shows as fig. 2.3. From the start state three actions lead into three chains; each chain
ends in a state whose every action loops back to itself and pays a reward for ever. All other
transitions pay 0 and every non-start state behaves the same whatever the action::

    action 0:  start -> a1 -> a2 (+2 for ever)                 first +2 at step 3
    action 1:  start -> b1 -> b2 -> b3 -> b4 -> b5 (+10 ...)   first +10 at step 6
    action 2:  start -> c1 -> ... -> c6 (+11 for ever)         first +11 at step 7

(step 1 is the move out of the start state). The chain lengths are fixed by the numbers KLM
quote: with gamma = 0.9 the three actions are worth 2*0.9^2/0.1 = 16.2, 10*0.9^5/0.1 = 59.0 and
11*0.9^6/0.1 = 58.5, and over a horizon of 5 steps +6, 0, 0. So

* finite horizon h = 4 (the thesis's h): 2 + 2 = 4 against 0 and 0: take the +2 branch;
* discounted, gamma = 0.9: 59.05 > 58.46 > 16.2: take the +10 branch;
* average reward: 2 < 10 < 11: take the +11 branch.

``batch_example()`` is fig. 2.8 (after Sutton & Barto 1998, example 6.4): four recorded episodes,
s1 -> s2 -> s5 with rewards 0, 0, then three times s2 -> s3 -> s4 with rewards 1, 1. Batch Monte
Carlo gives V(s1) = 0 (the one return seen from s1); batch TD(0) gives the value of the
maximum-likelihood Markov model, V(s1) = gamma * V(s2) = 0.75 * (gamma + gamma^2).

``random_walk(n)`` is Sutton & Barto's example 6.2: states A, B, ... between two terminals, each
step left or right with probability 1/2, reward 1 only on leaving at the right end, so that
V(k-th state) = k / (n + 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .mdp import MDP

__all__ = ["optimality_example", "batch_example", "BatchExample", "OPTIMALITY_BRANCHES", "random_walk"]

# (name prefix, number of chain states before the looping state, loop reward)
OPTIMALITY_BRANCHES = (("a", 2, 2.0), ("b", 5, 10.0), ("c", 6, 11.0))


def optimality_example() -> MDP:
    """The fig. 2.3 MDP (14 states, 3 actions, start state 0 named "start").

    Action ``i`` in the start state enters branch ``i`` (+2, +10, +11); elsewhere all three
    actions do the same thing. No state is terminal: it is a continuing task.
    """
    names = ["start"]
    for prefix, length, _ in OPTIMALITY_BRANCHES:
        names += [f"{prefix}{i}" for i in range(1, length + 1)]
    index = {name: i for i, name in enumerate(names)}
    n_states, n_actions = len(names), len(OPTIMALITY_BRANCHES)
    next_state = np.zeros((n_states, n_actions, 1), dtype=np.int64)
    reward = np.zeros((n_states, n_actions, 1))
    for a, (prefix, length, loop_reward) in enumerate(OPTIMALITY_BRANCHES):
        next_state[0, a, 0] = index[f"{prefix}1"]
        for i in range(1, length + 1):
            s = index[f"{prefix}{i}"]
            if i < length:
                next_state[s, :, 0] = index[f"{prefix}{i + 1}"]  # walk down the chain, reward 0
            else:
                next_state[s, :, 0] = s  # the loop that keeps paying
                reward[s, :, 0] = loop_reward
    prob = np.ones((n_states, n_actions, 1))
    n_outcomes = np.ones((n_states, n_actions), dtype=np.int64)
    return MDP.from_outcomes(
        next_state,
        prob,
        reward,
        n_outcomes,
        np.zeros(n_states, dtype=bool),
        start=0,
        max_steps=100,
        name="optimality-example",
        state_names=names,
    )


@dataclass
class BatchExample:
    """Recorded episodes for batch prediction.

    ``episodes`` is a list of episodes, each a list of ``(state, reward, next_state)`` transitions
    with integer states; every episode ends in a terminal state. ``state_names[i]`` names state i.
    """

    episodes: list
    state_names: list
    terminal: np.ndarray

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    def to_mdp(self) -> MDP:
        """The maximum-likelihood (certainty-equivalence) model of the episodes: the observed
        transition frequencies and mean rewards, one action, starts as observed. Its exact values
        are what batch TD(0) converges to."""
        S = self.n_states
        counts = np.zeros((S, S))
        reward_sum = np.zeros((S, S))
        starts = np.zeros(S)
        for episode in self.episodes:
            starts[episode[0][0]] += 1
            for s, r, s2 in episode:
                counts[s, s2] += 1
                reward_sum[s, s2] += r
        P = np.zeros((S, 1, S))
        R = np.zeros((S, 1, S))
        for s in range(S):
            total = counts[s].sum()
            if total == 0:
                P[s, 0, s] = 1.0  # never left (terminal or unseen): absorbing
            else:
                P[s, 0] = counts[s] / total
                R[s, 0] = np.divide(reward_sum[s], counts[s], out=np.zeros(S), where=counts[s] > 0)
        return MDP(
            P,
            R,
            terminal=self.terminal.copy(),
            start=starts / starts.sum(),
            name="batch-example",
            state_names=self.state_names,
        )


def batch_example() -> BatchExample:
    """Fig. 2.8: s1 -> s2 -> s5 (rewards 0, 0) once, s2 -> s3 -> s4 (rewards 1, 1) three times."""
    s1, s2, s3, s4, s5 = range(5)
    episodes = [[(s1, 0.0, s2), (s2, 0.0, s5)]]
    episodes += [[(s2, 1.0, s3), (s3, 1.0, s4)] for _ in range(3)]
    terminal = np.array([False, False, False, True, True])
    return BatchExample(episodes=episodes, state_names=["s1", "s2", "s3", "s4", "s5"], terminal=terminal)


def random_walk(n=5) -> MDP:
    """Sutton & Barto's random walk: states A..E between two terminals, start in the middle; each
    step goes left or right with probability 1/2, only the right end pays 1. V(k) = k/(n+1)."""
    S = n + 2
    P = np.zeros((S, 1, S))
    R = np.zeros((S, 1, S))
    for s in range(1, n + 1):
        P[s, 0, s - 1] = P[s, 0, s + 1] = 0.5
    R[n, 0, n + 1] = 1.0
    P[0, 0, 0] = P[n + 1, 0, n + 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[[0, n + 1]] = True
    names = ["left"] + [chr(ord("A") + i) for i in range(n)] + ["right"]
    return MDP(
        P, R, terminal=terminal, start=(n + 1) // 2, max_steps=10_000, name=f"random-walk-{n}", state_names=names
    )


def max_bias(n_b=10) -> MDP:
    """Sutton & Barto's Example 6.7 (maximisation bias, fig 6.5): from A (start) "left" leads to B
    with 0 and "right" ends the episode with 0; each of B's actions ends it with a reward of mean
    -0.1 and standard deviation 1, drawn as two outcomes (-1.1 or +0.9, each with probability 1/2).
    Going left is worse, though the maximum over B's noisy estimates says otherwise.

    Every state has ``n_b`` actions (the library has one action count per MDP): in A, action 0 is
    "left" and the other ``n_b - 1`` are "right". So an epsilon-greedy agent explores left with
    probability epsilon / n_b, not the book's epsilon / 2 (the optimum to compare with)."""
    if not isinstance(n_b, int) or n_b < 2:
        raise ValueError(f"n_b must be an integer >= 2, got {n_b!r}")
    P, R = np.zeros((4, n_b, 4)), np.zeros((4, n_b, 4))
    P[0, 0, 1] = 1.0  # A, left: to B
    P[0, 1:, 2] = 1.0  # A, right: the end, 0
    P[1, :, 2], R[1, :, 2] = 0.5, -1.1
    P[1, :, 3], R[1, :, 3] = 0.5, 0.9
    P[2, :, 2] = P[3, :, 3] = 1.0
    return MDP(
        P,
        R,
        terminal=np.array([False, False, True, True]),
        name="sutton-max-bias",
        state_names=["A", "B", "end-right", "end-left"],
    )


def gambler(p_heads=0.4, goal=100) -> MDP:
    """Sutton & Barto's gambler's problem (Example 4.3, fig 4.3): capital 1..goal-1, a stake of 1 to
    min(capital, goal - capital) is won with probability ``p_heads`` (doubling it) or lost; reaching
    ``goal`` pays 1 and ends the episode, as does capital 0 (paying 0). Undiscounted.

    Every state has goal // 2 actions (one action count per MDP): action k stakes k + 1, and a stake
    above what the capital allows is the largest allowed one (so those actions tie with it)."""
    if not 0.0 < p_heads < 1.0:
        raise ValueError(f"p_heads must be in (0, 1), got {p_heads!r}")
    if not isinstance(goal, int) or goal < 2:
        raise ValueError(f"goal must be an integer >= 2, got {goal!r}")
    S, A = goal + 1, goal // 2
    P, R = np.zeros((S, A, S)), np.zeros((S, A, S))
    for s in range(1, goal):
        for a in range(A):
            stake = min(a + 1, s, goal - s)
            P[s, a, s + stake] += p_heads
            P[s, a, s - stake] += 1.0 - p_heads
            R[s, a, goal] = 1.0
    P[0, :, 0] = P[goal, :, goal] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[[0, goal]] = True
    start = np.r_[0.0, np.full(goal - 1, 1.0 / (goal - 1)), 0.0]
    return MDP(P, R, terminal=terminal, start=start, name="sutton-gambler", state_names=[str(s) for s in range(S)])


_BLOCKING_OPEN_RIGHT = """
........G
.........
.........
########.
.........
...S.....
"""
_OPEN_LEFT = """
........G
.........
.........
.########
.........
...S.....
"""
_SHORTCUT_BOTH = """
........G
.........
.........
.#######.
.........
...S.....
"""


def _maze_phase(text, name):
    from .grid import GridWorld
    from .rewards import Rewards

    return GridWorld(text.strip("\n"), actions=4, rewards=Rewards.binary(), name=name)


def blocking_maze(switch=1000):
    """Sutton & Barto's blocking maze (fig 8.4): the short way round the wall's right end is closed
    after ``switch`` real steps and a longer way opens at its left end. Reward 1 at the goal."""
    from .changing import ChangingWorld

    return ChangingWorld(
        [(0, _maze_phase(_BLOCKING_OPEN_RIGHT, "blocking-right")), (switch, _maze_phase(_OPEN_LEFT, "blocking-left"))],
        name="sutton-blocking-maze",
    )


def shortcut_maze(switch=3000):
    """Sutton & Barto's shortcut maze (fig 8.5): the way round the wall's left end stays open, and a
    shorter way opens at its right end after ``switch`` real steps. Reward 1 at the goal."""
    from .changing import ChangingWorld

    return ChangingWorld(
        [(0, _maze_phase(_OPEN_LEFT, "shortcut-left")), (switch, _maze_phase(_SHORTCUT_BOTH, "shortcut-both"))],
        name="sutton-shortcut-maze",
    )
