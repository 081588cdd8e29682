"""The Simulator's view: ipywidgets around a ``SimulatorModel``.

Five sections, top to bottom, as the thesis's GUI laid them out (appendix A): the problem (library,
random maze, rewards, slip, and the maze editor with its DP values and policy), the agents (a form
built from the parts' declared parameters), the run (episodes, runs, seed, Run, Stop, progress),
the results (the six panels, and one agent's values, policy and greedy path) and the files.

Every button calls one method of ``Simulator`` (``paint``, ``add_agent``, ``start``, ``stop``,
``save_results`` ...) that does the same thing from Python; errors of the model and of the parts
(ValueError, TypeError) are shown in the status line, never raised out of a click.
"""

from __future__ import annotations

import base64
import html
import io
import math
import threading
import time

import numpy as np
from matplotlib.figure import Figure

from ..panel import _embed_picture, _figure_view
from .model import (
    PAINT_KINDS,
    REWARD_FIELDS,
    SimulatorModel,
    default_spec,
    form_params,
    learner_class,
    learner_groups,
    param_kind,
    strategy_class,
)

__all__ = ["Simulator"]

CPU_PANELS = ("reward", "cum_reward", "steps", "cum_steps", "cpu_time", "cum_cpu_time")
COUNTS = ("steps", "updates", "cpu_time")  # per-episode panels that hold counts (never below 0)


def _spanning_decades(curves, panels) -> tuple:
    """The per-episode count panels whose mean curves span more than a decade: drawn on a log axis,
    where a linear one would flatten every curve but the first episodes' (thesis fig A.5 draws
    them so too)."""
    out = []
    for panel in panels:
        if panel not in COUNTS:
            continue
        means = [np.atleast_2d(np.asarray(c[panel], dtype=float)).mean(axis=0) for c in curves.values()]
        top = max(float(m.max()) for m in means)
        low = min(float(m[m > 0].min()) if np.any(m > 0) else top for m in means)
        if top > 10 * max(low, 1e-12):
            out.append(panel)
    return tuple(out)


UPDATE_PANELS = ("reward", "cum_reward", "steps", "cum_steps", "updates", "cum_updates")


class Simulator:
    """The reinforcement-learning simulator of the course (thesis appendix A), as an ipywidgets app.

    ``Simulator(world=None, episodes=100, runs=5, seed=0)``; display it in a notebook cell. Every
    control has a Python twin: ``paint(row, col, kind)``, ``load_problem(name)``,
    ``new_problem(rows, cols, ...)``, ``set_rewards(...)``, ``set_slip(...)``,
    ``add_agent(learner, ...)``, ``start()`` / ``run()`` / ``stop()`` / ``wait()``,
    ``save_problem(path)``, ``save_results(path)``, ``save_session(path)`` (all of it in one file)
    and their ``load_*``. ``status`` is the text of
    the status line (the last message or error).
    """

    def __init__(self, world=None, *, episodes=100, runs=5, seed=0):
        import ipywidgets as w

        self.model = SimulatorModel(world, episodes=episodes, runs=runs, seed=seed)
        self._thread = None
        self._pending_teleport = None  # the source cell of a teleport whose target is the next click
        self.status_html = w.HTML(layout=w.Layout(min_height="1.6em"))
        self.status = ""
        self.error = None
        style = {"description_width": "initial"}
        small = w.Layout(width="150px")

        # -- problem --
        self.w_library = w.Dropdown(options=_grid_names(), description="library", style=style)
        self.w_load_library = w.Button(description="Load problem")
        self.w_rows = w.BoundedIntText(value=8, min=2, max=100, description="rows", style=style, layout=small)
        self.w_cols = w.BoundedIntText(value=8, min=2, max=100, description="cols", style=style, layout=small)
        self.w_density = w.BoundedFloatText(
            value=0.2, min=0, max=0.9, step=0.05, description="density", style=style, layout=small
        )
        self.w_maze_seed = w.BoundedIntText(
            value=0, min=0, max=10**9, description="maze seed", style=style, layout=small
        )
        self.w_actions = w.Dropdown(options=[4, 8], value=4, description="actions", style=style, layout=small)
        self.w_topology = w.Checkbox(value=False, description="topology", indent=False, layout=w.Layout(width="90px"))
        self.w_gradient = w.BoundedFloatText(
            value=1.2,
            min=0.01,
            max=round(math.pi / 2, 4),
            step=0.05,
            description="max gradient",
            style=style,
            layout=w.Layout(width="170px"),
        )
        self.w_generate = w.Button(description="New random maze")
        self.w_rewards = {
            f: w.FloatText(value=0.0, description=f, style=style, layout=w.Layout(width="130px")) for f in REWARD_FIELDS
        }
        self.w_slip = w.Text(description="slip (-2..+2)", style=style, placeholder="e.g. 2, 10, 76, 10, 2")
        self.w_apply = w.Button(description="Apply rewards and slip", layout=w.Layout(width="auto"))
        self.w_tool = w.Dropdown(
            options=[(label, kind) for kind, label in PAINT_KINDS.items()], value="#", description="click paints"
        )
        self.w_strength = w.BoundedIntText(value=1, min=0, max=9, description="wind", style=style, layout=small)
        self.w_teleport_reward = w.FloatText(
            value=0.0, description="teleport reward", style=style, layout=w.Layout(width="190px")
        )
        self.editor_figure = Figure(figsize=(5.0, 4.2), layout="constrained")
        self.editor_view, self._show_editor = _figure_view(self.editor_figure)
        self.editor_figure.canvas.mpl_connect("button_press_event", self._on_click)

        # -- agents --
        self.w_learner = w.Dropdown(options=_learner_options(), value="QLearning", description="learner")
        self.w_agent_name = w.Text(description="name", placeholder="(the learner's name)")
        self.w_explore = w.Dropdown(options=_strategy_names(), description="explore")
        self.w_params = w.Box(layout=w.Layout(flex_flow="row wrap"))
        self.w_explore_params = w.Box(layout=w.Layout(flex_flow="row wrap"))
        self.w_add = w.Button(description="Add agent", button_style="info")
        self.w_agent_list = w.Select(
            options=[], description="agents", rows=4, layout=w.Layout(width="100%", max_width="520px")
        )
        self.w_remove = w.Button(description="Remove agent")
        self._param_inputs, self._explore_inputs = {}, {}

        # -- run --
        self.w_episodes = w.BoundedIntText(value=episodes, min=1, max=10**7, description="episodes", style=style)
        self.w_runs = w.BoundedIntText(value=runs, min=1, max=10**5, description="runs", style=style)
        self.w_seed = w.BoundedIntText(value=seed, min=0, max=2**31, description="seed", style=style)
        self.w_run = w.Button(description="Run", button_style="success")
        self.w_stop = w.Button(description="Stop", button_style="danger", disabled=True)
        self.w_progress = w.IntProgress(value=0, min=0, max=1, description="episodes")

        # -- results --
        self.w_cost = w.ToggleButtons(options=["CPU time", "updates"], value="updates", description="cost")
        # At most 7 inches (700 px) wide: the panels fit a notebook column beside the file browser.
        self.results_figure = Figure(figsize=(7.0, 6.4), layout="constrained")
        self.results_view, self._show_results = _figure_view(self.results_figure)
        self.w_result_agent = w.Dropdown(options=[], description="agent")
        # Which run the panels show: the last finished one, until a new run finishes.
        self.w_showing = w.HTML(layout=w.Layout(min_height="1.4em"))
        self.agent_figure = Figure(figsize=(5.0, 4.2), layout="constrained")
        self.agent_view, self._show_agent = _figure_view(self.agent_figure)

        # -- files --
        self.w_path = w.Text(value="simulator", description="file")
        self.w_save_problem = w.Button(description="Save problem")
        self.w_load_problem = w.Button(description="Load problem file")
        self.w_save_results = w.Button(description="Save results")
        self.w_load_results = w.Button(description="Load results")
        self.w_save_session = w.Button(description="Save session", tooltip="problem, agents, settings and results")
        self.w_load_session = w.Button(description="Load session", tooltip="problem, agents, settings and results")

        self._wire()
        self.widget = w.VBox(
            [
                w.HTML("<h3>RL Basics: the simulator</h3>"),
                w.HTML("<b>1. Problem</b>"),
                w.HBox([self.w_library, self.w_load_library]),
                w.HBox([self.w_rows, self.w_cols, self.w_density, self.w_maze_seed]),
                w.HBox([self.w_actions, self.w_topology, self.w_gradient, self.w_generate]),
                w.HBox(list(self.w_rewards.values())[:4]),
                w.HBox(list(self.w_rewards.values())[4:]),
                w.HBox([self.w_slip, self.w_apply]),
                w.HBox([self.w_tool, self.w_strength, self.w_teleport_reward]),
                self.editor_view,
                w.HTML("<b>2. Agents</b>"),
                w.HBox([self.w_learner, self.w_agent_name]),
                self.w_params,
                self.w_explore,
                self.w_explore_params,
                w.HBox([self.w_add]),
                w.HBox([self.w_agent_list, self.w_remove]),
                w.HTML("<b>3. Run</b>"),
                w.HBox([self.w_episodes, self.w_runs, self.w_seed]),
                w.HBox([self.w_run, self.w_stop, self.w_progress]),
                w.HTML("<b>4. Results</b>"),
                self.w_cost,
                self.w_showing,
                self.results_view,
                self.w_result_agent,
                self.agent_view,
                w.HTML("<b>5. Files</b>"),
                w.HBox([self.w_path, self.w_save_problem, self.w_load_problem]),
                w.HBox([self.w_save_results, self.w_load_results, self.w_save_session, self.w_load_session]),
                self.status_html,
            ]
        )
        # Class names for the browser test (and for styling): the app, its figures.
        self.widget.add_class("rlbook-simulator")
        self.w_showing.add_class("rlbook-sim-showing")
        for button in _buttons(self.widget):  # a label is never cut off ("Apply rewards an...")
            button.layout.width = "auto"
        for view, name in ((self.editor_view, "editor"), (self.results_view, "results"), (self.agent_view, "agent")):
            view.add_class(f"rlbook-sim-{name}")
        self._show_learner_form()
        self._sync_problem()
        self._draw_results()
        self._say(f"ready: {self.model.world.name}, {self.model.world.n_states} states; add agents, then Run")

    # -- the Python twins of the controls -------------------------------------------------------
    def load_problem(self, name, *, seed=None):
        """Load a grid problem of the library (``rl.problems.grid_names()``)."""
        return self._act(lambda: self.model.load_problem(name, seed=seed), f"loaded problem {name!r}")

    def new_problem(self, rows=8, cols=8, *, density=0.2, seed=0, actions=4, topology=False, max_gradient=None):
        """A random maze of ``rows`` x ``cols`` (obstacle ``density``, ``seed``; 4/8 actions; a
        random landscape with ``topology=True``, its steepest allowed move ``max_gradient``)."""
        return self._act(
            lambda: self.model.new_problem(
                rows, cols, density=density, seed=seed, actions=actions, topology=topology, max_gradient=max_gradient
            ),
            f"new random maze {rows}x{cols}",
        )

    def paint(self, row, col, kind, *, to=None, reward=0.0, strength=1):
        """Change cell (row, col) exactly as a click of the editor does (see ``SimulatorModel.paint``)."""
        what = PAINT_KINDS.get(kind, kind) if isinstance(kind, str) else kind
        return self._act(
            lambda: self.model.paint(row, col, kind, to=to, reward=reward, strength=strength),
            f"painted ({row}, {col}) {what}",
        )

    def set_rewards(self, **fields):
        """Change the reward of some state types (``goal=``, ``step=``, ``wall=`` ...)."""
        return self._act(lambda: self.model.set_rewards(**fields), "rewards changed")

    def set_slip(self, slip):
        """The transition probabilities: 5 numbers for rotations -2..+2 of the chosen move, or None."""
        return self._act(lambda: self.model.set_slip(slip), f"slip set to {slip}")

    def add_agent(self, learner="QLearning", name=None, *, explore=None, explore_params=None, **params):
        """Add an agent (see ``SimulatorModel.add_agent``); a bad value shows in the status line."""
        added = self._act(
            lambda: self.model.add_agent(learner, name, explore=explore, explore_params=explore_params, **params),
            None,
            redraw=False,
        )
        if added is not None:
            self._sync_agents()
            self._say(f"added agent {added!r}: {self.model.agents[added].build()!r}")
        return added

    def remove_agent(self, name):
        if self._act(lambda: self.model.remove_agent(name) or True, f"removed agent {name!r}", redraw=False):
            self._sync_agents()

    def run(self):
        """Run every agent now, in this thread (a notebook cell waits for it); returns the results
        (None, with the reason in the status line, if the settings or the agents are not valid)."""
        if not self._prepare_run():
            return None
        try:
            return self._run_body()
        finally:
            self._finish_run()

    def start(self):
        """Start the run on a background thread (what the Run button does): the kernel keeps
        handling clicks, so Stop works. The status line follows the agents as they finish; the
        panels keep the last finished run's results until this one finishes (a stopped run leaves
        them as they were), and the line above them says which run they show."""
        if self._thread is not None and self._thread.is_alive():
            self._say("a run is going on: Stop it first")
            return False
        if not self._prepare_run():
            return False
        self._thread = threading.Thread(target=self._thread_body, name="rlbook-simulator", daemon=True)
        self._thread.start()
        return True

    def stop(self):
        """Stop the run (from any thread); the agents that finished keep their results."""
        self.model.stop()
        self._say("stopping ...")

    def wait(self, timeout=None) -> bool:
        """Wait for a started run to end; True if it has."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    def close(self):
        """Close every widget of the app (a notebook that is done with a Simulator stores less)."""
        self.stop()
        self.wait(5)
        _close(self.widget)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    @property
    def results(self):
        """The results the panels show and "Save results" saves, as a ``Comparison``: the last
        finished run's (or a loaded file's); ``model.latest`` holds a stopped run's finished agents."""
        return self.model.comparison()

    @property
    def showing(self) -> str:
        """Which run the panels show: "showing run 2, finished", "run 3 stopped: showing run 2"."""
        return self.model.shown

    def save_problem(self, path):
        return self._act(lambda: self.model.save_problem(path), f"saved the problem to {path}.txt/.json", redraw=False)

    def load_problem_file(self, path):
        return self._act(lambda: self.model.load_problem_file(path), f"loaded the problem {path}")

    def save_results(self, path):
        return self._act(
            lambda: self.model.save_results(path),
            f"saved {len(self.model.results)} results to {path}.npz/.json",
            redraw=False,
        )

    def load_results(self, path):
        loaded = self._act(lambda: self.model.load_results(path), None)
        if loaded is not None:
            self._sync_run_settings()
            self._sync_agents()
            self._draw_results()
            self._say(f"loaded {len(loaded)} results from {path}: {', '.join(loaded.names())}")
        return loaded

    def save_session(self, path):
        """Save the problem, the agents, the settings and the results in one file, ``NAME.session.npz``."""
        if self.running:
            self._say("a run is going on: Stop it before saving the session")
            return None
        saved = self._act(lambda: self.model.save_session(path), None, redraw=False)
        if saved is not None:
            self._say(
                f"saved the session ({len(self.model.agents)} agents, {len(self.model.results)} results) to {saved}"
            )
        return saved

    def load_session(self, path):
        """Load a session saved by ``save_session``; a bad file shows in the status line and changes nothing."""
        if self.running:
            self._say("a run is going on: Stop it before loading a session")
            return None
        loaded = self._act(lambda: self.model.load_session(path), None)
        if loaded is not None:
            self._sync_run_settings()
            self._sync_agents()
            self._draw_results()
            self._say(f"loaded the session {path}: {len(self.model.agents)} agents, {len(loaded)} results")
        return loaded

    # -- status ------------------------------------------------------------------------------------
    def _say(self, text):
        self.status, self.error = text, None
        self.status_html.value = f'<span class="rlbook-sim-status">{html.escape(text)}</span>'

    def _fail(self, error):
        self.error = f"{type(error).__name__}: {error}"
        self.status = self.error
        self.status_html.value = (
            f'<span class="rlbook-sim-status" style="color:#b00020"><b>Error</b> {html.escape(self.error)}</span>'
        )

    def _act(self, action, message, *, redraw=True):
        """Do one step of the model; show its message, or its error (never raise it)."""
        try:
            out = action()
        # A bad input (ValueError, TypeError, OSError) or a bug of ours: shown, never raised out of a click.
        except Exception as error:  # noqa: BLE001
            self._fail(error)
            return None
        if redraw:
            self._sync_problem()
        if message:
            self._say(message)
        return out

    # -- wiring --------------------------------------------------------------------------------------
    def _wire(self):
        def click(button, fn):
            button.on_click(lambda _: self._guard(fn))

        click(self.w_load_library, lambda: self.load_problem(self.w_library.value))
        click(
            self.w_generate,
            lambda: self.new_problem(
                self.w_rows.value,
                self.w_cols.value,
                density=self.w_density.value,
                seed=self.w_maze_seed.value,
                actions=self.w_actions.value,
                topology=self.w_topology.value,
                max_gradient=self.w_gradient.value,
            ),
        )
        click(self.w_apply, self._apply_rewards_and_slip)
        click(self.w_add, self._add_from_form)
        click(self.w_remove, lambda: self.w_agent_list.value and self.remove_agent(self.w_agent_list.value))
        click(self.w_run, self._click_run)
        click(self.w_stop, self.stop)
        click(self.w_save_problem, lambda: self.save_problem(self.w_path.value))
        click(self.w_load_problem, lambda: self.load_problem_file(self.w_path.value))
        click(self.w_save_results, lambda: self.save_results(self.w_path.value))
        click(self.w_load_results, lambda: self.load_results(self.w_path.value))
        click(self.w_save_session, lambda: self.save_session(self.w_path.value))
        click(self.w_load_session, lambda: self.load_session(self.w_path.value))
        self.w_learner.observe(lambda _: self._guard(self._show_learner_form), names="value")
        self.w_explore.observe(lambda _: self._guard(self._show_explore_form), names="value")
        self.w_cost.observe(lambda _: self._guard(self._draw_results), names="value")
        self.w_result_agent.observe(lambda _: self._guard(self._draw_agent), names="value")

    def _guard(self, fn):
        # ipywidgets only logs an exception of a callback: show it instead.
        try:
            fn()
        except Exception as error:  # noqa: BLE001 - shown to the student, not swallowed
            self._fail(error)

    def _click_run(self):
        self.model.episodes, self.model.runs, self.model.seed = (
            self.w_episodes.value,
            self.w_runs.value,
            self.w_seed.value,
        )
        self.start()

    def _apply_rewards_and_slip(self):
        fields = {f: float(box.value) for f, box in self.w_rewards.items()}
        text = self.w_slip.value.strip()
        try:
            slip = None if text in ("", "none", "None") else [float(x) for x in text.replace(",", " ").split()]
        except ValueError:
            self._fail(ValueError(f"slip must be 5 numbers separated by commas, got {text!r}"))
            return
        if self._act(lambda: self.model.change(rewards=fields, slip=slip), "rewards and slip applied") is None:
            return

    def _on_click(self, event):
        if event.inaxes is None or event.xdata is None or not self.editor_figure.axes:
            return
        if event.inaxes is not self.editor_figure.axes[0]:
            return
        row, col = int(round(event.ydata)), int(round(event.xdata))
        self._guard(lambda: self.click_cell(row, col))

    def click_cell(self, row, col):
        """What a click on cell (row, col) of the editor does with the current tool."""
        kind = self.w_tool.value
        if kind == "teleport":
            if self._pending_teleport is None:
                self._pending_teleport = (row, col)
                self._say(f"teleport from ({row}, {col}): now click its target")
                return
            source, self._pending_teleport = self._pending_teleport, None
            return self.paint(*source, "teleport", to=(row, col), reward=self.w_teleport_reward.value)
        return self.paint(row, col, kind, strength=self.w_strength.value)

    # -- forms ---------------------------------------------------------------------------------------
    def _show_learner_form(self):
        learner = self.w_learner.value
        spec = default_spec(learner, learner)
        for box in self._param_inputs.values():
            _close(box)
        self._param_inputs = _inputs(form_params(learner_class(learner)), spec.params)
        self.w_params.children = tuple(self._param_inputs.values())
        self.w_explore.disabled = spec.explore is None
        if spec.explore is not None:
            self.w_explore.value = spec.explore
        self._show_explore_form(spec.explore_params if spec.explore is not None else None)

    def _show_explore_form(self, values=None):
        for box in self._explore_inputs.values():
            _close(box)
        if self.w_explore.disabled:
            self._explore_inputs = {}
            self.w_explore_params.children = ()
            return
        cls = strategy_class(self.w_explore.value)
        params = form_params(cls)
        values = values if values else {n: p.default for n, p in params.items()}
        self._explore_inputs = _inputs(params, values)
        self.w_explore_params.children = tuple(self._explore_inputs.values())

    def _add_from_form(self):
        learner = self.w_learner.value
        params = _values(form_params(learner_class(learner)), self._param_inputs)
        explore, explore_params = None, None
        if not self.w_explore.disabled:
            explore = self.w_explore.value
            explore_params = _values(form_params(strategy_class(explore)), self._explore_inputs)
        self.add_agent(
            learner, self.w_agent_name.value.strip() or None, explore=explore, explore_params=explore_params, **params
        )

    # -- runs ------------------------------------------------------------------------------------------
    def _prepare_run(self) -> bool:
        try:
            self.model.check_run()
        except (ValueError, TypeError) as error:
            self._fail(error)
            return False
        self._sync_run_settings()
        self.w_progress.max = max(1, self.model.episodes_total)
        self.w_progress.value = 0
        self.w_run.disabled, self.w_stop.disabled = True, False
        self._say(f"running {len(self.model.agents)} agents ...")
        return True

    def _thread_body(self):
        try:
            self._run_body()
        except Exception as error:  # noqa: BLE001 - a background thread has no one to raise to
            self._fail(error)
        finally:
            self._finish_run()

    def _run_body(self):
        shown = [0.0]

        def on_progress(done, total):
            # At most ten widget updates a second (the reference backend reports every episode).
            now = time.monotonic()
            if done == total or now - shown[0] >= 0.1:
                self.w_progress.value, shown[0] = done, now
                self._show_which()

        def on_result(name, result):
            # The panels keep the last finished run until this one finishes: only the status moves.
            self.w_progress.value = self.model.episodes_done
            self._show_which()
            self._say(f"{name} done ({self.model.done_agents} of {len(self.model.agents)} agents)")

        return self.model.run(on_result, on_progress)

    def _finish_run(self):
        self.w_run.disabled, self.w_stop.disabled = False, True
        self._draw_results()  # the finished run's results, or (stopped) the last finished run's
        if self.error is not None:
            return
        done, total = self.model.done_agents, len(self.model.agents)
        if self.model.stopped:
            self._say(f"stopped: {done} of {total} agents finished")
        else:
            self._say(f"run finished: {done} agents, {self.model.runs} runs of {self.model.episodes} episodes")

    # -- drawing -------------------------------------------------------------------------------------
    def _sync_problem(self):
        world = self.model.world
        for f, box in self.w_rewards.items():
            box.value = getattr(world.rewards, f)
        self.w_slip.value = "" if world.slip is None else ", ".join(f"{100 * p:g}" for p in world.slip)
        self._draw_editor()

    def _sync_run_settings(self):
        self.w_episodes.value, self.w_runs.value, self.w_seed.value = (
            self.model.episodes,
            self.model.runs,
            self.model.seed,
        )

    def _sync_agents(self):
        # Short labels ("Q-learning, e-greedy 0.1"): a part's repr is cut off in the list.
        self.w_agent_list.options = [(agent_label(n, spec), n) for n, spec in self.model.agents.items()]

    def _show_which(self):
        text = self.model.shown
        if self.w_showing.value != (value := f'<i class="rlbook-sim-showing-text">{html.escape(text)}</i>'):
            self.w_showing.value = value

    def _draw_editor(self):
        from ... import plot

        world = self.model.world
        solution = self.model.solve()
        fig = self.editor_figure
        fig.clear()
        ax = fig.add_subplot()
        title = f"{world.name}\nDP values and policy, gamma {self.model.dp_gamma:g}"  # two lines: no clipping
        # One arrow per state (the first best action): DP's exact ties drew overlapping arrows as blobs.
        best = np.argmax(solution.Q, axis=1)
        plot.maze(world, ax=ax, values=solution.V, policy=best, title=title, legend=False, colorbar_label="V by DP")
        if world.wind is not None:
            for c, strength in enumerate(world.wind):
                if strength:
                    ax.text(c, world.shape[0] - 0.5, f"\u2191{strength}", ha="center", va="top", fontsize=8)
        self._show_editor()

    def _draw_results(self):
        from ... import plot

        fig = self.results_figure
        fig.clear()
        results = self.model.results
        names = list(results)
        if self.w_result_agent.options != tuple(names):
            keep = self.w_result_agent.value
            self.w_result_agent.options = names
            self.w_result_agent.value = keep if keep in names else (names[0] if names else None)
        if not results:
            ax = fig.add_subplot()
            ax.text(0.5, 0.5, "no results yet: add agents and press Run", ha="center", va="center")
            ax.set_axis_off()
        else:
            panels = UPDATE_PANELS if self.w_cost.value == "updates" else CPU_PANELS
            # A thin fourth row, hidden, keeps the legend (drawn at the bottom) off the last panels.
            grid = fig.subplots(4, 2, height_ratios=(1, 1, 1, 0.12))
            for ax in grid[3]:
                ax.set_visible(False)
            curves = {n: r.curves() for n, r in results.items()}
            plot.learning_curves(
                curves, axes=grid[:3].ravel(), panels=panels, cpu_noise=None, log=_spanning_decades(curves, panels)
            )
        self._show_which()
        self._show_results()
        self._draw_agent()

    def _draw_agent(self):
        from ... import plot
        from ...worlds.mdp import greedy_path

        fig = self.agent_figure
        fig.clear()
        ax = fig.add_subplot()
        name = self.w_result_agent.value
        result = self.model.results.get(name) if name is not None else None
        world = self.model.world
        if result is None or result.Q.shape[1:] != (world.n_states, world.n_actions):
            ax.text(0.5, 0.5, "an agent's values, policy and greedy path show here", ha="center", va="center")
            ax.set_axis_off()
        else:
            Q = result.Q[0]
            path = greedy_path(world, Q, max_steps=4 * world.n_states)
            values = np.where(world.terminal, 0.0, Q.max(axis=1))
            plot.maze(
                world,
                ax=ax,
                values=values,
                policy=Q,
                path=path,
                title=f"{name}\nmax Q, greedy policy and path",
                colorbar_label="max Q (run 1)",
            )
        self._show_agent()

    # -- display -------------------------------------------------------------------------------------
    def png(self) -> bytes:
        """The problem editor's figure as PNG bytes (the app's static picture)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        buffer = io.BytesIO()
        canvas = self.editor_figure.canvas
        try:
            FigureCanvasAgg(self.editor_figure).print_png(buffer)
        finally:
            # A new canvas takes the figure over; give it back, or the ipympl view is cut off from it.
            self.editor_figure.set_canvas(canvas)
        return buffer.getvalue()

    def _repr_mimebundle_(self, include=None, exclude=None):
        # As the chapters' panels: the widget for a live front end, a PNG and a line for the rest.
        # Only the editor's picture is stored (the results figures are drawn again when run).
        png = self.png()
        _embed_picture(self.editor_view, self.editor_figure, png)
        bundle = self.widget._repr_mimebundle_(include=include, exclude=exclude) or {}
        if isinstance(bundle, tuple):
            bundle = bundle[0]
        bundle = dict(bundle)
        world = self.model.world
        bundle["text/plain"] = (
            f"[Simulator: {world.name}, {len(self.model.agents)} agents; run the cell to use the app]"
        )
        bundle["image/png"] = base64.b64encode(png).decode("ascii")
        return bundle


def _close(widget):
    """Close a widget, its children, and its layout and style models (separate widgets too)."""
    for child in getattr(widget, "children", ()):
        _close(child)
    for part in ("layout", "style"):
        model = getattr(widget, part, None)
        if model is not None and hasattr(model, "close"):
            model.close()
    widget.close()


def _buttons(widget):
    import ipywidgets as w

    if isinstance(widget, w.Button):
        yield widget
    for child in getattr(widget, "children", ()):
        yield from _buttons(child)


# Short names of the parts, for the agent list ("Q-learning, e-greedy 0.1"); a part without one
# here is shown by its class name split into words.
LEARNER_LABELS = {
    "QLearning": "Q-learning",
    "Sarsa": "Sarsa",
    "NStepSarsa": "n-step Sarsa",
    "ExpectedSarsa": "Expected Sarsa",
    "DoubleQLearning": "Double Q-learning",
    "DynaQ": "Dyna-Q",
    "DynaQPlus": "Dyna-Q+",
    "PrioritizedSweeping": "prioritized sweeping",
    "SarsaLambda": "Sarsa(\u03bb)",
    "QLambda": "Q(\u03bb)",
    "SarsaLambdaTheta": "Sarsa(\u03bb, \u03b8)",
    "QLambdaTheta": "Q(\u03bb, \u03b8)",
    "PolicyIteration": "policy iteration",
    "ValueIteration": "value iteration",
}
# The parameter that tells a learner's variants apart, shown after its name ("Sarsa(λ) 0.8").
LEARNER_KEYS = {"n": "n", "lam": "\u03bb", "theta": "\u03b8", "n_planning": "planning", "residual": "residual"}
STRATEGY_LABELS = {
    "Greedy": ("greedy", ()),
    "Uniform": ("uniform", ()),
    "EpsilonGreedy": ("e-greedy", ("epsilon",)),
    "Boltzmann": ("Boltzmann T", ("T",)),
    "MaxBoltzmann": ("max-Boltzmann", ("epsilon", "T")),
    "FrequencyBased": ("frequency-based c", ("c",)),
    "RecencyBased": ("recency-based c", ("c",)),
    "ErrorBased": ("error-based c", ("c",)),
}


def _words(name: str) -> str:
    import re

    return re.sub(r"(?<=[a-z])(?=[A-Z])", " ", name)


def _number(value) -> str:
    return f"{value:g}" if isinstance(value, (int, float)) and not isinstance(value, bool) else str(value)


def agent_label(name, spec) -> str:
    """The agent list's line for an agent: its name and a short description of its parts, e.g.
    "QLearning: Q-learning, e-greedy 0.1" or "Sarsa(0.8): Sarsa(λ) λ 0.8, e-greedy 0.2, decay 0.95"."""
    learner = LEARNER_LABELS.get(spec.learner, _words(spec.learner))
    keys = [f"{short} {_number(spec.params[k])}" for k, short in LEARNER_KEYS.items() if k in spec.params]
    if spec.is_dp and "gamma" in spec.params:
        keys.append(f"gamma {_number(spec.params['gamma'])}")
    parts = [" ".join([learner, ", ".join(keys[:2])]).strip()]
    if spec.explore is not None and not spec.is_dp:
        label, shown = STRATEGY_LABELS.get(spec.explore, (_words(spec.explore), ()))
        values = [_number(spec.explore_params[k]) for k in shown if k in spec.explore_params]
        strategy = " ".join([label, *values])
        decay = spec.explore_params.get("decay")
        if isinstance(decay, (int, float)) and decay != 1:
            strategy += f", decay {_number(decay)}"
        parts.append(strategy)
    text = ", ".join(parts)
    return text if name in (spec.learner, learner) else f"{name}: {text}"


def _grid_names():
    from ...worlds import problems

    return problems.grid_names()


def _learner_options():
    return [(f"{group}: {name}", name) for group, names in learner_groups().items() for name in names]


def _strategy_names():
    from ...parts import registered

    return [e.name for e in registered("strategy")]


def _inputs(params: dict, values: dict) -> dict:
    """One input per declared parameter, its description the name, its tooltip the doc."""
    import ipywidgets as w

    style = {"description_width": "initial"}
    layout = w.Layout(width="260px")
    inputs = {}
    for name, param in params.items():
        kind = param_kind(param)
        value = values.get(name, param.default)
        tip = f"{param.describe()}: {param.doc}" if param.doc else param.describe()
        if kind == "choice":
            box = w.Dropdown(options=list(param.choices), value=value, description=name, style=style, layout=layout)
        elif kind == "bool":
            box = w.Checkbox(value=bool(value), description=name, indent=False, layout=layout)
        elif kind == "int":
            box = w.IntText(value=int(value), description=name, style=style, layout=layout)
        elif kind == "real" and not (isinstance(value, float) and math.isinf(value)):
            box = w.FloatText(value=float(value), description=name, style=style, layout=layout)
        else:
            box = w.Text(value=repr(value) if value is not None else "None", description=name, style=style)
        box.tooltip = tip
        inputs[name] = box
    return inputs


def _values(params: dict, inputs: dict) -> dict:
    """The form's values, as the parts take them (text inputs: a number, inf or None)."""
    import ipywidgets as w

    out = {}
    for name, box in inputs.items():
        value = box.value
        if isinstance(box, w.Text):
            text = value.strip()
            if text in ("None", ""):
                value = None
            elif text in ("inf", "math.inf"):
                value = math.inf
            else:
                try:
                    number = float(text)
                except ValueError:
                    raise ValueError(f"{name} must be a number, inf or None, got {text!r}") from None
                value = int(number) if number.is_integer() and param_kind(params[name]) != "real" else number
        out[name] = value
    return out
