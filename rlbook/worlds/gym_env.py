"""rlbook -> Gymnasium: any rlbook world as a Gymnasium environment (``world.to_gymnasium()``).

The environment reads a world only through what every world has: ``to_mdp()`` (its tables) and
``state_text(state, action)`` (how ``render()`` draws it in ``"ansi"`` mode; a world without one is
drawn by its MDP's). So this module knows no kind of world, and ``MDP`` and ``GridWorld`` can
offer ``to_gymnasium`` as a method. The other direction, ``from_gymnasium``, and how Gymnasium's
``terminated`` flags become terminal states are in ``rlbook/worlds/gymnasium.py``. Gymnasium itself
is imported only when an environment is made, so ``import rlbook`` never needs it.
"""

from __future__ import annotations

import numpy as np

from .._validate import MAX_STEPS, check_int

INSTALL_HINT = "pip install rlbook[gym]"
RENDER_MODES = (None, "ansi")


def _import_gymnasium():
    try:
        import gymnasium
    except ImportError as err:
        raise ImportError(f"Gymnasium interop needs the gymnasium package: {INSTALL_HINT}") from err
    return gymnasium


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
            draw = getattr(self.world, "state_text", self.mdp.state_text)
            return draw(self.s, self.lastaction)

    RlbookEnv.__module__ = __name__  # pickle finds it through the module's __getattr__ below
    RlbookEnv.__qualname__ = "RlbookEnv"
    _ENV_CLASS.append(RlbookEnv)
    return RlbookEnv


def __getattr__(name):
    if name == "RlbookEnv":
        return _env_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
