"""``rl.predict``: many seeded runs of a prediction method, with RMS error curves against the truth.

::

    walk = rl.problems.load("random-walk-19")
    res = rl.predict(walk, rl.TD(alpha=0.4, n=4), episodes=10, runs=100, seed=0)
    res.mean_rms()      # the measure of S&B fig 7.2: RMS error over the states, mean over episodes and runs
    res.rms_curve()     # per episode, mean over runs

What a call does. Each run starts from ``V0`` (default 0; terminal states are always 0) and plays
``episodes`` episodes with the policy, learning from each with the method (``rl.TD``,
``rl.MonteCarlo``, ``rl.TDLambda``, ``rl.LambdaReturn``, ``rl.TrueOnlineTD``; their updates are
documented in ``rlbook/agents/prediction.py``). The result holds the values before the first and
after every episode, ``V`` of shape (runs, episodes + 1, S), and their RMS error over the
non-terminal states against ``truth``, ``rms`` of shape (runs, episodes): ``rms[r, e]`` is the
error of ``V[r, e + 1]``, after episode ``e``.

``truth`` defaults to the exact V^pi, from a linear solve of the Bellman equation over the
non-terminal states, V = r_pi + gamma P_pi V (rlbook's DP policy evaluation above 2000 of them).

Policy: an (S, A) array of action probabilities (or (S,) actions). It may be omitted when every
non-terminal state has one action (the random walks); otherwise it is refused, by name.

Seeds and draws (as ``rl.run``, rlbook/run.py): run ``r`` draws from the PCG64 stream of
``numpy.random.SeedSequence(seed).spawn(runs)[r]``, so run ``r`` gets the same numbers whatever
``runs`` is. Within an episode, in this order: the start state, one ``rng.random()`` and only if
more than one state can start (a start on a terminal state is an episode of 0 steps); then at each
step the action, one draw and only if pi(.|s) gives more than one action a probability > 0 (the
first a with u < the cumulative probability), then the outcome, one draw and only if the action
has more than one outcome. The methods draw nothing. An episode stops at a terminal state or after
``world.max_steps`` steps (``truncated``).

Backends: ``"numba"`` runs ``rlbook/fast/prediction.py`` on worker threads (one per core, each taking
the next run), ``"reference"`` the plain Python of ``rlbook/agents/prediction.py`` in the calling
thread; they give identical values, to the last bit (a run's numbers depend on its stream only).
``"auto"`` takes numba when it imports. Jupyter's interrupt stops either (``rlbook/workers.py``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from ._validate import check_choice, check_int, check_real
from .agents.loop import generator
from .agents.prediction import PredictionMethod, policy_tables, run_prediction
from .run import seed_streams
from .scale import note_reference_backend, numba_available
from .workers import new_control, run_workers
from .worlds.mdp import as_mdp, policy_matrix

__all__ = ["predict", "PredictResult", "true_values"]

BACKENDS = ("auto", "numba", "reference")
MAX_VALUE_BYTES = 2**30  # the value history of one call: runs x (episodes + 1) x S floats
LINEAR_SOLVE_STATES = 2000  # above this many non-terminal states the truth comes from DP


@dataclass
class PredictResult:
    """What ``rl.predict`` returns.

    ``V`` (runs, episodes + 1, S): the values before the first episode (``V[:, 0]``, V0) and after
    each; ``rms`` (runs, episodes): the RMS error over the non-terminal states of ``V[:, 1:]``
    against ``truth`` (S,); ``steps``, ``truncated``, ``updates`` (runs, episodes): each episode's
    length, whether it was cut off by ``max_steps``, and the value updates it made."""

    V: np.ndarray
    rms: np.ndarray
    truth: np.ndarray
    steps: np.ndarray
    truncated: np.ndarray
    updates: np.ndarray
    method: PredictionMethod
    world: str = ""
    gamma: float = 1.0
    seed: int = 0
    backend: str = "reference"
    terminal: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    @property
    def runs(self) -> int:
        return self.rms.shape[0]

    @property
    def episodes(self) -> int:
        return self.rms.shape[1]

    @property
    def final(self) -> np.ndarray:
        """The values after the last episode, (runs, S)."""
        return self.V[:, -1]

    def mean_rms(self) -> float:
        """The RMS error averaged over episodes and runs: the measure of S&B figs 7.2 and 12.3."""
        return float(self.rms.mean())

    def rms_curve(self) -> np.ndarray:
        """The RMS error after each episode, averaged over runs, (episodes,)."""
        return self.rms.mean(axis=0)

    def final_rms(self) -> float:
        """The RMS error after the last episode, averaged over runs."""
        return float(self.rms[:, -1].mean())

    def rms_se(self) -> float:
        """The standard error over runs of the per-run mean RMS error (0 with one run)."""
        per_run = self.rms.mean(axis=1)
        return float(per_run.std(ddof=1) / np.sqrt(per_run.size)) if per_run.size > 1 else 0.0

    def __repr__(self):
        return (
            f"PredictResult({self.method!r} on {self.world!r}: {self.runs} runs x {self.episodes} episodes, "
            f"mean RMS {self.mean_rms():.4g}, final RMS {self.final_rms():.4g}, backend={self.backend!r})"
        )


def true_values(world, policy=None, *, gamma=1.0) -> np.ndarray:
    """The exact V^pi, (S,) with 0 at the terminal states: a linear solve of V = r_pi + gamma P_pi V
    over the non-terminal states (rlbook's DP policy evaluation above 2000 of them). A ValueError
    if V^pi is not finite (gamma = 1 and a policy that may never reach a terminal state)."""
    mdp = as_mdp(world)
    pi = _policy(mdp, policy)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    return _truth(mdp, pi, gamma)


def _truth(mdp, pi, gamma):
    S = mdp.n_states
    live = np.flatnonzero(~mdp.terminal)
    if live.size > LINEAR_SOLVE_STATES:
        from .dp import policy_evaluation

        res = policy_evaluation(mdp, pi, gamma=gamma, residual=1e-12)
        if not res.converged or not np.all(np.isfinite(res.V)):
            raise ValueError(_IMPROPER.format(name=mdp.name))
        return np.where(mdp.terminal, 0.0, res.V)
    # P_pi and r_pi from the outcome tables: P_pi[s, s'] = sum_a pi(a|s) sum_k p_k [s'_k = s'].
    weight = pi[:, :, None] * mdp.prob  # (S, A, K)
    P = np.zeros((S, S))
    rows = np.broadcast_to(np.arange(S)[:, None, None], mdp.next_state.shape)
    np.add.at(P, (rows, mdp.next_state), weight)
    r = np.sum(weight * mdp.reward, axis=(1, 2))
    A = np.eye(live.size) - gamma * P[np.ix_(live, live)]
    try:
        v = np.linalg.solve(A, r[live])
    except np.linalg.LinAlgError:
        raise ValueError(_IMPROPER.format(name=mdp.name)) from None
    if not np.all(np.isfinite(v)) or np.abs(A @ v - r[live]).max() > 1e-8 * max(1.0, np.abs(v).max()):
        raise ValueError(_IMPROPER.format(name=mdp.name))
    V = np.zeros(S)
    V[live] = v
    return V


_IMPROPER = (
    "V^pi of {name!r} is not finite under this policy and gamma (with gamma = 1 the policy must reach a "
    "terminal state from every state with probability 1): pass truth=, or gamma < 1"
)


def _policy(mdp, policy):
    if policy is not None:
        return policy_matrix(policy, mdp.n_states, mdp.n_actions)
    allowed = getattr(mdp, "action_mask", None)
    if allowed is None:
        allowed = np.ones((mdp.n_states, mdp.n_actions), dtype=bool)
    allowed = np.asarray(allowed, dtype=bool)
    counts = allowed.sum(axis=1)
    several = np.flatnonzero((counts != 1) & ~mdp.terminal)
    if several.size:
        s = int(several[0])
        raise ValueError(
            f"policy is needed: state {s} of {mdp.name!r} has {int(counts[s])} actions (it may be omitted only "
            f"when every non-terminal state has one); pass an (S, A) array of action probabilities, e.g. "
            f"np.full(({mdp.n_states}, {mdp.n_actions}), 1 / {mdp.n_actions}) for the uniform random policy"
        )
    pi = np.zeros((mdp.n_states, mdp.n_actions))
    pi[np.arange(mdp.n_states), np.argmax(allowed, axis=1)] = 1.0
    return pi


def _choose_backend(backend):
    check_choice("backend", backend, BACKENDS)
    if backend == "auto":
        if numba_available():
            return "numba"
        note_reference_backend()
        return "reference"
    if backend == "numba":
        from .fast import require_numba

        require_numba("backend='numba'")
    return backend


def predict(
    world,
    method,
    *,
    policy=None,
    episodes,
    runs=1,
    seed=0,
    gamma=1.0,
    V0=None,
    truth=None,
    backend="auto",
) -> PredictResult:
    """Run a prediction method: ``runs`` seeded runs of ``episodes`` episodes each (module docstring).

    ``world``: an MDP or GridWorld; ``method``: ``rl.TD(...)``, ``rl.MonteCarlo(...)``,
    ``rl.TDLambda(...)``, ``rl.LambdaReturn(...)`` or ``rl.TrueOnlineTD(...)``; ``policy``: (S, A)
    probabilities or (S,) actions, omitted only where every non-terminal state has one action;
    ``gamma``: the discount (1 for the book's walks); ``V0``: the initial values (S,), default 0;
    ``truth``: the values the RMS error is measured against (S,), default the exact V^pi.
    Returns a :class:`PredictResult`: ``V`` (runs, episodes + 1, S), ``rms`` (runs, episodes).
    """
    mdp = as_mdp(world)
    if isinstance(method, type) and issubclass(method, PredictionMethod):
        raise TypeError(f"method must be a prediction method instance such as {method.example}, got the class itself")
    if not isinstance(method, PredictionMethod):
        raise TypeError(
            "method must be a prediction method: rl.TD(alpha, n=1), rl.MonteCarlo(alpha=None, first_visit=True), "
            f"rl.TDLambda(alpha, lam), rl.LambdaReturn(alpha, lam) or rl.TrueOnlineTD(alpha, lam); got {method!r}"
        )
    episodes = check_int("episodes", episodes, 1)
    runs = check_int("runs", runs, 1)
    seed = check_int("seed", seed, 0)
    gamma = check_real("gamma", gamma, 0.0, 1.0)
    S = mdp.n_states
    if runs * (episodes + 1) * S * 8 > MAX_VALUE_BYTES:
        raise ValueError(
            f"runs x (episodes + 1) x states = {runs:,} x {episodes + 1:,} x {S:,} values would take over "
            f"{MAX_VALUE_BYTES // 2**30} GiB; run fewer runs or episodes per call"
        )
    pi = _policy(mdp, policy)
    V0 = _vector("V0", V0, mdp, default=0.0)
    V0[mdp.terminal] = 0.0
    truth = _truth(mdp, pi, gamma) if truth is None else _vector("truth", truth, mdp)
    backend = _choose_backend(backend)
    only_action, pi_cum = policy_tables(pi)
    streams = seed_streams(seed, runs)
    V = np.zeros((runs, episodes + 1, S))
    steps = np.zeros((runs, episodes), dtype=np.int64)
    truncated = np.zeros((runs, episodes), dtype=bool)
    updates = np.zeros((runs, episodes), dtype=np.int64)
    if backend == "numba":
        from .fast.prediction import predict_runs

        args = (*method.kernel_args(), gamma, mdp.tables(), only_action, pi_cum, streams, V0, V, steps)
        workers = min(runs, max(2, os.cpu_count() or 1))  # the pool's size (rlbook/workers.py)
        control = new_control(workers)
        # Each worker takes the next run until none are left; an interrupt sets the stop flag.
        run_workers([lambda: predict_runs(*args, truncated, updates, control)] * workers, control)
    else:
        tables = mdp.tables(as_lists=True)
        only, cum = only_action.tolist(), pi_cum.tolist()
        for r in range(runs):
            V[r], steps[r], truncated[r], updates[r] = run_prediction(
                tables, only, cum, method, gamma, episodes, generator(streams[r]), V0
            )
    live = ~mdp.terminal
    with np.errstate(over="ignore", invalid="ignore"):  # a diverging method: inf or nan, not warnings
        rms = np.sqrt(np.mean((V[:, 1:, live] - truth[live]) ** 2, axis=2))
    return PredictResult(
        V=V,
        rms=rms,
        truth=truth,
        steps=steps,
        truncated=truncated,
        updates=updates,
        method=method,
        world=mdp.name,
        gamma=gamma,
        seed=seed,
        backend=backend,
        terminal=mdp.terminal.copy(),
    )


def _vector(name, values, mdp, default=None):
    if values is None:
        return np.full(mdp.n_states, default, dtype=np.float64)
    try:
        arr = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be {mdp.n_states} numbers, got {values!r}") from None
    if arr.shape != (mdp.n_states,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be {mdp.n_states} finite numbers (one per state), got shape {arr.shape}")
    return arr
