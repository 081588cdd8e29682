"""Chapter 8's live panel: pick a problem and one agent of each family, see them side by side.

``closing_panel()`` has five dropdowns: the problem (four problems of the earlier chapters) and,
per family (one-step, trace, sigmoidal, planning), which of its two members to show. It draws

* left, the steps per episode (trailing mean over 5 episodes; a log axis where they span a decade);
* middle, the accumulated reward;
* right, the accumulated value updates, what the learning cost (log scale);

each the mean of the runs with the 95 % t interval of the mean as a band (none from fewer than 5
runs), one colour per family, and a status line with each agent's totals (with 95 % intervals).
What each control moves: the problem changes every curve and the axes; a family's dropdown
replaces that family's curve (and its line in the status).

Every (problem, agent) is run once per session (``figures.closing_run``): the chapter's
comparison has already run all of them at the panel's scale, so in a notebook run from the top no
dropdown recomputes anything; elsewhere the first choice of a setting takes up to a second or two.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import LogLocator, MaxNLocator, NullLocator

from .. import figures, plot
from ..stats import band_label
from .panel import LivePanel, _fill_band, _interval_text, _mean_band

__all__ = ["closing_compute", "closing_draw", "closing_status", "closing_panel"]

SMOOTH = 5


def closing_compute(*, problem="maze-15x15", runs=10, seed=0, **members):
    """The chosen member of each family on ``problem`` (``figures.closing_run``, kept for the
    session). ``members``: ``one_step=``, ``trace=``, ``sigmoidal=``, ``planning=``, each a name of
    ``figures.FAMILIES`` (default: the family's first member).

    Returns a dict: ``problem``, ``world``, ``shortest``, and per family a dict with ``member``,
    ``result`` and the curves ``steps`` (trailing mean over 5 episodes), ``reward`` and ``updates``
    (accumulated), each (mean, low, high): the mean over the runs and its 95 % t interval, low and
    high None from fewer than 5 runs."""
    world = figures.closing_world(problem)
    data = {"problem": problem, "world": world, "shortest": figures.closing_shortest(problem), "families": {}}
    for family, options in figures.FAMILIES.items():
        member = members.get(family.replace("-", "_"), options[0])
        if member not in options:
            raise ValueError(f"{family} must be one of {', '.join(map(repr, options))}, got {member!r}")
        res = figures.closing_run(problem, member, runs=runs, seed=seed)
        curves = {}
        for key, values in (
            ("steps", plot._moving_average(res.steps.astype(float), SMOOTH)),
            ("reward", np.cumsum(res.reward, axis=1)),
            ("updates", np.cumsum(res.updates, axis=1).astype(float)),
        ):
            curves[key] = _mean_band(values)
        data["families"][family] = dict(member=member, result=res, curves=curves)
    return data


def _few_ticks(ax):
    """Few tick labels and no minor ticks: drawing text is most of a redraw."""
    ax.xaxis.set_major_locator(MaxNLocator(5))
    if ax.get_yscale() == "log":
        ax.yaxis.set_major_locator(LogLocator(base=10, numticks=5))
    else:
        ax.yaxis.set_major_locator(MaxNLocator(5))
    ax.yaxis.set_minor_locator(NullLocator())


def closing_draw(fig, data):
    """Three panels, one line per family. Returns ``refresh(data)``."""
    axes = fig.subplots(1, 3)
    lines, bands = {}, {}
    keys = ("steps", "reward", "updates")
    for ax, key in zip(axes, keys):
        for family, colour in figures.FAMILY_COLOURS.items():
            (lines[family, key],) = ax.plot([], [], color=colour, lw=1.6, label=family)
            bands[family, key] = None
        ax.grid(True, alpha=0.3)
        ax.set_xlabel("episode")
    axes[1].set_ylabel("accumulated reward")
    axes[2].set_ylabel("accumulated value updates (log scale)")
    axes[2].set_yscale("log")
    axes[1].set_title("accumulated reward", fontsize="medium")
    axes[2].set_title("cost: accumulated value updates", fontsize="medium")
    runs = next(iter(data["families"].values()))["result"].runs
    legend = axes[0].legend(fontsize="x-small", loc="upper right", title=_legend_title(runs), title_fontsize="x-small")
    (shortest,) = axes[0].plot([], [], color="black", ls=":", lw=1)
    for ax in axes:
        _few_ticks(ax)

    def refresh(data):
        for family in figures.FAMILY_COLOURS:
            d = data["families"][family]
            x = np.arange(1, d["result"].episodes + 1)
            for ax, key in zip(axes, keys):
                mean, low, high = d["curves"][key]
                lines[family, key].set_data(x, mean)
                colour = figures.FAMILY_COLOURS[family]
                bands[family, key] = _fill_band(ax, x, low, high, bands[family, key], color=colour, alpha=0.2)
        for text, family in zip(legend.get_texts(), figures.FAMILY_COLOURS):
            text.set_text(f"{family}: {data['families'][family]['member']}")
        legend.get_title().set_text(_legend_title(min(d["result"].runs for d in data["families"].values())))
        episodes = max(d["result"].episodes for d in data["families"].values())
        shortest.set_data([1, episodes], [data["shortest"]] * 2)
        for ax in axes:
            ax.relim()
            ax.autoscale_view()
            ax.set_xlim(0, episodes + 1)
        low = min(float(d["curves"]["steps"][0].min()) for d in data["families"].values())
        high = max(float(d["curves"]["steps"][0].max()) for d in data["families"].values())
        log = high > 10 * max(low, data["shortest"])
        if axes[0].get_yscale() != ("log" if log else "linear"):
            axes[0].set_yscale("log" if log else "linear")
            _few_ticks(axes[0])
        axes[0].set_ylim((0.7 * min(low, data["shortest"]), 1.5 * high) if log else (0, 1.1 * high))
        axes[0].set_ylabel("steps per episode" + (" (log scale)" if log else ""))
        axes[0].set_title(f"{data['problem']}: steps per episode", fontsize="medium")

    refresh(data)
    return refresh


def _legend_title(runs):
    return f"trailing mean over {SMOOTH} episodes; {band_label(runs)}"


def closing_status(data) -> str:
    parts = []
    for family, d in data["families"].items():
        res = d["result"]
        parts.append(
            f"<b>{family}</b> {d['member']}: total reward {_interval_text(res.reward.sum(axis=1))}, "
            f"{res.steps.sum(axis=1).mean():,.0f} real steps, {res.updates.sum(axis=1).mean():,.0f} value updates"
        )
    return "<br>".join(parts)


def closing_panel(*, problem="maze-15x15", runs=10, seed=0, **members):
    """A problem dropdown and one dropdown per family over the closing comparison (chapter 8)."""
    import ipywidgets as w

    style = {"description_width": "initial"}
    controls = {
        "problem": w.Dropdown(
            options=list(figures.CLOSING_PROBLEMS), value=problem, description="problem", style=style
        ),
    }
    for family, options in figures.FAMILIES.items():
        name = family.replace("-", "_")
        controls[name] = w.Dropdown(
            options=list(options),
            value=members.get(name, options[0]),
            description=family,
            style=style,
            layout=w.Layout(width="190px"),
        )
    return LivePanel(
        controls,
        lambda **v: closing_compute(**v, runs=runs, seed=seed),
        lambda fig, data: closing_draw(fig, data),
        figsize=(12.0, 3.8),
        status=closing_status,
        title=f"One agent of each family, side by side ({runs} runs, seed {seed}; {band_label(runs)}; "
        "dotted: the shortest path)",
    )


#: What ``make bench`` times (benchmarks/sliders.py): the panel at its defaults, one control moved
#: (the settings are run once first, as the chapter does before it shows the panel).
def _warm_panel():
    for problem in figures.CLOSING_PROBLEMS:
        for options in figures.FAMILIES.values():
            for member in options:
                figures.closing_run(problem, member)
    return closing_panel()


SLIDER_BENCHMARKS = {
    "ch8 closing comparison (problem dropdown)": (
        _warm_panel,
        [{"problem": p} for p in ("sutton-dyna-maze", "thesis-cliff", "delayed-reward-hill", "maze-15x15")],
    ),
    "ch8 closing comparison (planning dropdown)": (
        _warm_panel,
        [{"planning": m} for m in ("PS(10)", "Dyna-Q(10)")],
    ),
}
__all__ += ["SLIDER_BENCHMARKS"]
