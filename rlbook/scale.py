"""How big a chapter's experiments are: full size where numba compiles the kernels, lighter where
only the reference backend runs (a Python with no numba, such as one in a browser).

A chapter sizes its heavy experiments with :func:`sized`::

    runs = rl.sized(20, light=3)        # 20 runs with numba, 3 on the reference backend alone

``RLBOOK_LIGHT=1`` forces the light sizes (tests use it to try a chapter the way a numba-less
Python would run it); ``RLBOOK_LIGHT=0`` forces the full sizes even without numba.

Without numba rlbook says so once per process: the first time ``backend="auto"`` falls back to the
reference, or ``sized`` picks a light size because numba is missing, it issues one
:class:`ReferenceBackendWarning` (later calls are silent, whatever the warning filters). Silence
it with ``warnings.filterwarnings("ignore", category=rl.ReferenceBackendWarning)``.
"""

from __future__ import annotations

import os
import sys
import warnings
from functools import lru_cache

NO_NUMBA_MESSAGE = (
    "numba is not installed in this Python, so rlbook runs on its reference backend (plain Python: "
    "the same numbers, only slower) and the chapters use their lighter sizes (rl.sized). "
    "Install numba (pip install numba) for the full speed and sizes."
)


class ReferenceBackendWarning(UserWarning):
    """numba is missing, so rlbook runs everything on the reference backend (issued once per process)."""


_noted = False


@lru_cache(maxsize=1)
def numba_available() -> bool:
    """True when numba imports (checked once per process)."""
    # Intel's SVML (numba uses it when icc-rt is installed) computes exp differently from the C
    # library that the reference's math.exp calls: Boltzmann's draws would differ in the last bit.
    os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
    try:
        import numba  # noqa: F401
    except Exception:  # ImportError, or a broken install that fails while importing
        return False
    return True


def note_reference_backend() -> None:
    """Warn, the first time in this process only, that numba is missing (see the module docstring)."""
    global _noted
    if _noted:
        return
    _noted = True
    # Point the warning at the first caller outside rlbook (a notebook cell, a script).
    frame, level = sys._getframe(0), 1
    while frame is not None and frame.f_globals.get("__name__", "").partition(".")[0] == "rlbook":
        frame, level = frame.f_back, level + 1
    warnings.warn(NO_NUMBA_MESSAGE, ReferenceBackendWarning, stacklevel=level)


def is_light() -> bool:
    """True when chapters should run at their light sizes: no numba, or ``RLBOOK_LIGHT=1``."""
    forced = os.environ.get("RLBOOK_LIGHT", "").strip()
    if forced in ("0", "1"):
        return forced == "1"
    if forced:  # a typo such as "yes" must not silently run the wrong sizes
        raise ValueError(f"RLBOOK_LIGHT must be 0 (full sizes) or 1 (light sizes), or unset; got {forced!r}")
    return not numba_available()


def sized(full, *, light):
    """``full`` normally, ``light`` when the reference backend must carry the work alone."""
    if not is_light():
        return full
    if not numba_available():
        note_reference_backend()
    return light


__all__ = ["sized", "is_light", "numba_available", "ReferenceBackendWarning"]
