"""Live slider panels for the chapters: move gamma, alpha, epsilon or the residual and the plot follows.

A ``LivePanel`` is a row of ipywidgets sliders, a figure and a status line. On every slider change
it calls ``compute(**values)`` (the library does the work) and then redraws, and it keeps the time
each took in ``panel.timings``. ``draw(fig, data)`` builds the figure once and may return a
``refresh(data)`` function that updates its artists in place (new image data, arrow directions,
line data); the layout is computed on the first draw only, since matplotlib's constrained layout
alone costs more than the 150 ms a redraw may take. The figure lives in an ipympl canvas when
ipympl is installed; otherwise an Output widget shows a fresh inline PNG each time.

Chapters display panels in cells tagged ``nbval-ignore-output``: widget views are not
reproducible, while the numbers a chapter teaches are printed by ordinary cells.
"""

from __future__ import annotations

import time

import numpy as np
from matplotlib.figure import Figure

from . import dp, figures, plot
from .agents.onestep import QLearning, Sarsa
from .explore import EpsilonGreedy
from .run import compare
from .worlds.mdp import greedy_path


class LivePanel:
    """Sliders + figure + status line; ``update()`` recomputes and redraws with the current values."""

    def __init__(self, controls: dict, compute, draw, *, figsize=(8.6, 3.6), status=None, title=None):
        import ipywidgets as w

        self.controls = dict(controls)
        self.compute, self.draw, self.status_of = compute, draw, status
        self.figure = Figure(figsize=figsize, layout="constrained")
        self.view, self._show = _figure_view(self.figure)
        self.status = w.HTML()
        self.timings = {"compute": float("nan"), "draw": float("nan")}
        self.data = None
        self._refresh = None
        self._quiet = False  # set while update() moves sliders itself, so each move redraws once
        for control in self.controls.values():
            control.observe(lambda change: None if self._quiet else self.update(), names="value")
        header = [w.HTML(f"<b>{title}</b>")] if title else []
        self.widget = w.VBox(header + [w.HBox(list(self.controls.values())), self.view, self.status])
        self.update()

    def values(self) -> dict:
        return {name: control.value for name, control in self.controls.items()}

    def update(self, **values):
        """Set any given slider values, then recompute and redraw once."""
        self._quiet = True
        try:
            for name, value in values.items():
                self.controls[name].value = value
        finally:
            self._quiet = False
        t0 = time.perf_counter()
        self.data = self.compute(**self.values())
        t1 = time.perf_counter()
        if self._refresh is not None:
            self._refresh(self.data)
        else:
            self.figure.clear()
            self.figure.set_layout_engine("constrained")
            self._refresh = self.draw(self.figure, self.data)
            if self._refresh is not None:
                self.figure.canvas.draw()  # lay out once, then freeze the layout for in-place updates
                self.figure.set_layout_engine("none")
        self._show()
        t2 = time.perf_counter()
        self.timings = {"compute": t1 - t0, "draw": t2 - t1}
        if self.status_of is not None:
            self.status.value = self.status_of(self.data)
        return self.data

    def _ipython_display_(self):
        from IPython.display import display

        display(self.widget)


def _figure_view(figure):
    """A widget showing ``figure`` and a function that pushes a fresh rendering of it."""
    import matplotlib

    backend = matplotlib.get_backend()
    try:
        from ipympl.backend_nbagg import Canvas, FigureManager
    except ImportError:  # fall back to an inline PNG re-rendered into an Output widget
        import ipywidgets as w
        from IPython.display import display

        out = w.Output()

        def show():
            out.clear_output(wait=True)
            with out:
                display(figure)

        return out, show
    if matplotlib.get_backend() != backend:
        # Importing ipympl switches pyplot's backend to ipympl when matplotlib is already loaded;
        # switch it back, or every later plt figure of an inline notebook becomes a widget.
        matplotlib.use(backend)
    canvas = Canvas(figure)
    # ipympl keeps an embedded PNG (_data_url) in sync until a front end says it is ready, but the
    # one it writes when the figure is drawn before being displayed lacks its "data:" prefix: a
    # browser then fails to load it and leaves the canvas at 0x0 pixels (found in a headless
    # Chromium check of JupyterLab 4 with ipympl 0.10). The panels draw before they are shown, so
    # turn the embedding off: the front end asks for a fresh image when it starts.
    canvas.syncing_data_url = False
    FigureManager(canvas, 0)
    canvas.header_visible = False
    canvas.toolbar_visible = False
    canvas.resizable = False

    def show():
        canvas.draw()  # render now (Agg) so the timing covers the whole redraw

    return canvas, show


def _slider(kind, value, lo, hi, step, description, **extra):
    import ipywidgets as w

    cls = {"float": w.FloatSlider, "int": w.IntSlider, "log": w.FloatLogSlider}[kind]
    style = {"description_width": "initial"}
    if kind == "log":
        return cls(value=value, base=10, min=lo, max=hi, step=step, description=description,
                   continuous_update=True, style=style, readout_format=".0e", **extra)
    return cls(value=value, min=lo, max=hi, step=step, description=description,
               continuous_update=True, style=style, **extra)


# -- chapter 2: dynamic programming --------------------------------------------------------------

def dp_compute(world, *, method="value", gamma=0.9, residual=1e-3, eval_sweeps=None):
    """Value or policy iteration with the given discount and Bellman residual."""
    if method == "value":
        return dp.value_iteration(world, gamma=gamma, residual=residual)
    return dp.policy_iteration(world, gamma=gamma, residual=residual, eval_sweeps=eval_sweeps)


def dp_draw(fig, world, result, method):
    left, right = fig.subplots(1, 2, width_ratios=(1.25, 1))
    plot.maze(world, ax=left, values=result.V, policy=result.policy, legend=False,
              title="greedy policy on V")
    heat, arrows = left.images[1], left.collections[-1]
    lines = []
    for key, style in (("value_changes", "o-"), ("policy_changes", "s-")):
        lines += right.plot(*_history(result, key), style, ms=3, label=key.replace("_", " "))
    right.set_xlabel("sweep" if method == "value" else "policy-iteration iteration")
    right.set_ylabel("states")
    right.legend(fontsize="small")
    right.set_title("changes per " + ("sweep" if method == "value" else "iteration"))

    def refresh(result):
        heat.set_data(plot.state_grid(world, result.V))
        heat.autoscale()
        arrows.set_UVC(*plot.greedy_arrows(world, result.policy)[2:])
        for line, key in zip(lines, ("value_changes", "policy_changes")):
            line.set_data(*_history(result, key))
        right.relim()
        right.autoscale_view()

    return refresh


def _history(result, key):
    y = result.history[key]
    return np.arange(1, len(y) + 1), y


def dp_panel(world, *, method="value", gamma=0.9, residual=1e-3):
    """gamma and residual sliders over value iteration (``method="value"``) or policy iteration."""
    controls = {"gamma": _slider("float", gamma, 0.0, 0.999, 0.001, "gamma", readout_format=".3f"),
                "residual": _slider("log", residual, -6, 2, 0.25, "residual")}

    def status(res):
        return (f"{res.sweeps} sweeps, {res.iterations} iterations, {res.updates} state updates, "
                f"converged: {res.converged}")

    return LivePanel(controls, lambda **v: dp_compute(world, method=method, **v),
                     lambda fig, res: dp_draw(fig, world, res, method), figsize=(8.6, 3.7), status=status,
                     title=f"{'Value' if method == 'value' else 'Policy'} iteration on {world.name}")


# -- chapter 2: optimality models -----------------------------------------------------------------

def optimality_draw(fig, data, labels=None):
    # One y axis per model: h-step sums, discounted values and gains have different scales.
    axes = fig.subplots(1, 3)
    bars = []
    for ax, (model, (choice, q)) in zip(axes, data.items()):
        names = labels or [f"a{a}" for a in range(len(q))]
        bars.append(ax.bar(names, q))
        ax.tick_params(axis="x", labelsize="small")

    def refresh(data):
        for ax, bar, (model, (choice, q)) in zip(axes, bars, data.items()):
            names = labels or [f"a{a}" for a in range(len(q))]
            for a, rect in enumerate(bar):
                rect.set_height(q[a])
                rect.set_color("tab:green" if a == choice else "tab:gray")
            ax.set_title(f"{model}: {names[choice]}")
            ax.relim()
            ax.autoscale_view()

    refresh(data)
    return refresh


def optimality_panel(mdp, *, horizon=4, gamma=0.9, labels=None):
    """Horizon and gamma sliders: which branch do the three optimality models choose?"""
    controls = {"horizon": _slider("int", horizon, 1, 30, 1, "horizon h"),
                "gamma": _slider("float", gamma, 0.0, 0.99, 0.01, "gamma")}

    def status(data):
        names = labels or [f"a{a}" for a in range(len(next(iter(data.values()))[1]))]
        return ", ".join(f"{m}: {names[c]}" for m, (c, _) in data.items())

    return LivePanel(controls, lambda **v: figures.optimality_choices(mdp=mdp, **v),
                     lambda fig, d: optimality_draw(fig, d, labels), figsize=(8.6, 2.8), status=status,
                     title="Three optimality models: the worth of each first action (green: the choice)")


# -- chapter 2: batch TD versus batch Monte Carlo -------------------------------------------------

def td_mc_compute(example, *, gamma=1.0):
    from .agents import prediction

    td = prediction.td0_batch(example.episodes, example.n_states, gamma=gamma)
    mc = prediction.mc_batch(example.episodes, example.n_states, gamma=gamma)
    return {"TD(0)": td.V, "Monte Carlo": mc.V}


def td_mc_draw(fig, data, names):
    ax = fig.subplots()
    x = np.arange(len(names))
    bars = [ax.bar(x + (i - 0.5) * 0.38, V, width=0.38, label=label) for i, (label, V) in enumerate(data.items())]
    ax.set_xticks(x, names)
    ax.set_ylabel("batch estimate of V(s)")
    ax.legend()

    def refresh(data):
        for bar, V in zip(bars, data.values()):
            for rect, v in zip(bar, V):
                rect.set_height(v)
        ax.relim()
        ax.autoscale_view()

    return refresh


def td_mc_panel(example, *, gamma=1.0):
    """A gamma slider over batch TD(0) and batch Monte Carlo on the recorded episodes of fig 2.8."""
    names = list(getattr(example, "state_names", None) or [f"s{i}" for i in range(example.n_states)])
    controls = {"gamma": _slider("float", gamma, 0.0, 1.0, 0.01, "gamma")}

    def status(data):
        td, mc = data["TD(0)"], data["Monte Carlo"]
        return f"V({names[0]}): TD {td[0]:.4f}, MC {mc[0]:.4f}"

    return LivePanel(controls, lambda **v: td_mc_compute(example, **v), lambda fig, d: td_mc_draw(fig, d, names),
                     figsize=(7, 3), status=status, title="Batch TD(0) against batch Monte Carlo")


# -- chapter 2: SARSA and Q-learning --------------------------------------------------------------

def control_compute(world, *, alpha=0.5, gamma=1.0, epsilon=0.1, episodes=200, runs=5, seed=0):
    agents = {"SARSA": Sarsa(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon)),
              "Q-learning": QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))}
    return compare(world, agents, episodes=episodes, runs=runs, seed=seed)


def control_draw(fig, world, cmp, window=10):
    grid = fig.add_gridspec(2, 2, height_ratios=(1, 1))
    curve = fig.add_subplot(grid[:, 0])
    lines = [curve.plot(*_smoothed(res, window), label=name)[0] for name, res in cmp.items()]
    curve.set_xlabel("episode")
    curve.set_ylabel(f"reward per episode\n(mean of runs, {window}-episode average)")
    curve.legend()
    mazes = []
    for row, (name, res) in enumerate(cmp.items()):
        ax = fig.add_subplot(grid[row, 1])
        plot.maze(world, ax=ax, policy=res.greedy_policy(0), path=greedy_path(world, res.Q[0]), legend=False,
                  title=f"{name}: greedy path of run 0")
        arrows = ax.collections[-1]
        mazes.append((arrows, ax.lines[0], ax.lines[1]))

    def refresh(cmp):
        for line, res in zip(lines, cmp.results.values()):
            line.set_data(*_smoothed(res, window))
        curve.relim()
        curve.autoscale_view()
        for (arrows, path, ends), res in zip(mazes, cmp.results.values()):
            arrows.set_UVC(*plot.greedy_arrows(world, res.greedy_policy(0))[2:])
            rc = world.coords[greedy_path(world, res.Q[0])]
            path.set_data(rc[:, 1], rc[:, 0])
            ends.set_data(rc[[0, -1], 1], rc[[0, -1], 0])

    return refresh


def _smoothed(res, window):
    mean = res.mean("reward")
    return np.arange(window, len(mean) + 1), np.convolve(mean, np.ones(window) / window, mode="valid")


def control_panel(world, *, alpha=0.5, gamma=1.0, epsilon=0.1, episodes=200, runs=5, seed=0):
    """alpha, gamma and epsilon sliders over SARSA and Q-learning on ``world``."""
    controls = {"alpha": _slider("float", alpha, 0.01, 1.0, 0.01, "alpha"),
                "gamma": _slider("float", gamma, 0.0, 1.0, 0.01, "gamma"),
                "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "epsilon")}

    def status(cmp):
        parts = [f"{name}: mean reward of the last 50 episodes {res.reward[:, -50:].mean():.1f}"
                 for name, res in cmp.items()]
        return "; ".join(parts)

    return LivePanel(controls,
                     lambda **v: control_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
                     lambda fig, cmp: control_draw(fig, world, cmp), figsize=(8.6, 4.0), status=status,
                     title=f"SARSA and Q-learning on {world.name}")


# -- latency benchmarks (benchmarks/run.py reads this) --------------------------------------------

def _time_panel(make_panel, changes):
    """Median compute and draw time of a panel over a sequence of slider changes."""
    panel = make_panel()
    computes, draws = [], []
    for change in changes:
        panel.update(**change)
        computes.append(panel.timings["compute"])
        draws.append(panel.timings["draw"])
    return float(np.median(computes)), float(np.median(draws))


def _bench_value_iteration():
    from .worlds import problems

    world = problems.load("random-obstacles-20x20")
    return _time_panel(lambda: dp_panel(world, gamma=0.9),
                       [{"gamma": g} for g in (0.8, 0.85, 0.9, 0.95, 0.99)])


def _bench_policy_iteration():
    from .worlds import problems

    world = problems.load("random-obstacles-20x20")
    return _time_panel(lambda: dp_panel(world, method="policy", gamma=0.99),
                       [{"residual": r} for r in (1e-4, 1e-3, 1e-2, 1e-1, 1.0)])


def _bench_control():
    from .worlds import problems

    world = problems.load("sutton-cliff")
    return _time_panel(lambda: control_panel(world),
                       [{"alpha": a} for a in (0.1, 0.3, 0.5, 0.7, 0.9)])


def _bench_td_mc():
    from .worlds.examples import batch_example

    return _time_panel(lambda: td_mc_panel(batch_example()), [{"gamma": g} for g in (0.5, 0.7, 0.9, 0.95, 1.0)])


BENCHMARK_DEMOS = {
    "ch2 value iteration (20x20, gamma slider)": _bench_value_iteration,
    "ch2 policy iteration (20x20, residual slider)": _bench_policy_iteration,
    "ch2 SARSA vs Q-learning (cliff, alpha slider)": _bench_control,
    "ch2 batch TD vs MC (fig 2.8, gamma slider)": _bench_td_mc,
}


# -- chapter 1: a first agent learns a maze -------------------------------------------------------

def first_agent_compute(world, *, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=20, seed=0):
    """Q-learning with epsilon-greedy exploration on ``world``: the runs and each run's greedy path."""
    from .run import run

    agent = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    return {"result": res, "paths": [greedy_path(world, q) for q in res.Q],
            "shortest": len(world.shortest_path()) - 1}


def _reaches_goal(world, path):
    return bool(world.terminal[path[-1]])


def first_agent_draw(fig, world, data):
    """Left: mean steps per episode (log scale) against the shortest path; right: run 0's greedy
    policy (arrows for every tied best action) and greedy path."""
    curve, board = fig.subplots(1, 2, width_ratios=(1.1, 1))
    res = data["result"]
    x = np.arange(1, res.episodes + 1)
    (line,) = curve.plot(x, res.mean("steps"), color="tab:blue", label="mean of the runs")
    curve.axhline(data["shortest"], color="tab:green", linestyle="--", label="shortest path")
    curve.set_yscale("log")
    curve.set_xlabel("episode")
    curve.set_ylabel("steps per episode")
    curve.grid(True, which="both", alpha=0.3)
    curve.legend(fontsize="small")

    def draw_board(data):
        board.clear()
        path = data["paths"][0]
        steps = len(path) - 1 if _reaches_goal(world, path) else None
        title = f"run 0: greedy path {steps} steps" if steps is not None else "run 0: greedy policy loops"
        plot.maze(world, ax=board, policy=data["result"].Q[0], path=path, legend=False, title=title)

    def refresh(data):
        line.set_data(x, data["result"].mean("steps"))
        curve.relim()
        curve.autoscale_view()
        draw_board(data)

    draw_board(data)
    return refresh


def first_agent_panel(world, *, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=20, seed=0):
    """alpha, gamma and epsilon sliders over Q-learning on a maze (chapter 1): steps per episode
    and the greedy path after ``episodes`` episodes."""
    controls = {"alpha": _slider("float", alpha, 0.01, 1.0, 0.01, "alpha"),
                "gamma": _slider("float", gamma, 0.5, 1.0, 0.01, "gamma"),
                "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "epsilon")}

    def status(data):
        res, shortest = data["result"], data["shortest"]
        best = sum(_reaches_goal(world, p) and len(p) - 1 == shortest for p in data["paths"])
        last = res.steps[:, -10:].mean()
        return (f"{best} of {res.runs} runs end with a shortest greedy path ({shortest} steps); "
                f"mean steps over the last 10 episodes: {last:.1f}")

    return LivePanel(controls,
                     lambda **v: first_agent_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
                     lambda fig, data: first_agent_draw(fig, world, data), figsize=(8.6, 3.4), status=status,
                     title=f"Q-learning on {world.name}")


def _bench_first_agent():
    from .worlds import problems

    world = problems.load("sutton-dyna-maze")
    return _time_panel(lambda: first_agent_panel(world),
                       [{"epsilon": e} for e in (0.0, 0.05, 0.2, 0.5, 1.0)] + [{"alpha": 0.5}, {"gamma": 1.0}])


BENCHMARK_DEMOS["ch1 Q-learning on the Dyna maze (alpha/gamma/epsilon sliders)"] = _bench_first_agent
