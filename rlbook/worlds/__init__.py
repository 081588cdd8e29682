"""Worlds: grid worlds compiled into the MDP tables that everything else consumes.

``MDP`` (mdp.py) is the one table representation; ``GridWorld`` (grid.py) compiles a text map into
it; ``Rewards`` (rewards.py) is the reward per kind of transition; ``problems`` is the library of
named problems and ``generators`` makes new, always solvable mazes; ``examples`` holds the small
hand-made MDPs of chapter 2 and ``graph`` the searches over the tables (the one breadth-first
search, the goal-first state order). ``gymnasium`` converts to and from Gymnasium environments
(the optional extra ``rlbook[gym]``; gymnasium is imported only when a conversion is called).
"""

from . import examples, generators, graph, problems
from .changing import ChangingWorld
from .grid import LEGEND, GridWorld
from .gymnasium import from_gymnasium, to_gymnasium
from .mdp import MDP
from .rewards import Rewards

__all__ = [
    "ChangingWorld",
    "MDP",
    "GridWorld",
    "Rewards",
    "LEGEND",
    "examples",
    "generators",
    "graph",
    "problems",
    "from_gymnasium",
    "to_gymnasium",
]
