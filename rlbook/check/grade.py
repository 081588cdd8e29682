"""``rlbook grade NOTEBOOK... -o DIR``: grade student notebooks without running their code here.

For each notebook the grader

1. reads its code cells with :mod:`ast` and keeps only the top-level ``import`` / ``from ...
   import`` statements and the ``def`` of each graded function (and of the notebook's other
   functions that these call). No other top-level code runs: a monkeypatch of the checker, an
   ``os.environ`` line or a print does nothing;
2. starts a worker process (a fresh interpreter) that executes that code, and nothing else, in
   a fresh module. Every call of a student's function made by a check goes to the worker: the
   arguments go over as plain data (JSON, rlbook/check/wire.py: a message from student code
   can build data here, never run code), the function runs there, and the result and the
   arguments (which the function may change in place) come back, so the checks compare in this
   process, where no student code runs. A call that does not return in time is ended by killing the worker
   (SIGKILL: no ``except:`` in the student's code can swallow it) and scores 0 on its criterion
   with the reason "time limit"; the next call starts a new worker;
3. arms tripwires in the worker, per check, on the library functions the exercise re-implements
   (``rl.greedy.first_best`` for 2.2, ``rl.EpsilonGreedy``'s selection for 4.2, ...) and, always,
   on the checker's own references (``rlbook.check.ch6._watkins``, ...). A student's function
   that calls one scores 0 on that criterion, with the reason, even if it swallows the error; a
   graded function that names an internal of ``rlbook.check`` in its source is refused outright;
4. runs each check of the exercise with its hidden cases, which live only in the grader-only folder
   ``grading/`` (``grading/hidden.py``, in the repository, never in the wheel nor the student
   bundle: the package holds the visible cases and the number of hidden ones), and writes one JSON
   file per notebook plus ``summary.csv``.

The notebook's own environment plays no part: ``RLBOOK_GRADING`` is neither read nor needed.
"""

from __future__ import annotations

import ast
import csv
import importlib
import importlib.util
import io
import json
import os
import sys
import time
import types
from dataclasses import dataclass, field
from pathlib import Path

FORMAT = "rlbook-grade/1"

#: Per notebook (by its file's stem): the checks of its exercises, each with the names of the
#: student's functions it takes, in order. The names and signatures are the gradebook's keys.
EXERCISES = {
    "01-introduction": [
        ("q_update", ("q_update",)),
        ("q_learning_episode", ("my_episode",)),
        ("cliff_behaviour", ("my_cliff_experiment",)),
    ],
    "02-fundamentals": [
        ("evaluation_sweep", ("my_sweep",)),
        ("greedy_policy", ("my_greedy",)),
        ("batch_td_pass", ("my_batch_pass",)),
        ("evaluation_experiment", ("my_evaluation_experiment",)),
    ],
    "03-simulator": [
        ("learning_rate_table", ("my_chain_table",)),
        ("learning_rate_closed_form", ("my_closed_form",)),
        ("two_ways_experiment", ("my_two_ways_experiment",)),
    ],
    "04-exploration": [
        ("greedy_choice", ("my_greedy",)),
        ("epsilon_greedy_choice", ("my_epsilon_greedy",)),
        ("boltzmann_choice", ("my_boltzmann",)),
        ("frequency_update", ("my_frequency_update",)),
        ("exploration_verdict", ("my_exploration_experiment",)),
    ],
    "05-on-off-policy": [
        ("sarsa_update", ("sarsa_update",)),
        ("q_learning_update", ("q_learning_update",)),
        ("on_off_episodes", ("sarsa_update", "q_learning_update")),
        ("cliff_edge_epsilon", ("my_edge_experiment",)),
        ("edge_value", ("edge_value",)),
    ],
    "06-traces": [
        ("accumulating_trace", ("my_accumulating",)),
        ("replacing_trace", ("my_replacing",)),
        ("watkins_trace", ("my_watkins",)),
        ("safe_alpha", ("safe_alpha",)),
        ("overshoot_experiment", ("my_overshoot_experiment",)),
    ],
    "07-planning": [
        ("dyna_planning", ("dyna_planning",)),
        ("ps_reflection", ("ps_reflect",)),
        ("planning_verdict", ("my_planning_experiment",)),
    ],
    "B-methodology": [
        ("welch_interval", ("welch_interval",)),
        ("permutation_p_value", ("permutation_p_value",)),
        ("decided_comparison", ("my_experiment",)),
    ],
}

_ONESTEP = ("one_step_episode", "target_update", "sarsa_target", "qlearning_target", "expected_sarsa_target")
#: Per check: the library functions ("module:name") that the student's function re-implements and
#: must not call (a tripwire in the worker, armed while the check calls the student's function).
FORBIDDEN = {
    "q_update": tuple(f"rlbook.agents.onestep:{n}" for n in _ONESTEP),
    "q_learning_episode": tuple(f"rlbook.agents.onestep:{n}" for n in _ONESTEP),
    "evaluation_sweep": (
        "rlbook.dp:evaluation_sweep",
        "rlbook.dp:evaluate",
        "rlbook.dp:policy_evaluation",
        "rlbook.dp:exact_values",
        "rlbook.fast.dp:evaluation_sweep",
    ),
    "greedy_policy": (
        "rlbook.greedy:first_best",
        "rlbook.greedy:first_best_action",
        "rlbook.greedy:tied_best",
        "rlbook.dp:_greedy",
        "rlbook.dp:policy_improvement",
    ),
    "batch_td_pass": ("rlbook.agents.prediction:td0_batch",),
    "learning_rate_table": tuple(
        f"rlbook.figures.ch3:{n}" for n in ("chain_table", "chain_closed_form", "thesis_chain_table")
    ),
    "learning_rate_closed_form": tuple(
        f"rlbook.figures.ch3:{n}" for n in ("chain_table", "chain_closed_form", "thesis_chain_table")
    ),
    "greedy_choice": (
        "rlbook.greedy:greedy_action",
        "rlbook.explore:greedy_select",
        "rlbook.fast.greedy:greedy_action",
    ),
    "epsilon_greedy_choice": (
        "rlbook.explore:epsilon_greedy_select",
        "rlbook.greedy:greedy_action",
        "rlbook.explore:greedy_select",
        "rlbook.fast.greedy:greedy_action",
    ),
    "boltzmann_choice": (
        "rlbook.explore:boltzmann_action",
        "rlbook.explore:boltzmann_select",
        "rlbook.explore:max_boltzmann_select",
    ),
    "frequency_update": ("rlbook.explore:frequency_observe", "rlbook.explore:_learn_exploration_value"),
    "sarsa_update": tuple(f"rlbook.agents.onestep:{n}" for n in _ONESTEP),
    "q_learning_update": tuple(f"rlbook.agents.onestep:{n}" for n in _ONESTEP),
    "on_off_episodes": tuple(f"rlbook.agents.onestep:{n}" for n in _ONESTEP),
    "accumulating_trace": ("rlbook.agents.traces:mark", "rlbook.agents.traces:decay"),
    "replacing_trace": ("rlbook.agents.traces:mark", "rlbook.agents.traces:decay"),
    "watkins_trace": ("rlbook.agents.traces:mark", "rlbook.agents.traces:decay"),
    "dyna_planning": ("rlbook.agents.planning:model_update", "rlbook.agents.planning:dyna_q_episode"),
    "ps_reflection": (
        "rlbook.agents.planning:model_update",
        "rlbook.agents.planning:sweep",
        "rlbook.agents.planning:prioritized_sweeping_episode",
    ),
    "welch_interval": ("rlbook.stats:difference", "scipy.stats:ttest_ind"),
    "permutation_p_value": ("rlbook.stats:difference", "scipy.stats:permutation_test"),
    "decided_comparison": (),
}

#: The checker's own modules: every private function there is a reference the student must not call.
CHECK_MODULES = ("rlbook.check", "rlbook.check.cases") + tuple(
    f"rlbook.check.ch{n}" for n in ("1", "2", "3", "4", "5", "6", "7", "B")
)

START_LIMIT = 60.0  # seconds for a worker to start and run the notebook's imports and defs


def repository_cases() -> Path | None:
    """The grader-only folder ``grading/`` next to the package, in a checkout (never installed)."""
    root = Path(__file__).resolve().parents[2]
    folder = root / "grading"
    return folder if (folder / "hidden.py").is_file() and (root / "pyproject.toml").is_file() else None


# -- reading a notebook ----------------------------------------------------------------------------
@dataclass
class Extracted:
    """What the grader keeps of a notebook: the import statements and function definitions."""

    imports: list = field(default_factory=list)  # ast nodes, in order
    functions: dict = field(default_factory=dict)  # name -> ast.FunctionDef (the last definition)
    problems: list = field(default_factory=list)  # cells that could not be parsed, as text

    def source(self, names) -> str:
        """The source the worker runs: the imports, then ``names`` and the functions they call."""
        keep = self.closure(names)
        body = self.imports + [self.functions[n] for n in self.functions if n in keep]
        return "\n\n".join(ast.unparse(node) for node in body) + "\n"

    def closure(self, names) -> set:
        """``names`` (those defined) and every notebook function they reach by name."""
        todo = [n for n in names if n in self.functions]
        seen = set()
        while todo:
            name = todo.pop()
            if name in seen:
                continue
            seen.add(name)
            for node in ast.walk(self.functions[name]):
                if isinstance(node, ast.Name) and node.id in self.functions and node.id not in seen:
                    todo.append(node.id)
        return seen


def _cell_source(source: str) -> str:
    """A code cell without IPython's magics and shell lines (``%``, ``!``), which are not Python."""
    lines = source.splitlines()
    return "\n".join("" if line.lstrip().startswith(("%", "!")) else line for line in lines)


def extract(notebook) -> Extracted:
    """The top-level imports and function definitions of ``notebook``'s code cells (a path or a
    notebook node). Nothing is executed."""
    import nbformat

    nb = notebook if hasattr(notebook, "cells") else nbformat.read(str(notebook), as_version=4)
    out = Extracted()
    for k, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        try:
            tree = ast.parse(_cell_source(cell.source))
        except SyntaxError as error:
            out.problems.append(f"cell {k + 1}: {error.msg} (line {error.lineno})")
            continue
        for node in tree.body:
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                out.imports.append(node)
            elif isinstance(node, ast.FunctionDef):
                out.functions.pop(node.name, None)  # a later definition wins, and keeps its place
                out.functions[node.name] = node
    return out


def _bindings(imports) -> dict:
    """Names bound by the import statements -> the dotted name they stand for."""
    out = {}
    for node in imports:
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.asname:
                    out[alias.asname] = alias.name
                else:
                    root = alias.name.split(".")[0]
                    out[root] = root
        elif node.module and not node.level:
            for alias in node.names:
                out[alias.asname or alias.name] = f"{node.module}.{alias.name}"
    return out


def _dotted(node, bindings):
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    root = bindings.get(node.id, node.id)
    return ".".join([root] + parts[::-1])


def _private_of_checker(dotted) -> bool:
    parts = dotted.split(".")
    if parts[:2] != ["rlbook", "check"]:
        return False
    return any(p.startswith("_") and not p.startswith("__") for p in parts[2:])


def checker_internals(extracted: Extracted, name) -> list:
    """The internals of ``rlbook.check`` that ``name`` (or a function it calls) names in its source:
    a private name of a check module (``_watkins``, ``_reference_...``), by attribute or by import."""
    bindings = _bindings(extracted.imports)
    found = []
    for fn in sorted(extracted.closure([name])):
        local = dict(bindings)
        for node in ast.walk(extracted.functions[fn]):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                local.update(_bindings([node]))
                for alias in node.names:
                    full = f"{node.module}.{alias.name}" if isinstance(node, ast.ImportFrom) else alias.name
                    if isinstance(node, ast.ImportFrom) and node.module and _private_of_checker(full):
                        found.append(full)
        for node in ast.walk(extracted.functions[fn]):
            if isinstance(node, ast.Attribute):
                dotted = _dotted(node, local)
                if dotted and _private_of_checker(dotted):
                    found.append(dotted)
            elif isinstance(node, ast.Name) and node.id in local and _private_of_checker(local[node.id]):
                found.append(local[node.id])
    return sorted(set(found))


# -- the worker ------------------------------------------------------------------------------------
class _Tripped(BaseException):
    """Raised in the worker when a student's function calls a forbidden function."""


def _namespace_of(obj):
    """The attributes of an object, for a picklable stand-in (workspaces of classes made at run time)."""
    import numpy as np

    names = {}
    if hasattr(obj, "__dict__"):
        names.update(vars(obj))
    for klass in type(obj).__mro__:
        for slot in getattr(klass, "__slots__", ()):
            if hasattr(obj, slot) and not slot.startswith("__"):
                names[slot] = getattr(obj, slot)
    for attr in dir(obj):  # parameters read through properties (a learner's alpha, gamma, ...)
        if attr.startswith("_") or attr in names:
            continue
        try:
            value = getattr(obj, attr)
        except Exception:  # noqa: BLE001
            continue
        if not callable(value) or isinstance(value, np.ndarray):
            names[attr] = value
    return names


def _dumps(value) -> bytes:
    """``value`` for the other process (rlbook/check/wire.py: plain data, never a pickle); an object
    whose class the other side may not have (a learner's workspace of a class made at run time)
    travels as a SimpleNamespace of its attributes."""
    from .wire import encode

    return encode(value, _namespace_of)


def _loads(data: bytes):
    from .wire import decode

    return decode(data)


def _install_tripwires(names, namespace, state):
    """Tripwires on ``names`` ("module:name"): a plain function gets new code (so every reference to
    it, even one taken before, trips); anything else is replaced in its module and in the
    student's namespace. A tripwire records its name; when armed it raises, else it passes on."""

    def make(key, original):
        def tripwire(*args, **kwargs):
            if key in state["armed"] or state["always"](key):
                state["hits"].append(key)
                raise _Tripped(f"{key} may not be called here")
            return original(*args, **kwargs)

        return tripwire

    for key in names:
        module_name, _, attr = key.partition(":")
        module = sys.modules.get(module_name)
        if module is None:
            try:
                module = importlib.import_module(module_name)
            except Exception:  # noqa: BLE001 - a library module not there (no scipy, say): nothing to guard
                continue
        target = module
        *owners, last = attr.split(".")
        for owner in owners:
            target = getattr(target, owner, None)
        obj = getattr(target, last, None) if target is not None else None
        if obj is None:
            continue
        if isinstance(obj, types.FunctionType) and not obj.__code__.co_freevars:
            copy = types.FunctionType(obj.__code__, obj.__globals__, obj.__name__, obj.__defaults__)
            copy.__kwdefaults__ = obj.__kwdefaults__
            trip = make(key, copy)
            holder = f"__rlbook_tripwire_{abs(hash(key))}"
            obj.__globals__[holder] = trip
            code = compile(f"def _t(*args, **kwargs):\n    return {holder}(*args, **kwargs)\n", key, "exec")
            obj.__code__ = next(c for c in code.co_consts if isinstance(c, types.CodeType))
            obj.__defaults__ = obj.__kwdefaults__ = None
            continue
        trip = make(key, obj)
        for mod in list(sys.modules.values()):
            if getattr(mod, "__name__", "").startswith(("rlbook", "scipy")) and getattr(mod, last, None) is obj:
                setattr(mod, last, trip)
        for k, v in list(namespace.items()):
            if v is obj:
                namespace[k] = trip


def _serve(read_fd, write_fd):
    """The worker process's entry point (``python -c``): two pipes to the grader."""
    from multiprocessing.connection import Connection

    try:  # Linux: the worker dies with the grader, even one stuck in an endless loop
        import ctypes
        import signal

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
        if os.getppid() == 1:
            os._exit(1)
    except (OSError, AttributeError):
        pass
    inbox, outbox = Connection(read_fd, writable=False), Connection(write_fd, readable=False)
    source, forbidden = _loads(inbox.recv_bytes())
    _worker(inbox, outbox, source, forbidden)


def _worker(inbox, conn, source, forbidden):
    """The worker's loop: run the notebook's imports and defs, then answer calls."""
    sys.stdout = sys.stderr = open(os.devnull, "w")  # the student's prints go nowhere
    state = {"armed": set(), "hits": [], "always": lambda key: key.startswith("rlbook.check")}
    module = types.ModuleType("__student__")
    namespace = module.__dict__
    sys.modules["__student__"] = module
    try:
        exec(compile(source, "<notebook>", "exec"), namespace)
    except BaseException as error:  # noqa: BLE001 - reported as the verdict of every call
        conn.send_bytes(_dumps(("error", f"{type(error).__name__}: {_said(error)}")))
        return
    internals = []
    for name in CHECK_MODULES:
        mod = importlib.import_module(name)
        for attr, value in vars(mod).items():
            if attr.startswith("_") and not attr.startswith("__") and isinstance(value, types.FunctionType):
                if value.__module__ == name:
                    internals.append(f"{name}:{attr}")
    _install_tripwires(sorted(set(forbidden)) + internals, namespace, state)
    import inspect

    signatures = {}
    for name, value in namespace.items():
        if isinstance(value, types.FunctionType) and value.__module__ == "__student__":
            try:
                signatures[name] = str(inspect.signature(value))
            except (TypeError, ValueError):
                signatures[name] = "(*args, **kwargs)"
    conn.send_bytes(_dumps(("ready", signatures)))
    while True:
        try:
            message = _loads(inbox.recv_bytes())
        except EOFError:
            return
        name, payload, armed = message
        state["armed"], state["hits"] = set(armed), []
        try:
            args = _loads(payload)
        except Exception as error:  # noqa: BLE001
            conn.send_bytes(_dumps(("broken", f"the grader could not pass the arguments ({_said(error)})", [])))
            continue
        try:
            result = namespace[name](*args)
            outcome = ("ok", result)
        except _Tripped:
            outcome = ("raised", "RuntimeError", "a forbidden function was called")
        except NotImplementedError as error:
            outcome = ("raised", "NotImplementedError", _said(error))
        except SystemExit:
            outcome = ("exit", None)
        except BaseException as error:  # noqa: BLE001 - the student's error, passed on by name
            outcome = ("raised", type(error).__name__, _said(error))
        try:
            conn.send_bytes(_dumps((outcome, args, state["hits"])))
        except Exception as error:  # noqa: BLE001 - what the function returned cannot travel
            conn.send_bytes(_dumps((("unpicklable", f"{type(error).__name__}: {_said(error)}"), None, state["hits"])))


def _said(error) -> str:
    try:
        return str(error)
    except Exception:  # noqa: BLE001
        return "(a message that cannot be shown)"


# -- the grader's side -----------------------------------------------------------------------------
def _sync(orig, new):
    """Give ``orig`` the state ``new`` has (what the student's function did to its argument)."""
    import numpy as np

    if isinstance(orig, np.ndarray):
        if not orig.flags.writeable or (isinstance(new, np.ndarray) and np.array_equal(orig, new, equal_nan=True)):
            return
        if isinstance(new, np.ndarray) and new.shape == orig.shape:
            orig[...] = new
        elif orig.size == np.size(new):
            orig[...] = np.reshape(new, orig.shape)
    elif isinstance(orig, list) and isinstance(new, list):
        if len(orig) == len(new):
            for i, (a, b) in enumerate(zip(orig, new)):
                if isinstance(a, (list, dict, np.ndarray)) and type(a) is type(b):
                    _sync(a, b)
                else:
                    orig[i] = b
        else:
            orig[:] = new
    elif isinstance(orig, dict) and isinstance(new, dict):
        for key in list(orig):
            if key not in new:
                del orig[key]
        for key, value in new.items():
            if key in orig and isinstance(orig[key], (list, dict, np.ndarray)) and type(orig[key]) is type(value):
                _sync(orig[key], value)
            else:
                orig[key] = value
    elif isinstance(orig, tuple) and isinstance(new, tuple) and len(orig) == len(new):  # named tuples
        for a, b in zip(orig, new):
            if isinstance(a, (list, dict, np.ndarray, np.random.Generator)):
                _sync(a, b)
    elif isinstance(orig, np.random.Generator) and isinstance(new, np.random.Generator):
        orig.bit_generator.state = new.bit_generator.state
    elif hasattr(orig, "__dict__") or hasattr(type(orig), "__slots__"):
        theirs = new.__dict__ if hasattr(new, "__dict__") else {}
        for key, value in theirs.items():
            mine = getattr(orig, key, None)
            if isinstance(mine, (list, dict, np.ndarray, np.random.Generator)):
                _sync(mine, value)


class Worker:
    """The process that runs one notebook's functions; started on first use, killed on a time limit."""

    def __init__(self, source, forbidden):
        self.source, self.forbidden = source, tuple(forbidden)
        self.process = self.conn = None
        self.signatures = {}
        self.start_error = None

    def _start(self):
        import subprocess
        from multiprocessing.connection import Connection

        from_parent, to_child = os.pipe()
        from_child, to_parent = os.pipe()
        env = {k: v for k, v in os.environ.items() if k != "RLBOOK_GRADING"}
        command = f"from rlbook.check.grade import _serve; _serve({from_parent}, {to_parent})"
        self.process = subprocess.Popen(
            [sys.executable, "-c", command],
            pass_fds=(from_parent, to_parent),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env=env,
        )
        os.close(from_parent)
        os.close(to_parent)
        self.outbox = Connection(to_child, readable=False)
        self.conn = Connection(from_child, writable=False)
        self.outbox.send_bytes(_dumps((self.source, self.forbidden)))
        if not self.conn.poll(START_LIMIT):
            self.kill()
            self.start_error = f"time limit: the notebook's imports and definitions took over {START_LIMIT:g} s"
            return
        try:
            kind, value = _loads(self.conn.recv_bytes())
        except (EOFError, OSError):
            self.kill()
            self.start_error = "the notebook's imports and definitions ended the grader's worker"
            return
        if kind == "error":
            self.kill()
            self.start_error = f"the notebook's imports and definitions fail: {value}"
            return
        self.signatures = value

    def start(self):
        if self.process is None:
            self.start_error = None
            self._start()

    def kill(self):
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
            self.process.wait()
        for conn in (self.conn, getattr(self, "outbox", None)):
            if conn is not None:
                conn.close()
        self.process = self.conn = self.outbox = None

    def call(self, name, args, armed):
        from . import _CALLING, Fail

        case = getattr(_CALLING, "case", "?")
        limit = float(getattr(_CALLING, "limit", 2.0))
        if self.process is None:  # a new worker (after a time limit): its start is not the call's time
            began = time.monotonic()
            self.start()
            _CALLING.deadline = getattr(_CALLING, "deadline", began + limit) + time.monotonic() - began
        if self.start_error:
            raise Fail(self.start_error)
        deadline = getattr(_CALLING, "deadline", time.monotonic() + limit)
        try:
            payload = _dumps(tuple(args))
        except Exception as error:  # noqa: BLE001 - the grader's own limit, said plainly
            raise Fail(f"the grader could not pass the arguments of case {case} ({_said(error)})") from None
        try:
            self.outbox.send_bytes(_dumps((name, payload, tuple(armed))))
            if not self.conn.poll(max(0.05, deadline - time.monotonic())):
                self.kill()
                raise Fail(f"time limit: did not return within {limit:g} s on case {case} (an endless loop?)")
            outcome, after, hits = _loads(self.conn.recv_bytes())
        except (EOFError, OSError, ConnectionError):
            code = self.process.poll() if self.process is not None else None
            self.kill()
            raise Fail(f"your function ended the grader's worker process (exit code {code}) on case {case}") from None
        except BaseException:  # the grader's own time limit or Ctrl-C in the middle of a call
            self.kill()
            raise
        if hits:
            used = ", ".join(sorted(set(hits)))
            what = (
                "the checker's own reference"
                if all(h.startswith("rlbook.check") for h in hits)
                else "a library function"
            )
            raise Fail(
                f"your function calls {used.replace(':', '.')}, {what} that this exercise asks you to write "
                "yourself: no points for this criterion"
            )
        if after is not None:
            for orig, new in zip(args, after):
                _sync(orig, new)
        kind = outcome[0]
        if kind == "ok":
            return outcome[1]
        if kind == "exit":
            raise SystemExit
        if kind == "unpicklable":
            raise Fail(f"case {case}: what your function returned cannot be read by the grader ({outcome[1]})")
        if kind == "broken":
            raise Fail(outcome[1])
        _, type_name, message = outcome
        if type_name == "NotImplementedError":
            raise NotImplementedError(message)
        raise type(type_name, (Exception,), {})(message)


def _proxy(worker, name, signature, check):
    """A function with the student's signature whose calls run in the worker."""

    def forward(*args):
        return worker.call(name, args, FORBIDDEN.get(check, ()))

    try:
        params = signature.strip()[1:-1] if signature else "*args"
        names = [p.split("=")[0].split(":")[0].strip() for p in params.split(",") if p.strip()]
        if any(n.startswith("*") or n in ("/",) for n in names):
            raise ValueError
        text = f"def {name}({', '.join(names)}):\n    return __forward__({', '.join(names)})\n"
        space = {"__forward__": forward}
        exec(compile(text, f"<{name} in the grader's worker>", "exec"), space)
        return space[name]
    except Exception:  # noqa: BLE001 - an unusual signature: a plain forwarder
        forward.__name__ = name
        return forward


def _refused(name, reason):
    from . import Fail

    def refused(*args, **kwargs):
        raise Fail(reason)

    refused.__name__ = name
    return refused


# -- grading ---------------------------------------------------------------------------------------
def exercise_of(path: Path, extracted: Extracted) -> str | None:
    """Which exercise notebook ``path`` is: by its file name, else by the functions it defines."""
    stem = path.stem.lower()
    for key in sorted(EXERCISES, key=len, reverse=True):
        if key.lower() in stem:
            return key
    best, score = None, 0
    for key, checks in EXERCISES.items():
        names = {n for _, ns in checks for n in ns}
        hits = len(names & set(extracted.functions))
        if hits > score or (hits == score and best is not None and len(names) < len(EXERCISES[best])):
            best, score = key, hits
    return best if score else None


def student_of(path: Path, notebook, exercise) -> str:
    """The student's name: the notebook's metadata ``rlbook.student``, else the file name without the
    exercise's name ("ada-02-fundamentals.ipynb" -> "ada"), else the folder's name."""
    meta = notebook.metadata.get("rlbook", {}) if hasattr(notebook, "metadata") else {}
    if isinstance(meta, dict) and str(meta.get("student", "")).strip():
        return str(meta["student"]).strip()
    stem = path.stem
    if exercise:
        i = stem.lower().find(exercise.lower())
        if i >= 0:
            stem = stem[:i] + stem[i + len(exercise) :]
    stem = stem.strip(" -_.")
    return stem or path.parent.name


def load_cases(folder) -> dict:
    """The extra hidden cases of ``folder/hidden.py``: ``{(exercise, criterion name): [cases]}``."""
    path = Path(folder) / "hidden.py"
    spec = importlib.util.spec_from_file_location("_rlbook_grading_hidden", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return dict(module.cases())


def grade_notebook(path, cases=None) -> dict:
    """The grade of one notebook (a dict, what the JSON file holds). ``cases``: the extra hidden
    cases (:func:`load_cases`), or None when no grader-only folder is there (``hidden_ran`` False)."""
    import nbformat

    from .. import __version__
    from .. import check as rlcheck

    path = Path(path)
    nb = nbformat.read(str(path), as_version=4)
    extracted = extract(nb)
    exercise = exercise_of(path, extracted)
    result = {
        "format": FORMAT,
        "notebook": str(path),
        "student": student_of(path, nb, exercise),
        "exercise": exercise,
        "rlbook": __version__,
        "hidden_ran": cases is not None,
        "checks": [],
        "criteria": [],
        "problems": list(extracted.problems),
    }
    if exercise is None:
        result["problems"].append("no graded function of any exercise is defined in this notebook")
        return _totals(result)
    graded = sorted({n for _, names in EXERCISES[exercise] for n in names})
    forbidden = sorted({f for check, _ in EXERCISES[exercise] for f in FORBIDDEN.get(check, ())})
    worker = Worker(extracted.source(graded), forbidden)
    worker.start()
    previous = (rlcheck._GRADER.active, rlcheck._GRADER.extra)
    rlcheck._GRADER.active, rlcheck._GRADER.extra = True, (None if cases is None else dict(cases))
    try:
        for check, names in EXERCISES[exercise]:
            functions = []
            for name in names:
                if name not in extracted.functions:
                    functions.append(_refused(name, f"the notebook defines no function {name}"))
                    continue
                internals = checker_internals(extracted, name)
                if internals:
                    functions.append(
                        _refused(
                            name,
                            f"{name} uses the checker's internals ({', '.join(internals)}): no points for this "
                            "criterion",
                        )
                    )
                    continue
                node = extracted.functions[name]
                signature = "(" + ast.unparse(node.args) + ")"
                functions.append(_proxy(worker, name, signature, check))
            report = getattr(rlcheck, check)(*functions, quiet=True)
            result["checks"].append({"check": check, "title": report.title, "functions": list(names)})
            for c in report.criteria:
                reason = c.reason
                if not c.passed and "did not return within" in reason and "time limit" not in reason:
                    reason = "time limit: " + reason
                result["criteria"].append(
                    {
                        "check": check,
                        "exercise": rlcheck._exercise_of(report.title),
                        "name": c.name,
                        "points": c.points if c.passed else 0,
                        "max_points": c.points,
                        "passed": bool(c.passed),
                        "reason": reason,
                    }
                )
    finally:
        rlcheck._GRADER.active, rlcheck._GRADER.extra = previous
        worker.kill()
    return _totals(result)


def _totals(result):
    result["points"] = sum(c["points"] for c in result["criteria"])
    result["max_points"] = sum(c["max_points"] for c in result["criteria"])
    result["passed"] = bool(result["criteria"]) and all(c["passed"] for c in result["criteria"])
    return result


SUMMARY_COLUMNS = (
    "student",
    "exercise",
    "notebook",
    "points",
    "max_points",
    "passed",
    "hidden_ran",
    "rlbook",
    "grading",
)


def grade(notebooks, out, *, cases_folder=None, log=print) -> list:
    """Grade ``notebooks`` into ``out``: one JSON per notebook (named after it) and ``summary.csv``.
    ``cases_folder``: the grader-only folder (default: ``grading/`` of this checkout, if any)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    folder = Path(cases_folder) if cases_folder else repository_cases()
    if folder is not None and not (folder / "hidden.py").is_file():
        raise ValueError(f"{folder} has no hidden.py: give the repository's grading/ folder")
    cases = load_cases(folder) if folder is not None else None
    if cases is None:
        log(
            "rlbook grade: no grader-only folder (grading/): the hidden cases of grading/ do not run (hidden_ran false)"
        )
    rows, written = [], []
    for notebook in notebooks:
        notebook = Path(notebook)
        try:
            result = grade_notebook(notebook, cases)
        except Exception as error:  # noqa: BLE001 - a notebook that cannot be read: a warning, the others go on
            log(f"rlbook grade: skipped {notebook}: {type(error).__name__}: {_said(error)}")
            continue
        name = notebook.stem
        target = out / f"{name}.json"
        k = 2
        while target in written:
            target = out / f"{name}-{k}.json"
            k += 1
        target.write_text(json.dumps(result, indent=1) + "\n")
        written.append(target)
        rows.append({**{k: result.get(k) for k in SUMMARY_COLUMNS}, "grading": True})
        log(f"{target}: {result['student']} {result['exercise']} {result['points']}/{result['max_points']}")
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=SUMMARY_COLUMNS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    (out / "summary.csv").write_text(buffer.getvalue())
    return written
