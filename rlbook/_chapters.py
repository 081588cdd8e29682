"""Chapter-sized modules: ``figures``, ``widgets`` and ``check`` each hold one module per chapter
(``ch1.py``, ``ch2.py``, ...). A package imports all of its chapter modules with this, so that adding
a chapter is adding a file: nothing else to register."""

from __future__ import annotations

import pkgutil
import re
from importlib import import_module

PER_MODULE = {"SLIDER_BENCHMARKS"}  # names every chapter module may define for itself
_CHAPTER = re.compile(r"ch(\d+)$")


def import_chapters(package: str, path, namespace: dict) -> list:
    """Import every ``chN`` module of ``package`` in chapter order, copy its ``__all__`` names into
    ``namespace`` (the package's globals) and return them."""
    names = sorted(
        (int(m.group(1)), info.name) for info in pkgutil.iter_modules(path) if (m := _CHAPTER.match(info.name))
    )
    exported = []
    for _, name in names:
        module = import_module(f"{package}.{name}")
        namespace[name] = module
        for attr in getattr(module, "__all__", ()):
            if attr in PER_MODULE:
                continue  # read from each chapter module, never from the package
            if attr in exported:
                raise ImportError(
                    f"{package}.{name} exports {attr!r}, which an earlier chapter module of "
                    f"{package} exports too: rename one of them"
                )
            namespace[attr] = getattr(module, attr)
            exported.append(attr)
    return exported
