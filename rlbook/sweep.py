"""``sweep``: a parameter grid of agents on one world, through any ``concurrent.futures.Executor``.

Every grid point of every agent is one ``rl.run(world, agent.replace(**point), episodes=...,
runs=..., seed=seed)``: the same seed at every point and for every agent (common random numbers, as
``rl.compare`` gives), so the numbers are those ``rl.run`` gives for that point, whatever executor
computes them, in whatever order. Each point is one task, sent to the executor as the world's
``MDP`` tables and the agent (both pickle: parts are plain parameters, worlds plain arrays); the
worker function is ``_run_point`` below, importable by any process, so nothing but data travels.

The default executor is a local pool of spawned processes, one per core (numba's on-disk cache,
``NUMBA_CACHE_DIR``, lets each load the compiled kernels instead of compiling them). Anything with
``submit`` works: ``ThreadPoolExecutor()`` keeps it in this process, and a cluster takes it over
with Dask's ``Client(...).get_executor()`` (``pip install rlbook[cluster]``) or Ray's executor.
A spawned process imports the calling script again, so a script (not a notebook) calls
``rl.sweep`` under ``if __name__ == "__main__":``; a part class defined in the notebook or script
itself cannot be imported there and needs ``executor=ThreadPoolExecutor()`` (the default pool
refuses it up front).

Grid names: a learner's parameters by name (``"alpha"``, ``"lam"``), the strategy's as
``"explore.<name>"`` (``"explore.epsilon"``, ``"explore.T"``), and ``"explore"`` for whole
strategies. The thesis's sweeps are one call each::

    from rlbook.figures import ch4, ch6
    world = ch4.ch4_world()                                           # figs 4.2-4.4: epsilon
    eps = rl.sweep(world, {"Q-learning": ch4.q_agent(rl.EpsilonGreedy(0.1))},
                   grid={"explore.epsilon": ch4.CH4_EPSILONS}, episodes=1000, runs=100)
    temps = rl.sweep(world, {"Q-learning": ch4.q_agent(rl.Boltzmann(1.0))},     # fig 4.6: T
                     grid={"explore.T": ch4.CH4_TEMPERATURES}, episodes=500, runs=20)
    sarsa = rl.SarsaLambda(**ch6.STANDARD, trace="replacing", explore=rl.MaxBoltzmann(0.5, 15.0))
    lams = rl.sweep(rl.problems.load("random-15x15"), {"SARSA(lambda)": sarsa},   # fig 6.6: lambda
                    grid={"lam": ch6.SWEEP_LAMBDAS}, episodes=1000, runs=100)
    eps.summary("steps")                     # per point: mean total steps per run and its SE
    eps.plot("steps", against="explore.epsilon")

Ctrl-C (Jupyter's interrupt) cancels the points not yet started and raises ``KeyboardInterrupt``;
the default pool's processes are ended at once, while on an executor you passed the points already
running finish in the background.
"""

from __future__ import annotations

import itertools
import math
import numbers
import os
import sys
from concurrent.futures import FIRST_COMPLETED, Executor, wait

import numpy as np

from ._validate import check_int
from .parts import PartParam
from .results import RunResult
from .run import PROGRESS_DELAY, _check_agent, _check_common, _check_world, choose_backend, run
from .workers import STOP_REQUESTED

POLL_SECONDS = 0.1
TABLE_RECORDS = ("steps", "reward", "updates", "truncated", "cpu_time")
REDUCES = ("total", "final")


def _run_point(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps):
    """One grid point (the worker function: module level, so that spawned processes import it)."""
    return run(
        mdp,
        agent,
        episodes=episodes,
        runs=runs,
        seed=seed,
        backend=backend,
        n_jobs=n_jobs,
        max_steps=max_steps,
        progress=False,
    )


# -- the grid --------------------------------------------------------------------------------------
def grid_names(agent) -> list:
    """The names a grid may set on ``agent``: its parameters, and ``"<part>.<name>"`` for the
    parameters of each part it holds (``"explore.epsilon"``)."""
    names = []
    for name, param in agent.param_specs().items():
        names.append(name)
        if isinstance(param, PartParam):
            names.extend(f"{name}.{sub}" for sub in getattr(agent, name).param_specs())
    return names


def _plain(value):
    """A grid value as a plain Python object (numpy scalars hash and print like Python's)."""
    return value.item() if isinstance(value, np.generic) else value


def _check_grid(grid) -> dict:
    if not isinstance(grid, dict) or not grid:
        raise TypeError(f"grid must be a non-empty dict of parameter name -> list of values, got {grid!r}")
    checked = {}
    for key, values in grid.items():
        if not isinstance(key, str):
            raise TypeError(f"grid names must be strings such as 'alpha' or 'explore.epsilon', got {key!r}")
        if isinstance(values, np.ndarray):
            if values.ndim != 1:
                raise ValueError(f"grid[{key!r}] must be a 1-D list of values, got an array of shape {values.shape}")
            values = values.tolist()
        if not isinstance(values, (list, tuple, range)):
            raise TypeError(f"grid[{key!r}] must be a list or tuple of values, got {values!r}")
        values = tuple(_plain(v) for v in values)
        if not values:
            raise ValueError(f"grid[{key!r}] has no values")
        for i, v in enumerate(values):
            if any(_same(v, w) for w in values[:i]):
                raise ValueError(f"grid[{key!r}] lists {v!r} twice")
        checked[key] = values
    return checked


def _same(a, b) -> bool:
    return type(a) is type(b) and a == b or (_is_real(a) and _is_real(b) and a == b)


def _is_real(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def _apply(name, agent, point: dict):
    """``agent`` with the grid point's parameters set: whole parts first, then their parameters."""
    valid = grid_names(agent)
    plain, nested = {}, {}
    for key, value in point.items():
        head, dot, sub = key.partition(".")
        if "__" in key and key not in valid:
            hint = key.replace("__", ".")
            raise ValueError(f"grid name {key!r}: a strategy's parameters are spelled with a dot, e.g. {hint!r}")
        if dot:
            param = agent.param_specs().get(head)
            if not isinstance(param, PartParam):
                raise ValueError(f"{name} has no grid name {key!r}; its valid names are: {', '.join(valid)}")
            nested.setdefault(head, {})[sub] = value
        elif key not in agent.param_specs():
            raise ValueError(f"{name} has no grid name {key!r}; its valid names are: {', '.join(valid)}")
        else:
            plain[key] = value
    changed = _replace(name, point, agent, plain)
    for head, subs in nested.items():
        part = getattr(changed, head)
        unknown = [s for s in subs if s not in part.param_specs()]
        if unknown:
            raise ValueError(
                f"{name}'s {head} {type(part).__name__} has no parameter {unknown[0]!r}; "
                f"its valid grid names are: {', '.join(grid_names(changed))}"
            )
        changed = _replace(name, point, changed, {head: _replace(name, point, part, subs)})
    return changed


def _replace(name, point, part, changes):
    """``part.replace(**changes)``, its error saying which agent and grid point it was."""
    try:
        return part.replace(**changes)
    except (TypeError, ValueError) as error:
        raise type(error)(f"{name} at grid point {point}: {error}") from None


def _column(values):
    """A table column of grid values: numbers and strings as they are, parts by their repr."""
    if all(isinstance(v, (bool, np.bool_)) for v in values):
        return np.array(values, dtype=np.bool_)
    if all(isinstance(v, numbers.Integral) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(_is_real(v) for v in values):
        return np.array(values, dtype=np.float64)
    return np.array([v if isinstance(v, str) else repr(v) for v in values])


# -- the result ------------------------------------------------------------------------------------
class SweepResult:
    """The runs of every agent at every grid point.

    ``results[(name, point)]``: the RunResult of agent ``name`` at ``point``, a tuple of values in
    the order of ``grid`` (``points`` lists them in the order they ran); ``result(name, *values)``
    looks one up. ``table``: one tidy table, a dict of equal-length numpy columns (the grid names,
    ``agent``, ``run``, ``episode``, then the records); ``to_pandas()`` makes it a DataFrame."""

    def __init__(self, grid: dict, results: dict, *, world: str = "", seed: int = 0):
        self.grid = dict(grid)
        self.results = dict(results)
        self.world, self.seed = world, seed
        self.names = list(dict.fromkeys(name for name, _ in self.results))
        self.points = list(itertools.product(*self.grid.values()))
        self._table = None

    def result(self, name, *values) -> RunResult:
        """The RunResult of agent ``name`` at the grid point ``values`` (in the grid's order)."""
        if len(values) == 1 and isinstance(values[0], tuple) and len(self.grid) != 1:
            values = values[0]
        key = (name, tuple(_plain(v) for v in values))
        if key not in self.results:
            raise KeyError(
                f"no result for {name!r} at {dict(zip(self.grid, key[1]))}; "
                f"the agents are {self.names} and the grid is {self.grid}"
            )
        return self.results[key]

    def __repr__(self):
        grid = ", ".join(f"{k}: {len(v)}" for k, v in self.grid.items())
        first = next(iter(self.results.values()))
        return (
            f"SweepResult(agents={self.names}, grid={{{grid}}}, world={self.world!r}, "
            f"runs={first.runs}, episodes={first.episodes})"
        )

    @property
    def table(self) -> dict:
        if self._table is None:
            self._table = self._make_table()
        return self._table

    def _make_table(self) -> dict:
        extras = list(dict.fromkeys(k for res in self.results.values() for k in res.episode_records))
        parts = {k: [] for k in [*self.grid, "agent", "run", "episode", *TABLE_RECORDS, *extras]}
        for name in self.names:
            for point in self.points:
                res = self.results[(name, point)]
                n = res.runs * res.episodes
                for key, value in zip(self.grid, point):
                    parts[key].append([value] * n)
                parts["agent"].append([name] * n)
                parts["run"].append(np.repeat(np.arange(res.runs), res.episodes))
                parts["episode"].append(np.tile(np.arange(res.episodes), res.runs))
                for record in TABLE_RECORDS:
                    parts[record].append(getattr(res, record).reshape(-1))
                for extra in extras:  # a record another agent has: NaN for this one
                    values = res.episode_records.get(extra)
                    parts[extra].append(np.full(n, np.nan) if values is None else np.asarray(values).reshape(-1))
        table = {}
        for key, chunks in parts.items():
            if key in self.grid:
                table[key] = _column([v for chunk in chunks for v in chunk])
            elif key == "agent":
                table[key] = np.array([v for chunk in chunks for v in chunk])
            else:
                table[key] = np.concatenate(chunks)
        return table

    def to_pandas(self):
        """The tidy table as a pandas DataFrame (pandas is not a dependency of rlbook)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "to_pandas() needs pandas: pip install pandas (or use .table, a dict of arrays)"
            ) from None
        return pd.DataFrame(self.table)

    def per_run(self, measure="steps", reduce="total", last=None) -> dict:
        """``{(name, point): per-run values}``: each run's total of ``measure`` over all episodes
        (``"total"``), or its mean per episode over the last ``last`` ones (``"final"``; default
        the last tenth, at least one)."""
        if reduce not in REDUCES:
            raise ValueError(f"reduce must be one of {', '.join(map(repr, REDUCES))}, got {reduce!r}")
        out = {}
        for key, res in self.results.items():
            values = res._record(measure)  # a ValueError listing the measures there are
            if reduce == "total":
                out[key] = values.sum(axis=1)
            else:
                n = max(1, res.episodes // 10) if last is None else check_int("last", last, 1)
                n = min(n, res.episodes)
                out[key] = values[:, -n:].sum(axis=1) / n
        return out

    def summary(self, measure="steps", reduce="total", last=None, *, confidence=0.95) -> dict:
        """Per agent and grid point, the mean over the runs of ``per_run(measure, reduce, last)``,
        its standard error (SD with ddof = 1 over sqrt(runs), ``scipy.stats.sem``) and its t
        interval at ``confidence`` (``rl.stats.interval``; NaN from a single run): a dict of
        columns, the grid names, ``agent``, ``mean``, ``se``, ``low``, ``high`` and ``runs``."""
        from .stats import interval

        per_run = self.per_run(measure, reduce, last)
        keys = [(name, point) for name in self.names for point in self.points]
        columns = {k: _column([point[i] for _, point in keys]) for i, k in enumerate(self.grid)}
        columns["agent"] = np.array([name for name, _ in keys])
        columns["mean"] = np.array([per_run[k].mean() for k in keys])
        runs = [len(per_run[k]) for k in keys]
        columns["se"] = np.array(
            [per_run[k].std(ddof=1) / math.sqrt(n) if n > 1 else math.nan for k, n in zip(keys, runs)]
        )
        bounds = [interval(per_run[k], confidence=confidence) if n > 1 else None for k, n in zip(keys, runs)]
        columns["low"] = np.array([b.low if b else math.nan for b in bounds])
        columns["high"] = np.array([b.high if b else math.nan for b in bounds])
        columns["runs"] = np.array(runs, dtype=np.int64)
        return columns

    def plot(self, measure="steps", against=None, *, reduce="total", last=None, band="ci", logx=False, ax=None):
        """``measure`` (reduced per run, see ``per_run``) against the grid parameter ``against``:
        one line per agent (and per combination of the other grid parameters), the mean over the
        runs with a shaded band: the 95 % t interval of the mean (``band="ci"``), +-1 standard
        error (``"se"``) or +-1 standard deviation of the runs (``"sd"``). With fewer than
        ``rl.stats.MIN_BAND_RUNS`` runs no band is drawn and the title says why. Returns the Axes."""
        from .stats import MIN_BAND_RUNS, band_label

        if against is None:
            numeric = [k for k, v in self.grid.items() if all(_is_real(x) for x in v)]
            if len(numeric) != 1:
                raise ValueError(f"against must name the grid parameter for the x axis, one of {list(self.grid)}")
            against = numeric[0]
        if against not in self.grid:
            raise ValueError(f"against must be one of the grid names {list(self.grid)}, got {against!r}")
        if not all(_is_real(x) for x in self.grid[against]):
            raise ValueError(f"against={against!r} needs numeric values, got {self.grid[against]}")
        if band not in ("ci", "se", "sd"):
            raise ValueError(f"band must be 'ci', 'se' or 'sd', got {band!r}")
        per_run = self.per_run(measure, reduce, last)
        if ax is None:
            import matplotlib.pyplot as plt

            ax = plt.figure(figsize=(6.4, 4.2), layout="constrained").add_subplot()
        axis = list(self.grid).index(against)
        others = [k for k in self.grid if k != against]
        x_values = self.grid[against]
        order = np.argsort(x_values)
        xs = np.asarray(x_values, dtype=np.float64)[order]
        for name in self.names:
            for rest in itertools.product(*(self.grid[k] for k in others)):
                points = [rest[:axis] + (x,) + rest[axis:] for x in x_values]
                runs = [per_run[(name, p)] for p in points]
                mean = np.array([r.mean() for r in runs])[order]
                label = name + "".join(f", {k} = {_short(v)}" for k, v in zip(others, rest))
                (line,) = ax.plot(xs, mean, "o-", label=label)
                fewest = min(len(r) for r in runs)
                if fewest < MIN_BAND_RUNS:
                    continue
                if band == "ci":
                    low, high = np.array([(b.low, b.high) for b in map(_interval, runs)])[order].T
                else:
                    spread = np.array([r.std(ddof=1) / (math.sqrt(len(r)) if band == "se" else 1.0) for r in runs])
                    low, high = mean - spread[order], mean + spread[order]
                ax.fill_between(xs, low, high, color=line.get_color(), alpha=0.2, lw=0)
        if logx:
            ax.set_xscale("log")
        res = next(iter(self.results.values()))
        if reduce == "total":
            ylabel = f"total {measure} per run"
        else:
            n = max(1, res.episodes // 10) if last is None else min(last, res.episodes)
            ylabel = f"{measure} per episode, last {n} episodes"
        ax.set_xlabel(against)
        what = {"ci": "band: 95 % interval of the mean", "se": "band: +-1 SE", "sd": "band: +-1 SD of the runs"}[band]
        if res.runs < MIN_BAND_RUNS:
            what = band_label(res.runs)
        ax.set_ylabel(f"{ylabel} (mean)")
        ax.set_title(f"{self.world}: {res.runs} runs x {res.episodes} episodes\n{what}", fontsize="medium")
        ax.legend(fontsize="small")
        return ax


def _interval(values):
    from .stats import interval

    return interval(values)


def _short(value) -> str:
    return f"{value:g}" if _is_real(value) else str(value)


# -- running ---------------------------------------------------------------------------------------
def _bar(total, progress):
    if progress is not None and not isinstance(progress, bool):
        raise TypeError(f"progress must be True, False or None (a bar for long sweeps only), got {progress!r}")
    if progress is False or (progress is None and os.environ.get("RLBOOK_PROGRESS") == "0"):
        return None
    from tqdm import tqdm  # text bar on stderr, as rl.run's

    return tqdm(
        total=total, desc="sweep", unit="point", file=sys.stderr, leave=False, delay=0.0 if progress else PROGRESS_DELAY
    )


def _default_executor(tasks):
    # spawn: the start method every platform has. A fork-started pool works too (workers.py makes a
    # forked child its own worker threads), and gives the same numbers.
    import multiprocessing  # here: the process machinery costs `import rlbook` milliseconds
    from concurrent.futures import ProcessPoolExecutor

    workers = max(1, min(len(tasks), os.cpu_count() or 1))
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))


def _check_importable(tasks):
    """Spawned processes find a part's class by module; one defined in a notebook (``__main__``) is
    not there, so refuse it before anything starts rather than fail in every worker."""
    for (name, _), agent in tasks.items():
        for part in agent.parts():
            if type(part).__module__ == "__main__":
                raise TypeError(
                    f"{name}: {type(part).__name__} is defined in __main__ (a notebook or script), which the "
                    f"default process pool cannot import; pass executor=concurrent.futures.ThreadPoolExecutor(), "
                    f"or move the class into a module"
                )


def _end_pool(pool):
    """Stop our own pool now: cancel what waits, end the processes running points."""
    for process in list(getattr(pool, "_processes", {}).values()):
        if process.is_alive():
            process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


def sweep(
    world,
    agents: dict,
    *,
    grid: dict,
    episodes: int,
    runs: int = 1,
    seed: int = 0,
    executor: Executor | None = None,
    backend: str = "auto",
    n_jobs: int = 1,
    max_steps: int | None = None,
    progress: bool | None = None,
) -> SweepResult:
    """Run every agent of ``agents`` (name -> agent) at every point of ``grid`` (name -> values; the
    points are all combinations, the first name varying slowest) on ``world``.

    Each point is ``rl.run(world, agent.replace(**point), episodes=episodes, runs=runs, seed=seed,
    backend=backend, n_jobs=n_jobs, max_steps=max_steps)``, the same seed everywhere. Grid names:
    the learner's parameters (``"alpha"``, ``"lam"``), ``"explore"`` (strategies), and
    ``"explore.<name>"`` for the strategy's parameters; a name or value an agent refuses raises
    before anything runs. ``executor``: any ``concurrent.futures.Executor`` (default: a pool of
    spawned processes, one per core); the numbers do not depend on it. ``progress``: a bar over the
    grid points (True, False, or None: only after 2 s; ``RLBOOK_PROGRESS=0`` turns it off).
    Ctrl-C cancels the points not started and raises ``KeyboardInterrupt``. See the module
    docstring for the thesis's epsilon, T and lambda sweeps as one call each."""
    mdp = _check_world(world)
    if not isinstance(agents, dict) or not agents:
        raise TypeError(f"agents must be a non-empty dict of name -> agent, got {agents!r}")
    for name, agent in agents.items():
        if not isinstance(name, str):
            raise TypeError(f"agent names must be strings, got {name!r}")
        _check_agent(f"agents[{name!r}]", agent)
    grid = _check_grid(grid)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor must be a concurrent.futures.Executor (anything with .submit), got {executor!r}")
    episodes, runs, seed, n_jobs, max_steps, _ = _check_common(episodes, runs, seed, backend, n_jobs, max_steps, False)

    points = list(itertools.product(*grid.values()))
    tasks = {}
    for name, agent in agents.items():
        for point in points:
            tasks[(name, point)] = _apply(name, agent, dict(zip(grid, point)))
    for agent in tasks.values():
        choose_backend(agent, backend)  # backend="numba" refuses a part without a kernel, here
    own = executor is None
    if own:
        _check_importable(tasks)
    bar = _bar(len(tasks), progress)
    if own:
        executor = _default_executor(tasks)
    futures = {}
    try:
        futures = {
            executor.submit(_run_point, mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps): key
            for key, agent in tasks.items()
        }
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=POLL_SECONDS, return_when=FIRST_COMPLETED)
            for future in done:
                future.result()  # the first error a point raises stops the sweep
                if bar is not None:
                    bar.update(1)
            if STOP_REQUESTED.is_set():
                raise KeyboardInterrupt("stop requested")
    except BaseException:
        for future in futures:
            future.cancel()
        if own:
            _end_pool(executor)
            own = False
        raise
    finally:
        if bar is not None:
            bar.close()
        if own:
            executor.shutdown(wait=True)
    results = {futures_key: future.result() for future, futures_key in futures.items()}
    results = {key: results[key] for key in tasks}  # grid order, not the order they finished in
    return SweepResult(grid, results, world=mdp.name, seed=seed)


__all__ = ["sweep", "SweepResult", "grid_names"]
