"""Numba twins of the reference learners: module for module, name for name (DESIGN.md principle 2).

Every function here is ``@njit(cache=True, nogil=True)``; where the cache lives is below
(``cache_base``). The kernels trust their input: ``rl.run`` validates it first.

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
``$NUMBA_CACHE_DIR`` when set; else, when rlbook is imported from a checkout of the repository (an
editable install), the checkout's ``.numba_cache``, the folder the Makefile names too, so ``make``,
the ``rlbook`` command and a notebook share one cache; else (an installed wheel)
``$XDG_CACHE_HOME/rlbook-numba`` or ``~/.cache/rlbook-numba``. Old folders are not deleted
(``make clean`` removes both; the per-user one may be deleted by hand at any time).

Functions decorated with ``cache=True`` outside the package keep numba's own rules, in
``<base>/<SOURCE_HASH>``: a hash of all the kernel sources (``KERNEL_SOURCES``) with numba's version,
which also names the warm-up's stamp (``rlbook/warmup.py``). Both ``numba.config.CACHE_DIR``
(read when a function is decorated) and the environment variable (numba's compiler reloads its
config from the environment, and child processes inherit it) point there.

Importing this package does not import numba (``import rlbook`` and the ``rlbook`` command stay
quick: ``rl.register`` looks a kernel's module up here at import time). The set-up above
(``set_up``) runs the first time a kernel submodule is imported or numba itself is (a finder on
``sys.meta_path`` runs it before the submodule's code and right after numba's, so before any
``@njit(cache=True)``), or when ``NUMBA``, ``SOURCE_HASH`` or ``CACHE_DIR`` is read.

Without numba (a browser's Python has none) the set-up sets nothing up: ``NUMBA`` is False and
``SOURCE_HASH`` and ``CACHE_DIR`` are None. The kernel submodules import numba themselves and fail
to import; ``rl.run`` and the DP functions never reach them, because ``backend="auto"`` picks the
reference then (``rlbook/scale.py``), and ``require_numba`` refuses an explicit ``backend="numba"``
clearly.
"""

from __future__ import annotations

import hashlib
import importlib.abc
import importlib.machinery
import os
import re
import sys
import threading
from pathlib import Path

from ..scale import numba_available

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
    import numba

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


def checkout_cache(root: str | os.PathLike = PACKAGE_ROOT.parent) -> Path | None:
    """``root/.numba_cache`` when ``root`` (the folder above ``rlbook/``) is a checkout of the
    repository that can be written to (it holds ``pyproject.toml`` and the ``Makefile``: an
    editable install, or ``make``), else None (an installed wheel)."""
    root = Path(root)
    if (root / "pyproject.toml").is_file() and (root / "Makefile").is_file() and os.access(root, os.W_OK):
        return root / ".numba_cache"
    return None


def cache_base() -> Path:
    """Where the hashed folders live: ``$NUMBA_CACHE_DIR``; else, run from a checkout, its
    ``.numba_cache`` (the folder the Makefile names too); else a per-user cache directory."""
    env = os.environ.get("NUMBA_CACHE_DIR", "")
    if env:
        base = Path(env)
        # Already pointed at a hashed folder (a child process, or this module imported again).
        return base.parent if _HASH_NAME.fullmatch(base.name) else base
    local = checkout_cache()
    if local is not None:
        return local
    xdg = os.environ.get("XDG_CACHE_HOME", "")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "rlbook-numba"


def require_numba(what: str) -> None:
    """Raise an ImportError that says numba is missing and what to do, unless numba imports."""
    if not numba_available():
        raise ImportError(
            f"{what} needs numba, which is not installed in this Python: install it "
            f"(pip install numba) or use backend='reference' (or 'auto', which picks it when numba is missing)"
        )


_SET_UP = ("NUMBA", "SOURCE_HASH", "CACHE_DIR")  # module attributes that exist once set_up() ran
_lock = threading.RLock()
_done = False  # set_up() has finished
_busy = False  # set_up() is running, on the thread that holds _lock


def set_up() -> None:
    """Import numba and point its cache at this tree's folders (once per process; see the module
    docstring). Runs by itself before a kernel submodule is imported."""
    global _done, _busy
    if _done:
        return
    # numba imports before the lock is taken: its import runs set_up() too, maybe on another thread.
    available = numba_available()
    with _lock:  # another thread waits here until the set-up is complete
        if _done or _busy:  # _busy: called again from inside, importing the cache module below
            return
        _busy = True
        try:
            state = globals()
            state["NUMBA"] = available
            if not available:  # nothing is compiled, so nothing is cached; leave the environment alone
                state["SOURCE_HASH"] = state["CACHE_DIR"] = None
            else:
                from numba.core import config as numba_config

                state["SOURCE_HASH"] = source_hash()
                state["CACHE_DIR"] = str(cache_base() / state["SOURCE_HASH"])
                os.environ["NUMBA_CACHE_DIR"] = state["CACHE_DIR"]
                numba_config.CACHE_DIR = state["CACHE_DIR"]
                from . import cache  # rlbook's own kernels: keyed by the files each depends on

                cache.install(cache_base())
        finally:
            _busy = False
        _done = True


class _SetUpFirst(importlib.machinery.PathFinder):
    """Finds this package's submodules, and numba, as the path finder does, with a loader that runs
    :func:`set_up` before a submodule's code and right after numba's (so a ``@njit(cache=True)``
    written after ``import numba`` caches in this tree's folder too). Finding alone
    (``importlib.util.find_spec``) sets nothing up."""

    @classmethod
    def find_spec(cls, fullname, path=None, target=None):
        if fullname == "numba":
            after = True
        elif fullname.rpartition(".")[0] == __name__:
            after = False
        else:
            return None
        spec = super().find_spec(fullname, path, target)
        if spec is not None and spec.loader is not None and not isinstance(spec.loader, _SetUpLoader):
            spec.loader = _SetUpLoader(spec.loader, after)
        return spec


class _SetUpLoader(importlib.abc.Loader):
    def __init__(self, loader, after):
        self._loader, self._after = loader, after

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module):
        if not self._after:
            set_up()
        self._loader.exec_module(module)
        if self._after:
            set_up()

    def __getattr__(self, name):  # get_source, get_filename, ...: the file loader's
        return getattr(self._loader, name)


# Before numba loads, whoever imports it: the C library's exp, not Intel's SVML (rlbook/scale.py).
os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
if not any(finder is _SetUpFirst for finder in sys.meta_path):
    sys.meta_path.insert(0, _SetUpFirst)
if "numba" in sys.modules:  # imported before rlbook: nothing left to save
    set_up()


def __getattr__(name):
    # NUMBA, SOURCE_HASH and CACHE_DIR once set up; rl.fast.onestep and the like load on first use.
    import importlib

    if name in _SET_UP:
        set_up()
        return globals()[name]
    if name in {"core", "dp", "explore", "greedy", "loop", "onestep", "registry"}:
        require_numba(f"rl.fast.{name}")
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
