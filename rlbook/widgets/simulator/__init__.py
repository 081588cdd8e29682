"""The Simulator: the successor of the thesis's "RL Basics" GUI (appendix A), in JupyterLab.

``rl.widgets.Simulator()`` builds a maze (from the library, or random, edited by clicking), defines
any number of agents, runs them on a background thread with a progress bar and a Stop button, and
shows the six result panels and each agent's values, policy and greedy path; problems and results
are saved and loaded as plain text, JSON and npz. ``model.py`` holds the pure-Python model
(testable without a front end), ``view.py`` the ipywidgets app around it.
"""

from .model import AgentSpec, PolicyIteration, SimulatorModel, ValueIteration, learner_groups
from .view import Simulator

__all__ = ["Simulator", "SimulatorModel", "AgentSpec", "PolicyIteration", "ValueIteration", "learner_groups"]
