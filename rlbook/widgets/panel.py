"""The panel framework: a row of sliders, a figure that follows them, and a status line.

A ``LivePanel`` is a row of ipywidgets sliders, a figure and a status line. On every slider change
it calls ``compute(**values)`` (the library does the work) and then redraws, and it keeps the time
each took in ``panel.timings``. ``draw(fig, data)`` builds the figure once and may return a
``refresh(data)`` function that updates its artists in place (new image data, arrow directions,
line data); the layout is computed on the first draw only, since matplotlib's constrained layout
alone costs more than the 150 ms a redraw may take. The figure lives in an ipympl canvas when
ipympl is installed; otherwise an Output widget shows a fresh inline PNG each time.

Three promises every panel keeps (checked by ``tests/test_widgets.py`` and the browser test):

* **A static picture.** Displayed, a panel also stores a PNG of its current figure and a one-line
  text in the same output, so a reader without a kernel (a static viewer, a notebook opened
  before it is run) sees the figure and not ``VBox(children=...``. A live front end shows the
  widget instead.
* **Errors are shown, never swallowed.** An exception in ``compute`` or ``draw`` is caught and
  shown in the panel's status line with its type and message; the last good figure stays.
* **No stale work.** Sliders report a new value when released or moved by a key, not on every
  pixel of a drag (``continuous_update=False``), so a drag never queues recomputes.

The chapters' panels are built from these pieces in ``ch1.py``, ``ch2.py``, ...
"""

from __future__ import annotations

import base64
import functools
import html
import io
import math
import time

import numpy as np
from matplotlib.figure import Figure

from ..stats import MIN_BAND_RUNS

__all__ = ["LivePanel"]

#: The widest a panel's figure is drawn, in inches (at matplotlib's 100 dpi, 700 px): it fits the
#: notebook column of JupyterLab beside the file browser. A wider ``figsize`` is drawn this wide,
#: its text a little smaller (at most by FONT_FLOOR) so that the same layout fits.
MAX_WIDTH = 7.0
FONT_FLOOR = 0.8


def fit_width(figsize) -> tuple:
    """``(figsize, font_scale)``: ``figsize`` at most ``MAX_WIDTH`` wide (the height kept) and the
    factor for its text sizes."""
    width, height = figsize
    if width <= MAX_WIDTH:
        return (width, height), 1.0
    return (MAX_WIDTH, height), max(FONT_FLOOR, MAX_WIDTH / width)


class LivePanel:
    """Sliders + figure + status line; ``update()`` recomputes and redraws with the current values."""

    def __init__(self, controls: dict, compute, draw, *, figsize=(8.6, 3.6), status=None, title=None):
        import ipywidgets as w

        self.controls = dict(controls)
        self.compute, self.draw, self.status_of = compute, draw, status
        figsize, self.font_scale = fit_width(figsize)
        self.figure = Figure(figsize=figsize, layout="constrained")
        self.view, self._show = _figure_view(self.figure)
        self.status = w.HTML()
        self.timings = {"compute": float("nan"), "draw": float("nan")}
        self.data = None
        self.error = None  # the message of the last failed update, shown in the status line
        self.title = title
        self._refresh = None
        self._quiet = False  # set while update() moves sliders itself, so each move redraws once
        for control in self.controls.values():
            control.observe(lambda change: None if self._quiet else self._safe_update(), names="value")
        header = [w.HTML(f"<b>{title}</b>")] if title else []
        self.widget = w.VBox(header + [w.HBox(list(self.controls.values())), self.view, self.status])
        self.update()

    def _safe_update(self):
        """A slider moved: update, and show any error in the panel (ipywidgets would only log it)."""
        try:
            self.update()
        except Exception as error:  # noqa: BLE001 - shown to the student, not swallowed
            self.error = f"{type(error).__name__}: {error}"
            self.status.value = f'<span style="color:#b00020"><b>Error</b> {html.escape(self.error)}</span>'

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
            with _font_scale(self.font_scale):
                self._refresh = self.draw(self.figure, self.data)
                if self.font_scale != 1.0:
                    _fix_tick_sizes(self.figure)
                if self._refresh is not None:
                    self.figure.canvas.draw()  # lay out once, then freeze the layout for in-place updates
                    self.figure.set_layout_engine("none")
        self._show()
        t2 = time.perf_counter()
        self.timings = {"compute": t1 - t0, "draw": t2 - t1}
        self.error = None
        if self.status_of is not None:
            self.status.value = self.status_of(self.data)
        return self.data

    def png(self) -> bytes:
        """The figure as it stands, as PNG bytes (the panel's static picture)."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        buffer = io.BytesIO()
        canvas = self.figure.canvas
        try:
            FigureCanvasAgg(self.figure).print_png(buffer)
        finally:
            # A new canvas takes the figure over; give it back, or the ipympl view is cut off from it.
            self.figure.set_canvas(canvas)
        return buffer.getvalue()

    def _repr_mimebundle_(self, include=None, exclude=None):
        # The widget for a live front end; a PNG and a line of text for everything else. JupyterLab
        # renders a widget view only in a trusted notebook (its renderer is "unsafe"): a notebook
        # opened before it is run, as from a fresh clone, shows the PNG. A trusted one, nbconvert's
        # HTML and nbviewer rebuild the widgets from the notebook's saved widget state instead, so
        # the canvas's own model carries the same picture (_embed_picture).
        png = self.png()
        _embed_picture(self.view, self.figure, png)
        bundle = self.widget._repr_mimebundle_(include=include, exclude=exclude) or {}
        if isinstance(bundle, tuple):
            bundle = bundle[0]
        values = ", ".join(f"{k} = {v:g}" if isinstance(v, float) else f"{k} = {v}" for k, v in self.values().items())
        bundle = dict(bundle)
        bundle["text/plain"] = (
            f"[live panel{': ' + self.title if self.title else ''} ({values}); run the cell to move the sliders]"
        )
        bundle["image/png"] = base64.b64encode(png).decode("ascii")
        return bundle


def _font_scale(scale):
    """Text sizes times ``scale`` while a figure is built (``rcParams["font.size"]``, which the
    relative sizes "small", "medium" ... follow)."""
    import contextlib

    import matplotlib as mpl

    if scale == 1.0:
        return contextlib.nullcontext()
    return mpl.rc_context({"font.size": mpl.rcParams["font.size"] * scale})


def _fix_tick_sizes(figure):
    """Give every axis its tick-label size of now (the scaled one, or the size its draw chose):
    ticks made later (a redraw that needs more of them) would otherwise take the size of then."""
    for ax in figure.axes:
        for axis in (ax.xaxis, ax.yaxis):
            ticks = axis.get_major_ticks()  # made now, inside the scaled sizes
            if ticks:
                axis.set_tick_params(which="both", labelsize=ticks[0].label1.get_fontsize())


def _embed_picture(view, figure, png):
    """Store ``png`` as the picture of an ipympl canvas's saved state (``_data_url``, ``_size``).

    A front end that restores a canvas from saved state (no kernel behind it) draws ``_data_url``
    at ``_size``; without them the canvas stays blank, 0x0. ipympl's own embedding writes a URL
    without its "data:" prefix (see ``_figure_view``), so the panels turn its syncing off and this
    sends one correct URL when the panel is displayed, the figure of the panel's current values.
    A live front end ignores it: it asks the kernel for a fresh image when its view starts.
    """
    if not hasattr(view, "syncing_data_url"):
        return  # the Output-widget fallback: its stored output is an inline PNG already
    ratio = getattr(view, "device_pixel_ratio", 1) or 1
    syncing = view.syncing_data_url
    view.syncing_data_url = True  # let this one value reach the front end (and the saved state)
    try:
        view._data_url = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
    finally:
        view.syncing_data_url = syncing
    view._size = (figure.get_figwidth() * figure.dpi / ratio, figure.get_figheight() * figure.dpi / ratio)


# -- the bands of the learning curves ----------------------------------------------------------------
# Every panel's band is the 95 % t interval of the mean over the runs, the numbers of
# ``rl.stats.band``: mean -/+ t(0.975, runs - 1) SD(ddof = 1) / sqrt(runs). From fewer than
# ``rl.stats.MIN_BAND_RUNS`` runs no band is drawn and the label (``rl.stats.band_label``) says why.
BAND_CONFIDENCE = 0.95


@functools.cache
def _half_width_factor(runs: int) -> float:
    """t(0.975, runs - 1) / sqrt(runs): the 95 % half-width per unit SD. scipy's ``t.ppf`` is
    computed once per number of runs (once per panel), not on every redraw."""
    from scipy import stats

    return float(stats.t.ppf(0.5 + BAND_CONFIDENCE / 2.0, runs - 1)) / math.sqrt(runs)


def _mean_band(values):
    """``(mean, low, high)`` over the runs of ``values`` (runs, points): the mean per point and its
    95 % t interval, as ``rl.stats.band`` gives them; ``low`` and ``high`` are None (no band) with
    fewer than ``MIN_BAND_RUNS`` runs."""
    x = np.asarray(values, dtype=np.float64)
    mean = x.mean(axis=0)
    if x.shape[0] < MIN_BAND_RUNS:
        return mean, None, None
    half = _half_width_factor(x.shape[0]) * x.std(axis=0, ddof=1)
    return mean, mean - half, mean + half


def _fill_band(ax, x, low, high, old=None, **style):
    """Replace the band ``old`` (a ``fill_between`` collection, or None) by the one between ``low``
    and ``high``; None where there is no band (too few runs), so it disappears and comes back as
    the runs cross ``MIN_BAND_RUNS``."""
    if old is not None:
        old.remove()
    if low is None:
        return None
    return ax.fill_between(x, low, high, **({"lw": 0} | style))


def _interval_text(values, fmt=",.0f") -> str:
    """The mean of ``values`` (one number per run) and, from ``MIN_BAND_RUNS`` runs on, its 95 % t
    interval: "1,234 (95 % interval 1,100 to 1,368)"."""
    x = np.asarray(values, dtype=np.float64)
    mean = float(x.mean())
    if x.size < MIN_BAND_RUNS:
        return f"{mean:{fmt}}"
    half = _half_width_factor(x.size) * float(x.std(ddof=1))
    return f"{mean:{fmt}} (95 % interval {mean - half:{fmt}} to {mean + half:{fmt}})"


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
        return cls(
            value=value,
            base=10,
            min=lo,
            max=hi,
            step=step,
            description=description,
            style=style,
            readout_format=".0e",
            **({"continuous_update": False} | extra),
        )
    return cls(
        value=value,
        min=lo,
        max=hi,
        step=step,
        description=description,
        style=style,
        **({"continuous_update": False} | extra),
    )
