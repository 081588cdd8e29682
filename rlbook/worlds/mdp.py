"""The one world representation every algorithm consumes (DESIGN.md principle 1).

A finite MDP is stored as *outcome tables*: for each state ``s`` and action ``a`` a short, padded
list of ``n_outcomes[s, a]`` possible results ``k``, each with a next state ``next_state[s, a, k]``,
a probability ``prob[s, a, k]`` and a reward ``reward[s, a, k]``. A grid world with slip has at
most five outcomes per action, so the tables stay small even for a 100x100 maze, and both the
reference learners and the numba kernels read them the same way.

Terminal states are absorbing: each of their actions leads back to the state with probability 1 and
reward 0, so dynamic programming needs no special case, and learners stop an episode on entering
one. Every episode also stops after ``max_steps`` steps, so no policy can loop forever.

Sampling an outcome (both backends, see ``rlbook/agents/core.py``): if ``n_outcomes[s, a] > 1``
draw one ``u = rng.random()`` and take the first ``k`` with ``u < cum_prob[s, a, k]``; a
deterministic action draws nothing.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._validate import MAX_STEPS, check_distribution, check_int
from ..greedy import first_best
from .gym_env import to_gymnasium

DEFAULT_MAX_STEPS = 10_000
MAX_DENSE_BYTES = 2**30  # the most memory dense() may ask for


class Tables(NamedTuple):
    """What a learner reads of an MDP. The numba kernels get numpy arrays; the reference learners
    get the same numbers as nested Python lists, which plain Python indexes several times faster."""

    next_state: object
    cum_prob: object
    reward: object
    n_outcomes: object
    terminal: object
    start_cum: object
    first_start: int  # the start state when there is only one, else -1 (then one draw picks it)
    max_steps: int


class MDP:
    """A finite MDP in outcome-table form.

    ``MDP(P, R, terminal=None)`` builds one from dense arrays: ``P[s, a, s']`` transition
    probabilities and ``R[s, a, s']`` (or ``R[s, a]``) rewards. ``terminal`` is an optional boolean
    mask of absorbing states, ``start`` a start state or a start distribution (default: state 0).
    Use :meth:`from_outcomes` to build one from outcome lists directly.
    """

    def __init__(self, P, R, terminal=None, *, start=0, max_steps=DEFAULT_MAX_STEPS, name="mdp", state_names=None):
        P = _as_float_array("P", P)
        if P.ndim != 3 or P.shape[0] == 0 or P.shape[1] == 0 or P.shape[0] != P.shape[2]:
            raise ValueError(
                f"P must have shape (n_states, n_actions, n_states) with n_states, n_actions >= 1, got shape {P.shape}"
            )
        n_states, n_actions, _ = P.shape
        if np.any(P < 0):
            raise ValueError("P must contain probabilities >= 0, got a negative entry")
        sums = P.sum(axis=2)
        bad = np.argwhere(np.abs(sums - 1.0) > 1e-9)
        if bad.size:
            s, a = bad[0]
            raise ValueError(f"P[{s}, {a}, :] must sum to 1 (within 1e-9), got {sums[s, a]!r}")
        R = _as_float_array("R", R)
        if R.shape == (n_states, n_actions):
            R = np.repeat(R[:, :, None], n_states, axis=2)
        if R.shape != P.shape:
            raise ValueError(f"R must have shape {P.shape} or {P.shape[:2]}, got {R.shape}")
        terminal = _terminal_mask(terminal, n_states)

        width = max(1, int((P > 0).sum(axis=2).max()))
        next_state = np.zeros((n_states, n_actions, width), dtype=np.int64)
        prob = np.zeros((n_states, n_actions, width))
        reward = np.zeros((n_states, n_actions, width))
        n_outcomes = np.zeros((n_states, n_actions), dtype=np.int64)
        for s in range(n_states):
            for a in range(n_actions):
                targets = np.flatnonzero(P[s, a] > 0)
                k = targets.size
                next_state[s, a, :k] = targets
                prob[s, a, :k] = P[s, a, targets]
                reward[s, a, :k] = R[s, a, targets]
                n_outcomes[s, a] = k
        self._set_tables(next_state, prob, reward, n_outcomes, terminal, start, max_steps, name, state_names)

    @classmethod
    def from_outcomes(
        cls,
        next_state,
        prob,
        reward,
        n_outcomes,
        terminal,
        *,
        start=0,
        max_steps=DEFAULT_MAX_STEPS,
        name="mdp",
        state_names=None,
    ):
        """Build an MDP from padded outcome tables (shapes ``(S, A, K)`` and ``(S, A)``)."""
        self = cls.__new__(cls)
        next_state = np.array(next_state, dtype=np.int64)
        prob = _as_float_array("prob", prob)
        reward = _as_float_array("reward", reward)
        n_outcomes = np.array(n_outcomes, dtype=np.int64)
        if next_state.ndim != 3 or prob.shape != next_state.shape or reward.shape != next_state.shape:
            raise ValueError(
                "next_state, prob and reward must share one shape (n_states, n_actions, width), "
                f"got {next_state.shape}, {prob.shape}, {reward.shape}"
            )
        n_states, n_actions, width = next_state.shape
        if n_outcomes.shape != (n_states, n_actions) or n_outcomes.min() < 1 or n_outcomes.max() > width:
            raise ValueError(f"n_outcomes must have shape {(n_states, n_actions)} with entries in [1, {width}]")
        if next_state.min() < 0 or next_state.max() >= n_states:
            raise ValueError(f"next_state entries must be states in [0, {n_states - 1}]")
        valid = np.arange(width)[None, None, :] < n_outcomes[:, :, None]
        if np.any(prob < 0) or np.any(np.abs(np.where(valid, prob, 0).sum(axis=2) - 1) > 1e-9):
            raise ValueError("prob must be >= 0 and each state-action's outcomes must sum to 1")
        prob[~valid], reward[~valid] = 0.0, 0.0  # both are our own copies
        self._set_tables(
            next_state,
            prob,
            reward,
            n_outcomes,
            _terminal_mask(terminal, n_states),
            start,
            max_steps,
            name,
            state_names,
        )
        return self

    def _set_tables(self, next_state, prob, reward, n_outcomes, terminal, start, max_steps, name, state_names):
        n_states, n_actions, _ = next_state.shape
        # Terminal states become absorbing with reward 0, whatever the caller put there.
        next_state[terminal] = np.arange(n_states)[terminal][:, None, None]
        prob[terminal] = 0.0
        prob[terminal, :, 0] = 1.0
        reward[terminal] = 0.0
        n_outcomes[terminal] = 1
        self.next_state = next_state
        self.prob = prob
        self.reward = reward
        self.n_outcomes = n_outcomes
        # Cumulative probabilities for sampling; the last valid entry is forced to 1 so that
        # rounding in the sum can never let a draw fall off the end.
        cum = np.cumsum(prob, axis=2)
        last = n_outcomes - 1
        cum[np.arange(n_states)[:, None], np.arange(n_actions)[None, :], last] = 1.0
        self.cum_prob = cum
        self.terminal = terminal
        self.start = _start_distribution(start, n_states)
        if np.all(terminal[self.start > 0]):
            raise ValueError("start must put probability on at least one non-terminal state")
        self.start_cum = np.cumsum(self.start)
        self.start_cum[np.flatnonzero(self.start)[-1] :] = 1.0
        self.max_steps = check_int("max_steps", max_steps, 1, MAX_STEPS)
        self.name = str(name)
        self.state_names = None if state_names is None else list(state_names)
        for arr in (
            self.next_state,
            self.prob,
            self.reward,
            self.n_outcomes,
            self.cum_prob,
            self.terminal,
            self.start,
            self.start_cum,
        ):
            arr.setflags(write=False)

    # -- sizes and views -------------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return self.next_state.shape[0]

    @property
    def n_actions(self) -> int:
        return self.next_state.shape[1]

    def to_mdp(self) -> MDP:
        return self

    def tables(self, as_lists: bool = False) -> Tables:
        """The outcome tables as the learners read them (numpy arrays, or lists for the reference)."""
        key = "_tables_lists" if as_lists else "_tables_arrays"
        if key not in self.__dict__:
            starts = np.flatnonzero(self.start)
            first_start = int(starts[0]) if starts.size == 1 else -1
            arrays = (self.next_state, self.cum_prob, self.reward, self.n_outcomes, self.terminal, self.start_cum)
            if as_lists:
                arrays = tuple(arr.tolist() for arr in arrays)
            self.__dict__[key] = Tables(*arrays, first_start, self.max_steps)
        return self.__dict__[key]

    def dense(self):
        """Return dense ``(P, R)`` with ``P[s, a, s']`` and the expected reward ``R[s, a, s']``.

        Only for small problems: the arrays take ``n_states**2 * n_actions`` floats each, and a
        request above ``MAX_DENSE_BYTES`` (1 GiB for the pair) is refused rather than allowed to
        exhaust the machine's memory (a 200x200 maze would need 27 GiB).
        """
        S, A = self.n_states, self.n_actions
        need = 3 * 8 * S * S * A  # P, the reward-weighted sum and R
        if need > MAX_DENSE_BYTES:
            raise ValueError(
                f"dense tables of {self.name!r} ({S} states x {A} actions x {S} states) would need "
                f"{need / 2**30:.1f} GiB, over the {MAX_DENSE_BYTES / 2**30:.0f} GiB limit "
                f"(rlbook.worlds.mdp.MAX_DENSE_BYTES); use the outcome tables (mdp.tables()) instead"
            )
        P = np.zeros((S, A, S))
        PR = np.zeros((S, A, S))
        s_idx, a_idx = np.meshgrid(np.arange(S), np.arange(A), indexing="ij")
        for k in range(self.next_state.shape[2]):
            np.add.at(P, (s_idx, a_idx, self.next_state[:, :, k]), self.prob[:, :, k])
            np.add.at(PR, (s_idx, a_idx, self.next_state[:, :, k]), self.prob[:, :, k] * self.reward[:, :, k])
        R = np.divide(PR, P, out=np.zeros_like(PR), where=P > 0)
        return P, R

    @property
    def P(self) -> np.ndarray:
        return self.dense()[0]

    @property
    def R(self) -> np.ndarray:
        return self.dense()[1]

    def to_gymnasium(self, **kwargs):
        """This MDP as a Gymnasium environment (needs ``pip install rlbook[gym]``); ``kwargs``
        (``render_mode``, ``max_steps``) go to :func:`rlbook.worlds.gymnasium.to_gymnasium`."""
        return to_gymnasium(self, **kwargs)

    def state_text(self, state, action=None) -> str:
        """One line naming ``state`` (and the ``action`` that led there): how a Gymnasium
        environment of this MDP renders (``render_mode="ansi"``)."""
        names = self.state_names
        text = f"{self.name}: state {state}" + (f" ({names[state]})" if names else "")
        return text + ("" if action is None else f" after action {action}") + "\n"

    def expected_reward(self) -> np.ndarray:
        """``r(s, a)``: the mean immediate reward of each state-action pair, shape ``(S, A)``."""
        return np.sum(self.prob * self.reward, axis=2)

    def __repr__(self):
        return (
            f"MDP(name={self.name!r}, n_states={self.n_states}, n_actions={self.n_actions}, "
            f"terminal={int(self.terminal.sum())}, max_steps={self.max_steps})"
        )


def _as_float_array(name, values):
    try:
        arr = np.array(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be an array of numbers, got {type(values).__name__}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain only finite numbers, got NaN or inf")
    return arr


def _terminal_mask(terminal, n_states):
    if terminal is None:
        return np.zeros(n_states, dtype=bool)
    mask = np.asarray(terminal)
    if mask.dtype != bool:
        raise TypeError(f"terminal must be a boolean mask of length {n_states}, got dtype {mask.dtype}")
    if mask.shape != (n_states,):
        raise ValueError(f"terminal must have shape ({n_states},), got {mask.shape}")
    return mask.copy()


def _start_distribution(start, n_states):
    if np.isscalar(start) and not isinstance(start, (str, bytes)):
        s = check_int("start", start, 0, n_states - 1)
        dist = np.zeros(n_states)
        dist[s] = 1.0
        return dist
    return check_distribution("start", start, n_states).copy()


def as_mdp(world) -> MDP:
    """Accept an MDP or anything with ``.to_mdp()`` (a GridWorld)."""
    if hasattr(world, "to_mdp") and not isinstance(world, MDP):
        world = world.to_mdp()
    if not isinstance(world, MDP):
        raise TypeError(f"mdp must be an rlbook MDP or have a .to_mdp() method, got {type(world).__name__}")
    return world


def policy_matrix(policy, n_states: int, n_actions: int) -> np.ndarray:
    """Check ``policy`` and return it as an (S, A) matrix of action probabilities pi(a|s).

    ``policy`` is either (S,) integer actions (a deterministic policy) or an (S, A) array whose
    rows are probability distributions.
    """
    try:
        arr = np.asarray(policy)
    except Exception:
        raise TypeError(f"policy must be an array, got {type(policy).__name__}") from None
    if arr.ndim == 1:
        if arr.shape != (n_states,):
            raise ValueError(
                f"policy must have shape ({n_states},) (one action per state) or "
                f"({n_states}, {n_actions}) (action probabilities), got shape {arr.shape}"
            )
        if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
            raise TypeError(f"policy of shape ({n_states},) must hold integer actions, got dtype {arr.dtype}")
        if arr.min() < 0 or arr.max() >= n_actions:
            bad = arr[(arr < 0) | (arr >= n_actions)][0]
            raise ValueError(f"policy actions must be integers in [0, {n_actions - 1}], got {bad}")
        pi = np.zeros((n_states, n_actions))
        pi[np.arange(n_states), arr] = 1.0
        return pi
    if arr.ndim == 2:
        if arr.shape != (n_states, n_actions):
            raise ValueError(
                f"policy must have shape ({n_states},) or ({n_states}, {n_actions}), got shape {arr.shape}"
            )
        try:
            pi = np.array(arr, dtype=np.float64)
        except (TypeError, ValueError):
            raise TypeError(f"policy must hold numbers, got dtype {arr.dtype}") from None
        if not np.all(np.isfinite(pi)) or np.any(pi < 0):
            raise ValueError("policy must hold probabilities >= 0 (finite), got a negative or non-finite entry")
        sums = pi.sum(axis=1)
        bad = np.flatnonzero(np.abs(sums - 1.0) > 1e-9)
        if bad.size:
            raise ValueError(f"policy[{bad[0]}, :] must sum to 1 (a distribution over actions), got {sums[bad[0]]!r}")
        return pi
    raise ValueError(f"policy must have shape ({n_states},) or ({n_states}, {n_actions}), got shape {arr.shape}")


def policy_path(world, policy, *, start=None, max_steps=None) -> list:
    """The states visited by following a deterministic ``policy`` ((S,) actions) from the start.

    Each step takes the policy's action and that action's most likely outcome (the first on ties;
    in a deterministic world, its only outcome), and the walk stops at a terminal state, on
    revisiting a state (the policy loops) or after ``max_steps`` steps (default: the MDP's).
    """
    mdp = world.to_mdp()
    policy = np.asarray(policy)
    if policy.shape != (mdp.n_states,) or not np.issubdtype(policy.dtype, np.integer):
        raise ValueError(
            f"policy must hold one integer action per state, shape ({mdp.n_states},), "
            f"got shape {policy.shape} and dtype {policy.dtype}"
        )
    if policy.min() < 0 or policy.max() >= mdp.n_actions:
        raise ValueError(
            f"policy actions must be in [0, {mdp.n_actions - 1}], got values in [{policy.min()}, {policy.max()}]"
        )
    s = int(np.argmax(mdp.start)) if start is None else check_int("start", start, 0, mdp.n_states - 1)
    limit = mdp.max_steps if max_steps is None else check_int("max_steps", max_steps, 1)
    path, seen = [s], {s}
    for _ in range(limit):
        if mdp.terminal[s]:
            break
        a = int(policy[s])
        k = int(np.argmax(mdp.prob[s, a]))
        s = int(mdp.next_state[s, a, k])
        path.append(s)
        if s in seen:
            break
        seen.add(s)
    return path


def greedy_path(world, Q, *, start=None, max_steps=None) -> list:
    """The states visited by following the greedy action of ``Q`` from the start state.

    Each step takes the greedy action (``rlbook.greedy.first_best``: the lowest index among exact
    ties, so the path is reproducible) and its most likely outcome, and the walk stops at a
    terminal state, on revisiting a state (the greedy policy loops) or after ``max_steps`` steps
    (see :func:`policy_path`). This is the "converged path" the thesis draws on the cliff
    (figs 5.1-5.2).
    """
    mdp = world.to_mdp()
    Q = np.asarray(Q, dtype=np.float64)
    if Q.shape != (mdp.n_states, mdp.n_actions):
        raise ValueError(f"Q must have shape {(mdp.n_states, mdp.n_actions)}, got {Q.shape}")
    return policy_path(mdp, first_best(Q), start=start, max_steps=max_steps)
