r"""Chapter 1 (thesis ch. 1; the maze of Sutton & Barto's Example 8.1): the first agent's experiments
at the course's sizes.

The lesson calls these without sizes: each one sizes itself with :func:`rlbook.scale.sized`, full
where numba compiles the kernels and lighter where only the reference runs (a Python without numba),
so that the lesson's text never has to.

* :func:`first_agent_runs`: how many independent runs the lesson averages (30);
* :func:`greedy_path_length`: the length of a Q table's greedy path, ``None`` where it loops;
* :func:`shortest_path_runs`: after each of several episode counts, how many runs end on a
  shortest greedy path (50, 200, 500, 1000 and 2000 episodes);
* :func:`random_walker`: Q-learning with epsilon = 1 (30 runs of 200 episodes).
"""

from __future__ import annotations

from ..agents.onestep import QLearning
from ..explore import EpsilonGreedy
from ..run import run
from ..scale import sized
from ..worlds.mdp import greedy_path

__all__ = ["first_agent_runs", "greedy_path_length", "shortest_path_runs", "random_walker"]


def first_agent_runs() -> int:
    """The number of independent runs chapter 1 averages over: 30 (10 without numba)."""
    return sized(30, light=10)


def greedy_path_length(world, Q):
    """The number of steps of ``Q``'s greedy path from the start to a terminal state, or ``None``
    when the greedy policy loops before it gets there."""
    path = greedy_path(world, Q)
    return len(path) - 1 if world.terminal[path[-1]] else None


def shortest_path_runs(world, learner, *, checkpoints=None, runs=None, seed=0) -> dict:
    """``{episodes: how many of the runs end on a shortest greedy path after that many episodes}``.

    Each checkpoint is its own call of ``rl.run`` with the same seed, so the first episodes of every
    checkpoint are the same episodes. Defaults: episodes (50, 200, 500, 1000, 2000) ((50, 1000)
    without numba) and :func:`first_agent_runs` runs.
    """
    checkpoints = sized((50, 200, 500, 1000, 2000), light=(50, 1000)) if checkpoints is None else checkpoints
    runs = first_agent_runs() if runs is None else runs
    shortest = len(world.shortest_path()) - 1
    return {
        n: sum(
            greedy_path_length(world, q) == shortest for q in run(world, learner, episodes=n, runs=runs, seed=seed).Q
        )
        for n in checkpoints
    }


def random_walker(world, *, gamma, alpha=0.1, episodes=None, runs=None, seed=0):
    """Q-learning with epsilon = 1 (every action uniformly random) on ``world``: the ``rl.run`` result
    of 30 runs of 200 episodes (5 runs of 100 without numba)."""
    episodes = sized(200, light=100) if episodes is None else episodes
    runs = sized(30, light=5) if runs is None else runs
    walker = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(1.0))
    return run(world, walker, episodes=episodes, runs=runs, seed=seed)
