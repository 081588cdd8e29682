"""The MDP tables as a graph: which states can follow which, breadth-first distances, and
renumbering the states.

This is the package's one breadth-first search (:func:`bfs`). Everything that asks "can it get
there, and in how many steps?" calls it:

* ``GridWorld`` checks that every start reaches a terminal cell and finds shortest paths
  (``rlbook/worlds/grid.py``);
* the maze generators check that the goal is reachable from the start, on the map before it is
  compiled (:func:`cell_graph`, ``rlbook/worlds/generators.py``);
* chapter 2 sorts the states by their distance to the goal for the goal-first sweep order of
  value iteration (:func:`goal_first_order`, :func:`reorder_states`; thesis fig 2.7).

A graph is a pair of CSR arrays ``(indptr, indices)``: the successors of node ``s`` are
``indices[indptr[s]:indptr[s + 1]]``, in increasing order. Only which transitions are *possible*
counts (the outcomes ``k < n_outcomes[s, a]``), not how likely they are.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from .mdp import MDP

__all__ = ["successors", "reverse", "bfs", "cell_graph", "distance_to_terminal", "goal_first_order", "reorder_states"]


def _csr(src, dst, n):
    """CSR arrays of the edges ``src -> dst`` on ``n`` nodes, duplicates dropped, each row sorted."""
    src, dst = np.asarray(src, dtype=np.int64), np.asarray(dst, dtype=np.int64)
    order = np.lexsort((dst, src))
    src, dst = src[order], dst[order]
    keep = np.ones(src.size, dtype=bool)
    keep[1:] = (src[1:] != src[:-1]) | (dst[1:] != dst[:-1])
    src, dst = src[keep], dst[keep]
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(src, minlength=n), out=indptr[1:])
    return indptr, dst


def successors(mdp):
    """The forward graph of an MDP (or anything with ``.to_mdp()``): ``s -> s'`` for every possible
    outcome of every action. Returns CSR arrays ``(indptr, indices)``."""
    mdp = mdp.to_mdp()
    valid = np.arange(mdp.next_state.shape[2])[None, None, :] < mdp.n_outcomes[:, :, None]
    src = np.broadcast_to(np.arange(mdp.n_states)[:, None, None], valid.shape)[valid]
    return _csr(src, mdp.next_state[valid], mdp.n_states)


def reverse(indptr, indices):
    """The same graph with every edge turned round (predecessors instead of successors)."""
    n = indptr.size - 1
    src = np.repeat(np.arange(n), np.diff(indptr))
    order = np.argsort(indices, kind="stable")  # rows of the reversed graph stay sorted
    rev_indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(indices, minlength=n), out=rev_indptr[1:])
    return rev_indptr, src[order]


def bfs(indptr, indices, sources):
    """Breadth-first search from all ``sources`` at once over a CSR graph.

    Returns ``(dist, parent)``, two int64 arrays: the fewest edges from the nearest source and the
    node each was first reached from, -1 where unreached (and ``parent`` -1 at the sources).
    Successors are visited in index order, so the parents (and any path read from them) are
    reproducible.
    """
    n = indptr.size - 1
    # Plain Python lists: indexing them one element at a time is much faster than numpy.
    dist = [-1] * n
    parent = [-1] * n
    queue = deque()
    for s in np.atleast_1d(sources).tolist():
        if dist[s] < 0:
            dist[s] = 0
            queue.append(s)
    indptr_l, indices_l = indptr.tolist(), indices.tolist()
    while queue:
        s = queue.popleft()
        for t in indices_l[indptr_l[s] : indptr_l[s + 1]]:
            if dist[t] < 0:
                dist[t] = dist[s] + 1
                parent[t] = s
                queue.append(t)
    return np.array(dist, dtype=np.int64), np.array(parent, dtype=np.int64)


def cell_graph(passable):
    """The 4-connected graph of a map's passable cells (a boolean (rows, cols) array), before any
    world is compiled from it. Node ``r * cols + c`` is cell (r, c); impassable cells have no
    edges. Returns CSR arrays ``(indptr, indices)``."""
    passable = np.asarray(passable, dtype=bool)
    rows, cols = passable.shape
    node = np.arange(rows * cols).reshape(rows, cols)
    src, dst = [], []
    for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
        r0, r1 = max(0, -dr), rows - max(0, dr)  # cells whose neighbour (r+dr, c+dc) exists
        c0, c1 = max(0, -dc), cols - max(0, dc)
        both = passable[r0:r1, c0:c1] & passable[r0 + dr : r1 + dr, c0 + dc : c1 + dc]
        src.append(node[r0:r1, c0:c1][both])
        dst.append(node[r0 + dr : r1 + dr, c0 + dc : c1 + dc][both])
    return _csr(np.concatenate(src), np.concatenate(dst), rows * cols)


def distance_to_terminal(mdp) -> np.ndarray:
    """Fewest possible transitions from each state to a terminal state (-1 if none is reachable)."""
    mdp = mdp.to_mdp()
    dist, _ = bfs(*reverse(*successors(mdp)), np.flatnonzero(mdp.terminal))
    return dist


def goal_first_order(mdp) -> np.ndarray:
    """The states sorted by their distance to the nearest terminal state (ties by state number;
    states that reach none come last)."""
    mdp = mdp.to_mdp()
    dist = distance_to_terminal(mdp)
    dist = np.where(dist < 0, dist.max() + 1, dist)
    return np.lexsort((np.arange(mdp.n_states), dist))


def reorder_states(mdp, order) -> MDP:
    """The same MDP with its states renumbered: new state ``i`` is old state ``order[i]``.

    The in-place sweeps of ``rlbook.dp`` visit states by number, so renumbering changes only the
    order of the sweep. A policy of the new MDP maps back to the old numbering as
    ``policy[np.argsort(order)]``.
    """
    mdp = mdp.to_mdp()
    order = np.asarray(order, dtype=np.int64)
    if sorted(order.tolist()) != list(range(mdp.n_states)):
        raise ValueError(f"order must be a permutation of the {mdp.n_states} states")
    inverse = np.argsort(order)
    names = None if mdp.state_names is None else [mdp.state_names[s] for s in order]
    return MDP.from_outcomes(
        inverse[mdp.next_state[order]],
        mdp.prob[order],
        mdp.reward[order],
        mdp.n_outcomes[order],
        mdp.terminal[order],
        start=mdp.start[order],
        max_steps=mdp.max_steps,
        name=f"{mdp.name} (reordered)",
        state_names=names,
    )
