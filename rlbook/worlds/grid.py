"""Grid worlds: a map of characters compiled into the MDP tables every algorithm reads.

The thesis's simulator (chapter 3, Appendix A) solves mazes: a rectangle of cells inside an outer
wall, with walls built inside, several kinds of special cells, 4 or 8 actions, a little randomness
in where an action takes the agent, and optionally a landscape (the "topology dimension").
Here a maze is written as text, one character per cell, for example Sutton & Barto's cliff::

    ............
    ............
    ............
    SCCCCCCCCCCG

:meth:`GridWorld.from_text` reads such a map and *compiles* it once into an :class:`~rlbook.worlds.mdp.MDP`
(for every state and action, the few possible next states with their probabilities and rewards).
Learners, dynamic programming and plots then use only those tables; none of them knows what a grid is.

Legend (also in :data:`LEGEND`)
-------------------------------
======  =========================================================================================
``.``   free cell
``#``   wall or solid obstacle: not a state; moving into it leaves the agent where it was
``S``   start (a free cell); several ``S`` make a uniform start distribution
``G``   goal: terminal, reward ``rewards.goal``
``g``   second goal type: terminal, reward ``rewards.subgoal`` (a sub-optimal goal, chapter 4)
``o``   penetrative obstacle: not terminal, can be crossed, reward ``rewards.obstacle``
``A``   abyss: terminal, reward ``rewards.abyss`` (the thesis's cliff, chapter 5)
``C``   cliff of Sutton & Barto: reward ``rewards.cliff`` and the agent is sent back to the start;
        the episode goes on
``^ > v <``  slide (a drain downhill): whatever the agent does, it moves one cell in the arrow's
        direction, deterministically (used by the delayed-reward hill, thesis fig 6.7)
``1-9`` teleport source (a free cell): with ``teleports={"1": ((row, col), reward), ...}`` every
        action from it moves the agent to that cell with that reward (Sutton & Barto's Example
        3.5: A -> A' with +10, B -> B' with +5)
======  =========================================================================================

The map must be rectangular. The outer boundary always acts as a wall, so drawing a ``#`` border is
optional (it only costs characters: wall cells are not states). States are the non-wall cells,
numbered row by row (row-major), so state 0 is the first non-wall cell of the top row.

Actions
-------
Actions are listed **clockwise**, so that turning the chosen direction is adding to its index:

* 4 actions: ``0 N, 1 E, 2 S, 3 W`` (90 degrees apart)
* 8 actions: ``0 N, 1 NE, 2 E, 3 SE, 4 S, 5 SW, 6 W, 7 NW`` (45 degrees apart)

``N`` is up the page (row - 1), ``E`` is to the right (col + 1). A diagonal move is blocked if its
target is a wall, and also if both cells beside it are walls (no squeezing between two walls that
touch at a corner); cutting past a single wall corner is allowed.

Slip (the transition probabilities)
-----------------------------------
``slip`` is a distribution over five **rotations of the chosen direction**, by offsets
``-2, -1, 0, +1, +2`` rotation steps (negative = anticlockwise), exactly like the thesis's
``[2, 10, 76, 10, 2]``:

* 4 actions, ``[2, 10, 76, 10, 2]``: 76 % the chosen move, 10 % each 90-degree side, and the
  opposite direction twice (offsets -2 and +2 both point backwards), 2 % + 2 % = 4 %;
* 8 actions, ``[2, 5, 86, 5, 2]``: 86 % chosen, 5 % each 45-degree tilt, 2 % each 90-degree side.

Give percentages (summing to 100) or probabilities (summing to 1). The default ``slip=None`` is
deterministic. Every outcome is a move to a neighbour (or staying put after a bump): a two-cell jump
is impossible. Outcomes that lead to the same next state with the same reward are merged, so a
deterministic world has one outcome per action, and a bump into a corner by two slip directions is
one outcome. Slides ignore slip.

Wind (Sutton & Barto's Example 6.5)
-----------------------------------
``wind`` gives each column an upward strength (non-negative integers, one per column, as a list or
a string of digits such as ``"0001112210"``). After the move (and its slip), the wind of the column
the agent started in pushes it that many cells up (north), stopping at a wall or the map's edge:
it never goes further than the grid, as in the book. ``wind_noise=True`` is the book's stochastic
variant (Exercise 6.10): in a windy column the push is one less, as given, or one more, a third of
the time each. When the wind moves the agent, the step's reward is that of the cell it ends in. A
teleport ignores the wind.

Continuing tasks
----------------
A map needs a terminal cell reachable from every start, unless ``continuing=True`` (the 5x5 grid of
Example 3.5 has none): then episodes end only at ``max_steps``, and dynamic programming with
gamma < 1 gives the book's values.

Topology dimension
------------------
``topology`` is a height map ``z`` (a 2-D array with the map's shape, or text with one digit per
cell, walls included, or whitespace-separated numbers per row). With it on, the agent has 8 actions (the thesis:
"eight connectivity is always used when the topology is turned on"), and a move from ``s`` to
``s'`` that is not blocked earns, on top of the reward of the cell it enters::

    g(s, s') = arctan(z(s) - z(s'))           # thesis section 3.1, g = tan^-1(z_s - z_s')
    reward  += rewards.gradient * g(s, s')    # downhill (z falls) positive, uphill negative

``g`` is an angle in radians in (-pi/2, pi/2), computed from the plain height difference (as in the
thesis, not divided by the length of a diagonal step). A move with ``|g(s, s')| > max_gradient`` is
impossible: it counts as a bump into a wall (stay put, ``rewards.wall``), uphill or downhill.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np

from .._validate import MAX_STEPS, check_choice, check_distribution, check_int, check_real
from . import graph
from .gym_env import to_gymnasium
from .mdp import DEFAULT_MAX_STEPS, MDP
from .rewards import Rewards

LEGEND = {
    ".": "free cell",
    "#": "wall / solid obstacle (not a state; bumping into it leaves the agent in place)",
    "S": "start (free cell; several S = uniform start distribution)",
    "G": "goal (terminal, rewards.goal)",
    "g": "second goal type (terminal, rewards.subgoal; a sub-optimal goal)",
    "o": "penetrative obstacle (crossable, rewards.obstacle)",
    "A": "abyss (terminal, rewards.abyss)",
    "C": "cliff (rewards.cliff, back to the start, episode continues)",
    "^": "slide north (every action moves the agent one cell up)",
    ">": "slide east (every action moves the agent one cell right)",
    "v": "slide south (every action moves the agent one cell down)",
    "<": "slide west (every action moves the agent one cell left)",
}

TERMINAL_CELLS = "GgA"
TELEPORT_CELLS = "123456789"
LEGEND.update({d: "teleport source (free cell; see teleports=)" for d in TELEPORT_CELLS})

ACTION_NAMES = {4: ("N", "E", "S", "W"), 8: ("N", "NE", "E", "SE", "S", "SW", "W", "NW")}
ACTION_DELTAS = {
    4: np.array([(-1, 0), (0, 1), (1, 0), (0, -1)], dtype=np.int64),
    8: np.array([(-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1)], dtype=np.int64),
}
# Rotation offsets of the five slip entries, in steps of 360/n_actions degrees.
SLIP_OFFSETS = (-2, -1, 0, 1, 2)
_SLIDE_COMPASS = {"^": "N", ">": "E", "v": "S", "<": "W"}


def _legend_text() -> str:
    return "; ".join(f"{c!r} {d}" for c, d in LEGEND.items())


def parse_map(text) -> np.ndarray:
    """Turn map text (or a list of row strings) into a 2-D array of characters, checking it.

    Common indentation and blank lines around the map are removed, so maps can be written as
    indented triple-quoted strings.
    """
    if isinstance(text, (list, tuple)):
        if not all(isinstance(row, str) for row in text):
            raise TypeError("text must be a string or a list of row strings, got a list with non-strings")
        text = "\n".join(text)
    if not isinstance(text, str):
        raise TypeError(f"text must be a string (the map), got {type(text).__name__}")
    lines = [line.rstrip() for line in textwrap.dedent(text.replace("\t", "    ")).splitlines()]
    while lines and not lines[0]:
        lines.pop(0)
    while lines and not lines[-1]:
        lines.pop()
    if not lines:
        raise ValueError("text must contain a map with at least one row, got an empty map")
    width = len(lines[0])
    for r, line in enumerate(lines):
        if len(line) != width:
            raise ValueError(
                f"text must be a rectangular map: row {r} has {len(line)} characters, "
                f"row 0 has {width} (row {r} is {line!r})"
            )
    for r, line in enumerate(lines):
        for c, ch in enumerate(line):
            if ch not in LEGEND:
                raise ValueError(
                    f"text has an unknown character {ch!r} at row {r}, col {c}; allowed characters: {_legend_text()}"
                )
    return np.array([list(line) for line in lines], dtype="<U1")


def parse_heights(topology, shape) -> np.ndarray:
    """Turn a height map (2-D array, or text of digits / numbers) into a float array of ``shape``."""
    if isinstance(topology, str):
        lines = [ln.strip() for ln in textwrap.dedent(topology).strip("\n").splitlines()]
        lines = [ln for ln in lines if ln]
        rows = []
        for r, ln in enumerate(lines):
            tokens = ln.split() if len(ln.split()) > 1 else list(ln)
            try:
                rows.append([float(t) for t in tokens])
            except ValueError:
                raise ValueError(
                    f"topology text must hold one digit per cell or whitespace-separated numbers, row {r} is {ln!r}"
                ) from None
        if len({len(row) for row in rows}) > 1:
            raise ValueError(f"topology text must be rectangular, got rows of lengths {[len(row) for row in rows]}")
        topology = rows
    try:
        z = np.array(topology, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(
            f"topology must be a 2-D array of heights or text of digits, got {type(topology).__name__}"
        ) from None
    if z.shape != tuple(shape):
        raise ValueError(f"topology must have the map's shape {tuple(shape)}, got {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError("topology must contain only finite heights, got NaN or inf")
    return z


def slip_probabilities(slip) -> np.ndarray | None:
    """Check ``slip`` and return it as 5 probabilities (or None for deterministic moves)."""
    if slip is None:
        return None
    if isinstance(slip, (str, bytes)) or np.isscalar(slip):
        raise TypeError(f"slip must be None or a sequence of 5 numbers (offsets -2..+2), got {slip!r}")
    try:
        arr = np.array(slip, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"slip must be a sequence of 5 numbers (offsets -2..+2), got {slip!r}") from None
    if arr.ndim != 1 or arr.size != len(SLIP_OFFSETS):
        raise ValueError(
            f"slip must have 5 entries (rotations by -2, -1, 0, +1, +2 steps of the chosen direction), got {slip!r}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"slip must contain finite numbers, got {slip!r}")
    if np.any(arr < 0):
        raise ValueError(f"slip must contain numbers >= 0, got {slip!r}")
    total = float(arr.sum())
    if abs(total - 100.0) <= 1e-6:
        arr = arr / 100.0
    elif abs(total - 1.0) > 1e-9:
        raise ValueError(
            f"slip must sum to 100 (percentages) or 1 (probabilities), got {slip!r} which sums to {total!r}"
        )
    return check_distribution("slip", arr / arr.sum(), len(SLIP_OFFSETS))


MAX_WIND = 1000  # a wind stronger than the tallest map could be blows to the wall anyway


def parse_wind(wind, n_cols) -> np.ndarray | None:
    """Check ``wind`` and return one non-negative integer strength per column (or None)."""
    if wind is None:
        return None
    if isinstance(wind, str):
        if not wind.isdigit():
            raise ValueError(f"wind given as text must be one digit per column, got {wind!r}")
        wind = [int(ch) for ch in wind]
    try:
        values = list(wind)
    except TypeError:
        raise TypeError(
            f"wind must be a sequence of {n_cols} non-negative integers (one per column), got {wind!r}"
        ) from None
    if len(values) != n_cols:
        raise ValueError(f"wind must give one strength per column ({n_cols}), got {len(values)}: {wind!r}")
    out = []
    for c, w in enumerate(values):
        if isinstance(w, bool) or not isinstance(w, (int, np.integer)):
            if isinstance(w, (float, np.floating)) and float(w).is_integer():
                w = int(w)
            else:
                raise ValueError(f"wind strengths must be non-negative integers, got {w!r} in column {c}")
        if w < 0:
            raise ValueError(f"wind strengths must be non-negative integers, got {w} in column {c}")
        if w > MAX_WIND:
            # the wind is applied cell by cell: a huge strength would only burn time against the wall
            raise ValueError(f"wind strengths must be at most {MAX_WIND}, got {w} in column {c}")
        out.append(int(w))
    arr = np.array(out, dtype=np.int64)
    arr.setflags(write=False)
    return arr


def parse_teleports(teleports, cells) -> dict:
    """Check ``teleports`` against the map's digit cells: ``{digit: ((row, col), reward)}``."""
    digits = sorted(set(cells.ravel()) & set(TELEPORT_CELLS))
    if teleports is None:
        teleports = {}
    if not isinstance(teleports, dict):
        raise TypeError(f"teleports must be a dict {{'1': ((row, col), reward), ...}}, got {teleports!r}")
    out = {}
    for key, value in teleports.items():
        key = str(key)
        if key not in TELEPORT_CELLS:
            raise ValueError(f"teleports keys must be the digits 1-9 marking source cells, got {key!r}")
        if key not in digits:
            raise ValueError(f"teleports[{key!r}] is given but the map has no cell {key!r}")
        try:
            (row, col), reward = value
        except (TypeError, ValueError):
            raise TypeError(f"teleports[{key!r}] must be ((row, col), reward), got {value!r}") from None
        rows, cols = cells.shape
        row, col = check_int("teleport row", row, 0, rows - 1), check_int("teleport col", col, 0, cols - 1)
        if cells[row, col] == "#":
            raise ValueError(f"teleports[{key!r}] leads into a wall at (row, col) = ({row}, {col})")
        out[key] = ((row, col), check_real(f"teleports[{key!r}] reward", reward))
    missing = [str(d) for d in digits if d not in out]
    if missing:
        raise ValueError(f"the map has teleport cell(s) {missing} but teleports gives no destination for them")
    return out


class GridWorld:
    """A grid world built from a text map (see the module docstring for the legend and rules).

    Parameters
    ----------
    text : str or list of str
        The map, one character per cell.
    actions : 4, 8 or None
        Number of actions; None means 4, or 8 when ``topology`` is given (which requires 8).
    slip : None or 5 numbers
        Distribution over rotations -2..+2 of the chosen direction, in percent or probabilities.
    rewards : None, preset name, dict or Rewards
        The reward function (:class:`~rlbook.worlds.rewards.Rewards`); None is the thesis's
        ``"standard"`` reward; a dict changes only the fields it names.
    topology : None, 2-D array or text
        Height map; turns the topology dimension on.
    max_gradient : None or float in (0, pi/2]
        Moves with ``|arctan(dz)|`` above it are blocked (only with ``topology``).
    max_steps : int >= 1
        Every episode stops after this many steps.
    name : str
        Shown in reprs and plots.
    wind : None, sequence of non-negative ints, or a string of digits
        Upward push per column (Sutton & Barto's windy grid world).
    wind_noise : bool
        The book's stochastic wind: one less, as given or one more, a third of the time each.
    teleports : None or dict
        ``{"1": ((row, col), reward), ...}``: every action from a cell marked ``1`` moves to
        (row, col) with that reward.
    continuing : bool
        Allow a map with no terminal cell (a continuing task; episodes end at ``max_steps``).
    """

    def __init__(
        self,
        text,
        *,
        actions=None,
        slip=None,
        rewards=None,
        topology=None,
        max_gradient=None,
        max_steps=DEFAULT_MAX_STEPS,
        name=None,
        wind=None,
        wind_noise=False,
        teleports=None,
        continuing=False,
    ):
        cells = parse_map(text)
        heights = None if topology is None else parse_heights(topology, cells.shape)
        if actions is None:
            actions = 8 if heights is not None else 4
        actions = check_choice("actions", check_int("actions", actions), (4, 8))
        if heights is not None and actions != 8:
            raise ValueError(f"actions must be 8 when the topology dimension is on (thesis section 3.1), got {actions}")
        if max_gradient is not None:
            if heights is None:
                raise ValueError(
                    f"max_gradient needs a topology (height map), got max_gradient={max_gradient!r} with topology=None"
                )
            max_gradient = check_real("max_gradient", max_gradient, 0.0, math.pi / 2, low_open=True)
        self.wind = parse_wind(wind, cells.shape[1])
        if not isinstance(wind_noise, bool):
            raise TypeError(f"wind_noise must be True or False, got {wind_noise!r}")
        if wind_noise and self.wind is None:
            raise ValueError("wind_noise=True needs a wind (one strength per column), got wind=None")
        self.wind_noise = wind_noise
        self.teleports = parse_teleports(teleports, cells)
        if not isinstance(continuing, bool):
            raise TypeError(f"continuing must be True or False, got {continuing!r}")
        self.continuing = continuing
        # Kept as given, for replace(): a changed copy is checked again when it is built.
        self._options = dict(
            actions=actions,
            slip=slip,
            rewards=rewards,
            topology=heights,
            max_gradient=max_gradient,
            max_steps=max_steps,
            name=name,
            wind=wind,
            wind_noise=wind_noise,
            teleports=teleports,
            continuing=continuing,
        )
        self.slip = slip_probabilities(slip)
        self.rewards = Rewards.of(rewards)
        self.max_steps = check_int("max_steps", max_steps, 1, MAX_STEPS)
        if name is not None and not isinstance(name, str):
            raise TypeError(f"name must be a string or None, got {name!r}")
        self.name = "gridworld" if name is None else name
        self.cells = cells
        self.cells.setflags(write=False)
        self.heights = heights
        if heights is not None:
            heights.setflags(write=False)
        self.max_gradient = max_gradient
        self.n_actions = actions
        self.action_names = ACTION_NAMES[actions]
        self.action_deltas = ACTION_DELTAS[actions]

        open_ = cells != "#"
        self.coords = np.argwhere(open_).astype(np.int64)  # row-major, like the state numbers
        if self.coords.shape[0] == 0:
            raise ValueError("text must contain at least one non-wall cell, got a map of walls only")
        self._index = np.full(cells.shape, -1, dtype=np.int64)
        self._index[open_] = np.arange(self.coords.shape[0])
        self.kinds = cells[open_]  # the character of each state
        self.start_states = np.flatnonzero(self.kinds == "S")
        if self.start_states.size == 0:
            raise ValueError("text must contain at least one start cell 'S', got none")
        self.terminal = np.isin(self.kinds, list(TERMINAL_CELLS))
        self.start = np.zeros(self.n_states)
        self.start[self.start_states] = 1.0 / self.start_states.size
        for arr in (self.coords, self._index, self.kinds, self.start_states, self.terminal, self.start):
            arr.setflags(write=False)

        self._mdp = self._compile()
        self._check_reachable()

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def from_text(
        cls,
        text,
        *,
        actions=None,
        slip=None,
        rewards=None,
        topology=None,
        max_gradient=None,
        max_steps=DEFAULT_MAX_STEPS,
        name=None,
        wind=None,
        wind_noise=False,
        teleports=None,
        continuing=False,
    ) -> GridWorld:
        """Build a grid world from a text map (the same as ``GridWorld(text, ...)``)."""
        return cls(
            text,
            actions=actions,
            slip=slip,
            rewards=rewards,
            topology=topology,
            max_gradient=max_gradient,
            max_steps=max_steps,
            name=name,
            wind=wind,
            wind_noise=wind_noise,
            teleports=teleports,
            continuing=continuing,
        )

    def replace(self, **changes) -> GridWorld:
        """A new world with the same map and some options changed (e.g. ``slip=``, ``rewards=``).

        A dict given as ``rewards`` changes only the fields it names of this world's rewards;
        ``text=`` swaps the map and keeps the options.
        """
        unknown = set(changes) - set(self._options) - {"text"}
        if unknown:
            raise TypeError(f"replace() got unknown option(s) {sorted(unknown)}; options are {sorted(self._options)}")
        options = dict(self._options)
        options["rewards"] = self.rewards
        if "rewards" in changes:
            changes = dict(changes)
            changes["rewards"] = Rewards.of(changes["rewards"], default=self.rewards)
        if "topology" in changes:
            # Switching the landscape on or off changes the action count unless it is given too.
            if "actions" not in changes:
                options["actions"] = None
            if changes["topology"] is None and "max_gradient" not in changes:
                options["max_gradient"] = None
        options.update(changes)
        text = options.pop("text", self.text)
        return GridWorld(text, **options)

    # -- sizes and lookups -------------------------------------------------------------------
    @property
    def n_states(self) -> int:
        return self.coords.shape[0]

    @property
    def shape(self) -> tuple:
        return self.cells.shape

    @property
    def text(self) -> str:
        """The map as text, one row per line (copy it, edit it, pass it to ``from_text``)."""
        return "\n".join("".join(row) for row in self.cells)

    @property
    def deterministic(self) -> bool:
        return self.slip is None or bool(self.slip[2] == 1.0)

    def state_of(self, row, col) -> int:
        """The state number of cell (row, col); a ValueError for walls and cells outside the map."""
        rows, cols = self.shape
        row = check_int("row", row, 0, rows - 1)
        col = check_int("col", col, 0, cols - 1)
        s = int(self._index[row, col])
        if s < 0:
            raise ValueError(f"cell (row={row}, col={col}) is a wall '#', which is not a state")
        return s

    def cell_of(self, state) -> tuple:
        """The (row, col) of a state."""
        state = check_int("state", state, 0, self.n_states - 1)
        r, c = self.coords[state]
        return int(r), int(c)

    def kind_of(self, state) -> str:
        """The map character of a state ('.', 'S', 'G', ...)."""
        return str(self.kinds[check_int("state", state, 0, self.n_states - 1)])

    def states_of(self, chars) -> np.ndarray:
        """All states whose map character is one of ``chars`` (e.g. ``world.states_of("Gg")``)."""
        return np.flatnonzero(np.isin(self.kinds, list(chars)))

    def to_mdp(self) -> MDP:
        """The compiled MDP (built once, when the world is built)."""
        return self._mdp

    # -- compilation -------------------------------------------------------------------------
    def _cell_rewards(self) -> dict:
        rw = self.rewards
        table = {
            ".": rw.step,
            "S": rw.step,
            "G": rw.goal,
            "g": rw.subgoal,
            "o": rw.obstacle,
            "A": rw.abyss,
            "C": rw.cliff,
        }
        for arrow in _SLIDE_COMPASS:
            table[arrow] = rw.step
        for digit in TELEPORT_CELLS:
            table[digit] = rw.step
        return table

    def _moves(self):
        """Where each of the n_actions directions leads from each state, and the reward it earns.

        Returns ``(next, reward)`` of shape (n_states, n_actions). A cliff is marked ``next = -1``
        (the caller sends the agent to the start distribution).
        """
        rows, cols = self.shape
        r = self.coords[:, 0:1]
        c = self.coords[:, 1:2]
        dr = self.action_deltas[None, :, 0]
        dc = self.action_deltas[None, :, 1]

        def solid(rr, cc):
            inside = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            wall = np.ones(rr.shape, dtype=bool)
            wall[inside] = self.cells[rr[inside], cc[inside]] == "#"
            return wall

        tr, tc = r + dr, c + dc
        blocked = solid(tr, tc)
        diagonal = (dr != 0) & (dc != 0)
        # No squeezing between two walls that touch at a corner.
        blocked |= diagonal & solid(r + dr, c + 0 * dc) & solid(r + 0 * dr, c + dc)
        trc, tcc = np.clip(tr, 0, rows - 1), np.clip(tc, 0, cols - 1)
        gradient = np.zeros(blocked.shape)
        if self.heights is not None:
            z = self.heights
            angle = np.arctan(z[r, c] - z[trc, tcc])  # > 0 downhill, < 0 uphill
            if self.max_gradient is not None:
                blocked |= np.abs(angle) > self.max_gradient + 1e-12
            gradient = self.rewards.gradient * angle
        states = np.arange(self.n_states)[:, None]
        target = self._index[trc, tcc]
        target_kind = self.cells[trc, tcc]
        table = self._cell_rewards()
        cell_reward = np.zeros(blocked.shape)
        for ch, value in table.items():
            cell_reward[target_kind == ch] = value
        nxt = np.where(blocked, states, target)
        reward = np.where(blocked, self.rewards.wall, cell_reward + gradient)
        nxt = np.where(~blocked & (target_kind == "C"), -1, nxt)
        return nxt, reward

    def _compile(self) -> MDP:
        S, A = self.n_states, self.n_actions
        move_next, move_reward = self._moves()
        # Outcomes are listed chosen direction first, then the tilts, then the far rotations
        # (offsets 0, -1, +1, -2, +2), so that a table reads "mostly this, sometimes those".
        order = [2, 1, 3, 0, 4]
        offsets = np.array(SLIP_OFFSETS)[order]
        probs = (np.array([0.0, 0.0, 1.0, 0.0, 0.0]) if self.slip is None else self.slip)[order]
        # direction[a, j]: the direction actually taken when action a slips by offset j.
        direction = (np.arange(A)[:, None] + offsets[None, :]) % A
        nxt = move_next[:, direction]  # (S, A, 5)
        rew = move_reward[:, direction]
        prob = np.broadcast_to(probs, (S, A, 5)).copy()
        # Slides: every action moves in the arrow's direction, without slip.
        for arrow, compass in _SLIDE_COMPASS.items():
            slide = np.flatnonzero(self.kinds == arrow)
            if slide.size == 0:
                continue
            d = self.action_names.index(compass)
            if np.any(move_next[slide, d] == slide):
                bad = slide[np.flatnonzero(move_next[slide, d] == slide)[0]]
                raise ValueError(
                    f"text has a slide {arrow!r} at (row, col) = {self.cell_of(bad)} that points "
                    "into a wall (or a slope steeper than max_gradient); a slide must lead somewhere"
                )
            nxt[slide] = move_next[slide, d][:, None, None]
            rew[slide] = move_reward[slide, d][:, None, None]
            prob[slide] = 0.0
            prob[slide, :, 0] = 1.0
        if self.wind is not None:
            nxt, rew, prob = self._blow(nxt, rew, prob)
        # Teleports: every action from a source cell jumps to its destination, whatever the slip.
        for digit, (dest, reward) in self.teleports.items():
            for s in np.flatnonzero(self.kinds == digit):
                nxt[s] = self._index[dest]
                rew[s] = reward
                prob[s] = 0.0
                prob[s, :, 0] = 1.0
        # Cliffs: the agent lands on a start state (uniformly if there are several).
        cliff = nxt == -1
        if cliff.any():
            starts = self.start_states
            n = starts.size
            nxt = np.repeat(nxt[..., None], n, axis=3)
            rew = np.repeat(rew[..., None], n, axis=3)
            prob = np.repeat(prob[..., None], n, axis=3)
            nxt[cliff] = starts
            prob[cliff] /= n
            prob[~cliff, 1:] = 0.0  # a non-cliff outcome keeps one copy
            nxt, rew, prob = (x.reshape(S, A, -1) for x in (nxt, rew, prob))
        nxt, prob, rew, n_out = _merge_outcomes(nxt, prob, rew)
        names = [f"({r},{c})" for r, c in self.coords]
        return MDP.from_outcomes(
            nxt,
            prob,
            rew,
            n_out,
            self.terminal.copy(),
            start=self.start.copy(),
            max_steps=self.max_steps,
            name=self.name,
            state_names=names,
        )

    def _blow(self, nxt, rew, prob):
        """The wind: push every outcome up by the strength of the column the agent started in
        (three strengths, a third each, with wind_noise), stopping at walls and the edge."""
        rows, _ = self.shape
        S = self.n_states
        # up[s]: the state above s, or s itself under a wall or the top edge.
        r, c = self.coords[:, 0], self.coords[:, 1]
        above = np.where(r > 0, self._index[np.maximum(r - 1, 0), c], -1)
        up = np.where(above >= 0, above, np.arange(S))
        strength = self.wind[c]  # per origin state
        if self.wind_noise:
            pushes = np.stack([np.maximum(strength - 1, 0), strength, strength + 1], axis=1)
            weights = np.where(strength[:, None] > 0, 1.0 / 3.0, np.array([0.0, 1.0, 0.0]))
        else:
            pushes, weights = strength[:, None], np.ones((S, 1))
        n = pushes.shape[1]
        kind_reward = np.array([self._cell_rewards()[k] for k in self.kinds])
        landing = np.repeat(nxt[..., None], n, axis=3)  # (S, A, K, n)
        final = landing.copy()
        live = landing >= 0  # a cliff (-1) sends the agent to the start: no wind
        push = np.broadcast_to(pushes[:, None, None, :], final.shape)
        for step in range(1, int(pushes.max()) + 1 if pushes.size else 1):
            moving = live & (push >= step)
            final[moving] = up[final[moving]]
        moved = live & (final != landing)
        new_rew = np.repeat(rew[..., None], n, axis=3)
        new_rew[moved] = kind_reward[final[moved]]
        cliff_kind = np.zeros(S, dtype=bool)
        cliff_kind[self.kinds == "C"] = True
        into_cliff = moved & cliff_kind[np.where(live, final, 0)]
        final[into_cliff] = -1
        new_prob = prob[..., None] * weights[:, None, None, :]
        A = nxt.shape[1]
        return final.reshape(S, A, -1), new_rew.reshape(S, A, -1), new_prob.reshape(S, A, -1)

    # -- graph search over the compiled transitions (rlbook/worlds/graph.py) ------------------
    def _successors(self):
        """Forward graph of the possible transitions, CSR arrays (indptr, indices), built once."""
        if getattr(self, "_csr", None) is None:
            self._csr = graph.successors(self._mdp)
        return self._csr

    def _check_reachable(self):
        # Search backwards from all terminal states: every start must reach one of them.
        if self.continuing:
            return
        terminals = np.flatnonzero(self.terminal)
        if terminals.size == 0:
            raise ValueError(
                "text must contain a terminal cell (one of 'G', 'g', 'A') reachable from the start, got none at "
                "all (for a continuing task without one, pass continuing=True)"
            )
        dist, _ = graph.bfs(*graph.reverse(*self._successors()), terminals)
        stuck = self.start_states[dist[self.start_states] < 0]
        if stuck.size:
            raise ValueError(
                f"text must let the agent reach a terminal cell ('G', 'g' or 'A') from every "
                f"start, but none is reachable from the start at (row, col) = "
                f"{self.cell_of(stuck[0])}"
            )

    def shortest_path(self, source=None, targets=None) -> list:
        """A shortest sequence of states from ``source`` to the nearest of ``targets``.

        Only which transitions are *possible* counts (probability > 0), not how likely they are.
        ``source`` defaults to the first start state, ``targets`` to the goal cells ``G`` (all
        terminal states if there is no ``G``). The number of steps is ``len(path) - 1``; an empty
        list if no target is reachable.
        """
        source = int(self.start_states[0]) if source is None else check_int("source", source, 0, self.n_states - 1)
        if targets is None:
            targets = self.states_of("G")
            if targets.size == 0:
                targets = np.flatnonzero(self.terminal)
        targets = np.atleast_1d(np.asarray(targets, dtype=np.int64))
        dist, parent = graph.bfs(*self._successors(), [source])
        reached = targets[dist[targets] >= 0]
        if reached.size == 0:
            return []
        s = int(reached[np.argmin(dist[reached])])
        path = [s]
        while s != source:
            s = int(parent[s])
            path.append(s)
        return path[::-1]

    # -- display -----------------------------------------------------------------------------
    def __repr__(self):
        rows, cols = self.shape
        if self.slip is None:
            dynamics = "deterministic"
        else:
            dynamics = "slip=[" + ", ".join(f"{100 * p:g}" for p in self.slip) + "]%"
        topo = "" if self.heights is None else (f", topology on (max_gradient={self.max_gradient!r})")
        if self.wind is not None:
            topo += ", wind " + "".join(str(w) for w in self.wind) + (" (noisy)" if self.wind_noise else "")
        if self.teleports:
            topo += f", {len(self.teleports)} teleport(s)"
        if self.continuing:
            topo += ", continuing"
        head = (
            f"GridWorld({self.name!r}: {rows}x{cols} map, {self.n_states} states, {self.n_actions} "
            f"actions ({' '.join(self.action_names)}), {dynamics}{topo}, max_steps={self.max_steps},\n"
            f"  {self.rewards!r})"
        )
        if rows * cols <= 60 * 60:
            head += "\n" + textwrap.indent(self.text, "  ")
        return head

    def to_gymnasium(self, **kwargs):
        """This world as a Gymnasium environment (needs ``pip install rlbook[gym]``); ``kwargs``
        (``render_mode``, ``max_steps``) go to :func:`rlbook.worlds.gymnasium.to_gymnasium`."""
        return to_gymnasium(self, **kwargs)

    def state_text(self, state, action=None) -> str:
        """The map with the agent drawn as ``@`` in ``state``, and the ``action`` that led there on a
        line below: how a Gymnasium environment of this world renders (``render_mode="ansi"``)."""
        row, col = self.cell_of(state)
        lines = ["".join(cells) for cells in self.cells]
        lines[row] = lines[row][:col] + "@" + lines[row][col + 1 :]
        text = "\n".join(lines) + "\n"
        return text + ("" if action is None else f"  ({self.action_names[action]})\n")


def _merge_outcomes(nxt, prob, rew):
    """Merge outcomes with the same next state and reward, drop zero-probability ones, compact.

    Works on whole (S, A, K) tables at once: outcome k is folded into the first earlier live
    outcome j with the same (next state, reward). Returns (next, prob, reward, n_outcomes).
    Changes ``prob`` in place (the caller's arrays are its own temporaries: a 100x100 maze with
    slip has 300,000 outcomes, and every extra copy of a table costs 2.4 MB).
    """
    alive = prob > 0
    K = nxt.shape[2]
    for k in range(1, K):
        for j in range(k):
            same = alive[..., j] & alive[..., k] & (nxt[..., j] == nxt[..., k]) & (rew[..., j] == rew[..., k])
            prob[..., j] += np.where(same, prob[..., k], 0.0)
            alive[..., k] &= ~same
    order = np.argsort(~alive, axis=2, kind="stable")  # live outcomes first, in slip order
    n_out = alive.sum(axis=2)
    order = order[..., : int(n_out.max())]
    nxt, prob, rew, alive = (np.take_along_axis(x, order, axis=2) for x in (nxt, prob, rew, alive))
    nxt[~alive], prob[~alive], rew[~alive] = 0, 0.0, 0.0
    return nxt.astype(np.int64, copy=False), prob, rew, n_out.astype(np.int64)
