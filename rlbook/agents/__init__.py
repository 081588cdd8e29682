"""Reference learners, written to be read (DESIGN.md principle 2).

Prediction (TD(0), Monte Carlo, batch updating) lives in ``prediction.py``; one-step control
(SARSA, Q-learning, Expected SARSA, Double Q-learning: one shared episode around each learner's
target or update) in ``onestep.py``, the trace learners in ``traces.py``, Dyna-Q and Prioritized
Sweeping in ``planning.py``, and the run loop they share in ``loop.py`` and ``core.py``. The
package's public names are exported from ``rlbook/__init__.py``.
"""

from .prediction import PredictionResult, mc_batch, monte_carlo, td0, td0_batch

__all__ = ["PredictionResult", "td0", "monte_carlo", "td0_batch", "mc_batch"]
