"""Compile-time lookup of a part's kernel from the numba type of its workspace.

Every workspace is a named tuple of the part's own class (``rlbook/parts.py``), so numba's type
of it names the part; the overloads in ``rlbook/fast/explore.py`` and ``rlbook/fast/loop.py`` ask
here which compiled function to inline.
"""

from __future__ import annotations

from numba import types

from ..parts import entry


def kernel_of(workspace_type, role: str, required: bool = True):
    """The kernel for ``role`` ("episode", "select", "observe") of the part whose workspace has
    numba type ``workspace_type``; None for a missing optional role."""
    if not isinstance(workspace_type, types.BaseNamedTuple):
        raise TypeError(f"expected a part's workspace (a named tuple), got {workspace_type}")
    part = getattr(workspace_type.instance_class, "part", None)
    if part is None:
        raise TypeError(f"{workspace_type.instance_class.__name__} is not the workspace of a registered part")
    found = entry(part)
    if not found.has_kernel:
        raise TypeError(f"{found.name} has no numba kernel; run it with backend='reference'")
    if role not in found.kernel:
        if required:
            raise TypeError(f"{found.name} has no kernel for {role!r}")
        return None
    return found.kernel_function(role)
