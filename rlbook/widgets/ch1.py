"""Chapter 1's live panel: a first agent (Q-learning) learns a maze while the sliders move."""

from __future__ import annotations

import numpy as np

from .. import plot
from ..agents.onestep import QLearning
from ..explore import EpsilonGreedy
from ..worlds.mdp import greedy_path
from .panel import LivePanel, _slider

__all__ = ["first_agent_compute", "first_agent_draw", "first_agent_panel"]


def first_agent_compute(world, *, alpha=0.1, gamma=0.95, epsilon=0.1, episodes=50, runs=20, seed=0):
    """Q-learning with epsilon-greedy exploration on ``world``: the runs and each run's greedy path."""
    from ..run import run

    agent = QLearning(alpha=alpha, gamma=gamma, explore=EpsilonGreedy(epsilon))
    res = run(world, agent, episodes=episodes, runs=runs, seed=seed)
    return {"result": res, "paths": [greedy_path(world, q) for q in res.Q], "shortest": len(world.shortest_path()) - 1}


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
    controls = {
        "alpha": _slider("float", alpha, 0.01, 1.0, 0.01, "alpha"),
        "gamma": _slider("float", gamma, 0.5, 1.0, 0.01, "gamma"),
        "epsilon": _slider("float", epsilon, 0.0, 1.0, 0.01, "epsilon"),
    }

    def status(data):
        res, shortest = data["result"], data["shortest"]
        best = sum(_reaches_goal(world, p) and len(p) - 1 == shortest for p in data["paths"])
        last = res.steps[:, -10:].mean()
        return (
            f"{best} of {res.runs} runs end with a shortest greedy path ({shortest} steps); "
            f"mean steps over the last 10 episodes: {last:.1f}"
        )

    return LivePanel(
        controls,
        lambda **v: first_agent_compute(world, episodes=episodes, runs=runs, seed=seed, **v),
        lambda fig, data: first_agent_draw(fig, world, data),
        figsize=(8.6, 3.4),
        status=status,
        title=f"Q-learning on {world.name}",
    )
