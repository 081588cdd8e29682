"""Pictures of worlds and of learning: mazes, values, policies, trajectories, learning curves.

Every function draws into an ``ax`` (or ``axes``) you pass, or makes a new figure if you pass
none, and returns what it drew on (the Axes, or the Figure for multi-panel plots). None of them
touches pyplot's "current figure", so they can be combined freely, e.g.::

    fig, (left, right) = plt.subplots(1, 2)
    rl.plot.maze(world, ax=left, values=V, policy=policy)
    rl.plot.maze(world, ax=right, path=episode_states)

How the grid is drawn: cell (row, col) is centred on the point x = col, y = row, with row 0 at the
top (like the map text). Cell types are one ``imshow`` image, values a second, semi-transparent one
with a colorbar, and policy arrows one ``quiver`` (one arrow per state and greedy action), so that
redrawing even a 100x100 maze costs a handful of artists, not one per cell.

The six learning-curve panels follow the thesis's simulator (Appendix A, fig A.10): reward, steps
and CPU time per episode, each also accumulated over the episodes.
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PatchCollection
from matplotlib.colors import to_rgb
from matplotlib.patches import Patch, Rectangle

from ._validate import check_choice, check_int
from .greedy import tied_best
from .stats import MIN_BAND_RUNS, band, band_label

#: Colour and legend label of each cell type.
CELL_STYLE = {
    ".": ("#f4f4f4", "free"),
    "S": ("#8fc1e8", "start"),
    "#": ("#2b2b2b", "wall"),
    "G": ("#2ca02c", "goal"),
    "g": ("#a6dba0", "sub-goal"),
    "o": ("#ff9f40", "obstacle (penetrative)"),
    "A": ("#d62728", "abyss (terminal)"),
    "C": ("#7a0c0c", "cliff (back to start)"),
    "^": ("#ddd3ee", "slide"),
    ">": ("#ddd3ee", "slide"),
    "v": ("#ddd3ee", "slide"),
    "<": ("#ddd3ee", "slide"),
}

PANEL_TITLES = {
    "reward": "Reward per episode",
    "cum_reward": "Accumulated reward",
    "steps": "Steps per episode",
    "cum_steps": "Accumulated steps",
    "cpu_time": "CPU time per episode [s]",
    "cum_cpu_time": "Accumulated CPU time [s]",
    "updates": "Value updates per episode",
    "cum_updates": "Accumulated value updates",
}
PANELS = ("reward", "cum_reward", "steps", "cum_steps", "cpu_time", "cum_cpu_time")


def _new_axes(figsize):
    import matplotlib.pyplot as plt  # only to make a new figure; never its "current" state

    fig, ax = plt.subplots(figsize=figsize)
    track_unshown(fig)
    return ax


# -- figures a plain script never shows ------------------------------------------------------------
# In a notebook a new figure shows by itself. A plain script shows nothing until it saves the
# figure (fig.savefig) or shows it (plt.show(), with a GUI backend; under a non-interactive one such
# as Agg nothing can appear). So a script that ends with figures rlbook drew for it and never drew
# (neither saved nor shown) gets one note on stderr saying how, instead of nothing at all.
_UNSHOWN = None  # a WeakSet of the figures rlbook made, until each is first drawn


def _plain_script() -> bool:
    """True in ``python script.py``; False in a notebook, IPython, the interactive prompt and under
    pytest (whose tests close or inspect their figures)."""
    import sys

    if hasattr(sys, "ps1") or sys.flags.interactive or "pytest" in sys.modules:
        return False
    ipython = sys.modules.get("IPython")
    return ipython is None or getattr(ipython, "get_ipython", lambda: None)() is None


def track_unshown(fig):
    """Note ``fig`` (a figure rlbook made) as not yet shown; see :func:`unshown_note`."""
    global _UNSHOWN
    if not _plain_script():
        return fig
    import atexit
    import weakref

    if _UNSHOWN is None:
        _UNSHOWN = weakref.WeakSet()
        atexit.register(_note_unshown)
    _UNSHOWN.add(fig)
    fig.canvas.mpl_connect("draw_event", lambda event: _UNSHOWN.discard(event.canvas.figure))
    return fig


def unshown_note() -> str | None:
    """The note a plain script gets at its end for the figures rlbook drew that it never saved or
    showed, or None when there are none."""
    figures = [f for f in (_UNSHOWN or ()) if _open(f)]
    if not figures:
        return None
    import matplotlib

    backend = matplotlib.get_backend()
    n = len(figures)
    which = "1 figure was" if n == 1 else f"{n} figures were"
    if backend.lower() in ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template"):
        how = f"matplotlib's backend {backend!r} cannot open a window, so save it: fig.savefig('curves.png')"
    else:
        how = "save it with fig.savefig('curves.png') or show it with plt.show() (import matplotlib.pyplot as plt)"
    return f"rlbook: {which} drawn but never shown or saved; {how}"


def _open(fig) -> bool:
    import matplotlib.pyplot as plt

    manager = getattr(fig.canvas, "manager", None)
    return manager is None or plt.fignum_exists(manager.num)


def _note_unshown():
    import sys

    note = unshown_note()
    if note:
        print(note, file=sys.stderr)


def _check_world(world):
    if not all(hasattr(world, a) for a in ("cells", "coords", "action_deltas", "terminal")):
        raise TypeError(f"world must be a GridWorld (with cells and coords), got {type(world).__name__}")


def _state_array(name, values, world, *, ndim=1):
    arr = np.asarray(values, dtype=np.float64)
    if arr.shape[:1] != (world.n_states,) or arr.ndim not in ((1,) if ndim == 1 else (1, 2)):
        expected = (
            f"({world.n_states},)" if ndim == 1 else f"({world.n_states},) or ({world.n_states}, {world.n_actions})"
        )
        raise ValueError(f"{name} must have shape {expected}, got {arr.shape}")
    return arr


def cell_image(world) -> np.ndarray:
    """The RGB image (rows, cols, 3) of the map's cell types."""
    lut = {ch: to_rgb(colour) for ch, (colour, _) in CELL_STYLE.items()}
    rows, cols = world.shape
    image = np.zeros((rows, cols, 3))
    for ch, rgb in lut.items():
        image[world.cells == ch] = rgb
    return image


def state_grid(world, values) -> np.ma.MaskedArray:
    """Per-state ``values`` laid out on the map, walls and terminal cells masked (for heatmaps)."""
    v = _state_array("values", values, world)
    grid = np.full(world.shape, np.nan)
    keep = ~np.asarray(world.terminal)
    grid[world.coords[keep, 0], world.coords[keep, 1]] = v[keep]
    return np.ma.masked_invalid(grid)


def greedy_arrows(world, policy):
    """Arrow tails and directions (x, y, u, v) for a policy or the greedy actions of a Q table.

    ``policy`` is an (n_states,) array of actions, or an (n_states, n_actions) Q table whose tied
    maxima all get an arrow. Terminal states and cliff cells get none. Directions are unit length.
    """
    pol = np.asarray(policy)
    if pol.ndim == 1:
        if pol.shape != (world.n_states,):
            raise ValueError(
                f"policy must have shape ({world.n_states},) or ({world.n_states}, {world.n_actions}), got {pol.shape}"
            )
        if not np.issubdtype(pol.dtype, np.integer):
            if not np.all(np.isfinite(pol)) or np.any(pol != np.round(pol)):
                raise ValueError("policy must hold integer actions")
            pol = pol.astype(np.int64)
        if pol.size and (pol.min() < 0 or pol.max() >= world.n_actions):
            raise ValueError(
                f"policy must hold actions in [0, {world.n_actions - 1}], got values in [{pol.min()}, {pol.max()}]"
            )
        mask = np.zeros((world.n_states, world.n_actions), dtype=bool)
        mask[np.arange(world.n_states), pol] = True
    elif pol.shape == (world.n_states, world.n_actions):
        # Ties within rounding error count as ties: a greedy agent would pick either.
        mask = tied_best(pol)
    else:
        raise ValueError(
            f"policy must have shape ({world.n_states},) or ({world.n_states}, {world.n_actions}), got {pol.shape}"
        )
    mask[np.asarray(world.terminal)] = False
    # A cliff cell ('C') sends the agent back to the start: it never stays there to act.
    mask[world.cells[world.coords[:, 0], world.coords[:, 1]] == "C"] = False
    s, a = np.nonzero(mask)
    d = world.action_deltas[a].astype(np.float64)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rc = world.coords[s]
    return rc[:, 1].astype(float), rc[:, 0].astype(float), d[:, 1], d[:, 0]


def maze(
    world,
    ax=None,
    values=None,
    policy=None,
    path=None,
    title=None,
    cmap="viridis",
    *,
    legend=True,
    colorbar=True,
    contours=True,
    arrow_color="black",
    path_color="tab:red",
    vmin=None,
    vmax=None,
    norm=None,
    colorbar_label=None,
):
    """Draw a grid world: cell types, and optionally values, a policy and a trajectory.

    Parameters
    ----------
    world : GridWorld
    ax : matplotlib Axes or None (a new figure)
    values : (n_states,) array, drawn as a heatmap with a colorbar (terminal cells keep their colour)
    policy : (n_states,) int actions, or an (n_states, n_actions) Q table (arrows for all tied
        greedy actions, which the legend then names); terminal states get no arrow
    path : sequence of states, drawn as a line from the first to the last
    title : str
    cmap : colormap of the heatmap
    vmin, vmax, norm : the heatmap's colour scale (``norm``, e.g. ``LogNorm(1e-6, 1)``, in place
        of ``vmin``/``vmax``; with a log norm, values <= 0 are left uncoloured)
    colorbar_label : the colour bar's label (what the values are, with their unit)

    Returns the Axes. The artists are the Axes' usual lists: ``ax.images`` (cell image, heatmap),
    ``ax.collections`` (the policy's ``Quiver``, contour lines), ``ax.lines`` (the path).
    """
    _check_world(world)
    rows, cols = world.shape
    if ax is None:
        scale = 7.0 / max(rows, cols)
        ax = _new_axes(
            (
                max(3.0, cols * scale + (1.8 if values is not None else 0.6)),
                max(2.5, rows * scale + (1.0 if legend else 0.4)),
            )
        )
    extent = (-0.5, cols - 0.5, rows - 0.5, -0.5)
    ax.imshow(cell_image(world), interpolation="nearest", extent=extent, zorder=0)
    show_letters = set("S^>v<")
    if values is not None:
        im = ax.imshow(
            state_grid(world, values),
            cmap=cmap,
            interpolation="nearest",
            extent=extent,
            vmin=vmin,
            vmax=vmax,
            norm=norm,
            zorder=1,
        )
        if colorbar:
            bar = ax.figure.colorbar(im, ax=ax, fraction=0.046, pad=0.03)
            if colorbar_label is not None:
                bar.set_label(colorbar_label)
        # Obstacles and cliffs are covered by the heatmap: outline them (one artist for all).
        for ch in "oC":
            rc = np.argwhere(world.cells == ch)
            if rc.size:
                boxes = [Rectangle((c - 0.42, r - 0.42), 0.84, 0.84) for r, c in rc]
                ax.add_collection(
                    PatchCollection(boxes, facecolors="none", edgecolors=CELL_STYLE[ch][0], linewidths=1.5, zorder=2)
                )
    if contours and getattr(world, "heights", None) is not None:
        ax.contour(
            np.arange(cols), np.arange(rows), world.heights, colors="black", alpha=0.35, linewidths=0.6, zorder=2
        )
    letters = np.isin(world.cells, list(show_letters))
    fontsize = max(5.0, min(12.0, 140.0 / max(rows, cols)))
    for r, c in np.argwhere(letters):
        ax.text(
            c,
            r,
            world.cells[r, c],
            ha="center",
            va="center",
            fontsize=fontsize,
            fontweight="bold",
            color="#1f3b57",
            zorder=4,
        )
    tied = False
    if policy is not None:
        x, y, u, v = greedy_arrows(world, policy)
        tied = len(x) > len(set(zip(x.tolist(), y.tolist())))  # a cell with two arrows or more
        ax.quiver(
            x,
            y,
            u,
            v,
            angles="xy",
            scale_units="xy",
            scale=2.4,
            pivot="tail",
            color=arrow_color,
            width=0.004 * 10 / max(10, min(rows, cols)) ** 0.5,
            headwidth=4,
            headlength=4,
            headaxislength=3.5,
            zorder=3,
        )
    if path is not None:
        states = np.asarray(path, dtype=np.int64).ravel()
        if states.size and (states.min() < 0 or states.max() >= world.n_states):
            raise ValueError(f"path must hold states in [0, {world.n_states - 1}]")
        rc = world.coords[states]
        ax.plot(rc[:, 1], rc[:, 0], "-", color=path_color, linewidth=2.0, alpha=0.85, zorder=5)
        if states.size:
            ax.plot(rc[[0, -1], 1], rc[[0, -1], 0], "o", color=path_color, markersize=5, zorder=5)
    if legend:
        present = [ch for ch in CELL_STYLE if ch != "." and np.any(world.cells == ch)]
        handles, seen = [], set()
        for ch in present:
            colour, label = CELL_STYLE[ch]
            if label not in seen:
                seen.add(label)
                handles.append(Patch(facecolor=colour, edgecolor="#888888", label=label))
        if tied:
            from matplotlib.lines import Line2D

            handles.append(
                Line2D([], [], linestyle="none", marker="$\\leftarrow\\!\\uparrow$", markersize=13,
                       color=arrow_color, label="several arrows: tied greedy actions")
            )  # fmt: skip
        if handles:
            ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, -0.01),
                ncol=min(4, len(handles)),
                frameon=False,
                fontsize="small",
                handlelength=1.2,
                columnspacing=1.0,
            )
    ax.set_xlim(-0.5, cols - 0.5)
    ax.set_ylim(rows - 0.5, -0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    if title is not None:
        ax.set_title(title)
    return ax


def _compact(value, _pos=None) -> str:
    """A colour bar's tick label in at most 8 characters, whatever the range: 0.05, 12.5, 1234,
    1.2e+06 (so a redraw with new values never needs wider labels than the first draw made room for)."""
    a = abs(value)
    if a == 0:
        text = "0"
    elif a >= 1e4 or a < 1e-2:
        text = f"{value:.1e}"
    elif a >= 100:
        text = f"{value:.0f}"
    else:
        text = f"{value:.3g}"
    return text.replace("-", "\u2212")


def steady_colorbar(bar, sample="\u22128.8e+08"):
    """Keep a vertical colour bar's layout fixed across redraws of its values.

    Its tick labels get at most the width of ``sample`` (:func:`_compact`), and its label sits at a
    fixed distance right of the bar, beyond the widest such tick label, instead of beside the tick
    labels of the moment. So a figure laid out once (a live panel freezes its layout at the first
    draw) never has the label run into the plot on its right when new values widen the ticks.
    Returns the colour bar."""
    from matplotlib.textpath import TextToPath
    from matplotlib.ticker import FuncFormatter
    from matplotlib.transforms import ScaledTranslation

    axis = bar.ax.yaxis
    axis.set_major_formatter(FuncFormatter(_compact))
    ticks = axis.get_major_ticks()
    prop = ticks[0].label1.get_fontproperties() if ticks else None
    width = TextToPath().get_text_width_height_descent(sample, prop, ismath=False)[0] if prop else 40.0
    tick = ticks[0] if ticks else None
    gap = (tick.get_tick_padding() + tick.get_pad() if tick is not None else 7.0) + width + 3.0  # points
    figure = bar.ax.figure
    axis.set_label_coords(1.0, 0.5, transform=bar.ax.transAxes + ScaledTranslation(gap / 72, 0, figure.dpi_scale_trans))
    return bar


def value_heatmap(world, V, ax=None, **options):
    """A maze with the state values ``V`` (n_states,) as a heatmap; see :func:`maze`."""
    return maze(world, ax=ax, values=V, **options)


def policy_arrows(world, policy, ax=None, **options):
    """A maze with a policy (actions, or a Q table's greedy actions) as arrows; see :func:`maze`."""
    return maze(world, ax=ax, policy=policy, **options)


def trajectory(world, states, ax=None, **options):
    """A maze with the visited ``states`` of an episode as a line; see :func:`maze`."""
    return maze(world, ax=ax, path=states, **options)


# -- learning curves ----------------------------------------------------------------------------

#: The y-axis label of each learning-curve panel, with its unit.
PANEL_YLABELS = {
    "reward": "reward per episode",
    "cum_reward": "total reward so far",
    "steps": "steps per episode",
    "cum_steps": "total steps so far",
    "cpu_time": "CPU time per episode [s]",
    "cum_cpu_time": "total CPU time so far [s]",
    "updates": "value updates per episode",
    "cum_updates": "total value updates so far",
}

#: Below this mean CPU time per episode (seconds) a CPU panel shows timer noise, not cost.
CPU_NOISE = 1e-4

_CPU_STAND_IN = {"cpu_time": "updates", "cum_cpu_time": "cum_updates"}


def _has(curve, key):
    return key in curve if isinstance(curve, dict) else hasattr(curve, key)


def _field(curve, key, name):
    if isinstance(curve, dict):
        if key not in curve:
            raise ValueError(f"curves[{name!r}] has no {key!r}; it has {sorted(curve)}")
        value = curve[key]
    elif hasattr(curve, key):
        value = getattr(curve, key)
    else:
        raise ValueError(f"curves[{name!r}] must be a dict or a result with {key!r}, got {type(curve).__name__}")
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] == 0:
        raise ValueError(f"curves[{name!r}][{key!r}] must have shape (runs, episodes), got {arr.shape}")
    return arr


def _moving_average(data, window):
    """Trailing mean over ``window`` episodes (fewer at the start), same length as the input."""
    if window <= 1:
        return data
    c = np.cumsum(data, axis=-1)
    out = c.copy()
    out[..., window:] = c[..., window:] - c[..., :-window]
    counts = np.minimum(np.arange(1, data.shape[-1] + 1), window)
    return out / counts


def _cpu_stand_ins(curves, panels, cpu_noise):
    """Which CPU panels to replace by the update count: ``{cpu panel: (stand-in, seconds)}``.

    A CPU panel is replaced when the mean CPU time per episode over all curves is below
    ``cpu_noise`` (the timer's noise, not the cost of the work) and every curve records
    ``updates``, the deterministic cost measure. A panel whose stand-in is already shown stays.
    """
    cpu_panels = [p for p in panels if p in _CPU_STAND_IN]
    if cpu_noise is None or not cpu_panels or not all(_has(c, "updates") for c in curves.values()):
        return {}
    seconds = float(np.mean([_field(c, "cpu_time", n).mean() for n, c in curves.items()]))
    if not seconds < cpu_noise:
        return {}
    return {p: (_CPU_STAND_IN[p], seconds) for p in cpu_panels if _CPU_STAND_IN[p] not in panels}


def _auto_title(curves, spread):
    runs = {_runs(c, n) for n, c in curves.items()}
    if runs == {1}:
        return "Learning curves: one run"
    fewest = min(runs)
    what = f"mean of {fewest} runs" if len(runs) == 1 else "mean over the runs"
    if spread is not None and fewest < MIN_BAND_RUNS:
        what += f" ({band_label(fewest)})"
    elif spread is not None:
        kind = {
            "ci": "95 % interval of the mean",
            "std": "\u00b1 1 standard deviation",
            "sem": "\u00b1 1 standard error",
        }
        what += f" (band: {kind[spread]})"
    return f"Learning curves: {what}"


def _runs(curve, name):
    for key in ("reward", "steps", "updates", "cpu_time"):
        if _has(curve, key):
            return _field(curve, key, name).shape[0]
    return 1


def _mark_clip(ax, drawn, limits):
    """Set the panel's y limits; say in the panel how much of the curves they cut off."""
    low, high = limits
    ax.set_ylim(low, high)
    low, high = ax.get_ylim()
    notes = []
    for side, outside, edge, word in (
        ("low", lambda y: y < low, low, "below"),
        ("high", lambda y: y > high, high, "above"),
    ):
        hits = [(x[outside(y)], y[outside(y)], colour) for x, y, colour in drawn]
        n = sum(len(xs) for xs, _, _ in hits)
        if n == 0:
            continue
        for xs, _, colour in hits:
            if len(xs):
                ax.scatter(
                    xs,
                    np.full(len(xs), edge),
                    marker="v" if side == "low" else "^",
                    s=14,
                    color=colour,
                    clip_on=False,
                    zorder=5,
                )
        extreme = (
            min(y.min() for _, y, _ in hits if len(y)) if side == "low" else max(y.max() for _, y, _ in hits if len(y))
        )
        notes.append(f"clipped at {edge:g}: {n} point{'s' if n > 1 else ''} {word} (extreme {extreme:,.0f})")
    if notes:
        ax.text(
            0.98,
            0.03,
            "\n".join(notes),
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize="x-small",
            color="#444444",
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=1.5),
        )
    return notes


def learning_curves(
    curves,
    axes=None,
    panels=PANELS,
    spread="ci",
    smooth=1,
    title=None,
    colors=None,
    *,
    log=(),
    styles=None,
    ncols=2,
    figsize=None,
    ylim=None,
    cpu_noise=CPU_NOISE,
):
    """The thesis's six result graphs: per-episode and accumulated reward, steps and CPU time.

    Parameters
    ----------
    curves : dict name -> dict (or result object) with arrays "reward", "steps", "cpu_time"
        (and any other per-episode record), each of shape (runs, episodes) or (episodes,).
    axes : sequence of Axes (at least one per panel) or None (a new figure, ``ncols`` panels a row)
    panels : which panels, in order: "reward", "steps", "cpu_time", "updates", each optionally
        prefixed "cum_" for the accumulated version
    spread : "ci" (the 95 % t interval of the mean over the runs, ``rl.stats.band``), "std" (mean
        +- one standard deviation over runs), "sem" (+- one standard error) or None. With fewer
        than ``rl.stats.MIN_BAND_RUNS`` runs no band is drawn, and the title says why
    smooth : trailing moving-average window over episodes for the per-episode panels (the legend
        says so when it is above 1)
    title : the figure's title; by default (on a new figure) it says what the line and band are
    colors : one colour per curve (default: matplotlib's colour cycle)
    log : the panels (of ``panels``) drawn with a logarithmic y axis; one whose data include 0
        gets a symmetric-log axis (linear below 1 for counts), so that the zeros stay visible
    styles : dict name -> line properties for that curve (e.g. ``{"x": {"linestyle": "--"}}``),
        applied on top of its colour
    ncols, figsize : layout of a new figure (default size: 5.2 x 2.7 inches a panel)
    ylim : dict panel -> (low, high) y limits (``None`` for a free end). A panel whose curves
        these limits cut off says so: a note with the count and the extreme value, and a
        triangle on the edge for each clipped point.
    cpu_noise : seconds. CPU panels whose mean CPU time per episode is below this show timer
        noise rather than cost (a compiled episode takes microseconds); they are replaced by the
        value-update panels, the deterministic cost measure, when every curve records
        "updates" (the panel's title says so). ``None`` always draws CPU time.

    The line is the mean over runs in each episode; accumulated panels take the cumulative sum
    along the episodes of each run first and then average. Every panel has a y label with its
    unit. Returns the Figure: a notebook shows it by itself; a script saves it with
    ``fig.savefig("curves.png")`` or shows it with ``plt.show()`` (a GUI backend; under Agg nothing
    can be shown, and a script that neither saves nor shows the figure gets a note on stderr).
    """
    if not hasattr(curves, "items") or len(curves) == 0:
        raise ValueError("curves must be a non-empty dict name -> record of arrays")
    panels = tuple(panels)
    if not panels:
        raise ValueError("panels must name at least one panel")
    for p in panels:
        check_choice("panels", p, tuple(PANEL_TITLES))
    log = (log,) if isinstance(log, str) else tuple(log)
    for p in log:
        check_choice("log", p, panels)
    if spread is not None:
        check_choice("spread", spread, ("ci", "std", "sem"))
    smooth = check_int("smooth", smooth, 1)
    ncols = check_int("ncols", ncols, 1)
    styles = {} if styles is None else dict(styles)
    ylim = {} if ylim is None else dict(ylim)
    for p in ylim:
        check_choice("ylim", p, panels)
    stand_ins = _cpu_stand_ins(curves, panels, cpu_noise)
    if axes is None:
        import matplotlib.pyplot as plt

        ncols = min(ncols, len(panels))
        nrows = -(-len(panels) // ncols)
        if figsize is None:
            figsize = (5.2 * ncols, 2.7 * nrows + 0.8)
        fig, grid = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False, layout="constrained")
        track_unshown(fig)
        axes = list(grid.ravel())
        for extra in axes[len(panels) :]:
            extra.set_visible(False)
        own_figure = True
    else:
        axes = list(np.ravel(np.asarray(axes, dtype=object)))
        if len(axes) < len(panels):
            raise ValueError(f"axes must hold at least {len(panels)} Axes (one per panel), got {len(axes)}")
        fig = axes[0].figure
        own_figure = False
    if colors is None:
        import matplotlib as mpl

        cycle = mpl.rcParams["axes.prop_cycle"].by_key().get("color", ["C0"])
        colors = [cycle[i % len(cycle)] for i in range(len(curves))]
    shown = [stand_ins[p][0] if p in stand_ins else p for p in panels]
    drawn = {i: [] for i in range(len(panels))}  # per panel: (x, mean, colour) of every curve
    handles = []
    for i, (name, curve) in enumerate(curves.items()):
        color = colors[i % len(colors)]
        for j, (ax, panel) in enumerate(zip(axes, shown)):
            key = panel[4:] if panel.startswith("cum_") else panel
            data = _field(curve, key, name)
            if panel.startswith("cum_"):
                data = np.cumsum(data, axis=1)
            else:
                data = _moving_average(data, smooth)
            x = np.arange(1, data.shape[1] + 1)
            mean = data.mean(axis=0)
            (line,) = ax.plot(x, mean, **({"color": color, "linewidth": 1.4} | styles.get(name, {})), label=str(name))
            low = high = mean
            if spread is not None and data.shape[0] >= MIN_BAND_RUNS:
                if spread == "ci":
                    _, low, high = band(data)
                else:
                    width = data.std(axis=0) / (np.sqrt(data.shape[0]) if spread == "sem" else 1.0)
                    low, high = mean - width, mean + width
                ax.fill_between(x, low, high, color=color, alpha=0.2, linewidth=0)
            drawn[j].append((x, mean, line.get_color(), float(np.min(low)), float(np.max(high))))
        handles.append(line)
    for j, (ax, panel, shown_as) in enumerate(zip(axes, panels, shown)):
        if panel in stand_ins:
            seconds = stand_ins[panel][1]
            ax.set_title(
                f"{PANEL_TITLES[shown_as]}\n(in place of CPU time: "
                f"{seconds * 1e6:.0f} \u00b5s an episode is timer noise)",
                fontsize="medium",
            )
        else:
            ax.set_title(PANEL_TITLES[panel], fontsize="medium")
        ax.set_xlabel("episode")
        ax.set_ylabel(PANEL_YLABELS[shown_as])
        ax.grid(True, alpha=0.3)
        if panel in log:
            lowest = min(d[3] for d in drawn[j])
            if lowest > 0:
                ax.set_yscale("log")
            else:
                key = shown_as[4:] if shown_as.startswith("cum_") else shown_as
                positive = [y[y > 0] for _, y, _, _, _ in drawn[j]]
                smallest = min((float(p.min()) for p in positive if p.size), default=1.0)
                ax.set_yscale("symlog", linthresh=1.0 if key in ("steps", "updates") else min(1.0, smallest))
        if panel in ylim:
            _mark_clip(ax, [(x, y, c) for x, y, c, _, _ in drawn[j]], ylim[panel])
    labels = [h.get_label() for h in handles]
    ncol = min(len(handles), max(5, 2 * ncols))  # one legend row under a wide figure
    legend_title = None
    if smooth > 1 and any(not p.startswith("cum_") for p in shown):
        legend_title = f"per-episode panels: trailing mean over {smooth} episodes"
    if own_figure:
        fig.legend(handles, labels, loc="outside lower center", ncol=ncol, frameon=False, title=legend_title)
    else:
        fig.legend(handles, labels, loc="lower center", ncol=ncol, frameon=False, title=legend_title)
    if title is None and own_figure:
        title = _auto_title(curves, spread)
    elif spread is not None:
        fewest = min(_runs(c, n) for n, c in curves.items())
        if 1 < fewest < MIN_BAND_RUNS:  # a given title cannot say it: the first panel does
            axes[0].text(0.01, 0.99, band_label(fewest), transform=axes[0].transAxes, ha="left", va="top",
                         fontsize="x-small", color="0.3")  # fmt: skip
    if title:
        fig.suptitle(title)
    return fig


def credit_assignment(weights, ax=None, title=None, xlabel="n (steps back)", ylabel="credit"):
    """Credit-assignment curves: for each name, weights over n = 1, 2, ... steps back.

    ``weights`` maps a label (e.g. "lambda=0.9") to a 1-D array (thesis figs 6.1 and 6.4).
    Returns the Axes.
    """
    if not hasattr(weights, "items") or len(weights) == 0:
        raise ValueError("weights must be a non-empty dict label -> 1-D array")
    if ax is None:
        ax = _new_axes((6.0, 3.5))
    for label, w in weights.items():
        w = np.asarray(w, dtype=np.float64)
        if w.ndim != 1:
            raise ValueError(f"weights[{label!r}] must be 1-D, got shape {w.shape}")
        ax.plot(np.arange(1, w.size + 1), w, marker=".", label=str(label))
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    if title is not None:
        ax.set_title(title)
    return ax
