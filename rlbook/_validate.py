"""Parameter checks shared by every constructor ("validate at the door", DESIGN.md principle 4).

Each check raises a ValueError or TypeError whose message names the parameter, the value given and
the range allowed, so that a student who types ``alpha=2`` learns what went wrong from the message
alone. Kernels never check anything: what reaches them has passed through here.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

MAX_STEPS = 2**62  # the bound on max_steps (an episode's length): far beyond any run, safe from overflow


def _describe_interval(low, high, low_open, high_open) -> str:
    left = "(" if low_open else "["
    right = ")" if high_open else "]"
    lo = "-inf" if low is None else f"{low:g}"
    hi = "inf" if high is None else f"{high:g}"
    return f"{left}{lo}, {hi}{right}"


def check_real(name: str, value, low=None, high=None, *, low_open=False, high_open=False) -> float:
    """Return ``value`` as a float after checking it is a finite real number inside the interval."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {value!r} of type {type(value).__name__}")
    value = float(value)
    interval = _describe_interval(low, high, low_open, high_open)
    if math.isnan(value):
        raise ValueError(f"{name} must be a number in {interval}, got nan")
    too_low = low is not None and (value < low or (low_open and value == low))
    too_high = high is not None and (value > high or (high_open and value == high))
    if too_low or too_high or (low is None and high is None and math.isinf(value)):
        raise ValueError(f"{name} must be in {interval}, got {value!r}")
    return value


def _bound(n: int) -> str:
    """A bound as a person reads it: 2**62 rather than its 19 digits."""
    return (
        f"{'-' if n < 0 else ''}2**{abs(n).bit_length() - 1}"
        if abs(n) >= 2**32 and abs(n) & (abs(n) - 1) == 0
        else str(n)
    )


def check_int(name: str, value, low=None, high=None) -> int:
    """Return ``value`` as an int after checking it is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {value!r} of type {type(value).__name__}")
    value = int(value)
    if (low is not None and value < low) or (high is not None and value > high):
        lo = "-inf" if low is None else _bound(low)
        hi = "inf" if high is None else _bound(high)
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {value}")
    return value


def check_choice(name: str, value, choices) -> str:
    """Return ``value`` after checking it is one of ``choices``."""
    try:
        found = value in choices
    except (TypeError, ValueError):  # an array compares elementwise: no single truth value
        found = False
    if not found:
        allowed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {allowed}, got {value!r}")
    return value


def check_distribution(name: str, values, length=None) -> np.ndarray:
    """Return a float64 probability vector after checking it is finite, >= 0 and sums to 1."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a sequence of probabilities, got {values!r}") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence of probabilities, got shape {arr.shape}")
    if length is not None and arr.size != length:
        raise ValueError(f"{name} must have {length} entries, got {arr.size}: {values!r}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must contain finite probabilities, got {values!r}")
    if np.any(arr < 0):
        raise ValueError(f"{name} must contain probabilities >= 0, got {values!r}")
    total = float(arr.sum())
    if abs(total - 1.0) > 1e-9:
        raise ValueError(f"{name} must sum to 1 (within 1e-9), got {values!r} which sums to {total!r}")
    return arr
