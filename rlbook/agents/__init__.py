"""Reference learners, written to be read (DESIGN.md principle 2).

Prediction (TD(0), Monte Carlo, batch updating) lives in ``prediction.py``; one-step control
(SARSA, Q-learning) lives in ``onestep.py``, written separately; the lead extends this file.
"""

from .prediction import PredictionResult, mc_batch, monte_carlo, td0, td0_batch

__all__ = ["PredictionResult", "td0", "monte_carlo", "td0_batch", "mc_batch"]
