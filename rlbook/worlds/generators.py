"""Seeded maze generators: new problems for the grid world, always solvable.

The thesis's "random mazes" (figs 2.5, 4.11, 6.6, 6.9, 6.10; the simulator's "make" button,
Appendix A) are rectangles with randomly scattered obstacles, one start and one goal.
:func:`random_maze` makes those: each cell becomes an obstacle with probability ``density``.
:func:`perfect_maze` makes corridor mazes of the textbook kind (a random depth-first search
carves a spanning tree of corridors; ``loops`` knocks out extra walls to create alternative routes).
:func:`random_heights` makes a smooth random landscape for the topology dimension.

Every generator takes a ``seed`` and draws from its own ``numpy.random.default_rng(seed)``, never
from the global ``np.random`` state: the same seed gives the same map, whatever else ran before.
All of them return **map text** (see :mod:`rlbook.worlds.grid` for the legend), so a generated maze
can be printed, edited and stored like a hand-drawn one.

Solvability is guaranteed, not hoped for: after drawing the obstacles :func:`random_maze` checks by
breadth-first search (the package's one, :func:`rlbook.worlds.graph.bfs`) that the goal can be
reached from the start (through every cell that is not a wall ``#``; penetrative obstacles ``o``
can be crossed). If it cannot, it draws again (up to ``tries`` times, each from the same
generator, so still deterministic) and finally carves a random staircase path from start to goal.
"""

from __future__ import annotations

import numpy as np

from .._validate import check_int, check_real
from . import graph

MAX_SIDE = 1000  # rows and cols of a generated map: a million cells, far past any tabular experiment
MAX_TRIES = 10_000  # redraws of random_maze, and blurs of random_heights: each pass costs a full map


def _rng(seed):
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer))):
        raise TypeError(f"seed must be an integer or None, got {seed!r} of type {type(seed).__name__}")
    if seed is not None and seed < 0:
        raise ValueError(f"seed must be an integer >= 0 or None, got {seed}")
    return np.random.default_rng(seed)


def _cell(name, value, rows, cols):
    try:
        r, c = value
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a (row, col) pair, got {value!r}") from None
    r = check_int(f"{name}[0] (row)", r, -rows, rows - 1) % rows
    c = check_int(f"{name}[1] (col)", c, -cols, cols - 1) % cols
    return r, c


def reachable(cells, start, goal) -> bool:
    """True if ``goal`` can be reached from ``start`` by 4-connected moves through non-wall cells."""
    cells = np.asarray(cells)
    cols = cells.shape[1]
    dist, _ = graph.bfs(*graph.cell_graph(cells != "#"), [start[0] * cols + start[1]])
    return bool(dist[goal[0] * cols + goal[1]] >= 0)


def _to_text(cells) -> str:
    return "\n".join("".join(row) for row in cells)


def random_maze(rows, cols, *, density=0.25, seed=None, start=(0, 0), goal=(-1, -1), obstacle="#", tries=100) -> str:
    """A random-obstacle maze as map text, with the goal guaranteed reachable from the start.

    Parameters
    ----------
    rows, cols : int in [2, 1000]
        Size of the maze (no border is drawn; the outer boundary is a wall anyway).
    density : float in [0, 1)
        Probability that a cell (other than start and goal) is an obstacle.
    seed : int or None
        Seed of the generator (same seed, same maze).
    start, goal : (row, col)
        Where ``S`` and ``G`` go; negative indices count from the end (default: corners).
    obstacle : ``"#"`` or ``"o"``
        Solid walls, or penetrative obstacles (crossable, painful) as in the thesis's fig 2.5.
    tries : int in [1, 10000]
        Draws before giving up and carving a path.
    """
    rows = check_int("rows", rows, 2, MAX_SIDE)
    cols = check_int("cols", cols, 2, MAX_SIDE)
    density = check_real("density", density, 0.0, 1.0, high_open=True)
    if obstacle not in ("#", "o"):
        raise ValueError(f"obstacle must be '#' (solid wall) or 'o' (penetrative obstacle), got {obstacle!r}")
    tries = check_int("tries", tries, 1, MAX_TRIES)
    start = _cell("start", start, rows, cols)
    goal = _cell("goal", goal, rows, cols)
    if start == goal:
        raise ValueError(f"start and goal must be different cells, got both at {start}")
    rng = _rng(seed)
    for _ in range(tries):
        cells = np.where(rng.random((rows, cols)) < density, obstacle, ".").astype("<U1")
        cells[start], cells[goal] = "S", "G"
        if reachable(cells, start, goal):
            return _to_text(cells)
    # Still blocked: carve a random staircase (only moves towards the goal) and open it up.
    r, c = start
    moves = ["r"] * abs(goal[0] - r) + ["c"] * abs(goal[1] - c)
    rng.shuffle(moves)
    for m in moves:
        if m == "r":
            r += 1 if goal[0] > r else -1
        else:
            c += 1 if goal[1] > c else -1
        if cells[r, c] == obstacle:
            cells[r, c] = "."
    cells[goal] = "G"
    return _to_text(cells)


def perfect_maze(rows, cols, *, seed=None, loops=0.0) -> str:
    """A corridor maze (one-cell corridors between walls) as map text, start top-left, goal bottom-right.

    A randomised depth-first search carves a spanning tree on the cells with even (row, col), so
    there is exactly one path between any two cells; ``loops`` in [0, 1] then removes that fraction
    of the remaining inner walls between corridors, opening alternative routes. Odd sizes fit best
    (even sizes leave the last row/column as walls where the tree cannot reach).
    """
    rows = check_int("rows", rows, 3, MAX_SIDE)
    cols = check_int("cols", cols, 3, MAX_SIDE)
    loops = check_real("loops", loops, 0.0, 1.0)
    rng = _rng(seed)
    cells = np.full((rows, cols), "#", dtype="<U1")
    nr, nc = (rows + 1) // 2, (cols + 1) // 2
    visited = np.zeros((nr, nc), dtype=bool)
    stack = [(0, 0)]
    visited[0, 0] = True
    cells[0, 0] = "."
    while stack:
        r, c = stack[-1]
        options = [
            (r + dr, c + dc)
            for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1))
            if 0 <= r + dr < nr and 0 <= c + dc < nc and not visited[r + dr, c + dc]
        ]
        if not options:
            stack.pop()
            continue
        rr, cc = options[int(rng.integers(len(options)))]
        visited[rr, cc] = True
        cells[2 * rr, 2 * cc] = "."
        cells[r + rr, c + cc] = "."  # the wall between (2r, 2c) and (2rr, 2cc)
        stack.append((rr, cc))
    if loops > 0:
        # Inner walls that separate two corridor cells (horizontally or vertically).
        rr, cc = np.nonzero(cells == "#")
        between = [
            (r, c)
            for r, c in zip(rr.tolist(), cc.tolist())
            if (r % 2 == 0 and 0 < c < cols - 1 and cells[r, c - 1] == "." and cells[r, c + 1] == ".")
            or (c % 2 == 0 and 0 < r < rows - 1 and cells[r - 1, c] == "." and cells[r + 1, c] == ".")
        ]
        n_open = int(round(loops * len(between)))
        for i in rng.permutation(len(between))[:n_open]:
            cells[between[i]] = "."
    goal = (2 * (nr - 1), 2 * (nc - 1))
    cells[0, 0], cells[goal] = "S", "G"
    return _to_text(cells)


def random_heights(rows, cols, *, seed=None, levels=10, smoothness=2) -> np.ndarray:
    """A smooth random landscape: integer heights ``0 .. levels-1`` of shape (rows, cols).

    Uniform noise blurred ``smoothness`` times by a 3x3 box filter, then stretched to the levels.
    Pass it as ``topology=`` to a GridWorld (8 actions, gradient rewards).
    """
    rows = check_int("rows", rows, 1, MAX_SIDE)
    cols = check_int("cols", cols, 1, MAX_SIDE)
    levels = check_int("levels", levels, 2)
    smoothness = check_int("smoothness", smoothness, 0, MAX_TRIES)
    rng = _rng(seed)
    z = rng.random((rows, cols))
    for _ in range(smoothness):
        padded = np.pad(z, 1, mode="edge")
        z = sum(padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols] for dr in (-1, 0, 1) for dc in (-1, 0, 1)) / 9.0
    span = z.max() - z.min()
    z = (z - z.min()) / span if span > 0 else np.zeros_like(z)
    return np.minimum((z * levels).astype(np.int64), levels - 1)
