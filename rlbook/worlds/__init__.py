"""Worlds: grid worlds compiled into the MDP tables that everything else consumes."""
from .mdp import MDP

__all__ = ["MDP"]
