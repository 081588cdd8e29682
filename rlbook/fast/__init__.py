"""Numba twins of the reference learners: module for module, name for name (DESIGN.md principle 2).

Every function here is ``@njit(cache=True, nogil=True)``; the cache directory is set by the
Makefile (``NUMBA_CACHE_DIR``). The kernels trust their input: ``rl.run`` validates it first.

Layout: ``loop.py`` is the one run loop every learner shares (twin of ``rlbook/agents/loop.py``);
``onestep.py`` holds the learners' episode kernels, ``explore.py`` the strategies' select kernels,
``greedy.py`` the greedy choice, ``core.py`` the stream, the clock and the atomics, ``dp.py`` the
DP sweeps, and ``registry.py`` the compile-time lookup that finds a part's kernel from the class
of its workspace (``rlbook/parts.py``), so that adding a part touches no file here but its own.

Randomness: a kernel does not receive the run's ``numpy.random.Generator`` but a ``Stream``
(``fast/core.py``) over a row of PCG64 states; ``stream.random()`` is compiled inline and draws
exactly what ``Generator.random()`` would. Only ``random()`` exists in compiled code: every draw
the learners make is one uniform number.

The run loop is compiled with ``_nrt=False`` (no reference counting): it allocates nothing, and
numba's per-step reference counting of the arrays passed to inlined helpers otherwise doubled the
cost of a step. A kernel inlined into it must not allocate.

The on-disk cache is keyed by module (``rlbook/fast/cache.py``). numba checks only the file that
defines a cached function, but the kernels inline helpers from other files and the run loop inlines
a learner's episode, so a stale kernel could survive an edit. Each of rlbook's cached functions is
therefore filed under ``<base>/modules/<hash>``, the hash of the files it can depend on (its file,
or for a learner's loop the loop, the learner's module and its kernel's, and all they import from
rlbook), and that hash is the stamp numba checks. An edit recompiles the kernels whose files it
touches and no others; editing a chapter module, a plot or a test recompiles nothing. ``base`` is
``$NUMBA_CACHE_DIR`` when set (the Makefile sets ``.numba_cache``), else ``$XDG_CACHE_HOME/rlbook-numba``
or ``~/.cache/rlbook-numba``. Old folders are not deleted (``make clean`` removes the Makefile's
cache; the other may be deleted by hand at any time).

Functions decorated with ``cache=True`` outside the package keep numba's own rules, in
``<base>/<SOURCE_HASH>``: a hash of all the kernel sources (``KERNEL_SOURCES``) with numba's version,
which also names the warm-up's stamp (``rlbook/warmup.py``). Both ``numba.config.CACHE_DIR``
(read when a function is decorated) and the environment variable (numba's compiler reloads its
config from the environment, and child processes inherit it) point there.

Without numba (a browser's Python has none) this package still imports, so that ``rl.register``
can find a kernel's module, but sets nothing up: ``NUMBA`` is False and ``SOURCE_HASH`` and
``CACHE_DIR`` are None. The kernel submodules import numba themselves and fail to import; ``rl.run``
and the DP functions never reach them, because ``backend="auto"`` picks the reference then
(``rlbook/scale.py``), and ``require_numba`` refuses an explicit ``backend="numba"`` clearly.
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path

from ..scale import numba_available

NUMBA = numba_available()
if NUMBA:
    import numba
    from numba.core import config as _numba_config

PACKAGE_ROOT = Path(__file__).resolve().parent.parent  # the rlbook/ folder
_HASH_NAME = re.compile(r"[0-9a-f]{16}")


# What a compiled kernel can depend on: the kernels themselves, the reference modules whose
# registrations pick the kernels (the registry is read at compile time), and the helpers they
# import. Chapter modules (figures/, widgets/, check/), worlds, plots and results hold no kernel
# code, so editing them does not force a recompile.
KERNEL_SOURCES = ("fast/", "agents/", "explore.py", "greedy.py", "parts.py", "workers.py", "_validate.py")


def _kernel_source(relative: str) -> bool:
    return any(relative == k or (k.endswith("/") and relative.startswith(k)) for k in KERNEL_SOURCES)


def source_hash(root: str | os.PathLike = PACKAGE_ROOT) -> str:
    """16 hex digits of sha256 over every kernel-relevant ``*.py`` under ``root`` (``KERNEL_SOURCES``:
    relative path and bytes, sorted by path) and numba's version: this tree's cache folder."""
    root = Path(root)
    digest = hashlib.sha256(f"numba {numba.__version__}\n".encode())
    for path in sorted(root.rglob("*.py"), key=lambda p: p.relative_to(root).as_posix()):
        relative = path.relative_to(root).as_posix()
        if not _kernel_source(relative):
            continue
        data = path.read_bytes()
        digest.update(f"{relative}\n{len(data)}\n".encode())
        digest.update(data)
    return digest.hexdigest()[:16]


def cache_base() -> Path:
    """Where the hashed folders live: ``$NUMBA_CACHE_DIR``, else a per-user cache directory."""
    env = os.environ.get("NUMBA_CACHE_DIR", "")
    if env:
        base = Path(env)
        # Already pointed at a hashed folder (a child process, or this module imported again).
        return base.parent if _HASH_NAME.fullmatch(base.name) else base
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "rlbook-numba"


def require_numba(what: str) -> None:
    """Raise an ImportError that says numba is missing and what to do, unless numba imports."""
    if not NUMBA:
        raise ImportError(
            f"{what} needs numba, which is not installed in this Python: install it "
            f"(pip install numba) or use backend='reference' (or 'auto', which picks it when numba is missing)"
        )


if NUMBA:
    SOURCE_HASH = source_hash()
    CACHE_DIR = str(cache_base() / SOURCE_HASH)
    os.environ["NUMBA_CACHE_DIR"] = CACHE_DIR
    _numba_config.CACHE_DIR = CACHE_DIR
    from . import cache as _cache  # rlbook's own kernels: keyed by the files each depends on

    _cache.install(cache_base())
else:  # nothing is compiled, so nothing is cached; leave the environment alone
    SOURCE_HASH = CACHE_DIR = None


def __getattr__(name):
    # rl.fast.onestep and the like load on first use, like rl.fast itself.
    import importlib

    if name in {"core", "dp", "explore", "greedy", "loop", "onestep", "registry"}:
        require_numba(f"rl.fast.{name}")
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
