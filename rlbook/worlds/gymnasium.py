"""Gymnasium interop (the optional extra ``pip install rlbook[gym]``): conversion both ways.

``from_gymnasium(env)`` reads a discrete environment that publishes its transition table the
toy-text way (FrozenLake, CliffWalking, Taxi: ``env.unwrapped.P[s][a]`` is a list of
``(prob, next_state, reward, terminated)``) into an :class:`~rlbook.worlds.mdp.MDP`;
``world.to_gymnasium()`` (or :func:`to_gymnasium`) wraps any rlbook world as a Gymnasium
environment. Gymnasium itself is imported only inside these functions, so ``import rlbook`` never
needs it.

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

from .._validate import check_int
from .grid import GridWorld
from .mdp import DEFAULT_MAX_STEPS, MAX_STEPS, MDP, _start_distribution

INSTALL_HINT = "pip install rlbook[gym]"
RENDER_MODES = (None, "ansi")


def _import_gymnasium():
    try:
        import gymnasium
    except ImportError as err:
        raise ImportError(f"Gymnasium interop needs the gymnasium package: {INSTALL_HINT}") from err
    return gymnasium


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


# -- rlbook -> Gymnasium ------------------------------------------------------------------------
def to_gymnasium(world, *, render_mode=None, max_steps=None):
    """A Gymnasium environment of an rlbook world (a GridWorld, an MDP, anything with ``to_mdp()``).

    Observations and actions are ``Discrete`` state and action numbers, the same as rlbook's. Seed
    it through ``reset(seed=...)``. An episode terminates on entering a terminal state and is
    truncated after ``max_steps`` steps (default: the world's). ``render_mode`` is None or
    ``"ansi"``: ``render()`` then returns the map with the agent as ``@`` (a GridWorld) or the
    state number (other worlds). Like the toy-text environments, it publishes its table as
    ``env.unwrapped.P`` and its start distribution as ``initial_state_distrib``, so
    ``from_gymnasium(world.to_gymnasium())`` gives back the same tables.
    """
    env_class = _env_class()
    return env_class(world, render_mode=render_mode, max_steps=max_steps)


_ENV_CLASS = []  # built on first use, so that gymnasium is imported only then


def _env_class():
    if _ENV_CLASS:
        return _ENV_CLASS[0]
    gym = _import_gymnasium()

    class RlbookEnv(gym.Env):
        """An rlbook world as a Gymnasium environment (made by ``world.to_gymnasium()``)."""

        metadata = {"render_modes": ["ansi"], "render_fps": 4}

        def __init__(self, world, render_mode=None, max_steps=None):
            if not hasattr(world, "to_mdp"):
                raise TypeError(f"world must be an rlbook world (GridWorld, MDP, ...), got {type(world).__name__}")
            if render_mode not in RENDER_MODES:
                raise ValueError(f"render_mode must be None or 'ansi', got {render_mode!r}")
            mdp = world.to_mdp()
            self.world = world
            self.mdp = mdp
            self.max_steps = mdp.max_steps if max_steps is None else check_int("max_steps", max_steps, 1, MAX_STEPS)
            self.render_mode = render_mode
            self.observation_space = gym.spaces.Discrete(mdp.n_states)
            self.action_space = gym.spaces.Discrete(mdp.n_actions)
            self.P = {
                s: {
                    a: [
                        (
                            float(mdp.prob[s, a, k]),
                            int(mdp.next_state[s, a, k]),
                            float(mdp.reward[s, a, k]),
                            bool(mdp.terminal[mdp.next_state[s, a, k]]),
                        )
                        for k in range(mdp.n_outcomes[s, a])
                    ]
                    for a in range(mdp.n_actions)
                }
                for s in range(mdp.n_states)
            }
            self.initial_state_distrib = mdp.start.copy()
            self.s = None
            self.lastaction = None
            self.elapsed_steps = 0

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            # The MDP's own sampling rule: the first entry whose cumulative probability exceeds u.
            u = self.np_random.random()
            self.s = min(int(np.searchsorted(self.mdp.start_cum, u, side="right")), self.mdp.n_states - 1)
            self.lastaction = None
            self.elapsed_steps = 0
            return self.s, {"prob": float(self.mdp.start[self.s])}

        def step(self, action):
            if self.s is None:
                raise RuntimeError("call reset() before step()")
            if not self.action_space.contains(action):
                raise ValueError(f"action must be an integer in [0, {self.mdp.n_actions - 1}], got {action!r}")
            s, a = self.s, int(action)
            n = int(self.mdp.n_outcomes[s, a])
            k = 0
            if n > 1:
                k = min(int(np.searchsorted(self.mdp.cum_prob[s, a, :n], self.np_random.random(), side="right")), n - 1)
            self.s = int(self.mdp.next_state[s, a, k])
            self.lastaction = a
            self.elapsed_steps += 1
            terminated = bool(self.mdp.terminal[self.s])
            truncated = not terminated and self.elapsed_steps >= self.max_steps
            return (
                self.s,
                float(self.mdp.reward[s, a, k]),
                terminated,
                truncated,
                {"prob": float(self.mdp.prob[s, a, k])},
            )

        def __str__(self):
            return f"<RlbookEnv {self.mdp.name!r}: {self.mdp.n_states} states, {self.mdp.n_actions} actions>"

        def render(self):
            if self.render_mode is None:
                return None
            if self.s is None:
                return "(call reset() first)\n"
            world = self.world
            if isinstance(world, GridWorld):
                row, col = world.cell_of(self.s)
                lines = ["".join(cells) for cells in world.cells]
                lines[row] = lines[row][:col] + "@" + lines[row][col + 1 :]
                text = "\n".join(lines) + "\n"
                if self.lastaction is not None:
                    text += f"  ({world.action_names[self.lastaction]})\n"
                return text
            names = self.mdp.state_names
            state = f"state {self.s}" + (f" ({names[self.s]})" if names else "")
            after = "" if self.lastaction is None else f" after action {self.lastaction}"
            return f"{self.mdp.name}: {state}{after}\n"

    RlbookEnv.__module__ = __name__  # pickle finds it through the module's __getattr__ below
    RlbookEnv.__qualname__ = "RlbookEnv"
    _ENV_CLASS.append(RlbookEnv)
    return RlbookEnv


def __getattr__(name):
    if name == "RlbookEnv":
        return _env_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
