"""rlbook: the library behind a Jupyter course on tabular reinforcement learning.

    import rlbook as rl
    world = rl.problems.load("sutton-cliff")
    res = rl.run(world, rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1)),
                 episodes=500, runs=10, seed=0)
"""

from .agents.onestep import QLearning, Sarsa
from .explore import EpsilonGreedy, Greedy, Uniform
from .results import Comparison, RunResult
from .run import compare, run
from .worlds import MDP

__version__ = "0.1.0"
