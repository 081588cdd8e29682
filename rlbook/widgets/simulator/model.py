"""The Simulator's model: the problem, the agents, the runs and the files, in plain Python.

Nothing here imports ipywidgets: the app's view (``view.py``) only turns clicks into calls of
``SimulatorModel`` and draws what it holds, so every step a student can click is also a call that
a test (or a notebook cell) can make, with the same effect.

* **Problem**: a :class:`~rlbook.worlds.grid.GridWorld`, from the library or generated, edited cell
  by cell (``paint``), with its rewards, slip, wind, teleports and topology; after every change
  ``solve()`` gives the dynamic-programming values and policy of the edited maze.
* **Agents**: named specifications (``AgentSpec``): a learner and its parameters, an exploration
  strategy and its parameters. The learners and strategies offered are the registry's
  (``rl.registered()``), so a newly registered part appears without editing the app; the two
  dynamic-programming "agents" solve the maze with the model, episode by episode, as in the
  thesis's figs 2.5-2.7 (``rlbook.figures.ch2``).
* **Runs**: agent after agent, each exactly ``rl.run(world, agent, episodes, runs, seed)``, so
  that the results equal the library's and every agent sees the same per-run seeds. ``stop()``
  (from any thread) stops the call that is running within a poll of the worker threads
  (``rlbook.workers.STOP_REQUESTED``). ``results`` are those of the last run that *finished*
  (or of a loaded file): a new run replaces them only when it finishes, so a stopped run leaves
  them, and what "Save results" writes, as they were (its finished agents are in ``latest``);
  ``shown`` says which run they are ("showing run 2, finished", "run 3 stopped: showing run 2").
* **Files**: a problem is a plain-text map (``NAME.txt``, as ``GridWorld.text``) plus its options
  as JSON (``NAME.json``); a result set is an ``.npz`` (``Comparison.save``) plus JSON metadata
  (the agents, episodes, runs, seed and the map); a *session* (``save_session``) is all of it in
  one file, ``NAME.session.npz``: the problem, the agents, the settings and the results (if any),
  so it is saved or kept as a whole. Never pickle; every file is written atomically
  (``rlbook.files.atomic_write``); a truncated or foreign file is refused with a ValueError.
"""

from __future__ import annotations

import json
import math
import os
import re
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ... import workers
from ...files import atomic_write
from ...parts import Bool, Choice, Int, Part, PartParam, Real, registered
from ...results import Comparison, RunResult, _read, _write
from ...worlds import GridWorld, Rewards, generators, problems
from ...worlds.grid import TELEPORT_CELLS
from ...worlds.rewards import FIELDS as REWARD_FIELDS

__all__ = [
    "AgentSpec",
    "SimulatorModel",
    "PolicyIteration",
    "ValueIteration",
    "learner_groups",
    "PAINT_KINDS",
    "read_problem_file",
]

# What a click can paint: the map characters (a digit is a teleport source) and the wind of a column.
PAINT_KINDS = {
    ".": "free",
    "#": "wall",
    "S": "start",
    "G": "goal",
    "g": "second goal",
    "o": "obstacle",
    "A": "abyss",
    "C": "cliff",
    "^": "slide N",
    ">": "slide E",
    "v": "slide S",
    "<": "slide W",
    "teleport": "teleport (source, then target)",
    "wind": "wind of the column",
}
PROBLEM_KIND, RESULTS_KIND, FORMAT = "rlbook-problem", "rlbook-results", 1
SESSION_KIND = "SimulatorSession"
MAX_SIDE = 100  # the largest random maze: its DP solution is redrawn after every click
OPTIONS = (
    "actions",
    "slip",
    "rewards",
    "topology",
    "max_gradient",
    "max_steps",
    "name",
    "wind",
    "wind_noise",
    "teleports",
    "continuing",
)


# -- the dynamic-programming "agents" --------------------------------------------------------------
class _DPAgent(Part):
    """A dynamic-programming solver run as an agent: after iteration ``e`` of the solver, episode
    ``e`` solves the maze with its greedy policy (one deterministic run; thesis figs 2.5-2.7)."""

    gamma = Real(0.99, 0.0, 1.0, high_open=True, doc="discount factor (below 1: DP needs it to converge)")

    def iterate(self, mdp) -> dict:
        """The solver's log, one entry per iteration: ``policy``, ``updates``, ``cpu_time``; and ``V``."""
        raise NotImplementedError


class PolicyIteration(_DPAgent):
    """Policy iteration with its Bellman residual, episode by episode (figs 2.5-2.6)."""

    residual = Real(
        0.1,
        0.0,
        None,
        low_open=True,
        also=(math.inf,),
        doc="evaluate each policy until no value changes by this much (inf: one sweep)",
    )
    start = Choice("random", ("random", "north"), doc="the first policy: equiprobable, or north everywhere")

    def iterate(self, mdp):
        from ...figures.ch2 import thesis_policy_iteration

        return thesis_policy_iteration(mdp, residual=self.residual, gamma=self.gamma, start=self.start)


class ValueIteration(_DPAgent):
    """Value iteration, one sweep per episode (fig 2.7)."""

    residual = Real(1e-6, 0.0, None, low_open=True, doc="stop once no value changes by this much in a sweep")

    def iterate(self, mdp):
        from ...dp import value_iteration

        result = value_iteration(mdp, gamma=self.gamma, residual=self.residual, record_policies=True)
        n = len(result.history["policy"])
        return {
            "policy": result.history["policy"],
            "updates": np.full(n, int((~mdp.terminal).sum())),
            "cpu_time": result.history["cpu_time"],
            "V": result.V,
        }


DP_AGENTS = {"PolicyIteration": PolicyIteration, "ValueIteration": ValueIteration}
# The thesis's GUI grouped its learners; a registered learner of another module goes to "other".
_GROUP_OF_MODULE = {"onestep": "one-step", "traces": "trace", "planning": "model-based"}
GROUPS = ("dynamic programming", "one-step", "trace", "model-based", "other")


def learner_groups() -> dict:
    """Group name -> learner class names, from the registry (plus the two DP agents)."""
    groups = {g: [] for g in GROUPS}
    groups["dynamic programming"] = list(DP_AGENTS)
    for entry in registered("learner"):
        leaf = entry.part.__module__.rsplit(".", 1)[-1]
        groups[_GROUP_OF_MODULE.get(leaf, "other")].append(entry.name)
    return {g: names for g, names in groups.items() if names}


def learner_class(name) -> type:
    if name in DP_AGENTS:
        return DP_AGENTS[name]
    for entry in registered("learner"):
        if entry.name == name:
            return entry.part
    names = [n for group in learner_groups().values() for n in group]
    raise ValueError(f"learner must be one of {', '.join(names)}, got {name!r}")


def strategy_class(name) -> type:
    for entry in registered("strategy"):
        if entry.name == name:
            return entry.part
    names = [e.name for e in registered("strategy")]
    raise ValueError(f"explore must be one of {', '.join(names)}, got {name!r}")


def form_params(cls) -> dict:
    """The parameters a form shows for a part: name -> Param, without the strategy slot."""
    return {n: p for n, p in cls.param_specs().items() if not isinstance(p, PartParam)}


def param_kind(param) -> str:
    """Which input a form uses for a parameter: "choice", "bool", "int", "real" or "text"."""
    if isinstance(param, Choice):
        return "choice"
    if isinstance(param, Bool):
        return "bool"
    if isinstance(param, Int):
        return "int" if isinstance(param.default, int) else "text"  # e.g. a capacity that may be None
    if isinstance(param, Real):
        return "real"
    return "text"


@dataclass
class AgentSpec:
    """One agent of the app: a learner (class name) with its parameters and, for learners that
    explore, a strategy (class name) with its parameters. ``build()`` makes the part, checked by
    the parts' own declarations (a ValueError/TypeError naming the parameter)."""

    name: str
    learner: str
    params: dict = field(default_factory=dict)
    explore: str | None = None
    explore_params: dict = field(default_factory=dict)

    @property
    def is_dp(self) -> bool:
        return self.learner in DP_AGENTS

    def build(self):
        cls = learner_class(self.learner)
        params = dict(self.params)
        if self.explore is not None and not self.is_dp:
            params["explore"] = strategy_class(self.explore)(**self.explore_params)
        return cls(**params)

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "learner": self.learner,
            "params": _jsonable(self.params),
            "explore": self.explore,
            "explore_params": _jsonable(self.explore_params),
        }

    @classmethod
    def from_json(cls, data) -> AgentSpec:
        if not isinstance(data, dict) or not {"name", "learner"} <= set(data):
            raise ValueError(f"an agent must be a JSON object with a name and a learner, got {data!r}")
        return cls(
            name=str(data["name"]),
            learner=str(data["learner"]),
            params=_from_jsonable(data.get("params", {})),
            explore=data.get("explore"),
            explore_params=_from_jsonable(data.get("explore_params", {})),
        )


def _jsonable(params: dict) -> dict:
    # JSON has no infinity: write it as the string "inf" (a residual of one sweep).
    return {k: ("inf" if isinstance(v, float) and math.isinf(v) and v > 0 else v) for k, v in params.items()}


def _from_jsonable(params) -> dict:
    if not isinstance(params, dict):
        raise ValueError(f"agent parameters must be a JSON object, got {params!r}")
    return {k: (math.inf if v == "inf" else v) for k, v in params.items()}


def default_spec(learner: str, name: str) -> AgentSpec:
    """A learner with its declared defaults (and its default strategy's)."""
    cls = learner_class(learner)
    params = {n: p.default for n, p in form_params(cls).items()}
    explore, explore_params = None, {}
    slot = next((p for p in cls.param_specs().values() if isinstance(p, PartParam)), None)
    if slot is not None:
        strategy = slot.default_factory()
        explore, explore_params = type(strategy).__name__, strategy.get_params()
    return AgentSpec(name, learner, params, explore, explore_params)


# -- the model ---------------------------------------------------------------------------------------
class SimulatorModel:
    """The problem, the agents and the results of one Simulator (see the module docstring)."""

    def __init__(self, world=None, *, episodes=100, runs=5, seed=0, dp_gamma=0.99):
        self.world = problems.load("sutton-cliff") if world is None else _check_grid(world)
        self.agents: dict[str, AgentSpec] = {}
        self.episodes, self.runs, self.seed = episodes, runs, seed
        self.dp_gamma = dp_gamma
        self.results: dict[str, RunResult] = {}  # the last finished run's (or a loaded file's)
        self.latest: dict[str, RunResult] = {}  # the latest run's finished agents, stopped or not
        self.shown = "no results yet"  # which run ``results`` are, in the app's words
        self.run_number = 0  # runs started
        self._shown_what = None  # "run 2", "the results loaded from x.npz": what ``results`` are
        self._provenance = None  # the settings, agents and problem that made ``results`` (save_results)
        self.stopped = False
        self.running = False
        self.done_agents = 0
        # Over every agent of the run in progress (a DP agent counts all its episodes at its end).
        self.episodes_done = 0
        self._stop = threading.Event()
        self._solution = None

    # -- the problem ---------------------------------------------------------------------------
    def set_world(self, world):
        self.world = _check_grid(world)
        self._solution = None
        return self.world

    def load_problem(self, name, *, seed=None):
        """A problem of the library (``rl.problems.names()``; grid problems only)."""
        if name not in problems.grid_names():
            raise ValueError(
                f"problem must be one of the grid problems {', '.join(problems.grid_names())}, got {name!r}"
            )
        return self.set_world(problems.load(name, seed=seed))

    def new_problem(self, rows=10, cols=10, *, density=0.2, seed=0, actions=4, topology=False, max_gradient=None):
        """A random maze (``rl.generators.random_maze``), optionally on a random landscape; at most
        ``MAX_SIDE`` cells a side (the editor redraws the solved maze after every click)."""
        from ..._validate import check_int

        rows, cols = check_int("rows", rows, 2, MAX_SIDE), check_int("cols", cols, 2, MAX_SIDE)
        text = generators.random_maze(rows, cols, density=density, seed=seed)
        heights = generators.random_heights(rows, cols, seed=seed) if topology else None
        world = GridWorld(
            text,
            actions=8 if topology else actions,
            topology=heights,
            max_gradient=max_gradient if topology else None,
            name=f"random {rows}x{cols} (seed {seed})",
        )
        return self.set_world(world)

    def change(self, **options):
        """The world with some options changed (``rewards=``, ``slip=``, ``wind=``, ``actions=`` ...).
        A change that leaves no valid maze is refused with a ValueError in the app's words (what
        to paint), and the world stays as it was."""
        try:
            world = self.world.replace(**options)
        except ValueError as error:
            raise ValueError(in_app_terms(str(error))) from None
        return self.set_world(world)

    def set_rewards(self, **fields):
        unknown = sorted(set(fields) - set(REWARD_FIELDS))
        if unknown:
            raise ValueError(f"rewards have the fields {', '.join(REWARD_FIELDS)}; got unknown {unknown}")
        return self.change(rewards=fields)

    def set_slip(self, slip):
        return self.change(slip=None if slip is None else list(slip))

    def paint(self, row, col, kind, *, to=None, reward=0.0, strength=1):
        """Change one cell, exactly as a click of the editor does, and return the new world.

        ``kind``: a map character (``"#"`` wall, ``"."`` free, ``"S"`` the start, which moves
        there, ``"G"``, ``"g"``, ``"o"``, ``"A"``, ``"C"``, a slide ``^ > v <``), ``"teleport"``
        (with ``to=(row, col)`` and ``reward``: the cell sends the agent there), or ``"wind"``
        (the cell's column gets wind ``strength``). A change that leaves no valid maze (no start,
        a goal no longer reachable, ...) raises a ValueError and keeps the world as it was.
        """
        world = self.world
        rows, cols = world.shape
        if isinstance(row, bool) or not isinstance(row, (int, np.integer)) or not 0 <= row < rows:
            raise ValueError(f"row must be an integer in [0, {rows - 1}], got {row!r}")
        if isinstance(col, bool) or not isinstance(col, (int, np.integer)) or not 0 <= col < cols:
            raise ValueError(f"col must be an integer in [0, {cols - 1}], got {col!r}")
        row, col = int(row), int(col)
        if not isinstance(kind, str) or kind not in PAINT_KINDS:
            raise ValueError(f"kind must be one of {', '.join(map(repr, PAINT_KINDS))}, got {kind!r}")
        if kind == "wind":
            from ..._validate import check_int

            # A push beyond the grid's height moves no further (and a huge one would be slow to build).
            strength = check_int("strength", strength, 0, rows)
            wind = [0] * cols if world.wind is None else [int(w) for w in world.wind]
            wind[col] = strength
            return self.change(wind=wind if any(wind) else None)
        cells = world.cells.copy()
        teleports = {k: v for k, v in world.teleports.items()}
        old = str(cells[row, col])
        if old in TELEPORT_CELLS:
            teleports.pop(old, None)
        if kind == "teleport":
            if to is None:
                raise ValueError("a teleport needs its target: to=(row, col)")
            free = sorted(set(TELEPORT_CELLS) - set(teleports))
            if not free:
                raise ValueError("a maze holds at most 9 teleports (1-9); paint one over first")
            kind = free[0]
            teleports[kind] = (tuple(to), reward)
        if kind == "S":
            cells[cells == "S"] = "."
        cells[row, col] = kind
        text = "\n".join("".join(r) for r in cells)
        return self.change(text=text, teleports=teleports or None)

    def solve(self):
        """Value iteration on the current world (``rl.value_iteration``, gamma ``dp_gamma``),
        cached until the world changes: what the editor draws after every click."""
        if self._solution is None:
            from ...dp import value_iteration

            self._solution = value_iteration(self.world, gamma=self.dp_gamma, residual=1e-8)
        return self._solution

    # -- the agents ------------------------------------------------------------------------------
    def add_agent(self, learner="QLearning", name=None, *, explore=None, explore_params=None, **params):
        """Add an agent (a learner with its declared defaults, changed by ``params``; for a
        learner that explores, a strategy ``explore`` with ``explore_params``). The part is built
        once here, so a bad value is refused now, with the part's own message. Returns its name."""
        spec = default_spec(learner, name or self._free_name(learner))
        if spec.name in self.agents:
            raise ValueError(f"name {spec.name!r} is taken; the agents are {list(self.agents)}")
        unknown = sorted(set(params) - set(spec.params))
        if unknown:
            raise TypeError(f"{learner} has no parameter {unknown[0]!r}; its parameters are: {', '.join(spec.params)}")
        spec.params.update(params)
        if explore is not None:
            if spec.is_dp:
                raise ValueError(f"{learner} solves the maze with the model: it takes no explore strategy")
            spec.explore = explore
            spec.explore_params = {n: p.default for n, p in form_params(strategy_class(explore)).items()}
        if explore_params:
            spec.explore_params.update(explore_params)
        spec.build()
        self.agents[spec.name] = spec
        return spec.name

    def remove_agent(self, name):
        if name not in self.agents:
            raise ValueError(f"no agent named {name!r}; the agents are {list(self.agents)}")
        del self.agents[name]
        self.results.pop(name, None)

    def _free_name(self, learner):
        if learner not in self.agents:
            return learner
        k = 2
        while f"{learner} {k}" in self.agents:
            k += 1
        return f"{learner} {k}"

    def built_agents(self) -> dict:
        return {name: spec.build() for name, spec in self.agents.items()}

    # -- running ---------------------------------------------------------------------------------
    def check_run(self):
        """Check episodes, runs, seed and the agents before a run; a ValueError that says what is wrong."""
        from ..._validate import check_int

        self.episodes = check_int("episodes", self.episodes, 1)
        self.runs = check_int("runs", self.runs, 1)
        self.seed = check_int("seed", self.seed, 0)
        if not self.agents:
            raise ValueError("no agents to run: add at least one")
        return self.built_agents()

    @property
    def episodes_total(self) -> int:
        return self.episodes * self.runs * len(self.agents)

    def run(self, on_result=None, on_progress=None) -> Comparison:
        """Run every agent in turn (see the module docstring); ``on_result(name, result)`` after
        each one, ``on_progress(episodes_done, episodes_total)`` as the episodes of all agents
        finish. Returns the results that finished; ``stopped`` says whether ``stop()`` cut it short."""
        agents = self.check_run()
        self._stop.clear()
        workers.STOP_REQUESTED.clear()
        self.run_number += 1
        number, finished = self.run_number, False
        made_by = self._settings()
        self.latest, self.stopped, self.running, self.done_agents = {}, False, True, 0
        self.episodes_done, per_agent = 0, self.episodes * self.runs
        self.shown = f"run {number} running: " + (
            f"showing {self._shown_what}" if self._shown_what else "its results show when it finishes"
        )

        def count(done):
            self.episodes_done = done
            if on_progress is not None:
                on_progress(done, self.episodes_total)

        try:
            for i, (name, agent) in enumerate(agents.items()):
                if self._stop.is_set():
                    break
                try:
                    result = self._run_one(agent, lambda done, _total, base=i * per_agent: count(base + done))
                except KeyboardInterrupt:
                    if not self._stop.is_set():
                        raise
                    break
                self.latest[name] = result
                self.done_agents += 1
                count((i + 1) * per_agent)
                if on_result is not None:
                    on_result(name, result)
            finished = not self._stop.is_set()
        finally:
            self.stopped = self._stop.is_set()
            self.running = False
            workers.STOP_REQUESTED.clear()
            if finished:  # only a finished run replaces the results (and what Save results writes)
                self.results, self._provenance = dict(self.latest), made_by
                self._shown_what = f"run {number}"
                self.shown = f"showing run {number}, finished"
            else:
                how = "stopped" if self.stopped else "failed"
                self.shown = f"run {number} {how}: " + (
                    f"showing {self._shown_what}" if self._shown_what else "no finished run to show"
                )
        return Comparison(self.latest)

    def _settings(self) -> dict:
        """What save_results writes beside the results: the settings, agents and problem of now."""
        return {
            "episodes": self.episodes,
            "runs": self.runs,
            "seed": self.seed,
            "agents": {n: spec.to_json() for n, spec in self.agents.items()},
            "problem": {"map": self.world.text, "options": world_options(self.world)},
        }

    def _run_one(self, agent, progress) -> RunResult:
        if isinstance(agent, _DPAgent):
            return dp_result(agent, self.world, self.episodes, self.seed, stop=self._stop)
        from ...run import run

        return run(self.world, agent, episodes=self.episodes, runs=self.runs, seed=self.seed, progress=progress)

    def stop(self):
        """Stop a run from any thread: the call that is running ends within a poll (50 ms of the
        worker threads), the agents that finished are kept."""
        self._stop.set()
        if self.running:
            workers.STOP_REQUESTED.set()

    def comparison(self) -> Comparison:
        return Comparison(self.results)

    # -- files -----------------------------------------------------------------------------------
    def problem_json(self) -> dict:
        return {"kind": PROBLEM_KIND, "format": FORMAT, "options": world_options(self.world)}

    def save_problem(self, path) -> tuple:
        """Write the map to ``NAME.txt`` and its options to ``NAME.json`` (atomically each)."""
        txt, js = _problem_paths(path)
        atomic_write(txt, self.world.text + "\n")
        atomic_write(js, json.dumps(self.problem_json(), indent=1) + "\n")
        return txt, js

    def load_problem_file(self, path):
        """Read a problem saved by ``save_problem`` (a map alone, ``NAME.txt`` without its JSON, is
        read with the default options)."""
        return self.set_world(read_problem_file(path))

    def save_results(self, path) -> tuple:
        """Write the results to ``NAME.npz`` (``Comparison.save``) and what made them to ``NAME.json``."""
        if not self.results:
            raise ValueError("no results to save: run the agents first (a stopped run leaves none)")
        npz, js = _results_paths(path)
        self.comparison().save(npz)
        # The settings, agents and problem of the run that made the results, not of now: a maze
        # edited since, or a stopped run with other settings, does not change what they were.
        made_by = self._provenance or self._settings()
        meta = {
            "kind": RESULTS_KIND,
            "format": FORMAT,
            "episodes": made_by["episodes"],
            "runs": made_by["runs"],
            "seed": made_by["seed"],
            "stopped": False,
            "agents": [made_by["agents"][n] for n in self.results if n in made_by["agents"]],
            "problem": made_by["problem"],
        }
        atomic_write(js, json.dumps(meta, indent=1) + "\n")
        return npz, js

    def load_results(self, path) -> Comparison:
        """Read results saved by ``save_results`` (and the agents, settings and problem that made them)."""
        from ..._validate import check_int

        npz, js = _results_paths(path)
        comparison = Comparison.load(npz)
        meta = _read_json(js, RESULTS_KIND) if js.exists() else None
        if meta is not None:
            # Everything is checked before anything changes: a bad file leaves the model as it was.
            agents_json = meta.get("agents", [])
            if not isinstance(agents_json, list):
                raise ValueError(f"{js}: agents must be a list, got {type(agents_json).__name__}")
            agents = [AgentSpec.from_json(a) for a in agents_json]
            problem = meta.get("problem") or {}
            if not isinstance(problem, dict):
                raise ValueError(f"{js}: problem must be a JSON object, got {type(problem).__name__}")
            world = world_from_options(problem["map"], problem.get("options", {})) if "map" in problem else None
            settings = (
                check_int("episodes", meta.get("episodes"), 1),
                check_int("runs", meta.get("runs"), 1),
                check_int("seed", meta.get("seed"), 0),
            )
            if world is not None:
                self.set_world(world)
            self.agents = {a.name: a for a in agents}
            self.episodes, self.runs, self.seed = settings
        self.results = dict(comparison.items())
        self._provenance = self._settings() if meta is not None else None
        self._shown_what = f"the results loaded from {npz.name}"
        self.shown = f"showing {self._shown_what}"
        return comparison

    # -- sessions: everything in one file ----------------------------------------------------------
    def session_json(self) -> dict:
        """The problem, the agents and the settings, as JSON values."""
        return {
            "format": FORMAT,
            "episodes": self.episodes,
            "runs": self.runs,
            "seed": self.seed,
            "dp_gamma": self.dp_gamma,
            "stopped": self.stopped,
            "agents": [spec.to_json() for spec in self.agents.values()],
            "problem": {"map": self.world.text, "options": world_options(self.world)},
        }

    def save_session(self, path) -> Path:
        """Write the whole session (problem, agents, settings and results) to one file,
        ``NAME.session.npz``, atomically: a failed save leaves the previous session intact."""
        arrays, meta = self.comparison().payload()
        return _write(_session_path(path), arrays, {"kind": SESSION_KIND, **meta, "session": self.session_json()})

    def load_session(self, path) -> Comparison:
        """Read a session written by ``save_session``. Everything is checked before anything
        changes: a truncated, foreign or inconsistent file is refused with a ValueError and the
        model is left as it was."""
        path = _session_path(path)
        arrays, meta = _read(path, SESSION_KIND)
        comparison = Comparison.from_payload(arrays, meta, path)
        session = meta.get("session")
        if not isinstance(session, dict) or session.get("format") != FORMAT:
            raise ValueError(f"{path} has no session of format {FORMAT} (the problem, agents and settings)")
        from ..._validate import check_int

        problem = session.get("problem")
        if not isinstance(problem, dict) or not isinstance(problem.get("map"), str):
            raise ValueError(f"{path}: the session has no problem map")
        world = world_from_options(problem["map"], problem.get("options", {}))
        agents_json = session.get("agents", [])
        if not isinstance(agents_json, list):
            raise ValueError(f"{path}: the session's agents must be a list, got {type(agents_json).__name__}")
        agents = {}
        for data in agents_json:
            spec = AgentSpec.from_json(data)
            if spec.name in agents:
                raise ValueError(f"{path}: two agents are named {spec.name!r}")
            spec.build()  # the parts' own checks: a bad value is refused now, not at Run
            agents[spec.name] = spec
        episodes = check_int("episodes", session.get("episodes"), 1)
        runs = check_int("runs", session.get("runs"), 1)
        seed = check_int("seed", session.get("seed"), 0)
        dp_gamma = session.get("dp_gamma", self.dp_gamma)
        if isinstance(dp_gamma, bool) or not isinstance(dp_gamma, (int, float)) or not 0 <= dp_gamma < 1:
            raise ValueError(f"{path}: dp_gamma must be a number in [0, 1), got {dp_gamma!r}")
        unknown = sorted(set(comparison.names()) - set(agents))
        if unknown:
            raise ValueError(f"{path}: results of agents {unknown} that the session does not have")
        self.set_world(world)
        self.agents, self.results = agents, dict(comparison.items())
        self.episodes, self.runs, self.seed, self.dp_gamma = episodes, runs, seed, float(dp_gamma)
        self.stopped = bool(session.get("stopped", False))
        self._provenance = None
        self._shown_what = f"the results of the session {path.name}" if self.results else None
        self.shown = f"showing {self._shown_what}" if self.results else "no results yet"
        return comparison


# -- the world's refusals, in the app's terms ------------------------------------------------------
# GridWorld speaks to a programmer ("text must contain ... pass continuing=True"); a student who
# painted a cell needs to hear what the map lacks and what to paint. Anything else passes unchanged.
_APP_TERMS = (
    (
        re.compile(r"text must contain a terminal cell"),
        "The map needs at least one goal or trap cell (goal G, second goal g or abyss A): paint one "
        "elsewhere first, then paint over this one.",
    ),
    (
        re.compile(r"text must let the agent reach a terminal cell .* from the start at \(row, col\) = (\(\d+, \d+\))"),
        "That would leave no way from the start at {0} to a goal or trap cell: keep a path of free "
        "cells open (the map was not changed).",
    ),
    (
        re.compile(r"text must contain at least one start cell"),
        "The map needs a start: paint the start (S) on another cell first (it moves there), then paint this one.",
    ),
    (
        re.compile(r"text must contain at least one non-wall cell"),
        "The map needs at least one cell that is not a wall.",
    ),
    (
        re.compile(r"text has a slide '(.)' at \(row, col\) = (\(\d+, \d+\)) that points into a wall"),
        "The slide {0} at {1} would point into a wall (or a slope too steep): a slide must lead somewhere.",
    ),
    (
        re.compile(r"teleports\['(\d)'\] leads into a wall at \(row, col\) = (\(\d+, \d+\))"),
        "Teleport {0} would lead into the wall at {1}: choose a free cell as its target.",
    ),
)


def in_app_terms(message: str) -> str:
    """A GridWorld's refusal said as the Simulator's user needs it (what to paint), or unchanged."""
    for pattern, text in _APP_TERMS:
        found = pattern.search(message)
        if found:
            return text.format(*found.groups())
    return message


# -- DP agents' records ------------------------------------------------------------------------------
def dp_result(agent, world, episodes, seed=0, stop=None) -> RunResult:
    """A DP agent's episodes as a one-run RunResult (DP is deterministic: one run says it all).

    Episode ``e`` runs iteration ``e`` of the solver (none once it has converged) and then solves
    the maze with the greedy policy of that iteration (``rlbook.figures.ch2.PolicyRunner``: the
    most likely outcome of each action); its cost is the iteration's value updates. ``stop`` (an
    Event) is looked at between episodes."""
    from ...dp import q_from_v
    from ...figures.ch2 import PolicyRunner

    mdp = world.to_mdp()
    log = agent.iterate(mdp)
    policies, n_iter = log["policy"], len(log["policy"])
    runner = PolicyRunner(world)
    steps = np.zeros(episodes, dtype=np.int64)
    reward, cpu = np.zeros(episodes), np.zeros(episodes)
    updates = np.zeros(episodes, dtype=np.int64)
    reached = np.zeros(episodes, dtype=bool)
    last = None  # (iteration, outcome, seconds): after convergence every episode repeats the last run
    for e in range(episodes):
        if stop is not None and stop.is_set():
            raise KeyboardInterrupt("stop requested")
        k = min(e, n_iter - 1)
        if last is None or last[0] != k:
            t0 = time.thread_time()
            outcome = runner(policies[k])
            last = (k, outcome, time.thread_time() - t0)
        (steps[e], reward[e], reached[e]), cpu[e] = last[1], last[2]
        if e < n_iter:
            cpu[e] += log["cpu_time"][e]
            updates[e] = log["updates"][e]
    return RunResult(
        steps=steps[None, :],
        reward=reward[None, :],
        cpu_time=cpu[None, :],
        updates=updates[None, :],
        truncated=~reached[None, :],
        Q=q_from_v(mdp, log["V"], agent.gamma)[None, :, :],
        agent=repr(agent),
        world=mdp.name,
        seed=seed,
        backend="dp",
        extra={"iterations": int(n_iter)},
    )


# -- problem files -----------------------------------------------------------------------------------
def world_options(world) -> dict:
    """A grid world's options as JSON values (everything but the map)."""
    opts = world._options
    heights = world.heights
    return {
        "actions": int(world.n_actions),
        "slip": None if world.slip is None else [float(p) for p in world.slip],
        "rewards": world.rewards.as_dict(),
        "topology": None if heights is None else heights.tolist(),
        "max_gradient": world.max_gradient,
        "max_steps": int(world.max_steps),
        "name": world.name,
        "wind": None if world.wind is None else [int(w) for w in world.wind],
        "wind_noise": bool(world.wind_noise),
        "teleports": {k: [list(cell), reward] for k, (cell, reward) in world.teleports.items()},
        "continuing": bool(opts.get("continuing", False)),
    }


def read_problem_file(path) -> GridWorld:
    """The world of a problem file as ``SimulatorModel.save_problem`` writes it: the map
    ``NAME.txt`` and its options ``NAME.json`` (a map alone is read with the default options;
    ``path`` may name either file, or the stem). Checked as any world is; what ``rlbook show
    NAME.txt`` prints."""
    txt, js = _problem_paths(path)
    if not txt.is_file() and Path(path).is_file():
        txt = Path(path)  # a map under another name (maze.map): the map alone
    if not txt.exists():
        raise ValueError(f"no problem file {txt}: a problem is a map NAME.txt (and its options NAME.json)")
    text = _read_text(txt, "a problem's map")
    options = {}
    if js.exists():
        data = _read_json(js, PROBLEM_KIND)
        options = data.get("options")
        if not isinstance(options, dict):
            raise ValueError(f"{js} has no options object")
    return world_from_options(text, options)


def world_from_options(text, options) -> GridWorld:
    """The grid world of a map and JSON options (as ``world_options`` writes them), checked."""
    if not isinstance(options, dict):
        raise ValueError(f"a problem's options must be a JSON object, got {type(options).__name__}")
    unknown = sorted(set(options) - set(OPTIONS))
    if unknown:
        raise ValueError(f"unknown problem option(s) {unknown}; the options are {', '.join(OPTIONS)}")
    options = dict(options)
    teleports = options.get("teleports")
    if teleports:
        if not isinstance(teleports, dict):
            raise ValueError(f"teleports must be a JSON object, got {teleports!r}")
        options["teleports"] = {k: (tuple(v[0]), v[1]) for k, v in teleports.items()}
    else:
        options["teleports"] = None
    if isinstance(options.get("rewards"), dict):
        options["rewards"] = Rewards(**options["rewards"])
    return GridWorld(text, **options)


def _check_grid(world):
    if not isinstance(world, GridWorld):
        raise TypeError(f"world must be a GridWorld (the Simulator edits mazes), got {type(world).__name__}")
    return world


def _stem(path, suffixes):
    path = Path(path)
    return path.with_suffix("") if path.suffix in suffixes else path


def _problem_paths(path):
    stem = _stem(path, (".txt", ".json"))
    return stem.with_name(stem.name + ".txt"), stem.with_name(stem.name + ".json")


def _session_path(path) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a str or a path, got {type(path).__name__}")
    stem = Path(path)
    if stem.name.endswith(".session.npz"):
        return stem
    stem = _stem(stem, (".npz", ".json"))
    return stem.with_name(stem.name + ".session.npz")


def _results_paths(path):
    stem = _stem(path, (".npz", ".json"))
    return stem.with_name(stem.name + ".npz"), stem.with_name(stem.name + ".json")


def _read_text(path, what):
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not a text file, so not {what}") from None


def _read_json(path, kind) -> dict:
    try:
        data = json.loads(_read_text(path, "a JSON file"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not complete JSON (truncated or foreign): {error}") from None
    if not isinstance(data, dict) or data.get("kind") != kind:
        found = data.get("kind") if isinstance(data, dict) else type(data).__name__
        raise ValueError(f"{path} holds {found!r}, not {kind!r}")
    if data.get("format") != FORMAT:
        raise ValueError(f"{path} has format {data.get('format')!r}; this rlbook reads format {FORMAT}")
    return data
