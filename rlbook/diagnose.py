"""``rlbook doctor`` and ``rl.doctor()``: is this environment ready for a lesson, and if not, what to do.

Each check gives one line, ``ok`` with what it found or ``fix:`` with what to do in plain words:

* Python, and the versions of the packages the course is tested with (``constraints.txt`` in a
  checkout; the ranges of the installed package's metadata otherwise);
* numba: importable (else the chapters run on the slower reference backend), its cache folder
  writable, and warm (the kernels compiled once, by ``python -m rlbook.warmup``);
* ipywidgets and its JupyterLab front end (``jupyterlab_widgets``, of the version ipywidgets asks
  for), ipympl and its front-end extension (``jupyter-matplotlib``, of the version ipympl speaks);
* the matplotlib backend a notebook draws with (inline or ipympl; ``MPLBACKEND=Agg`` draws nothing).

The front ends are looked for in this Python's Jupyter paths: on a JupyterHub whose server runs in
another environment than the kernel, install them there.
"""

from __future__ import annotations

import dataclasses
import importlib.metadata
import importlib.util
import os
import sys
import tempfile
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent
WIDGETS_FRONT_END = "@jupyter-widgets/jupyterlab-manager"
IPYMPL_FRONT_END = "jupyter-matplotlib"
NOTEBOOK_BACKENDS = ("inline", "ipympl", "widget", "nbagg")  # matched in the backend's lower-case name


@dataclasses.dataclass(frozen=True)
class Check:
    """One line of the diagnosis: what was checked, whether it is fine, and what was found or what to do."""

    name: str
    ok: bool
    detail: str

    def __str__(self) -> str:
        return f"{self.name:<20} " + (f"ok ({self.detail})" if self.ok else f"fix: {self.detail}")


class Diagnosis:
    """Every check's line (its text is what a notebook shows); ``ok`` when nothing needs fixing."""

    def __init__(self, checks):
        self.checks = list(checks)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def fixes(self) -> list:
        return [c for c in self.checks if not c.ok]

    def text(self) -> str:
        lines = [str(c) for c in self.checks]
        n = len(self.fixes)
        lines.append("Ready for a lesson." if not n else f"{n} thing{'s' if n > 1 else ''} to fix (see 'fix:' above).")
        return "\n".join(lines)

    __str__ = __repr__ = text


# -- what the checks look at (small functions, so tests can replace them) ---------------------------
def installed_version(name: str) -> str | None:
    """The installed distribution's version, or None when it is not installed."""
    try:
        return importlib.metadata.version(name)
    except importlib.metadata.PackageNotFoundError:
        return None


def requirements(name: str) -> list:
    """A distribution's ``Requires-Dist`` lines (empty when it is not installed)."""
    try:
        return list(importlib.metadata.requires(name) or [])
    except importlib.metadata.PackageNotFoundError:
        return []


def requires_python() -> str:
    try:
        return importlib.metadata.metadata("rlbook").get("Requires-Python") or ""
    except importlib.metadata.PackageNotFoundError:
        return ""


def python_version() -> str:
    return ".".join(str(v) for v in sys.version_info[:3])


def labextension_version(name: str) -> str | None:
    """The version of the JupyterLab front-end extension ``name`` found in this Python's Jupyter
    paths, or None."""
    import json

    try:
        from jupyter_core.paths import jupyter_path

        roots = jupyter_path("labextensions")
    except ImportError:
        roots = [str(Path(sys.prefix) / "share" / "jupyter" / "labextensions")]
    for root in roots:
        package = Path(root, *name.split("/"), "package.json")
        if package.is_file():
            try:
                return str(json.loads(package.read_text()).get("version", "?"))
            except (OSError, ValueError):
                return "?"
    return None


def numba_importable() -> bool:
    from .scale import numba_available

    return numba_available()


def numba_cache() -> tuple:
    """``(the cache folder the kernels use, whether it holds the warm stamp)``."""
    from .fast import CACHE_DIR
    from .warmup import STAMP

    return Path(CACHE_DIR), STAMP.exists()


def folder_writable(folder: Path) -> bool:
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError:
        return False
    return True


def notebook_backend() -> str | None:
    """The backend of the running notebook kernel, or None outside one."""
    if "ipykernel" not in sys.modules:
        return None
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    shell = get_ipython()
    if shell is None or type(shell).__name__ != "ZMQInteractiveShell":
        return None
    import matplotlib

    return matplotlib.get_backend()


def checkout_constraints() -> Path | None:
    """``constraints.txt`` of the checkout this package runs from (an editable install), or None."""
    root = PACKAGE_ROOT.parent
    path = root / "constraints.txt"
    return path if path.is_file() and (root / "pyproject.toml").is_file() else None


# -- the checks ------------------------------------------------------------------------------------
def _specifier(text):
    try:
        from packaging.specifiers import SpecifierSet
    except ImportError:  # pragma: no cover - packaging comes with JupyterLab
        return None
    return SpecifierSet(text)


def _parse_requirement(line):
    """``(name, specifier text)`` of a Requires-Dist line without an extra marker, else None."""
    if ";" in line:
        if "extra" in line.split(";", 1)[1]:
            return None
        line = line.split(";", 1)[0]
    name = line.strip()
    for i, ch in enumerate(name):
        if ch in "<>=!~ ([":
            return name[:i].strip(), name[i:].strip(" ()")
    return name, ""


def _normal(name: str) -> str:
    return name.lower().replace("_", "-").replace(".", "-")


def check_python() -> Check:
    needed, have = requires_python(), python_version()
    spec = _specifier(needed) if needed else None
    if spec is not None and have not in spec:
        return Check(
            "python", False, f"Python {have} is too old: the course needs Python {needed}; install a newer one"
        )
    return Check("python", True, f"{have}" + (f", the course needs {needed}" if needed else ""))


def check_versions() -> Check:
    constraints = checkout_constraints()
    if constraints is not None:
        return _check_pins(constraints)
    return _check_ranges()


def _check_pins(path: Path) -> Check:
    runtime = {_normal(r[0]) for line in requirements("rlbook") if (r := _parse_requirement(line))}
    wrong = []
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if "==" not in line:
            continue
        name, pinned = (part.strip() for part in line.split("==", 1))
        have = installed_version(name)
        if have is None:
            if _normal(name) in runtime:
                wrong.append(f"{name} is missing (tested with {pinned})")
        elif have != pinned:
            wrong.append(f"{name} {have} (tested with {pinned})")
    if wrong:
        return Check(
            "versions",
            False,
            "not the tested versions: " + ", ".join(wrong) + f"; run: pip install -c {path.name} -e . (or make lab)",
        )
    return Check("versions", True, f"as pinned in {path.name}")


def _check_ranges() -> Check:
    wrong, seen = [], 0
    for line in requirements("rlbook"):
        parsed = _parse_requirement(line)
        if parsed is None:
            continue
        name, text = parsed
        have, seen = installed_version(name), seen + 1
        spec = _specifier(text) if text else None
        if have is None:
            wrong.append(f"{name} is missing (needs {text or 'any version'})")
        elif spec is not None and have not in spec:
            wrong.append(f"{name} {have} (needs {text})")
    if not seen:
        return Check("versions", False, "rlbook's package metadata is missing: install it with pip install rlbook")
    if wrong:
        return Check("versions", False, ", ".join(wrong) + "; run: pip install --upgrade rlbook")
    return Check("versions", True, "within the ranges rlbook asks for")


def check_numba() -> list:
    if not numba_importable():
        return [
            Check(
                "numba",
                False,
                "numba does not import: the chapters run on the reference backend, slowly and at a lighter "
                "scale; install it with pip install 'numba>=0.68,<0.69'",
            )
        ]
    checks = [Check("numba", True, f"{installed_version('numba')} imports")]
    folder, warm = numba_cache()
    if not folder_writable(folder):
        checks.append(
            Check(
                "numba cache",
                False,
                f"{folder} is not writable, so every kernel compiles again in every session: "
                "set NUMBA_CACHE_DIR to a folder you can write",
            )
        )
    elif not warm:
        checks.append(
            Check(
                "numba cache",
                False,
                f"{folder} is cold: the first run of each lesson compiles for a minute; "
                "run python -m rlbook.warmup once",
            )
        )
    else:
        checks.append(Check("numba cache", True, f"warm, {folder}"))
    return checks


def _caret_matches(semver: str, version: str) -> bool:
    """Whether ``version`` satisfies the npm range ``semver``, read as a caret range (ipympl's
    ``^0.12``): the leading parts up to the first non-zero one must match."""
    want = semver.lstrip("^~=").split(".")
    have = version.split(".")
    if not want or not want[0].isdigit():
        return True  # a form we do not read: do not cry wolf
    # npm's caret: the leftmost non-zero part must match, and with a leading 0 the minor too.
    significant = 1 if want[0] != "0" else 2
    return have[:significant] == want[:significant]


def check_widgets() -> list:
    have = installed_version("ipywidgets")
    if have is None:
        return [Check("ipywidgets", False, "ipywidgets is not installed: pip install 'ipywidgets>=8.1'")]
    checks = [Check("ipywidgets", True, have)]
    wanted = next(
        (
            r[1]
            for line in requirements("ipywidgets")
            if (r := _parse_requirement(line)) and r[0] == "jupyterlab_widgets"
        ),
        "",
    )
    front = installed_version("jupyterlab_widgets")
    spec = _specifier(wanted) if wanted else None
    if front is None or labextension_version(WIDGETS_FRONT_END) is None:
        checks.append(
            Check(
                "widget front end",
                False,
                "JupyterLab's widget extension is missing, so sliders show as text: "
                f"pip install 'jupyterlab_widgets{wanted}' in the environment that runs JupyterLab, then restart it",
            )
        )
    elif spec is not None and front not in spec:
        checks.append(
            Check(
                "widget front end",
                False,
                f"jupyterlab_widgets {front} does not match ipywidgets {have} (it needs {wanted}): "
                f"pip install 'jupyterlab_widgets{wanted}', then restart JupyterLab",
            )
        )
    else:
        checks.append(Check("widget front end", True, f"jupyterlab_widgets {front}"))
    return checks


def check_ipympl() -> list:
    have = installed_version("ipympl")
    if have is None or importlib.util.find_spec("ipympl") is None:
        return [Check("ipympl", False, "ipympl is not installed (interactive figures): pip install 'ipympl>=0.9'")]
    checks = [Check("ipympl", True, have)]
    semver = _ipympl_js_semver()
    front = labextension_version(IPYMPL_FRONT_END)
    if front is None:
        checks.append(
            Check(
                "ipympl front end",
                False,
                f"the {IPYMPL_FRONT_END} extension is missing, so interactive figures do not draw: reinstall ipympl "
                "in the environment that runs JupyterLab (pip install --force-reinstall ipympl), then restart it",
            )
        )
    elif semver and not _caret_matches(semver, front):
        checks.append(
            Check(
                "ipympl front end",
                False,
                f"{IPYMPL_FRONT_END} {front} does not speak ipympl {have} (it needs {semver}): install the same "
                "ipympl where JupyterLab runs, then restart it",
            )
        )
    else:
        checks.append(Check("ipympl front end", True, f"{IPYMPL_FRONT_END} {front}"))
    return checks


def _ipympl_js_semver() -> str:
    spec = importlib.util.find_spec("ipympl._version")
    if spec is None or spec.origin is None:
        return ""
    for line in Path(spec.origin).read_text().splitlines():  # read, not import: no matplotlib needed
        if line.startswith("js_semver"):
            return line.split("=", 1)[1].strip().strip("'\"")
    return ""


def check_backend() -> Check:
    running = notebook_backend()
    if running is not None:
        if any(word in running.lower() for word in NOTEBOOK_BACKENDS):
            return Check("matplotlib backend", True, f"{running} in this notebook")
        return Check(
            "matplotlib backend",
            False,
            f"this notebook draws with {running}, which shows nothing: run %matplotlib inline "
            "(and start JupyterLab without MPLBACKEND set)",
        )
    env = os.environ.get("MPLBACKEND", "")
    if env and not any(word in env.lower() for word in NOTEBOOK_BACKENDS):
        return Check(
            "matplotlib backend",
            False,
            f"MPLBACKEND={env} is set, so notebooks started from this shell draw no figures: "
            "unset it before starting JupyterLab (env -u MPLBACKEND jupyter lab, or rlbook lab)",
        )
    return Check("matplotlib backend", True, f"notebooks draw {'with ' + env if env else 'inline'}")


def doctor() -> Diagnosis:
    """Check the environment a lesson needs; its text has one line per check, ``ok`` or ``fix:``
    with what to do. ``rlbook doctor`` prints it and exits 1 when something needs fixing."""
    checks = [check_python(), check_versions()]
    checks += check_numba()
    checks += check_widgets()
    checks += check_ipympl()
    checks.append(check_backend())
    return Diagnosis(checks)


__all__ = ["doctor", "Diagnosis", "Check"]
