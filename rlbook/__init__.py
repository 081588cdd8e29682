"""rlbook: the library behind a Jupyter course on tabular reinforcement learning.

import rlbook as rl
world = rl.problems.load("sutton-cliff")
agent = rl.QLearning(alpha=0.5, gamma=1.0, explore=rl.EpsilonGreedy(0.1))
res = rl.run(world, agent, episodes=500, runs=10, seed=0)
"""

from importlib import import_module

from . import stats  # intervals and tests on scipy.stats (imported on first use)
from .agents.base import Learner
from .agents.loop import DivergenceError
from .agents.nstep import NStepSarsa
from .agents.onestep import DoubleQLearning, ExpectedSarsa, QLearning, Sarsa
from .agents.planning import DynaQ, DynaQPlus, PrioritizedSweeping
from .agents.prediction import (
    TD,
    LambdaReturn,
    MonteCarlo,
    TDLambda,
    TrueOnlineTD,
    mc_batch,
    monte_carlo,
    td0,
    td0_batch,
)
from .agents.traces import QLambda, QLambdaTheta, SarsaLambda, SarsaLambdaTheta
from .dp import (
    average_reward,
    finite_horizon,
    policy_evaluation,
    policy_improvement,
    policy_iteration,
    q_from_v,
    value_iteration,
)
from .explore import (
    Boltzmann,
    EpsilonGreedy,
    ErrorBased,
    FrequencyBased,
    Greedy,
    MaxBoltzmann,
    RecencyBased,
    Strategy,
    Uniform,
)
from .parts import Bool, Choice, Int, Real, register, registered
from .predict import PredictResult, predict
from .results import Comparison, RunResult
from .run import compare, run
from .scale import ReferenceBackendWarning, sized
from .sweep import SweepResult, sweep
from .worlds import LEGEND, MDP, ChangingWorld, GridWorld, Rewards, generators, problems
from .worlds.gymnasium import from_gymnasium  # gymnasium itself is imported only when called
from .worlds.mdp import greedy_path

__version__ = "0.1.0"

# Modules that pull in matplotlib or numba load on first use, so `import rlbook` stays quick (and
# rl.testing, the parts' conformance checks, which only a part's author needs).
_LAZY = ("plot", "widgets", "figures", "fast", "check", "testing")

__all__ = [
    # worlds
    "GridWorld",
    "ChangingWorld",
    "MDP",
    "Rewards",
    "LEGEND",
    "problems",
    "generators",
    "greedy_path",
    "from_gymnasium",
    # dynamic programming
    "policy_evaluation",
    "policy_improvement",
    "policy_iteration",
    "value_iteration",
    "q_from_v",
    "finite_horizon",
    "average_reward",
    # prediction
    "td0",
    "monte_carlo",
    "td0_batch",
    "mc_batch",
    "predict",
    "PredictResult",
    "TD",
    "MonteCarlo",
    "TDLambda",
    "LambdaReturn",
    "TrueOnlineTD",
    # learners and strategies, and how to declare new ones
    "Learner",
    "Sarsa",
    "QLearning",
    "ExpectedSarsa",
    "DoubleQLearning",
    "Strategy",
    "Greedy",
    "Uniform",
    "EpsilonGreedy",
    "register",
    "registered",
    "Real",
    "Int",
    "Choice",
    # running and results
    "run",
    "compare",
    "RunResult",
    "Comparison",
    "DivergenceError",
    "sweep",
    "SweepResult",
    "sized",
    "ReferenceBackendWarning",
    "stats",
    *_LAZY,
    "doctor",
]


def __getattr__(name):
    if name in _LAZY:
        return import_module(f".{name}", __name__)
    if name == "doctor":  # the function rl.doctor(), loaded on first use (rlbook/diagnose.py)
        from .diagnose import doctor

        globals()["doctor"] = doctor
        return doctor
    raise AttributeError(f"module 'rlbook' has no attribute {name!r}")


def __dir__():
    # Tab completion in Jupyter lists the lazily loaded modules too.
    return sorted(set(globals()) | set(__all__))
