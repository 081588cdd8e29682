"""Appendix B's live panel: the 95 % interval of a difference tightening as runs are added.

``difference_panel()`` has one slider, the number of runs per learner (2 to 50). The runs are made
once (fig 5.3's comparison: SARSA and Q-learning with Max-Boltzmann (0.6, 15) on the thesis's
cliff, 400 episodes, 50 runs from one seed) and the slider takes the first n of them, as an
experimenter who adds runs one at a time would see them. It draws

* left, one dot per run: the falls off the cliff in the run's 400 episodes, for each learner (the
  first n runs in colour, the others grey);
* right, Welch's 95 % interval of mean(Q-learning) - mean(SARSA) against the number of runs (the
  grey band: every n; the black bar: the chosen n), with the line at 0.

The status line prints ``rl.stats.difference`` for the chosen n. A slider move slices arrays and
runs one t-test: no learner is re-run.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MaxNLocator

from .. import stats
from .panel import LivePanel, _slider

__all__ = ["DIFFERENCE_NAMES", "difference_runs", "difference_compute", "difference_draw", "difference_panel"]

DIFFERENCE_NAMES = ("Q-learning", "SARSA")  # a - b
COLOURS = {"SARSA": "#5e3c99", "Q-learning": "#e66101"}
MAX_RUNS = 50

_RUNS: dict = {}  # (runs, episodes, seed) -> the falls per run of each learner, kept for the session


def difference_runs(*, runs=MAX_RUNS, episodes=400, seed=0) -> dict:
    """Per learner, the falls off the thesis's cliff in each of ``runs`` runs of ``episodes``
    episodes (fig 5.3's setting: Max-Boltzmann (0.6, 15), alpha 0.2, gamma 0.99), made once per
    session. ``{"Q-learning": array, "SARSA": array}``, one number per run."""
    key = (int(runs), int(episodes), int(seed))
    if key not in _RUNS:
        from .. import figures
        from ..explore import MaxBoltzmann

        world = figures.cliff_world("thesis-cliff")
        explore = MaxBoltzmann(**figures.THESIS_MAX_BOLTZMANN)
        cmp = figures.on_off_comparison(world, explore, episodes=episodes, runs=runs, seed=seed, n_jobs=1)
        _RUNS[key] = {name: figures.falls(world, cmp[name]).sum(axis=1) for name in DIFFERENCE_NAMES}
    return _RUNS[key]


def _all_intervals(values) -> np.ndarray:
    """(n, mean, low, high) of the difference for every n from 2 to all the runs."""
    a, b = (values[name] for name in DIFFERENCE_NAMES)
    rows = []
    for n in range(2, a.size + 1):
        d = stats.difference(a[:n], b[:n], better="lower")
        rows.append((n, d.mean, d.low, d.high))
    return np.array(rows)


_CURVES: dict = {}


def difference_compute(*, runs=10, values=None, key=None):
    """The first ``runs`` runs of each learner and Welch's interval of their difference.

    Returns a dict: ``runs``, ``values`` (all the runs), ``difference`` (``rl.stats.difference``
    of the first ``runs``, fewer falls counted as better), ``curve`` ((n, mean, low, high) for every
    n, computed once per data set)."""
    values = difference_runs() if values is None else values
    n_max = min(v.size for v in values.values())
    runs = int(runs)
    if not 2 <= runs <= n_max:
        raise ValueError(f"runs must lie between 2 and {n_max}, got {runs}")
    key = id(values) if key is None else key
    if key not in _CURVES:
        _CURVES[key] = (values, _all_intervals(values))
    a, b = (values[name][:runs] for name in DIFFERENCE_NAMES)
    return {
        "runs": runs,
        "values": values,
        "difference": stats.difference(a, b, better="lower"),
        "curve": _CURVES[key][1],
    }


def difference_draw(fig, data):
    """Left the runs, right the interval against the number of runs. Returns ``refresh(data)``."""
    left, right = fig.subplots(1, 2, width_ratios=(1, 1.6))
    values = data["values"]
    n_max = min(v.size for v in values.values())
    rng = np.random.default_rng(0)  # a fixed horizontal jitter, so that equal values stay apart
    dots = {}
    for i, name in enumerate(DIFFERENCE_NAMES):
        x = i + rng.uniform(-0.18, 0.18, n_max)
        dots[name] = left.scatter(x, values[name][:n_max], s=14, lw=0)
    (means,) = left.plot([], [], "k_", ms=28, mew=2, label="mean of the runs shown")
    left.set_xticks([0, 1], DIFFERENCE_NAMES)
    left.set_xlim(-0.6, 1.6)
    left.set_ylabel("falls off the cliff per run\n(400 episodes)")
    left.legend(fontsize="x-small", loc="upper center")
    left.grid(True, axis="y", alpha=0.3)

    curve = data["curve"]
    right.fill_between(curve[:, 0], curve[:, 2], curve[:, 3], color="0.85", lw=0, label="95 % interval at each n")
    right.plot(curve[:, 0], curve[:, 1], color="0.55", lw=1, label="difference of the means at each n")
    right.axhline(0.0, color="#b00020", lw=1, ls="--", label="no difference")
    (bar,) = right.plot([], [], color="black", lw=3, solid_capstyle="butt")
    (point,) = right.plot([], [], "ko", ms=6, label="the chosen number of runs")
    right.set_xlim(1, n_max + 1)
    right.set_xlabel("runs per learner")
    right.set_ylabel("Q-learning minus SARSA\n(falls per run)")
    right.xaxis.set_major_locator(MaxNLocator(integer=True))
    right.legend(fontsize="x-small", loc="upper right")
    right.grid(True, alpha=0.3)
    title = right.set_title("", fontsize="medium")

    def refresh(data):
        n = data["runs"]
        for name in DIFFERENCE_NAMES:
            colours = np.tile(np.array([0.8, 0.8, 0.8, 1.0]), (n_max, 1))
            rgb = np.array([int(COLOURS[name][k : k + 2], 16) / 255 for k in (1, 3, 5)])
            colours[:n, :3] = rgb
            dots[name].set_facecolor(colours)
        shown = [float(data["values"][name][:n].mean()) for name in DIFFERENCE_NAMES]
        means.set_data([0, 1], shown)
        d = data["difference"]
        bar.set_data([n, n], [d.low, d.high])
        point.set_data([n], [d.mean])
        verdict = "excludes 0" if d.excludes_zero else "includes 0"
        title.set_text(f"{n} runs each: [{d.low:.1f}, {d.high:.1f}], {verdict}")

    refresh(data)
    return refresh


def _status(data) -> str:
    d = data["difference"]
    return f"<b>{data['runs']} runs per learner</b>: Q-learning minus SARSA, {d.text}"


def difference_panel(*, runs=5, values=None):
    """A slider for the number of runs over fig 5.3's falls (50 runs made once per session)."""
    values = difference_runs() if values is None else values
    n_max = min(v.size for v in values.values())
    controls = {"runs": _slider("int", runs, 2, n_max, 1, "runs per learner")}
    return LivePanel(
        controls,
        lambda **v: difference_compute(**v, values=values),
        difference_draw,
        figsize=(10.0, 3.9),
        status=_status,
        title="Falls off the thesis's cliff, Q-learning against SARSA (Max-Boltzmann 0.6/15, 400 episodes): "
        "Welch's 95 % interval of the difference as runs are added",
    )


SLIDER_BENCHMARKS = {
    "appendix B interval of a difference (runs slider)": (
        difference_panel,
        [{"runs": n} for n in (10, 20, 35, 50, 2)],
    ),
}
__all__ += ["SLIDER_BENCHMARKS"]
