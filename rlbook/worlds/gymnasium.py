"""Gymnasium interop (the optional extra ``pip install rlbook[gym]``): conversion both ways.

``from_gymnasium(env)`` reads a discrete environment that publishes its transition table the
toy-text way (FrozenLake, CliffWalking, Taxi: ``env.unwrapped.P[s][a]`` is a list of
``(prob, next_state, reward, terminated)``) into an :class:`~rlbook.worlds.mdp.MDP`;
``world.to_gymnasium()`` (or :func:`to_gymnasium`) wraps any rlbook world as a Gymnasium
environment (written in ``rlbook/worlds/gym_env.py``, below the worlds, which offer it as a method).
Gymnasium itself is imported only inside these functions, so ``import rlbook`` never needs it.

How ``terminated`` becomes rlbook's terminal states
---------------------------------------------------
Gymnasium marks each *transition* as ending the episode or not; rlbook marks *states* (an episode
ends on entering a terminal state, whatever transition led there). The translation:

1. The states an episode can visit are the start states and everything reachable from them by
   possible (probability > 0) transitions *not* marked terminated.
2. A state is terminal if a possible terminated transition out of a visitable state enters it, or if
   all its own possible transitions are terminated self-loops (an absorbing state written the
   toy-text way, as FrozenLake writes its holes and goal).
3. The table is refused with a ValueError naming the state and action when a visitable state has a
   possible transition into a terminal state that is *not* marked terminated (entering that state
   would end the episode only sometimes), or when a start state is terminal.

States no episode can visit (CliffWalking's cliff cells, Taxi's "passenger already delivered"
states) are kept with their transitions, and their ``terminated`` flags are not checked: nothing
can happen there. A terminal state's own transitions are never used by Gymnasium either; rlbook
replaces them with its absorbing self-loop of reward 0. Outcomes of probability 0 are dropped and
outcomes with the same next state and reward are merged (FrozenLake lists "slip into the wall" up
to twice), in the order they first appear.

Start states come from ``env.unwrapped.initial_state_distrib`` (FrozenLake, Taxi and the current
CliffWalking have it), else from ``env.unwrapped.start_state_index`` (older CliffWalkings), or
from ``start=``. The episode bound is ``env.spec.max_episode_steps`` when ``gym.make`` set one.
"""

from __future__ import annotations

import numpy as np

from .gym_env import _env_class, _import_gymnasium, to_gymnasium
from .mdp import DEFAULT_MAX_STEPS, MDP, _start_distribution

__all__ = ["from_gymnasium", "to_gymnasium"]


# -- Gymnasium -> rlbook ------------------------------------------------------------------------
def from_gymnasium(env, *, start=None, max_steps=None, name=None) -> MDP:
    """The rlbook MDP of a discrete Gymnasium environment with a transition table ``env.unwrapped.P``.

    ``env`` is e.g. ``gymnasium.make("FrozenLake-v1")``; state and action numbers stay Gymnasium's.
    ``start`` overrides the start state or distribution, ``max_steps`` the episode bound (default:
    the environment's time limit, else rlbook's default), ``name`` the MDP's name (default: the
    environment's id). See the module docstring for how ``terminated`` becomes terminal states and
    which tables are refused.
    """
    gym = _import_gymnasium()
    if not isinstance(env, gym.Env):
        raise TypeError(f"env must be a gymnasium.Env, got {type(env).__name__}")
    n_states = _discrete_size("observation", env.observation_space, gym)
    n_actions = _discrete_size("action", env.action_space, gym)
    base = env.unwrapped
    table = getattr(base, "P", None)
    if table is None:
        raise ValueError(
            f"env must publish its transition table as env.unwrapped.P[s][a] = [(prob, next_state, reward, "
            f"terminated), ...] (as FrozenLake, CliffWalking and Taxi do); {type(base).__name__} has no P"
        )
    outcomes = _read_table(table, n_states, n_actions)

    if start is None:
        if getattr(base, "initial_state_distrib", None) is not None:
            start = np.asarray(base.initial_state_distrib, dtype=np.float64)
        elif getattr(base, "start_state_index", None) is not None:
            start = int(base.start_state_index)
        else:
            raise ValueError(
                f"env.unwrapped ({type(base).__name__}) has neither initial_state_distrib nor "
                "start_state_index, so its start states are unknown; pass start= (a state or a distribution)"
            )
    start_dist = _start_distribution(start, n_states)
    terminal = _terminal_states(outcomes, start_dist)

    next_state, prob, reward, n_outcomes = _merged_tables(outcomes)
    spec = getattr(env, "spec", None)
    ours = isinstance(base, _env_class())  # made by to_gymnasium: its world's bound and name come back
    if max_steps is None:
        max_steps = getattr(spec, "max_episode_steps", None) or (base.max_steps if ours else DEFAULT_MAX_STEPS)
    if name is None:
        name = getattr(spec, "id", None) or (base.mdp.name if ours else type(base).__name__)
    return MDP.from_outcomes(
        next_state, prob, reward, n_outcomes, terminal, start=start, max_steps=max_steps, name=name
    )


def _discrete_size(label, space, gym) -> int:
    if not isinstance(space, gym.spaces.Discrete):
        raise ValueError(
            f"env must have a Discrete {label} space (a finite, numbered set), got {space!r}; "
            "rlbook handles tabular problems only"
        )
    if int(space.start) != 0:
        raise ValueError(f"env's {label} space must number from 0, got Discrete(start={int(space.start)})")
    return int(space.n)


def _read_table(table, n_states, n_actions) -> list:
    """``outcomes[s][a]``: the list of (prob, next_state, reward, terminated), checked."""
    if hasattr(table, "__len__") and len(table) != n_states:
        raise ValueError(f"env.unwrapped.P must have one entry per state ({n_states}), got {len(table)}")
    outcomes = []
    for s in range(n_states):
        try:
            row = table[s]
        except (KeyError, IndexError):
            raise ValueError(f"env.unwrapped.P has no entry for state {s}") from None
        if hasattr(row, "__len__") and len(row) != n_actions:
            raise ValueError(f"env.unwrapped.P[{s}] must have one entry per action ({n_actions}), got {len(row)}")
        per_action = []
        for a in range(n_actions):
            try:
                entries = list(row[a])
            except (KeyError, IndexError, TypeError):
                raise ValueError(f"env.unwrapped.P[{s}] has no list of outcomes for action {a}") from None
            per_action.append([_read_outcome(entry, s, a, n_states) for entry in entries])
            total = sum(p for p, _, _, _ in per_action[-1])
            if abs(total - 1.0) > 1e-9:
                raise ValueError(f"env.unwrapped.P[{s}][{a}]: the probabilities must sum to 1, got {total!r}")
        outcomes.append(per_action)
    return outcomes


def _read_outcome(entry, s, a, n_states):
    where = f"env.unwrapped.P[{s}][{a}]"
    try:
        p, next_s, r, done = entry
        p, r = float(p), float(r)
        ok_state = isinstance(next_s, (int, np.integer)) and not isinstance(next_s, bool)
    except (TypeError, ValueError):
        raise ValueError(f"{where} must hold (prob, next_state, reward, terminated) tuples, got {entry!r}") from None
    if not ok_state or not 0 <= next_s < n_states:
        raise ValueError(f"{where}: next_state must be a state number in [0, {n_states - 1}], got {next_s!r}")
    if not (np.isfinite(p) and p >= 0):
        raise ValueError(f"{where}: probabilities must be finite and >= 0, got {p!r}")
    if not np.isfinite(r):
        raise ValueError(f"{where}: rewards must be finite, got {r!r}")
    if not isinstance(done, (bool, np.bool_)):
        raise ValueError(f"{where}: terminated must be True or False, got {done!r}")
    return p, int(next_s), r, bool(done)


def _terminal_states(outcomes, start_dist) -> np.ndarray:
    """The terminal mask, by the rule of the module docstring (or a ValueError saying why not)."""
    n_states = len(outcomes)
    starts = [int(s) for s in np.flatnonzero(start_dist)]
    visitable = set(starts)
    frontier = list(starts)
    while frontier:
        s = frontier.pop()
        for entries in outcomes[s]:
            for p, t, _, done in entries:
                if p > 0 and not done and t not in visitable:
                    visitable.add(t)
                    frontier.append(t)

    reason = {}  # terminal state -> why it is terminal
    for s in sorted(visitable):
        for a, entries in enumerate(outcomes[s]):
            for p, t, _, done in entries:
                if p > 0 and done and t not in reason:
                    reason[t] = f"env.unwrapped.P[{s}][{a}] enters it with terminated=True"
    for s in range(n_states):
        if s not in reason and all(t == s and done for entries in outcomes[s] for p, t, _, done in entries if p > 0):
            reason[s] = "all its own transitions are terminated self-loops"

    for s in starts:
        if s in reason:
            raise ValueError(
                f"state {s} is a start state but also terminal ({reason[s]}); rlbook cannot start an episode "
                "in a terminal state"
            )
    for s in sorted(visitable):
        for a, entries in enumerate(outcomes[s]):
            for p, t, _, done in entries:
                if p > 0 and not done and t in reason:
                    raise ValueError(
                        f"env.unwrapped.P[{s}][{a}] enters state {t} with terminated=False, but state {t} is "
                        f"terminal ({reason[t]}); rlbook ends every episode that enters a terminal state, so "
                        "this table cannot be expressed"
                    )
    terminal = np.zeros(n_states, dtype=bool)
    terminal[list(reason)] = True
    return terminal


def _merged_tables(outcomes):
    """Padded outcome tables; zero-probability outcomes dropped, same (next state, reward) merged."""
    n_states, n_actions = len(outcomes), len(outcomes[0])
    merged = []
    for s in range(n_states):
        for a in range(n_actions):
            kept = {}
            for p, t, r, _ in outcomes[s][a]:
                if p > 0:
                    kept[(t, r)] = kept.get((t, r), 0.0) + p
            merged.append(kept)
    width = max(len(kept) for kept in merged)
    next_state = np.zeros((n_states * n_actions, width), dtype=np.int64)
    prob = np.zeros((n_states * n_actions, width))
    reward = np.zeros((n_states * n_actions, width))
    n_outcomes = np.zeros(n_states * n_actions, dtype=np.int64)
    for i, kept in enumerate(merged):
        for k, ((t, r), p) in enumerate(kept.items()):
            next_state[i, k], prob[i, k], reward[i, k] = t, p, r
        n_outcomes[i] = len(kept)
    shape = (n_states, n_actions, width)
    return next_state.reshape(shape), prob.reshape(shape), reward.reshape(shape), n_outcomes.reshape(shape[:2])
