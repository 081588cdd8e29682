"""Live slider panels for the chapters: move gamma, alpha, epsilon or the residual and the plot follows.

What lives where:

* ``panel.py``: the framework, ``LivePanel`` (sliders + figure + status line, recompute then
  redraw in place), the figure view (an ipympl canvas, or inline PNGs without ipympl) and the
  slider factory;
* ``simulator/``: ``Simulator``, the course's simulator app (thesis appendix A; its appendix
  notebook is ``chapters/A-simulator.ipynb``);
* ``ch1.py``, ``ch2.py``, ...: one module of panels per chapter, each a ``*_compute`` that asks the
  library (or the chapter's figure recipes) for the numbers, a ``*_draw`` and a ``*_panel``.

Every public name of those modules is a name of this package (``rl.widgets.dp_panel``). The
latency benchmarks of the panels live outside the package, in ``benchmarks/sliders.py``.

Chapters display panels in cells tagged ``nbval-ignore-output``: widget views are not
reproducible, while the numbers a chapter teaches are printed by ordinary cells.
"""

from .._chapters import import_chapters
from .panel import LivePanel, _figure_view, _slider
from .simulator import Simulator

__all__ = ["LivePanel", "Simulator", *import_chapters(__name__, __path__, globals())]

# Appendix B's panel: its module name is a letter, which import_chapters (numbered chapters) skips.
from . import chB  # noqa: E402

__all__ += [_n for _n in chB.__all__ if _n != "SLIDER_BENCHMARKS"]
globals().update({_n: getattr(chB, _n) for _n in chB.__all__ if _n != "SLIDER_BENCHMARKS"})
