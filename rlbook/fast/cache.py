"""numba's on-disk cache, keyed by module: a kernel is compiled again only when a file it can
depend on changes.

numba checks only the file that defines a cached function (its modification time), but rlbook's
kernels inline helpers from other files, and the run loop inlines whichever learner's episode it
is compiled for. So every cached function defined under ``rlbook/`` is filed here, by
``ModuleKeyedLocator``, in a folder named by a hash of the files it can depend on:

- its roots: the file that defines it, or, for a learner's run loop (``loop.run_runs_for``), the
  loop's file, the learner's module and its kernel's module (``py_func.cache_roots``);
- everything those files import from rlbook, followed through the imports written in them
  (function-level imports too; a package's ``__init__.py`` only when it is what is imported).

The stamp numba compares before loading is that same hash, not a modification time, so a checkout
or a copy that keeps the bytes keeps the cache, and an edit anywhere in the closure is a miss.
Editing ``fast/traces.py`` therefore recompiles the trace learners' loops and nothing else; a
chapter module, a plot or a test is in no kernel's closure and recompiles nothing.
"""

from __future__ import annotations

import ast
import functools
import hashlib
from pathlib import Path

import numba
from numba.core.caching import CacheImpl, _CacheLocator

PACKAGE_ROOT = Path(__file__).resolve().parent.parent  # the rlbook/ folder


def _module_file(parts: tuple) -> Path | None:
    """The file of the rlbook module named by ``parts`` (("rlbook", "fast", "core")), if any."""
    if not parts or parts[0] != PACKAGE_ROOT.name:
        return None
    base = PACKAGE_ROOT.parent.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


@functools.cache
def imported_files(path: Path) -> frozenset:
    """The rlbook files that the file ``path`` imports, anywhere in it."""
    package = path.parent.relative_to(PACKAGE_ROOT.parent).parts  # ("rlbook", "fast")
    found = set()
    for node in ast.walk(ast.parse(path.read_bytes(), str(path))):
        if isinstance(node, ast.Import):
            targets = [tuple(alias.name.split(".")) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            anchor = package[: len(package) - node.level + 1] if node.level else ()
            module = anchor + (tuple(node.module.split(".")) if node.module else ())
            # ``from . import explore`` names a module; ``from .core import step_size`` a name in one.
            targets = [
                module + (alias.name,) if _module_file(module + (alias.name,)) else module for alias in node.names
            ]
        else:
            continue
        found.update(f for f in map(_module_file, targets) if f is not None and f != path)
    return frozenset(found)


def closure(roots) -> list:
    """``roots`` and every rlbook file they import, directly or not, sorted."""
    seen, todo = set(), [Path(r).resolve() for r in roots]
    while todo:
        path = todo.pop()
        if path not in seen:
            seen.add(path)
            todo.extend(imported_files(path))
    return sorted(seen)


@functools.cache
def closure_hash(roots: tuple) -> str:
    """16 hex digits of sha256 over numba's version and the closure's files (path and bytes)."""
    digest = hashlib.sha256(f"numba {numba.__version__}\n".encode())
    for path in closure(roots):
        data = path.read_bytes()
        digest.update(f"{path.relative_to(PACKAGE_ROOT).as_posix()}\n{len(data)}\n".encode())
        digest.update(data)
    return digest.hexdigest()[:16]


class ModuleKeyedLocator(_CacheLocator):
    """Files a cached function defined under ``rlbook/`` in ``<base>/modules/<hash of its closure>``."""

    base = None  # set by rlbook/fast/__init__.py: the cache base folder

    def __init__(self, py_func, py_file):
        roots = tuple(getattr(py_func, "cache_roots", None) or (py_file,))
        self._key = closure_hash(tuple(str(Path(r).resolve()) for r in roots))
        self._path = str(Path(self.base) / "modules" / self._key)
        # Two run loops share one function's code and line: the learner's name tells their files apart.
        self._disambiguator = f"{py_func.__code__.co_firstlineno}{getattr(py_func, 'cache_name', '')}"

    def get_cache_path(self):
        return self._path

    def get_source_stamp(self):
        return self._key

    def get_disambiguator(self):
        return self._disambiguator

    @classmethod
    def from_function(cls, py_func, py_file):
        if cls.base is None or not Path(py_file).resolve().is_relative_to(PACKAGE_ROOT):
            return None  # someone else's function: numba's own locators, in numba's cache folder
        return cls(py_func, py_file)


def install(base) -> None:
    """Make ``ModuleKeyedLocator`` the first locator numba asks, with ``base`` as its folder."""
    ModuleKeyedLocator.base = str(base)
    if ModuleKeyedLocator not in CacheImpl._locator_classes:
        CacheImpl._locator_classes.insert(0, ModuleKeyedLocator)
