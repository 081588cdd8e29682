"""The Simulator app (rl.widgets.Simulator), driven through its Python API, and rlbook.files.

Each check compares with an independent computation: DP values with a value iteration on a world
built from the edited text; runs with rl.run; saved files with the objects that wrote them.
"""

import json
import threading
import time

import numpy as np
import pytest

import rlbook as rl
from rlbook import workers
from rlbook.figures.ch2 import run_policy_iteration
from rlbook.files import atomic_write
from rlbook.widgets import Simulator
from rlbook.widgets.simulator import learner_groups

MAZE = """\
S.....
.##...
...#..
......
"""


def make(episodes=20, runs=3):
    return Simulator(rl.GridWorld(MAZE + "....#G", name="small"), episodes=episodes, runs=runs, seed=7)


def same_records(a, b):
    """Equal in everything but CPU time (a wall-clock measurement)."""
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in ("steps", "reward", "updates", "truncated", "Q"))


# -- problems ------------------------------------------------------------------------------------
def test_painting_a_wall_changes_the_dp_values_as_value_iteration_on_the_edited_map_says():
    sim = make()
    before = sim.model.solve().V.copy()
    sim.paint(0, 1, "#")
    sim.paint(3, 1, "#")
    assert sim.error is None, sim.status
    edited = MAZE.replace("S.....", "S#....").replace("......\n", ".#....\n", 1) + "....#G"
    assert sim.model.world.text == edited.strip()
    expected = rl.value_iteration(rl.GridWorld(edited), gamma=0.99, residual=1e-8)
    np.testing.assert_allclose(sim.model.solve().V, expected.V, rtol=0, atol=1e-12)
    assert np.array_equal(sim.model.solve().policy, expected.policy)
    assert sim.model.solve().V.shape == (before.size - 2,)  # walls are not states


class Press:
    """What matplotlib hands a button_press_event handler: the axes and the data coordinates."""

    def __init__(self, ax, x, y):
        self.inaxes, self.xdata, self.ydata = ax, x, y


def test_a_click_in_the_editor_paints_as_paint_does():
    sim = make()
    sim.w_tool.value = "o"
    sim._on_click(Press(sim.editor_figure.axes[0], 4.3, 1.8))  # the cell centres are at whole numbers
    assert sim.model.world.cells[2, 4] == "o"
    sim._on_click(Press(None, 1.0, 1.0))  # outside the maze: nothing happens
    assert sim.model.world.cells[1, 1] == "#"
    sim.w_tool.value = "teleport"
    sim.w_teleport_reward.value = 5.0
    sim.click_cell(1, 4)  # the source
    assert sim.model.world.cells[1, 4] == "."
    sim.click_cell(0, 5)  # its target
    assert sim.model.world.cells[1, 4] == "1"
    assert sim.model.world.teleports == {"1": ((0, 5), 5.0)}
    sim.w_tool.value = "wind"
    sim.w_strength.value = 2
    sim.click_cell(3, 2)
    assert list(sim.model.world.wind) == [0, 0, 2, 0, 0, 0]
    expected = rl.value_iteration(
        rl.GridWorld(sim.model.world.text, teleports={"1": ((0, 5), 5.0)}, wind=[0, 0, 2, 0, 0, 0]),
        gamma=0.99,
        residual=1e-8,
    )
    np.testing.assert_allclose(sim.model.solve().V, expected.V, atol=1e-12)


def test_an_edit_that_breaks_the_maze_is_refused_in_the_status_and_changes_nothing():
    sim = make()
    text = sim.model.world.text
    sim.paint(0, 0, "#")  # the only start
    assert sim.error.startswith("ValueError") and "start" in sim.status
    assert sim.model.world.text == text
    sim.paint(9, 0, ".")
    assert "row must be an integer in [0, 4]" in sim.status


def test_rewards_slip_library_and_random_mazes():
    sim = make()
    sim.set_rewards(goal=10.0, step=-2.0)
    assert sim.model.world.rewards.goal == 10.0 and sim.w_rewards["goal"].value == 10.0
    sim.set_slip([2, 10, 76, 10, 2])
    np.testing.assert_allclose(sim.model.world.slip, [0.02, 0.1, 0.76, 0.1, 0.02])
    sim.set_slip([1, 2, 3])
    assert "slip must have 5 entries" in sim.status
    sim.load_problem("sutton-cliff")
    assert sim.model.world.name == "sutton-cliff"
    sim.new_problem(6, 7, seed=3, topology=True, max_gradient=1.2)
    world = sim.model.world
    assert world.shape == (6, 7) and world.n_actions == 8 and world.max_gradient == 1.2
    assert world.text == rl.generators.random_maze(6, 7, density=0.2, seed=3)


# -- agents and runs -------------------------------------------------------------------------------
def test_the_learners_are_offered_grouped_as_the_thesis_gui_did():
    """DP first, then every registered learner once, in the thesis GUI's group of the module that
    defines it (any other module: "other"), in the registry's order: a new learner needs no edit here."""
    family = {"onestep": "one-step", "traces": "trace", "planning": "model-based"}
    expected = {"dynamic programming": ["PolicyIteration", "ValueIteration"]}
    for group in ("one-step", "trace", "model-based", "other"):
        names = [
            e.name
            for e in rl.registered("learner")
            if family.get(e.part.__module__.removeprefix("rlbook.agents."), "other") == group
        ]
        if names:
            expected[group] = names
    assert expected.keys() >= {"one-step", "trace", "model-based"}  # the thesis's three families are there
    assert learner_groups() == expected


def test_the_form_is_built_from_the_declared_parameters():
    sim = make()
    sim.w_learner.value = "SarsaLambda"
    assert set(sim._param_inputs) == set(rl.SarsaLambda.param_specs()) - {"explore"}
    assert sim._param_inputs["trace"].options == ("accumulating", "replacing", "aggressive")
    sim.w_explore.value = "Boltzmann"
    assert set(sim._explore_inputs) == {"T", "decay", "floor"}
    sim._param_inputs["lam"].value = 0.5
    sim._explore_inputs["decay"].value = 0.99
    sim._add_from_form()
    agent = sim.model.agents["SarsaLambda"].build()
    assert agent == rl.SarsaLambda(lam=0.5, explore=rl.Boltzmann(decay=0.99))
    sim.w_learner.value = "PolicyIteration"
    assert sim.w_explore.disabled and set(sim._param_inputs) == {"gamma", "residual", "start"}


def test_an_invalid_parameter_shows_in_the_status_and_raises_nothing():
    sim = make()
    assert sim.add_agent("QLearning", alpha=1.5) is None
    assert sim.status == "ValueError: alpha must be in (0, 1], got 1.5"
    sim.w_learner.value = "Sarsa"
    sim.w_explore.value = "EpsilonGreedy"
    sim._explore_inputs["epsilon"].value = 2.0
    sim.w_add.click()  # a real button click: the callback must not raise either
    assert "epsilon must be in [0, 1]" in sim.status
    sim.add_agent("NoSuchLearner")
    assert sim.status.startswith("ValueError: learner must be one of")
    assert sim.model.agents == {}
    sim.w_run.click()
    assert sim.status == "ValueError: no agents to run: add at least one"


def test_three_agents_give_what_rl_run_gives_for_the_same_seed():
    sim = make(episodes=15, runs=3)
    sim.add_agent("QLearning", alpha=0.3)
    sim.add_agent("SarsaLambda", "trace", lam=0.8, explore="Boltzmann", explore_params={"T": 0.5})
    sim.add_agent("PolicyIteration", residual=1.0)
    assert sim.error is None, sim.status
    assert sim.start()
    assert sim.wait(120), "the run did not end"
    assert sim.status == "run finished: 3 agents, 3 runs of 15 episodes"
    world = sim.model.world
    results = sim.results
    assert results.names() == ["QLearning", "trace", "PolicyIteration"]
    q = rl.run(world, rl.QLearning(alpha=0.3), episodes=15, runs=3, seed=7)
    t = rl.run(world, rl.SarsaLambda(lam=0.8, explore=rl.Boltzmann(T=0.5)), episodes=15, runs=3, seed=7)
    assert same_records(results["QLearning"], q) and same_records(results["trace"], t)
    dp = run_policy_iteration(world, residual=1.0, gamma=0.99, episodes=15, skip=0, check_optimal=False)
    assert np.array_equal(results["PolicyIteration"].steps[0], dp.steps)
    assert np.array_equal(results["PolicyIteration"].updates[0], dp.updates_per_episode)
    # The panels were drawn: six result axes, and an agent's maze with its greedy path.
    assert len([ax for ax in sim.results_figure.axes if ax.get_title()]) == 6
    assert sim.agent_figure.axes[0].lines, "no greedy path drawn"
    # The bar counts episodes over all three agents (15 episodes x 3 runs each), and ends full.
    assert sim.w_progress.max == sim.w_progress.value == 3 * 15 * 3
    # Steps per episode span decades (a random first walk, then the learned path): a log axis, so
    # that the later episodes are not flattened into the x axis; accumulated panels stay linear.
    scales = {ax.get_title(): ax.get_yscale() for ax in sim.results_figure.axes if ax.get_title()}
    steps = [s for title, s in scales.items() if "steps" in title.lower() and "accum" not in title.lower()]
    assert steps and all(s in ("log", "symlog") for s in steps), scales


def test_stop_from_another_thread_ends_a_long_run_within_a_second():
    sim = make(episodes=10**7, runs=2)
    sim.add_agent("QLearning")
    sim.add_agent("Sarsa")
    rl.run(sim.model.world, rl.QLearning(), episodes=2)  # compiled before the clock starts
    assert sim.start()
    time.sleep(1.0)
    assert sim.running
    started = time.perf_counter()
    threading.Thread(target=sim.stop).start()
    assert sim.wait(5)
    assert time.perf_counter() - started < 1.0
    assert sim.model.stopped and sim.status == "stopped: 0 of 2 agents finished"
    # The bar moved while the first agent ran: it counts episodes, not agents.
    assert 0 < sim.w_progress.value < sim.w_progress.max == 2 * 10**7 * 2
    assert not workers.STOP_REQUESTED.is_set()  # the next call of the library runs normally
    assert rl.run(sim.model.world, rl.QLearning(), episodes=3).episodes == 3
    sim.model.episodes = 5
    sim.run()
    assert sim.results.names() == ["QLearning", "Sarsa"]


def test_a_dp_agent_stops_too():
    sim = Simulator(rl.problems.load("random-obstacles-20x20"), episodes=10**7)
    sim.add_agent("ValueIteration")
    assert sim.start()
    time.sleep(1.5)
    started = time.perf_counter()
    sim.stop()
    assert sim.wait(5) and time.perf_counter() - started < 1.0
    assert sim.model.stopped


# -- files -----------------------------------------------------------------------------------------
def test_a_problem_round_trips_through_text_and_json(tmp_path):
    sim = make()
    sim.paint(2, 4, "teleport", to=(0, 5), reward=3.0)
    sim.paint(0, 2, "wind", strength=1)
    sim.set_rewards(wall=-5.0)
    sim.set_slip([2, 10, 76, 10, 2])
    txt, js = sim.save_problem(tmp_path / "maze")
    assert txt.read_text() == sim.model.world.text + "\n"
    assert json.loads(js.read_text())["options"]["teleports"] == {"1": [[0, 5], 3.0]}
    other = Simulator()
    other.load_problem_file(tmp_path / "maze")
    a, b = sim.model.world, other.model.world
    assert a.text == b.text and a.rewards == b.rewards and a.teleports == b.teleports
    assert np.array_equal(a.wind, b.wind) and np.array_equal(a.slip, b.slip)
    assert np.array_equal(a.to_mdp().P, b.to_mdp().P) and np.array_equal(a.to_mdp().R, b.to_mdp().R)
    # A topology survives too.
    sim.new_problem(5, 5, seed=1, topology=True, max_gradient=1.2)
    sim.save_problem(tmp_path / "hills.json")
    other.load_problem_file(tmp_path / "hills.txt")
    assert np.array_equal(other.model.world.heights, sim.model.world.heights)
    assert other.model.world.max_gradient == 1.2


def test_results_round_trip_equal(tmp_path):
    sim = make(episodes=10, runs=2)
    sim.add_agent("QLearning")
    sim.add_agent("DynaQ", n_planning=3)
    sim.add_agent("ValueIteration")
    sim.run()
    npz, js = sim.save_results(tmp_path / "set")
    assert npz.suffix == ".npz" and json.loads(js.read_text())["agents"][1]["params"]["n_planning"] == 3
    other = Simulator()
    loaded = other.load_results(tmp_path / "set")
    assert loaded == sim.results  # bit for bit, CPU times included
    assert list(other.model.agents) == ["QLearning", "DynaQ", "ValueIteration"]
    assert other.model.world.text == sim.model.world.text and other.model.episodes == 10
    assert other.status.startswith("loaded 3 results")


def test_a_truncated_or_foreign_file_is_refused_clearly(tmp_path):
    sim = make(episodes=5, runs=1)
    sim.add_agent("Sarsa")
    sim.run()
    npz, js = sim.save_results(tmp_path / "set")
    data = npz.read_bytes()
    npz.write_bytes(data[: len(data) // 2])
    with pytest.raises(ValueError, match="not a result file of rlbook"):
        rl.Comparison.load(npz)
    other = Simulator()
    assert other.load_results(tmp_path / "set") is None
    assert other.status.startswith("ValueError:") and "set.npz" in other.status
    (tmp_path / "foreign.npz").write_text("not a zip")
    with pytest.raises(ValueError, match="not a result file"):
        rl.RunResult.load(tmp_path / "foreign.npz")
    np.savez(tmp_path / "plain.npz", x=np.arange(3))
    with pytest.raises(ValueError, match="has no metadata"):
        rl.RunResult.load(tmp_path / "plain.npz")
    sim.save_results(tmp_path / "good")
    with pytest.raises(ValueError, match="holds a Comparison, not a RunResult"):
        rl.RunResult.load(tmp_path / "good.npz")
    (tmp_path / "good.json").write_text('{"kind": "rlbook-results", "form')
    other.load_results(tmp_path / "good")
    assert "not complete JSON" in other.status
    (tmp_path / "p.txt").write_text("S.G\n")
    (tmp_path / "p.json").write_text('{"kind": "something else", "format": 1}')
    other.load_problem_file(tmp_path / "p")
    assert "holds 'something else', not 'rlbook-problem'" in other.status


def test_a_failed_save_leaves_the_old_file_intact(tmp_path, monkeypatch):
    sim = make(episodes=5, runs=1)
    sim.add_agent("QLearning")
    sim.run()
    npz, _ = sim.save_results(tmp_path / "set")
    old = npz.read_bytes()
    sim.model.episodes = 7
    sim.run()

    def broken(file, *args, **kwargs):
        file.write(b"PK\x03\x04 half an archive")
        raise OSError("disk full")

    monkeypatch.setattr(np.lib.format, "write_array", broken)  # what the results writer calls per entry
    sim.save_results(tmp_path / "set")
    assert sim.status == "OSError: disk full"
    assert npz.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set.json", "set.npz"]  # no temporary left
    assert rl.Comparison.load(npz)["QLearning"].episodes == 5


def test_atomic_write(tmp_path):
    target = tmp_path / "a.txt"
    assert atomic_write(target, "one") == target and target.read_text() == "one"
    atomic_write(target, lambda f: f.write(b"two"))
    assert target.read_text() == "two"

    def fail(f):
        f.write(b"thr")
        raise RuntimeError("midway")

    with pytest.raises(RuntimeError, match="midway"):
        atomic_write(target, fail)
    assert target.read_text() == "two" and [p.name for p in tmp_path.iterdir()] == ["a.txt"]
    with pytest.raises(TypeError, match="data must be bytes"):
        atomic_write(target, 3)
    with pytest.raises(ValueError, match="does not exist"):
        atomic_write(tmp_path / "no" / "b.txt", b"x")


def test_displayed_it_stores_a_picture_and_a_line_of_text():
    sim = make()
    bundle = sim._repr_mimebundle_()
    assert {"image/png", "text/plain", "application/vnd.jupyter.widget-view+json"} <= set(bundle)
    assert bundle["text/plain"] == "[Simulator: small, 0 agents; run the cell to use the app]"


# -- what a new user tripped on (issue 21) -------------------------------------------------------------
def test_a_stopped_run_keeps_the_last_finished_results_and_says_which_run_the_panels_show(tmp_path):
    sim = make(episodes=6, runs=2)
    sim.add_agent("QLearning")
    sim.add_agent("Sarsa")
    assert sim.showing == "no results yet"
    first = sim.run()
    assert sim.showing == "showing run 1, finished" and "showing run 1, finished" in sim.w_showing.value
    assert sim.results == first
    # A long second run, stopped before any agent finished: run 1's results stay, shown and saved.
    sim.model.episodes = 10**7
    rl.run(sim.model.world, rl.QLearning(), episodes=2)  # compiled before the run starts
    assert sim.start()
    time.sleep(0.5)
    sim.stop()
    assert sim.wait(10)
    assert sim.status == "stopped: 0 of 2 agents finished"
    assert sim.showing == "run 2 stopped: showing run 1" and "run 2 stopped: showing run 1" in sim.w_showing.value
    assert sim.results == first and sim.model.latest == {}
    npz, js = sim.save_results(tmp_path / "kept")
    assert sim.status.startswith("saved 2 results")
    assert rl.Comparison.load(npz) == first
    assert json.loads(js.read_text())["episodes"] == 6  # the settings of the run that made them
    # The panels show run 1's curves: six titled panels, drawn again after the stop.
    assert len([ax for ax in sim.results_figure.axes if ax.get_title()]) == 6
    # A third run that finishes replaces them.
    sim.model.episodes = 4
    third = sim.run()
    assert sim.showing == "showing run 3, finished" and sim.results == third and third["Sarsa"].episodes == 4


def test_a_first_run_stopped_shows_no_results_and_says_so():
    sim = make(episodes=10**7, runs=1)
    sim.add_agent("QLearning")
    rl.run(sim.model.world, rl.QLearning(), episodes=2)
    assert sim.start()
    time.sleep(0.3)
    sim.stop()
    assert sim.wait(10)
    assert sim.showing == "run 1 stopped: no finished run to show"
    assert sim.save_results("unused") is None and "no results to save" in sim.status


def test_painting_the_start_over_the_only_goal_is_refused_in_the_apps_words():
    sim = make()
    text = sim.model.world.text
    sim.paint(4, 5, "S")  # the only goal
    assert sim.model.world.text == text
    assert "The map needs at least one goal or trap cell" in sim.status
    assert "continuing=True" not in sim.status and "text must" not in sim.status
    sim.paint(0, 0, "#")  # the only start
    assert "The map needs a start" in sim.status and "text must" not in sim.status
    sim.paint(3, 5, "#")  # walls the goal in (its other neighbour is a wall): no way from the start
    assert "no way from the start at (0, 0) to a goal" in sim.status, sim.status


def test_the_agent_list_shows_short_names_and_no_label_or_panel_is_cut_off():
    import ipywidgets

    from rlbook.widgets.simulator.view import _buttons

    sim = make()
    sim.add_agent("QLearning")
    sim.add_agent("SarsaLambda", "Sarsa(0.8)", lam=0.8, explore="EpsilonGreedy", explore_params={"epsilon": 0.2})
    sim.add_agent("PolicyIteration", residual=1.0)
    assert [label for label, _ in sim.w_agent_list.options] == [
        "Q-learning, e-greedy 0.1",
        "Sarsa(0.8): Sarsa(\u03bb) \u03bb 0.8, e-greedy 0.2",
        "policy iteration residual 1, gamma 0.99",
    ]
    assert all(len(label) <= 60 for label, _ in sim.w_agent_list.options)
    buttons = list(_buttons(sim.widget))
    assert "Apply rewards and slip" in [b.description for b in buttons]
    assert all(b.layout.width == "auto" for b in buttons)  # a button is as wide as its label
    # Nothing wider than a notebook column beside the file browser (about 700 px).
    for fig in (sim.editor_figure, sim.results_figure, sim.agent_figure):
        assert fig.get_figwidth() * fig.dpi <= 700
    for box in _all_widgets(sim.widget):
        width = getattr(box.layout, "width", None) or ""
        assert not (width.endswith("px") and float(width[:-2]) > 700), (box, width)
    assert isinstance(sim.w_agent_list, ipywidgets.Select) and sim.w_agent_list.layout.width == "100%"


def _all_widgets(widget):
    yield widget
    for child in getattr(widget, "children", ()):
        yield from _all_widgets(child)


def test_the_agents_picture_names_tied_arrows_in_its_legend():
    sim = make(episodes=1, runs=1)
    sim.add_agent("QLearning")
    sim.run()  # one episode: most of Q is still 0, so most cells have tied greedy actions
    legend = sim.agent_figure.axes[0].get_legend()
    assert "several arrows: tied greedy actions" in [t.get_text() for t in legend.get_texts()]
