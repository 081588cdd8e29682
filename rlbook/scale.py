"""How big a chapter's experiments are: full size where numba compiles the kernels, lighter where
only the reference backend runs (a Python with no numba, such as one in a browser).

A chapter sizes its heavy experiments with :func:`sized`::

    runs = rl.sized(20, light=3)        # 20 runs with numba, 3 on the reference backend alone

``RLBOOK_LIGHT=1`` forces the light sizes (tests use it to try a chapter the way a numba-less
Python would run it); ``RLBOOK_LIGHT=0`` forces the full sizes even without numba.
"""

from __future__ import annotations

import os
from functools import lru_cache


@lru_cache(maxsize=1)
def numba_available() -> bool:
    """True when numba imports (checked once per process)."""
    try:
        import numba  # noqa: F401
    except Exception:  # ImportError, or a broken install that fails while importing
        return False
    return True


def is_light() -> bool:
    """True when chapters should run at their light sizes: no numba, or ``RLBOOK_LIGHT=1``."""
    forced = os.environ.get("RLBOOK_LIGHT", "").strip()
    if forced in ("0", "1"):
        return forced == "1"
    return not numba_available()


def sized(full, *, light):
    """``full`` normally, ``light`` when the reference backend must carry the work alone."""
    return light if is_light() else full


__all__ = ["sized", "is_light", "numba_available"]
