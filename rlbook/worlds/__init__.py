"""Worlds: grid worlds compiled into the MDP tables that everything else consumes.

``MDP`` (mdp.py) is the one table representation; ``GridWorld`` (grid.py) compiles a text map into
it; ``Rewards`` (rewards.py) is the reward per kind of transition; ``problems`` is the library of
named problems and ``generators`` makes new, always solvable mazes.
"""
from .mdp import MDP
from .rewards import Rewards
from .grid import GridWorld, LEGEND
from . import examples, generators, problems

__all__ = ["MDP", "GridWorld", "Rewards", "LEGEND", "examples", "generators", "problems"]
