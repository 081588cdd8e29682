"""The rlbook command: the course, its problems and figures, and the classroom tools.

rlbook lab [DIR]                copy the chapters and exercises into DIR (./rlbook-course) and open JupyterLab
rlbook doctor                   is this environment ready for a lesson? (exit 1 when something needs fixing)
rlbook problems                 the problem library, one line each
rlbook show sutton-cliff        a problem's map, ready to copy into GridWorld.from_text
rlbook show my-maze.txt         ... or a problem file's (as the Simulator's Save problem writes it)
rlbook figures                  the figures that have a recipe
rlbook figure 2.8               draw a thesis figure (the same recipe the chapter uses) to a PNG
rlbook figures --all -o DIR     every figure, DIR/REPORT.md and DIR/verdicts.json: the findings at the thesis's scale
rlbook figures --all --store    ... and replace the committed verdict store (rlbook/figures/verdicts.json)
rlbook figures --only 2.3,2.8 --quick -o DIR    a subset, at a small scale (a smoke test)
rlbook bundle OUT.zip           a student bundle: chapters, exercises, the rlbook wheel, requirements, README
rlbook verdicts FOLDER -o summary.csv   collect the students' rl.check.export JSON files into one table
rlbook grade NOTEBOOK... -o DIR  grade student notebooks (their functions run in killable worker processes)
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

QUICK = {"runs": 2, "episodes": 20}
"""The scale of ``rlbook figures --quick``: enough to run every study's code, far too little to judge it."""
QUICK_NOTE = (
    "This is a quick smoke test (`rlbook figures --quick`): it checks that every recipe and study runs; "
    "for the replication itself run `rlbook figures --all` without `--quick`."
)
COURSE = ("chapters", "exercises")
DEFAULT_LAB = "rlbook-course"


class UsageError(ValueError):
    """A bad command line: printed as one line, exit code 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line instead of argparse's usage block
        raise UsageError(f"{message} (see {self.prog} --help)")


# -- where the course lives ------------------------------------------------------------------------
def course_folder() -> Path:
    """The folder holding ``chapters/`` and ``exercises/``: the checkout's root when rlbook runs from
    a clone (an editable install), else the copy shipped in the package (``rlbook/_course``)."""
    package = Path(__file__).resolve().parent
    for root in (package.parent, package / "_course"):
        if all((root / name).is_dir() for name in COURSE) and (root / "README.md").is_file():
            return root
    raise ValueError(
        "the course notebooks are not installed with this rlbook: reinstall it from a wheel or "
        "the repository (pip install rlbook), or clone the repository"
    )


def course_files(root: Path) -> list:
    """Every notebook of the course, as paths relative to ``root`` (never a solution)."""
    return [p.relative_to(root) for name in COURSE for p in sorted((root / name).glob("*.ipynb"))]


# -- output paths ----------------------------------------------------------------------------------
def _reason(err: OSError) -> str:
    return err.strerror or str(err)


def writable_folder(path, what="output folder") -> Path:
    """``path`` as a folder that exists and can be written to (made if missing), or a ValueError
    that says why not."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"cannot write to {path}: it is a file, and the {what} must be a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as err:
        raise ValueError(f"cannot write to {path}: {_reason(err)}") from None
    return path


def writable_file(path, suffixes=None) -> Path:
    """``path`` as a file that can be written: its folder exists (made if missing, as
    :func:`writable_folder` makes one) and is writable, it is not a folder."""
    path = Path(path)
    if suffixes and path.suffix.lower() not in suffixes:
        raise ValueError(f"cannot write {path}: the name must end in {' or '.join(suffixes)}")
    if path.is_dir():
        raise ValueError(f"cannot write {path}: it is a folder, and a file is expected")
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:  # a file in the way (FileExistsError, NotADirectoryError), no permission
        blocker = next((p for p in (parent, *parent.parents) if p.exists() and not p.is_dir()), None)
        reason = f"{blocker} is a file, not a folder" if blocker is not None else _reason(err)
        raise ValueError(f"cannot write {path}: {reason}") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise ValueError(f"cannot write {path}: permission denied")
    try:  # a real probe: os.access says yes to root even where nothing can be made (/proc)
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as err:
        raise ValueError(f"cannot write {path}: {_reason(err)}") from None
    return path


# -- the commands ----------------------------------------------------------------------------------
def _problems(args) -> int:
    from .worlds import problems

    for name in problems.names():
        print(name)
    return 0


def _show(args) -> int:
    from .worlds import problems

    if args.name in problems.names() or not _looks_like_a_file(args.name):
        try:
            print(problems.text(args.name))
        except ValueError as err:
            raise ValueError(f"{err}; or give a problem file (NAME.txt, as the Simulator saves it)") from None
        return 0
    # A problem file, as the Simulator's "Save problem" writes it: NAME.txt (the map) and NAME.json
    # (its options), read and checked exactly as its "Load problem file" does.
    from .widgets.simulator.model import read_problem_file

    print(read_problem_file(args.name).text)
    return 0


def _looks_like_a_file(name) -> bool:
    path = Path(name)
    return (
        os.sep in name
        or path.suffix in (".txt", ".json")
        or path.exists()
        or path.with_name(path.name + ".txt").exists()
    )


def _figures_module():
    import matplotlib

    matplotlib.use("Agg")
    from . import figures

    return figures


def _figure_numbers(figures, text) -> list:
    numbers = [part.strip() for part in text.split(",") if part.strip()]
    if not numbers:
        raise UsageError("--only needs figure numbers such as 2.3,2.8")
    known = set(figures.FIGURES) | set(figures.BY_FIGURE)  # recipes, and findings without a picture ("closing")
    unknown = [n for n in numbers if n not in known]
    if unknown:
        shown = ", ".join(sorted(known, key=figures.replication._thesis_order))
        raise ValueError(f"no recipe or findings for figure {', '.join(unknown)}; available: {shown}")
    return numbers


def _figures(args) -> int:
    if not (args.all or args.only):
        if args.out or args.quick or args.store:
            raise UsageError("-o, --quick and --store go with --all or --only")
        figures = _figures_module()
        for number, summary in figures.listing().items():
            print(f"{number:>6}  {summary}")
        return 0
    if args.all and args.only:
        raise UsageError("give --all or --only, not both")
    if args.store and args.quick:
        raise UsageError("--store keeps verdicts judged at the thesis's scale; it does not go with --quick")
    figures = _figures_module()
    numbers = _figure_numbers(figures, args.only) if args.only else None
    out = writable_folder(args.out or "figures-out")  # made only once the numbers are known good
    failed = []
    report = figures.write_report(
        out,
        numbers=numbers,
        overrides=dict(QUICK) if args.quick else None,
        note=QUICK_NOTE if args.quick else "",
        progress=os.environ.get("RLBOOK_PROGRESS", "1") != "0",
        errors=failed,
    )
    print(report)
    if args.store and not failed:
        from .figures.replication import STORE, read_store, write_store

        # --only replaces its studies' entries and keeps the rest; --all replaces the whole store.
        print(write_store(STORE, read_store(report.parent / "verdicts.json"), merge=bool(args.only)))
    if failed:
        first, reason = failed[0]
        more = f" and {len(failed) - 1} more" if len(failed) > 1 else ""
        print(f"rlbook: figure {first} failed ({reason}){more}; the others are in {report}", file=sys.stderr)
        return 1
    return 0


def _figure(args) -> int:
    figures = _figures_module()
    if args.id not in figures.FIGURES:
        raise ValueError(f"no recipe for figure {args.id!r}; available: {', '.join(figures.listing())}")
    out = writable_file(args.out or f"fig-{args.id}.png")
    figures.figure(args.id).savefig(out, dpi=120)  # every recipe returns its Figure
    print(out)
    return 0


def copy_course(target) -> tuple:
    """Copy the course's notebooks into ``target``; a notebook already there (a student's work) is
    kept as it is. Returns ``(copied, kept)``, relative paths."""
    root = course_folder()
    target = writable_folder(target, "working folder")
    copied, kept = [], []
    for relative in course_files(root):
        dst = target / relative
        if dst.exists():
            kept.append(relative)
            continue
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / relative, dst)
        copied.append(relative)
    return copied, kept


def lab_command(folder: Path, *, browser: bool = True) -> list:
    command = [sys.executable, "-m", "jupyterlab", str(folder)]
    if hasattr(os, "geteuid") and os.geteuid() == 0:
        command.append("--allow-root")  # Jupyter refuses root unless told; containers often are root
    if not browser:
        command.append("--no-browser")
    return command


def _lab(args) -> int:
    folder = Path(args.folder)
    copied, kept = copy_course(folder)
    for relative in kept:
        print(f"kept {folder / relative} (already there: your work is not overwritten)")
    print(f"copied {len(copied)} notebook{'s' if len(copied) != 1 else ''} into {folder}")
    command = lab_command(folder, browser=not args.no_browser)
    if args.print_only:
        print(" ".join(command))
        return 0
    env = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}  # Agg would hide every figure
    if not args.no_warm:  # as make lab: compile the kernels once, so the first lesson does not wait
        status = subprocess.call([sys.executable, "-m", "rlbook.warmup"], env=env)
        if status:
            raise ValueError(f"compiling the kernels failed (exit {status}); rlbook lab --no-warm skips it")
    return subprocess.call(command, env=env)


def _doctor(args) -> int:
    from .diagnose import doctor

    diagnosis = doctor()
    print(diagnosis.text())
    return 0 if diagnosis.ok else 1


# -- the student bundle ----------------------------------------------------------------------------
BUILD_FILES = ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "constraints.txt")
"""What the wheel is built from besides rlbook/, chapters/ and exercises/ (never solutions/ nor grading/)."""


def build_wheel(folder) -> Path:
    """Build rlbook's wheel from this checkout into ``folder`` and return it. The build reads a copy
    of the package, the course's notebooks and the build files only, so neither ``solutions/`` nor
    the grader-only ``grading/`` can reach the wheel (and the checkout gets no build/ folder)."""
    import importlib.util

    root = course_folder()
    if not all((root / name).is_file() for name in BUILD_FILES[:2]):
        raise ValueError(
            "rlbook bundle builds rlbook's wheel from a checkout of the repository, and this rlbook is "
            "installed from a wheel: give that wheel with --wheel FILE"
        )
    folder = Path(folder)
    src, dist = folder / "src", folder / "dist"
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", "_course", "*.egg-info")
    shutil.copytree(root / "rlbook", src / "rlbook", ignore=ignore)
    for name in COURSE:
        shutil.copytree(root / name, src / name, ignore=ignore)
    for name in BUILD_FILES:
        shutil.copyfile(root / name, src / name)
    command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--quiet", "-w", str(dist), str(src)]
    # setuptools builds a wheel offline with the wheel package or from 70.1 on; otherwise pip's
    # isolated build fetches a current setuptools from the configured package index.
    if importlib.util.find_spec("wheel") or importlib.util.find_spec("setuptools.command.bdist_wheel"):
        command.insert(5, "--no-build-isolation")
    done = subprocess.run(command, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    wheels = sorted(dist.glob("rlbook-*.whl"))
    if done.returncode or len(wheels) != 1:
        said = [line for line in done.stderr.splitlines() if line.strip()]
        raise ValueError(
            f"building rlbook's wheel failed (pip wheel, exit {done.returncode}): {said[-1] if said else '?'}"
        )
    return wheels[0]


def wheel_requirements(wheel) -> tuple:
    """``(version, requirements)`` of an rlbook wheel: its version and its runtime dependencies (the
    ``Requires-Dist`` of its metadata, extras left out). Refuses a wheel that carries solutions or
    the grader's folder."""
    from email.parser import Parser

    wheel = Path(wheel)
    if not (wheel.is_file() and wheel.name.startswith("rlbook-") and wheel.suffix == ".whl"):
        raise ValueError(f"{wheel} is not an rlbook wheel (rlbook-VERSION-py3-none-any.whl)")
    with zipfile.ZipFile(wheel) as z:
        names = z.namelist()
        metadata = [n for n in names if n.endswith(".dist-info/METADATA")]
        if len(metadata) != 1:
            raise ValueError(f"{wheel} has no wheel metadata (.dist-info/METADATA)")
        meta = Parser().parsestr(z.read(metadata[0]).decode())
    leaked = [n for n in names if n.split("/")[0] in ("solutions", "grading") or "/solutions/" in n]
    if leaked:
        raise ValueError(f"{wheel} carries {leaked[0]}: a student's wheel holds no solutions nor grader files")
    requires = [r.strip() for r in meta.get_all("Requires-Dist") or [] if "extra ==" not in r]
    return meta["Version"], requires


def student_requirements(wheel_name, requires) -> str:
    """The bundle's requirements.txt: the wheel in the bundle, then its runtime dependencies."""
    return (
        "# The course's Python packages. From this folder, in a virtual environment (see README.md):\n"
        "#     python -m pip install -r requirements.txt\n"
        "# rlbook itself comes from the wheel next to this file; the rest from the package index.\n"
        f"./{wheel_name}\n" + "".join(f"{r}\n" for r in requires)
    )


def student_readme(version, wheel_name) -> str:
    """The bundle's README.md, written for the students (the repository's README is the developers')."""
    return f"""# Reinforcement learning, tabular: the course (rlbook {version})

This folder is the course your teacher handed out:

* `chapters/`: the lessons. Read them and run their cells from top to bottom.
* `exercises/`: one notebook per chapter with the tasks you solve and hand in.
* `{wheel_name}`: rlbook, the small library the notebooks call, and `requirements.txt`, which
  installs it with what it needs (NumPy, numba, matplotlib, JupyterLab, ...).

## Install (once)

You need Python 3.11 or newer. Open a terminal in this folder (`rlbook-course`), then make a virtual
environment, so the course's packages stay apart from the rest of your computer, and install:

    python3 -m venv .venv
    source .venv/bin/activate            # on Windows: .venv\\Scripts\\activate
    python -m pip install -r requirements.txt

Run the install from this folder: `requirements.txt` names the wheel by its place here. Then
`rlbook doctor` tells you whether everything a lesson needs is ready.

## Open the course

Each time, activate the environment (the `source` line above), then from this folder either

    rlbook lab .

which compiles the library's kernels once (a minute or two the first time, so the first lesson
does not wait) and opens JupyterLab here, or simply

    jupyter lab

Your notebooks are yours: `rlbook lab .` never overwrites a notebook that is already here. (Without
the `.`, `rlbook lab` makes a fresh copy of the course in a new folder `./rlbook-course`.)

## Check your work

Each task of an exercise notebook ends in a check cell, for example

    rl.check.greedy_policy(my_greedy)

Run it after your function's cell. It prints a score and one line per criterion: PASS, or FAIL with
the reason (the case, what your function returned and what was expected, often with a hint). A case
that takes more than its time limit (2 s) fails with "did not return within ...": look for an
endless loop. Run the check again as often as you like.

"k more checks are hidden (your instructor runs them)" means that your teacher's grading runs more
cases than the ones you see. Passing the visible ones is a good sign, not a guarantee: make your
function right for every input the task describes, not only for the cases shown.

What to know about the grading:

* Keep the names and the arguments of the functions a task asks for: the grader looks for them.
* The grader takes only your notebook's `import` lines and function definitions. Other code (a
  variable set in a cell, a print) does not run there: put what your function needs inside it, or
  in another function of yours.
* Write the function yourself. One that calls the library's own version of what the task asks you to
  write (or the checker's internals) gets no points for that criterion.
* Hand in the exercise notebooks (`.ipynb` files) as your teacher asks, for example named
  `yourname-02-fundamentals.ipynb`.

If your teacher asks for your checks' record, run at the end of a session, in the same notebook

    rl.check.export("verdicts-yourname.json", student="yourname")

and hand in that file too.
"""


def write_bundle(out, wheel=None) -> Path:
    """A zip for students: ``rlbook-course/`` with chapters/, exercises/, the rlbook wheel (``wheel``,
    else built from this checkout), a requirements.txt that installs it from the bundle, and a
    README for students. Never solutions/ nor grading/: only the course's own folders are read, and
    the wheel is refused if it carries either."""
    out = writable_file(out, suffixes=(".zip",))
    root = course_folder()
    tmp = out.with_name(out.name + ".tmp")
    try:
        with tempfile.TemporaryDirectory(prefix="rlbook-bundle-") as build:
            wheel = Path(wheel) if wheel else build_wheel(build)
            version, requires = wheel_requirements(wheel)
            with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as bundle:
                for relative in course_files(root):
                    bundle.write(root / relative, f"{DEFAULT_LAB}/{relative.as_posix()}")
                bundle.write(wheel, f"{DEFAULT_LAB}/{wheel.name}")
                bundle.writestr(f"{DEFAULT_LAB}/README.md", student_readme(version, wheel.name))
                bundle.writestr(f"{DEFAULT_LAB}/requirements.txt", student_requirements(wheel.name, requires))
        tmp.replace(out)
    finally:
        tmp.unlink(missing_ok=True)
    return out


def _bundle(args) -> int:
    print(write_bundle(args.out, wheel=args.wheel))
    return 0


def _verdicts(args) -> int:
    from .check.export import write_summary

    out = writable_file(args.out, suffixes=(".csv",))
    print(write_summary(args.folder, out, warn=lambda text: print(f"rlbook: {text}", file=sys.stderr)))
    return 0


def _grade(args) -> int:
    from .check.grade import grade

    notebooks = []
    for given in args.notebooks:
        path = Path(given)
        if path.is_dir():
            notebooks += sorted(path.rglob("*.ipynb"))
        elif path.is_file():
            notebooks.append(path)
        else:
            raise ValueError(f"no notebook {path}")
    if not notebooks:
        raise ValueError("no notebooks to grade")
    out = writable_folder(args.out)
    written = grade(notebooks, out, cases_folder=args.cases, log=lambda text: print(text, file=sys.stderr))
    print(out / "summary.csv")
    return 0 if len(written) == len(notebooks) else 1


def _parser() -> argparse.ArgumentParser:
    lines = __doc__.splitlines()
    parser = _Parser(
        prog="rlbook",
        description=lines[0],
        epilog="\n".join(lines[2:]),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    lab = sub.add_parser("lab", help="copy the course into a working folder and start JupyterLab there")
    lab.add_argument("folder", nargs="?", default=DEFAULT_LAB, help=f"the working folder (default ./{DEFAULT_LAB})")
    lab.add_argument("--no-browser", action="store_true", help="start JupyterLab without opening a browser")
    lab.add_argument("--print-only", action="store_true", help="copy, then print the command instead of running it")
    lab.add_argument("--no-warm", action="store_true", help="do not compile the kernels before starting")
    lab.set_defaults(run=_lab)
    sub.add_parser("doctor", help="check the environment a lesson needs").set_defaults(run=_doctor)
    sub.add_parser("problems", help="list the problem library").set_defaults(run=_problems)
    show = sub.add_parser("show", help="print a problem's map (a library problem, or a problem file)")
    show.add_argument("name", help="a name of `rlbook problems`, or a problem file NAME.txt (with its NAME.json)")
    show.set_defaults(run=_show)
    figs = sub.add_parser("figures", help="list the figures, or draw them all with a replication report")
    figs.add_argument("--all", action="store_true", help="draw every figure and write DIR/REPORT.md")
    figs.add_argument("--only", metavar="N,N", help="draw these figures only, e.g. 2.3,2.8 (with their report)")
    figs.add_argument("--quick", action="store_true", help=f"a smoke test at a small scale ({QUICK})")
    figs.add_argument("-o", "--out", metavar="DIR", help="the output folder (default figures-out)")
    figs.add_argument("--store", action="store_true", help="also write the findings into the committed verdict store")
    figs.set_defaults(run=_figures)
    fig = sub.add_parser("figure", help="draw a thesis figure to a PNG file")
    fig.add_argument("id", help='a figure number such as "2.8"')
    fig.add_argument("--out", "-o", help="output file (default fig-<id>.png; a missing folder is made)")
    fig.set_defaults(run=_figure)
    bundle = sub.add_parser("bundle", help="write a student bundle: the course, the rlbook wheel, a student README")
    bundle.add_argument("out", metavar="OUT.zip")
    bundle.add_argument(
        "--wheel", metavar="FILE", help="the rlbook wheel to ship (default: build it from this checkout)"
    )
    bundle.set_defaults(run=_bundle)
    verdicts = sub.add_parser("verdicts", help="collect students' verdict exports into one CSV")
    verdicts.add_argument("folder", metavar="FOLDER", help="a folder of rl.check.export JSON files")
    verdicts.add_argument("-o", "--out", required=True, metavar="summary.csv")
    verdicts.set_defaults(run=_verdicts)
    grade = sub.add_parser("grade", help="grade student notebooks: one JSON per notebook and summary.csv")
    grade.add_argument("notebooks", nargs="+", metavar="NOTEBOOK", help="student notebooks (or folders of them)")
    grade.add_argument("-o", "--out", required=True, metavar="DIR", help="the output folder")
    grade.add_argument("--cases", metavar="DIR", help="the grader-only hidden cases (default: the checkout's grading/)")
    grade.set_defaults(run=_grade)
    return parser


def main(argv=None) -> int:
    """Run the command; every error is one line on stderr and a non-zero exit code, no traceback."""
    try:
        args = _parser().parse_args(argv)
        return args.run(args)
    except UsageError as err:
        print(f"rlbook: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("rlbook: interrupted", file=sys.stderr)
        return 130
    except (ValueError, TypeError) as err:
        print(f"rlbook: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        print(f"rlbook: {where}{_reason(err)}", file=sys.stderr)
        return 1
    except Exception as err:  # a bug, still one line; RLBOOK_DEBUG=1 shows where
        if os.environ.get("RLBOOK_DEBUG") == "1":
            raise
        reason = " ".join(str(err).split())
        print(
            f"rlbook: internal error, {type(err).__name__}: {reason} (RLBOOK_DEBUG=1 shows the traceback)",
            file=sys.stderr,
        )
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
