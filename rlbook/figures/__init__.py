r"""One recipe per thesis figure, registered by its number: what ``rlbook figure 2.5`` and the
chapters draw.

What lives where:

* here, the framework: the registry (:func:`recipe` registers a function under a thesis figure
  number, :func:`figure` draws one by number, :func:`listing` lists them) and two drawing helpers
  the recipes share (:func:`new_figure`, :func:`colours`);
* ``replication.py``, the findings framework: a chapter registers, per figure, the experiment behind
  it and a function that turns its data into findings with verdicts; the chapters' verdict tables
  and ``rlbook figures --all``'s REPORT.md both come from it;
* ``ch2.py`` (chapter 2, thesis pp.7-21), and later ``ch3.py``, ``ch4.py``, ...: the recipes of
  one chapter and the experiments behind them.

Only recipes and experiments live in this package. What they are built from lives in its layer
below: MDPs in ``rlbook.worlds`` (e.g. ``examples.random_walk``), solvers in ``rlbook.dp`` (e.g.
``dp.exact_values``), searches and state orders in ``rlbook.worlds.graph``, plots in
``rlbook.plot``.

A recipe is a plain function named after its figure (``fig_2_5``) that returns a matplotlib
Figure. The data behind it comes from a companion function (``residual_experiment``, ...) that
returns plain numbers and arrays, so that a chapter can print the deterministic numbers and tests
can check them. Pass the data to the recipe to draw it without computing it twice::

    exp = rl.figures.residual_experiment()        # figs 2.5-2.6: seconds at most
    rl.figures.fig_2_5(exp); rl.figures.fig_2_6(exp)
    rl.figures.figure("2.5")                      # what ``rlbook figure 2.5`` draws

A chapter module registers a recipe with::

    @recipe("2.5")
    def fig_2_5(experiment=None, **kwargs): ...

Every public name of a chapter module is also a name of this package (``rl.figures.fig_2_5``).
"""

from __future__ import annotations

import numpy as np

# Primitives that lived here before moving down to their layer: still importable as figures.X.
from ..dp import exact_values
from ..worlds.examples import random_walk
from ..worlds.graph import goal_first_order, reorder_states

FIGURES: dict = {}
"""Thesis figure number (a string such as ``"2.5"``) -> its recipe."""


def recipe(number):
    """Decorator: register the decorated function as the recipe of thesis figure ``number``.

    (Named ``recipe``, not ``figure``, because ``figure("2.5")`` draws figure 2.5.)
    """
    key = str(number)

    def register(function):
        if key in FIGURES:
            raise ValueError(f"figure {key} already has a recipe, {FIGURES[key].__qualname__}")
        FIGURES[key] = function
        return function

    return register


def _thesis_order(number):
    parts = str(number).split(".")
    return (0, *map(int, parts)) if all(p.isdigit() for p in parts) else (1, str(number))


def listing() -> dict:
    """``{number: the first paragraph of its recipe's docstring, on one line}``, in thesis order."""
    out = {}
    for key in sorted(FIGURES, key=_thesis_order):
        paragraph = (FIGURES[key].__doc__ or "").strip().split("\n\n")[0]
        out[key] = " ".join(paragraph.split())
    return out


def figure(number, **kwargs):
    """Draw a thesis figure by its number, e.g. ``figure("2.5")``; ``kwargs`` go to the recipe."""
    key = str(number)
    if key not in FIGURES:
        raise ValueError(
            f"number must be one of the figures {', '.join(sorted(FIGURES, key=_thesis_order))}, got {number!r}"
        )
    return FIGURES[key](**kwargs)


def new_figure(nrows=1, ncols=1, figsize=None, **kwargs):
    """``plt.subplots`` with constrained layout: a new pyplot figure, so the notebook shows it."""
    import matplotlib.pyplot as plt

    return plt.subplots(nrows, ncols, figsize=figsize, layout="constrained", **kwargs)


def colours(n):
    """``n`` colours along viridis (one per agent of a figure)."""
    import matplotlib as mpl

    return [mpl.colormaps["viridis"](x) for x in np.linspace(0.0, 0.9, n)]


__all__ = [
    "FIGURES",
    "recipe",
    "figure",
    "listing",
    "new_figure",
    "colours",
    "exact_values",
    "random_walk",
    "goal_first_order",
    "reorder_states",
]

# Findings and verdicts (replication.py): what the chapters' tables and the replication report share.
from .replication import (  # noqa: E402
    BY_FIGURE,
    STUDIES,
    Compared,
    Exact,
    Finding,
    by_rule,
    compared,
    evaluate,
    expected_figures,
    findings,
    judge,
    no,
    not_shown,
    partly,
    verdicts,
    write_report,
    yes,
)

__all__ += [
    "BY_FIGURE",
    "STUDIES",
    "Compared",
    "Exact",
    "Finding",
    "by_rule",
    "compared",
    "not_shown",
    "evaluate",
    "expected_figures",
    "findings",
    "judge",
    "no",
    "partly",
    "verdicts",
    "write_report",
    "yes",
]

# The chapters, imported after the framework above (they register their recipes with it): every
# module chN.py of this package, its public names (its __all__) becoming names of the package.
from .._chapters import import_chapters  # noqa: E402

__all__ += import_chapters(__name__, __path__, globals())
