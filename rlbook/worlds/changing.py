"""Worlds that change during a run (Sutton & Barto sec. 8.3: the blocking and shortcut mazes).

``ChangingWorld([(0, world_a), (1000, world_b)])``: a run learns in ``world_a`` for its first 1000
real steps and in ``world_b`` from then on, in the middle of an episode if it comes to that. The
phases are grid worlds of one shape and options; they share one set of states, so Q, models and
traces carry over: a cell that is a wall in one phase and open in another is a state in every
phase, and in the phases where it is a wall no move enters it (a move into it is blocked, as into
a wall: the agent stays and gets the wall reward).

Only the reference backend runs a ChangingWorld: the kernels read fixed tables. The switch is made
by the reference's stop poll, which every episode calls once before each real step
(``rlbook/agents/core.py``, ``stop_requested``): the poll counts the run's steps and, at a phase's
step, overwrites the run's tables in place.
"""

from __future__ import annotations

import numpy as np

from .grid import GridWorld
from .mdp import MDP


class ChangingWorld:
    """Phases of one grid, each from a number of real steps of the run: ``[(0, a), (1000, b)]``."""

    def __init__(self, phases, *, name=None):
        phases = list(phases)
        if len(phases) < 2:
            raise ValueError(f"phases must list at least two (step, world) pairs, got {len(phases)}")
        steps = []
        for i, phase in enumerate(phases):
            if not (isinstance(phase, tuple) and len(phase) == 2 and isinstance(phase[1], GridWorld)):
                raise TypeError(f"phases[{i}] must be a (step, GridWorld) pair, got {phase!r}")
            step = phase[0]
            if not isinstance(step, (int, np.integer)) or isinstance(step, bool) or step < 0:
                raise ValueError(f"phases[{i}]'s step must be an integer >= 0, got {step!r}")
            steps.append(int(step))
        if steps[0] != 0:
            raise ValueError(f"the first phase must start at step 0, got {steps[0]}")
        if any(b <= a for a, b in zip(steps, steps[1:])):
            raise ValueError(f"the phases' steps must increase, got {steps}")
        worlds = [w for _, w in phases]
        first = worlds[0]
        for i, w in enumerate(worlds[1:], 1):
            if w.shape != first.shape or w.n_actions != first.n_actions:
                raise ValueError(f"phase {i}'s grid differs from phase 0's in shape or actions")
            if w.to_mdp().max_steps != first.to_mdp().max_steps:
                raise ValueError(f"phase {i}'s max_steps differs from phase 0's")
        walls = [w.cells == "#" for w in worlds]
        always = np.logical_and.reduce(walls)
        self.steps = steps
        self.name = name or f"changing-{first.name}"
        self.worlds = worlds
        self.phases = [(step, _phase_mdp(w, wall & ~always, self.name)) for step, w, wall in zip(steps, worlds, walls)]
        mdp0 = self.phases[0][1]
        mdp0.changing = self  # what rl.run looks for: it runs the phases, not the first one alone
        for i, (_, mdp) in enumerate(self.phases[1:], 1):
            if not np.array_equal(mdp.terminal, mdp0.terminal) or not np.array_equal(mdp.start, mdp0.start):
                raise ValueError(f"phase {i} moves a goal, trap or start: only walls may change between phases")

    def to_mdp(self) -> MDP:
        """The first phase's MDP (what a run starts in)."""
        return self.phases[0][1]

    def phase_tables(self) -> list:
        """``[(step, tables as lists)]``: what the reference reads, per phase."""
        return [(step, mdp.tables(as_lists=True)) for step, mdp in self.phases]

    def __repr__(self):
        return f"ChangingWorld({self.name!r}, phases from steps {self.steps})"


def _phase_mdp(world, closed, name) -> MDP:
    """The phase's MDP over the shared states: the world with its ``closed`` cells (walls here, open
    in another phase) opened, then every move into them turned back as a blocked move."""
    cells = world.cells.copy()
    cells[closed] = "."
    opened = world.replace(text="\n".join("".join(row) for row in cells))
    mdp = opened.to_mdp()
    blocked = np.array([opened.state_of(r, c) for r, c in zip(*np.nonzero(closed))], dtype=np.int64)
    next_state, reward = mdp.next_state.copy(), mdp.reward.copy()
    into = np.isin(next_state, blocked) & (np.arange(next_state.shape[2])[None, None, :] < mdp.n_outcomes[:, :, None])
    source = np.broadcast_to(np.arange(mdp.n_states)[:, None, None], next_state.shape)
    next_state[into] = source[into]
    reward[into] = world.rewards.wall
    return MDP.from_outcomes(
        next_state,
        mdp.prob,
        reward,
        mdp.n_outcomes,
        mdp.terminal,
        start=mdp.start,
        max_steps=mdp.max_steps,
        name=name,
        state_names=mdp.state_names,
    )


class PhaseSwitch:
    """Counts one run's real steps and overwrites the reference's tables at each phase's step.

    ``tables``: the lists the episodes read (changed in place, so an episode under way sees the new
    phase at its next step); called by the stop poll before every real step."""

    def __init__(self, tables, phases):
        self.tables = tables
        self.phases = phases  # [(step, tables as lists)], the first at step 0
        self.taken = 0
        self.next = 1

    def __call__(self, ctx, t) -> None:
        if t == 0 and ctx.episode == 0:  # a new run: back to the first phase
            self._load(0)
            self.taken, self.next = 0, 1
        if self.next < len(self.phases) and self.taken == self.phases[self.next][0]:
            self._load(self.next)
            self.next += 1
        self.taken += 1

    def _load(self, i) -> None:
        new = self.phases[i][1]
        for field in ("next_state", "cum_prob", "reward"):
            mine, theirs = getattr(self.tables, field), getattr(new, field)
            for s, row in enumerate(theirs):
                for a, outcomes in enumerate(row):
                    mine[s][a][:] = outcomes
        for s, row in enumerate(new.n_outcomes):
            self.tables.n_outcomes[s][:] = row
