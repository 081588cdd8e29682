"""The problem library: every world the thesis's experiments use, by name.

Use it like this::

    from rlbook.worlds import problems
    problems.names()                                 # ['sutton-cliff', 'sutton-dyna-maze', ...]
    world = problems.load("sutton-cliff")            # a GridWorld with the problem's settings
    world = problems.load("maze-15x15", actions=4, slip=None)   # ... or some of them changed
    print(problems.text("sutton-dyna-maze"))         # the map, to read, copy and edit

Each grid problem is a text map (the module-level constants below; see :mod:`rlbook.worlds.grid`
for the legend) plus the settings the thesis used for it: number of actions, slip, reward
function and episode bound. :func:`load` accepts ``actions=``, ``slip=``, ``rewards=``,
``max_steps=``, ``topology=``, ``max_gradient=`` and ``name=`` to override them; ``rewards`` may be
a preset name, a :class:`~rlbook.worlds.rewards.Rewards`, or a dict that changes only the fields
it names (``load("sutton-cliff", rewards={"cliff": -50})``). The random problems are generated from
fixed seeds when loaded (``seed=`` draws another one). :func:`info` gives a problem's description,
thesis figures and the learning settings it was used with (gamma, alpha, ...); these are
suggestions for the caller, the world itself has no discount.

Two problems are not grids: ``kaelbling-optimality`` (fig 2.3) and ``batch-td-mc`` (fig 2.8) are
small MDPs built in :mod:`rlbook.worlds.examples`; :func:`load` returns their :class:`MDP`.

Readings of the extracted thesis text (which lost zeros and figures) are noted per problem.
"""

from __future__ import annotations

import math

from .generators import random_heights, random_maze
from .grid import GridWorld
from .rewards import Rewards

# --------------------------------------------------------------------------------------------
# The maps. No border is needed (the outer boundary is a wall); some are drawn with one because
# the thesis's figures show it.
# --------------------------------------------------------------------------------------------

#: Sutton & Barto Example 6.6 (and thesis fig 5.3): 4x12, -1 a step, the cliff C costs -100 and
#: sends the agent back to S. Optimal path: 13 steps along the edge.
SUTTON_CLIFF = """
............
............
............
SCCCCCCCCCCG
"""

#: Sutton & Barto fig 8.2 (Dyna maze): 6x9, S at (2, 0), G at (0, 8). Shortest path: 14 steps.
SUTTON_WINDY = """
..........
..........
..........
S......G..
..........
..........
..........
"""

# Sutton & Barto's Example 3.5: A (1) jumps to A' (row 4, col 1) with +10, B (2) to B' (2, 3) with +5.
SUTTON_TELEPORT = """
.1.2.
.....
.....
.....
.S...
"""

SUTTON_DYNA_MAZE = """
.......#G
..#....#.
S.#....#.
..#......
.....#...
.........
"""

#: Thesis fig 5.1: a 20-cell edge along a terminal abyss A (-100).
THESIS_CLIFF = """
......................
......................
......................
SAAAAAAAAAAAAAAAAAAAAG
"""

#: Thesis fig 3.3: a 10x10 maze with a short way (over the top, 13 steps) and a long way (along
#: the bottom, 23 steps) from S to G, and a dead-end inner maze entered from the bottom.
TWO_PATH_10X10 = """
..........
.########.
S#......#G
.#.####.#.
.#.#..#.#.
.#.#..#.#.
.#.##.#.#.
.#......#.
.####.###.
..........
"""

#: Thesis figs 3.7 and 4.1: a 15x15 maze of rooms and walls (our drawing; the figure was lost).
MAZE_15X15 = """
S....#.........
.....#.........
..#..#..#####..
..#.....#......
..#######..#...
.......#...#...
####...#...####
...#...........
...#..######...
...#.......#...
...####....#...
......#....#...
.###..#..###...
......#....#...
......#....#..G
"""

#: Thesis figs 4.7-4.8: two easy sub-optimal goals g (reward 0) in the start room, 7 steps from S,
#: and the high-reward goal G, also 7 steps away but behind two penetrative, painful obstacles o
#: and around a corner, with dead ends beside it.
HIDDEN_GOAL = """
############
#g........g#
#..........#
#..........#
#....S.....#
#..........#
#..........#
####oo######
#...oo.#...#
#.####.#.#.#
#.....G#...#
############
"""

#: Thesis fig 4.10: the tougher hidden-goal task: a bigger start room with the sub-optimal goals
#: 8 steps from S; a single door through three painful cells, then G 14 steps from S, with a
#: maze of dead ends beside the route.
HIDDEN_GOAL_HARD = """
###############
#g...........g#
#.............#
#......S......#
#.............#
#.............#
###########o###
#.........#o#.#
#.#######.#o#.#
#.#.....#.....#
#.#.###.#####.#
#...#.......#G#
###############
"""

#: Thesis figs 6.7-6.8, the deterministic delayed-reward hill, seen from above. "Forward" is east.
#: From the top S: one step left (north) goes over the edge into a drain that slides (^) to the
#: empty terminal g; two steps forward (east, east) reach the drain (>) to the fuel G; one step
#: forward then right (south) the drain (v) to the crash A. Once on a slide every action moves
#: the agent on, so the crucial action lies 4 transitions before the reward.
DELAYED_REWARD_HILL = """
#########
###g#####
###^#####
###^#####
###^#####
###S.>>>G
####v####
####v####
####v####
####A####
#########
"""

#: Thesis fig 3.2: a 12x12 field with a few walls; its landscape (the topology dimension) is a
#: smooth random height map from a fixed seed, see :func:`rlbook.worlds.generators.random_heights`.
TOPOLOGY_12X12 = """
S...........
............
....####....
............
............
..#......#..
..#......#..
..#......#..
............
....####....
............
...........G
"""

# --------------------------------------------------------------------------------------------
# The registry
# --------------------------------------------------------------------------------------------

SLIP_4 = (2, 10, 76, 10, 2)  # thesis section 3.1, 4 actions
SLIP_8 = (2, 5, 86, 5, 2)  # thesis section 4.2, 8 actions
# Thesis ch. 5 says only "close to deterministic" (the numbers were lost). Any sideways slip makes
# the edge path unsafe (20 chances of falling), so the optimal path would leave the edge, which the
# thesis says it avoided; slipping backwards is harmless on this map, so we put 2 % there.
SLIP_CLIFF = (1, 0, 98, 0, 1)

# Thesis fig 4.7: "low reward (zero)", "high reward (1[00])", "painful (-1[0])", "a step gives -1".
HIDDEN_GOAL_REWARDS = Rewards(
    goal=100.0, subgoal=0.0, step=-1.0, obstacle=-10.0, wall=-1.0, abyss=-100.0, cliff=-100.0, gradient=0.0
)
# Fig 2.5: "goal = 1 and obstacle = -1" (penetrative obstacle states), nothing else rewarded.
OBSTACLE_REWARDS = Rewards(goal=1.0, subgoal=0.0, step=0.0, obstacle=-1.0, wall=0.0, abyss=0.0, cliff=0.0, gradient=0.0)
# Figs 6.7-6.8: rewards only at the bottom of the hill (a purely delayed reward): fuel 10,
# empty drain 0, crash -10.
HILL_REWARDS = Rewards(goal=10.0, subgoal=0.0, step=0.0, obstacle=0.0, wall=0.0, abyss=-10.0, cliff=0.0, gradient=0.0)


def _fixed(text):
    return lambda seed=None: text


_PROBLEMS = {
    "sutton-cliff": dict(
        map=_fixed(SUTTON_CLIFF),
        actions=4,
        slip=None,
        rewards=Rewards.sutton(),
        description="Sutton & Barto's cliff walking (Example 6.6): 4x12, -1 a step, the cliff costs -100 "
        "and sends the agent back to the start.",
        figures="S&B Example 6.6; thesis fig 5.3 (offered next to the thesis's own cliff)",
        settings=dict(gamma=1.0, alpha=0.5, epsilon=0.1),
    ),
    "sutton-dyna-maze": dict(
        map=_fixed(SUTTON_DYNA_MAZE),
        actions=4,
        slip=None,
        rewards=Rewards.binary(),
        description="Sutton & Barto's Dyna maze (fig 8.2): 6x9, reward 1 at the goal, 0 otherwise.",
        figures="S&B fig 8.2; thesis chapter 7",
        settings=dict(gamma=0.95, alpha=0.1, epsilon=0.1),
    ),
    "thesis-cliff": dict(
        map=_fixed(THESIS_CLIFF),
        actions=4,
        slip=SLIP_CLIFF,
        rewards=Rewards.standard(),
        description="The thesis's cliff walk: a 20-cell edge along a terminal abyss (-100), standard "
        "reward, near-deterministic moves (2 % slip backwards).",
        figures="thesis figs 5.1-5.3",
        settings=dict(gamma=0.99, alpha=0.2, epsilon=0.1),
    ),
    "two-path-10x10": dict(
        map=_fixed(TWO_PATH_10X10),
        actions=4,
        slip=None,
        rewards=Rewards.binary(),
        description="A 10x10 maze with a short (13 steps) and a long (23 steps) way to the goal; binary reward.",
        figures="thesis figs 3.3, 3.4, 3.6",
        settings=dict(gamma=(1.0, 0.9), alpha=0.5, epsilon=0.1),
    ),
    "maze-15x15": dict(
        map=_fixed(MAZE_15X15),
        actions=8,
        slip=SLIP_8,
        rewards=Rewards.standard(),
        description="The stochastic 15x15 maze of the reward-function and exploration experiments; "
        "8 actions, slip [2, 5, 86, 5, 2] %, standard reward.",
        figures="thesis figs 3.7, 4.1-4.6, 4.9",
        settings=dict(gamma=0.99, alpha=0.2, epsilon=0.1),
    ),
    "random-obstacles-20x20": dict(
        map=lambda seed=None: random_maze(20, 20, density=0.2, seed=205 if seed is None else seed, obstacle="o"),
        actions=4,
        slip=None,
        rewards=OBSTACLE_REWARDS,
        random=True,
        description="20x20 maze with one goal and randomly scattered penetrative obstacles (reward -1), "
        "goal 1; the Bellman-residual experiment.",
        figures="thesis figs 2.5-2.7",
        settings=dict(gamma=0.99),
    ),
    "hidden-goal": dict(
        map=_fixed(HIDDEN_GOAL),
        actions=4,
        slip=None,
        rewards=HIDDEN_GOAL_REWARDS,
        description="Two easy sub-optimal goals (0) and a high-reward goal (100) hidden behind painful "
        "penetrative obstacles (-10); a step costs -1.",
        figures="thesis figs 4.7-4.9",
        settings=dict(gamma=0.99, alpha=0.2),
    ),
    "hidden-goal-hard": dict(
        map=_fixed(HIDDEN_GOAL_HARD),
        actions=4,
        slip=None,
        rewards=HIDDEN_GOAL_REWARDS,
        description="The tougher hidden-goal task: a bigger start room, three painful cells in a single "
        "door, the high-reward goal 14 steps from the start beside a maze of dead ends.",
        figures="thesis fig 4.10",
        settings=dict(gamma=0.99, alpha=0.2),
    ),
    "delayed-reward-hill": dict(
        map=_fixed(DELAYED_REWARD_HILL),
        actions=4,
        slip=None,
        rewards=HILL_REWARDS,
        description="Deterministic delayed-reward hill: forward-forward slides to fuel (10), left to an "
        "empty drain (0), forward-right to a crash (-10); slides ignore the action.",
        figures="thesis figs 6.7-6.8",
        settings=dict(gamma=1.0, theta=4),
    ),
    "random-10x10": dict(
        map=lambda seed=None: random_maze(10, 10, density=0.25, seed=1010 if seed is None else seed),
        actions=4,
        slip=None,
        rewards=Rewards.binary(),
        random=True,
        description="A random 10x10 maze (25 % walls), 4 actions, binary reward.",
        figures="thesis fig 6.10",
        settings=dict(gamma=0.99),
    ),
    "random-15x15": dict(
        map=lambda seed=None: random_maze(15, 15, density=0.25, seed=1515 if seed is None else seed),
        actions=8,
        slip=SLIP_8,
        rewards=Rewards.standard(),
        random=True,
        description="A random 15x15 maze (25 % walls), 8 actions, slip [2, 5, 86, 5, 2] %, standard reward.",
        figures="thesis figs 6.6, 6.9",
        settings=dict(gamma=0.99, alpha=0.2),
    ),
    "random-100x100": dict(
        map=lambda seed=None: random_maze(100, 100, density=0.25, seed=100100 if seed is None else seed),
        actions=8,
        slip=SLIP_8,
        rewards=Rewards.standard(),
        random=True,
        max_steps=100_000,
        description="A random 100x100 maze (25 % walls), 8 actions, slip [2, 5, 86, 5, 2] %, standard "
        "reward; the scaling test of directed exploration.",
        figures="thesis fig 4.11",
        settings=dict(gamma=0.99, alpha=0.2),
    ),
    "topology-12x12": dict(
        map=_fixed(TOPOLOGY_12X12),
        actions=8,
        slip=None,
        rewards=Rewards.standard(),
        topology=lambda: random_heights(12, 12, seed=32, levels=10, smoothness=2),
        max_gradient=math.atan(2.5),
        description="A 12x12 landscape (topology dimension on): 8 actions, downhill rewarded, uphill "
        "punished by arctan of the height difference, height steps above 2 impossible.",
        figures="thesis fig 3.2",
        settings=dict(gamma=0.99, alpha=0.2),
    ),
    "sutton-windy": dict(
        map=_fixed(SUTTON_WINDY),
        actions=4,
        slip=None,
        rewards=Rewards.of({"step": -1.0, "goal": -1.0, "wall": -1.0}),
        wind="0001112210",
        description="Sutton & Barto's windy grid world (Example 6.5): 7x10, the wind pushes up by "
        "0001112210 cells per column, -1 a step; the shortest path takes 15 steps. "
        "load('sutton-windy', wind_noise=True) is the stochastic wind of Exercise 6.10.",
        figures="S&B Example 6.5 and Exercise 6.10",
        settings=dict(gamma=1.0, alpha=0.5, epsilon=0.1),
    ),
    "sutton-teleport": dict(
        map=_fixed(SUTTON_TELEPORT),
        actions=4,
        slip=None,
        rewards=Rewards.of({"step": 0.0, "wall": -1.0}),
        teleports={"1": ((4, 1), 10.0), "2": ((2, 3), 5.0)},
        continuing=True,
        max_steps=1000,
        description="Sutton & Barto's 5x5 grid (Example 3.5), a continuing task: from A (1) every action "
        "jumps to A' with +10, from B (2) to B' with +5, a bump into the edge costs -1.",
        figures="S&B figs 3.2 and 3.5 (values of the random and the optimal policy at gamma = 0.9)",
        settings=dict(gamma=0.9),
    ),
}


def _random_walk_19(max_steps=10_000):
    """The 19-state random walk of S&B fig 7.2: -1 at the left end, +1 at the right."""
    import numpy as np

    from .mdp import MDP

    n, S = 19, 21
    P, R = np.zeros((S, 1, S)), np.zeros((S, 1, S))
    for s in range(1, n + 1):
        P[s, 0, s - 1] = P[s, 0, s + 1] = 0.5
    R[1, 0, 0], R[n, 0, n + 1] = -1.0, 1.0
    P[0, 0, 0] = P[S - 1, 0, S - 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[[0, S - 1]] = True
    names = ["left"] + [str(k) for k in range(1, n + 1)] + ["right"]
    return MDP(P, R, terminal=terminal, start=10, max_steps=max_steps, name="random-walk-19", state_names=names)


# name -> (builder: a function of rlbook.worlds.examples by name, or a function here; description; figures)
_EXAMPLES = {
    "kaelbling-optimality": (
        "optimality_example",
        "Kaelbling, Littman & Moore's MDP where finite horizon, discounted and average "
        "reward optimality pick different branches.",
        "thesis fig 2.3",
    ),
    "batch-td-mc": (
        "batch_example",
        "The four recorded episodes of batch TD versus batch Monte Carlo.",
        "thesis fig 2.8",
    ),
    "sutton-max-bias": (
        "max_bias",
        "Sutton & Barto's maximisation-bias MDP (Example 6.7): left from A leads to B, whose actions "
        "pay -0.1 on average with sd 1; right ends at 0. 10 actions in every state.",
        "S&B Example 6.7 and fig 6.5",
    ),
    "sutton-blocking-maze": (
        "blocking_maze",
        "Sutton & Barto's blocking maze (fig 8.4), a ChangingWorld: after 1000 real steps the short "
        "way round the wall closes and a longer one opens. Binary reward.",
        "S&B fig 8.4",
    ),
    "sutton-shortcut-maze": (
        "shortcut_maze",
        "Sutton & Barto's shortcut maze (fig 8.5), a ChangingWorld: after 3000 real steps a shorter "
        "way opens. Binary reward.",
        "S&B fig 8.5",
    ),
    "random-walk-5": (
        "random_walk",
        "Sutton & Barto's random walk (Example 6.2): states A..E in a row between two terminals, start "
        "at C, each step left or right with probability 1/2 (one action), +1 for leaving at the right "
        "end, 0 at the left. V(A..E) = 1/6 .. 5/6.",
        "S&B Example 6.2 and fig 6.2 (TD(0) against constant-alpha MC)",
    ),
    "random-walk-19": (
        _random_walk_19,
        "Sutton & Barto's 19-state random walk (fig 7.2): 19 states in a row between two terminals, "
        "start in the middle, one action, -1 for leaving at the left end, +1 at the right. "
        "V = -0.9, -0.8, .., 0.9.",
        "S&B figs 7.2 (n-step TD), 12.3 (offline lambda-return), 12.6 (TD(lambda)), 12.8 (true online)",
    ),
    "sutton-gambler": (
        "gambler",
        "Sutton & Barto's gambler's problem (Example 4.3): stakes on a coin of p_h = 0.4 until the "
        "capital reaches 100 (reward 1) or 0.",
        "S&B Example 4.3 and fig 4.3",
    ),
}

_OVERRIDABLE = (
    "actions",
    "slip",
    "rewards",
    "max_steps",
    "topology",
    "max_gradient",
    "name",
    "wind",
    "wind_noise",
    "teleports",
    "continuing",
)


def names() -> list:
    """The names of all problems, grid problems first."""
    return list(_PROBLEMS) + list(_EXAMPLES)


def grid_names() -> list:
    """The names of the grid problems (those :func:`text` can print)."""
    return list(_PROBLEMS)


def _lookup(name):
    if not isinstance(name, str) or name not in _PROBLEMS and name not in _EXAMPLES:
        raise ValueError(f"name must be one of the problems {', '.join(map(repr, names()))}, got {name!r}")
    return _PROBLEMS.get(name)


def text(name, *, seed=None) -> str:
    """The map of a grid problem as text (for a random problem: the maze its seed gives)."""
    spec = _lookup(name)
    if spec is None:
        raise ValueError(
            f"name {name!r} is not a grid problem, it has no map; grid problems: {', '.join(map(repr, grid_names()))}"
        )
    if seed is not None and not spec.get("random"):
        raise ValueError(f"seed is only for the random problems, {name!r} has a fixed map (got seed={seed!r})")
    return spec["map"](seed).strip("\n")


def info(name) -> dict:
    """What a problem is, where the thesis uses it, and its default and suggested settings."""
    spec = _lookup(name)
    if spec is None:
        fn, description, figures = _EXAMPLES[name]
        builder = f"{fn.__module__}.{fn.__name__}" if callable(fn) else f"rlbook.worlds.examples.{fn}"
        return dict(name=name, grid=False, description=description, figures=figures, builder=builder)
    defaults = {k: spec.get(k) for k in ("actions", "slip", "rewards", "max_steps", "max_gradient")}
    defaults["max_steps"] = spec.get("max_steps", 10_000)
    defaults["topology"] = spec.get("topology") is not None
    return dict(
        name=name,
        grid=True,
        random=bool(spec.get("random")),
        description=spec["description"],
        figures=spec["figures"],
        defaults=defaults,
        settings=dict(spec.get("settings", {})),
    )


def load(name, *, seed=None, **overrides):
    """Build a problem by name, with its thesis defaults, changing any of them by keyword.

    Grid problems return a :class:`~rlbook.worlds.grid.GridWorld`; ``kaelbling-optimality`` and
    ``batch-td-mc`` return an :class:`~rlbook.worlds.mdp.MDP` (their keywords go to the builder).
    """
    spec = _lookup(name)
    if spec is None:
        if seed is not None:
            raise ValueError(f"seed is only for the random problems, {name!r} is fixed (got seed={seed!r})")
        from . import examples  # written separately; imported only when asked for

        builder = _EXAMPLES[name][0]
        return (builder if callable(builder) else getattr(examples, builder))(**overrides)
    unknown = sorted(set(overrides) - set(_OVERRIDABLE))
    if unknown:
        raise TypeError(
            f"load() got unknown setting(s) {unknown}; a problem's settings are "
            f"{', '.join(_OVERRIDABLE)} (and seed for random problems)"
        )
    topology = spec.get("topology")
    options = dict(
        actions=spec["actions"],
        slip=spec["slip"],
        rewards=spec["rewards"],
        max_steps=spec.get("max_steps", 10_000),
        name=name,
        topology=topology() if callable(topology) else None,
        max_gradient=spec.get("max_gradient"),
        wind=spec.get("wind"),
        teleports=spec.get("teleports"),
        continuing=spec.get("continuing", False),
    )
    if "rewards" in overrides:
        overrides["rewards"] = Rewards.of(overrides["rewards"], default=spec["rewards"])
    if "topology" in overrides:
        # Switching the landscape on or off changes the action count unless it is given too.
        if "actions" not in overrides:
            options["actions"] = None
        if overrides["topology"] is None and "max_gradient" not in overrides:
            options["max_gradient"] = None
    options.update(overrides)
    return GridWorld(text(name, seed=seed), **options)
