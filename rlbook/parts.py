"""Declare once: the parameters of every learner and strategy, and the registry of their code.

A *part* (a learner such as ``rl.Sarsa`` or an exploration strategy such as ``rl.EpsilonGreedy``)
declares its parameters once, in its class body, like a dataclass::

    class EpsilonGreedy(Strategy):
        epsilon = Real(0.1, low=0.0, high=1.0, doc="probability of a uniformly random action")

and everything else follows from that declaration (DESIGN.md principle 8): the constructor
(positional in declaration order, or by keyword), validation at the door with a message that names
the parameter, the value and the range, ``repr`` (which evaluates back to an equal part),
equality, hashing, ``get_params`` and ``replace``. Assigning a parameter later is checked too.

Registering a part ties it to its two implementations::

    @register(select=epsilon_greedy_select, kernel="epsilon_greedy_select")
    class EpsilonGreedy(Strategy): ...

* the **reference** functions, plain Python written to be read (a learner gives ``episode=``, a
  strategy ``select=`` and optionally ``observe=``);
* the **kernel**, their numba twins, named by function name in the mirrored module under
  ``rlbook.fast`` (``rlbook.explore`` -> ``rlbook.fast.explore``), or as ``"module:name"``, or
  given as the compiled functions themselves. A name that the module does not define fails here,
  at registration, without importing numba. ``kernel=None``: the part runs on the reference
  backend only, and ``backend="numba"`` refuses it by name.

What a run hands the code of a part is its **workspace** (principle 7): one named tuple per run
holding the part's parameters as typed scalars (a choice becomes its index in ``choices``) and the
per-run arrays the part allocates for a given MDP (``arrays(mdp)``: traces, models, counts). Both
backends receive the same named tuple; in the kernels its class is also what selects the part's
code at compile time (``rlbook/fast/registry.py``, ``kernel_of``).
"""

from __future__ import annotations

import ast
import importlib.util
import inspect
import math
import numbers
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._validate import check_choice, check_int, check_real

_MISSING = object()
_WORKSPACE_NAMES: set = set()


# -- parameter declarations ----------------------------------------------------------------------
class Param:
    """One declared parameter: a default, a check, a line of documentation."""

    kernel = True  # whether the workspace carries it as a typed scalar

    def __init__(self, default, doc: str = ""):
        self.default = default
        self.doc = doc
        self.name = None

    def __set_name__(self, owner, name):
        self.name = name

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        return obj.__dict__[self.name]

    def __set__(self, obj, value):
        obj.__dict__[self.name] = self.check(value)

    def check(self, value):  # pragma: no cover - every subclass overrides it
        raise NotImplementedError

    def to_kernel(self, value):
        """The value as the workspace stores it."""
        return value

    def describe(self) -> str:
        return ""


class Real(Param):
    """A finite real number in an interval (open or closed at either end)."""

    def __init__(self, default, low=None, high=None, *, low_open=False, high_open=False, also=(), doc=""):
        super().__init__(default, doc)
        self.low, self.high, self.low_open, self.high_open = low, high, low_open, high_open
        self.also = tuple(also)  # single values allowed besides the interval (0: "off")

    def check(self, value):
        if self.also and isinstance(value, numbers.Real) and not isinstance(value, bool) and value in self.also:
            return float(value)
        try:
            value = check_real(self.name, value, self.low, self.high, low_open=self.low_open, high_open=self.high_open)
            if math.isinf(value):  # an open end is still a finite number: inf in a kernel makes NaN
                raise ValueError(f"{self.name} must be a finite number, got {value!r}")
            return value
        except ValueError as error:
            if not self.also:
                raise
            extra = " or ".join(f"{v:g}" for v in self.also)
            raise ValueError(f"{error} (or exactly {extra})") from None

    def to_kernel(self, value):
        return float(value)

    def describe(self):
        left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        extra = "".join(f" or {v:g}" for v in self.also)
        return f"real in {left}{lo}, {hi}{right}{extra}"

    def bad_values(self):
        """Values the check must refuse (the conformance suite tries them)."""
        bad = [math.nan, "0.5", None, True]
        if self.low is not None:
            low_bad = self.low if self.low_open else self.low - 1.0
            bad.append(low_bad if low_bad not in self.also else self.low - 1.0)
        if self.high is not None:
            bad.append(self.high if self.high_open else self.high + 1.0)
        if self.low is None and self.high is None:
            bad.append(math.inf)
        return bad


INT_BOUND = 2**62  # where an Int without a declared bound stops: the kernels hold it in an int64


class Int(Param):
    """An integer in [low, high] (an open end stops at +-2**62, which the kernels' int64 holds)."""

    def __init__(self, default, low=None, high=None, *, doc=""):
        super().__init__(default, doc)
        self.low, self.high = low, high

    def check(self, value):
        low = -INT_BOUND if self.low is None else self.low
        return check_int(self.name, value, low, INT_BOUND if self.high is None else self.high)

    def to_kernel(self, value):
        return int(value)

    def describe(self):
        return f"integer in [{'-inf' if self.low is None else self.low}, {'inf' if self.high is None else self.high}]"

    def bad_values(self):
        bad = [1.5, "1", None, True]
        if self.low is not None:
            bad.append(self.low - 1)
        if self.high is not None:
            bad.append(self.high + 1)
        return bad


class Bool(Param):
    """True or False."""

    def check(self, value):
        if not isinstance(value, (bool, np.bool_)):
            raise TypeError(f"{self.name} must be True or False, got {value!r}")
        return bool(value)

    def describe(self):
        return "True or False"

    def bad_values(self):
        return [1, "yes", None]


class Choice(Param):
    """One of a few named options; the workspace holds its index in ``choices``."""

    def __init__(self, default, choices, *, doc=""):
        super().__init__(default, doc)
        self.choices = tuple(choices)

    def check(self, value):
        return check_choice(self.name, value, self.choices)

    def to_kernel(self, value):
        return self.choices.index(value)

    def describe(self):
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def bad_values(self):
        return ["no-such-option", None, 1]


class PartParam(Param):
    """A parameter that is itself a part (a learner's exploration strategy); not a kernel scalar."""

    kernel = False

    def __init__(self, default_factory, base, *, noun, doc=""):
        super().__init__(None, doc)
        self.default_factory, self.base, self.noun = default_factory, base, noun

    def check(self, value):
        base = self.base()
        short = base.__name__.lower()
        if isinstance(value, type) and issubclass(value, base):
            raise TypeError(f"{self.name} must be a {short} instance such as {value.__name__}(), got the class itself")
        if not isinstance(value, base):
            raise TypeError(f"{self.name} must be an {self.noun} (e.g. {base.example}), got {value!r}")
        return value

    def describe(self):
        return f"an {self.noun}"

    def bad_values(self):
        return [None, 0.1, "epsilon-greedy"]


# -- parts -----------------------------------------------------------------------------------------
class _Made:
    """A part-valued default as a signature shows it: the factory's product, made when shown."""

    def __init__(self, factory):
        self.factory = factory

    def __repr__(self):
        return repr(self.factory())


class Part:
    """Base class of learners and strategies: parameters from the declaration, nothing else."""

    example = ""
    ARRAYS: tuple = ()  # names of the per-run arrays that ``arrays(mdp)`` returns
    # The arrays among them that a run's result keeps as they stand at each run's end
    # (``RunResult.final_state``, name -> (runs, ...)): a model, the last traces, exploration values.
    FINAL_STATE: tuple = ()
    _params: dict = {}

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        params = {}
        for klass in reversed(cls.__mro__):  # base classes' parameters first, in declaration order
            for name, value in vars(klass).items():
                if isinstance(value, Param):
                    params.pop(name, None)
                    params[name] = value
        cls._params = params
        # The declared parameters as the constructor's signature: help(), inspect and tab completion
        # show ``Sarsa(alpha=0.1, gamma=0.99, explore=EpsilonGreedy(epsilon=0.1), ...)``.
        cls.__signature__ = inspect.Signature(
            [
                inspect.Parameter(
                    n,
                    inspect.Parameter.POSITIONAL_OR_KEYWORD,
                    default=_Made(p.default_factory) if isinstance(p, PartParam) else p.default,
                )
                for n, p in params.items()
            ]
        )
        # A named tuple class of its own per part: numba types a workspace by its class, and that
        # type is what selects the part's kernel at compile time. It is made here, with the class,
        # and lives on it (``Sarsa.Workspace``) so that pickle, and numba's on-disk cache, find it
        # by name in any process.
        # Its __name__ must be unique too: numba's dispatcher tells named tuples apart by class name
        # (two classes both called "Workspace" would share one compiled kernel).
        fields = tuple(n for n, p in params.items() if p.kernel) + tuple(cls.ARRAYS)
        name = f"{cls.__name__}Workspace"
        while name in _WORKSPACE_NAMES:
            name += "_"
        _WORKSPACE_NAMES.add(name)
        ws = NamedTuple(name, [(f, object) for f in fields])
        ws.__qualname__ = f"{cls.__qualname__}.Workspace"
        ws.__module__ = cls.__module__
        ws.part = cls
        cls.Workspace = ws

    def __init__(self, *args, **kwargs):
        names = list(self._params)
        if len(args) > len(names):
            raise TypeError(
                f"{type(self).__name__} takes at most {len(names)} positional arguments "
                f"({', '.join(names)}), got {len(args)}"
            )
        given = dict(zip(names, args))
        for key, value in kwargs.items():
            if key not in self._params:
                allowed = ", ".join(names) or "none"
                raise TypeError(f"{type(self).__name__} has no parameter {key!r}; its parameters are: {allowed}")
            if key in given:
                raise TypeError(f"{type(self).__name__} got {key!r} both by position and by keyword")
            given[key] = value
        for name, param in self._params.items():
            value = given.get(name, _MISSING)
            if value is _MISSING:
                value = param.default_factory() if isinstance(param, PartParam) else param.default
            setattr(self, name, value)  # Param.__set__ validates

    # -- derived from the declaration --
    @classmethod
    def param_specs(cls) -> dict:
        """The declared parameters: name -> Param (default, check, doc)."""
        return dict(cls._params)

    def get_params(self) -> dict:
        return {name: getattr(self, name) for name in self._params}

    def replace(self, **changes):
        """A copy with some parameters changed (checked like the constructor's)."""
        return type(self)(**(self.get_params() | changes))

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    def __eq__(self, other):
        return type(self) is type(other) and self.get_params() == other.get_params()

    def __hash__(self):
        return hash((type(self).__name__, tuple(self.get_params().items())))

    # -- what a run hands the part's code --
    def arrays(self, mdp) -> dict:
        """The part's own per-run arrays for ``mdp``, one per name in ``ARRAYS``; none by default.

        Each run starts from the values returned here (the kernels copy them back at the start of
        every run), so put initial values in, not just shapes."""
        return {}

    def workspace(self, mdp):
        """The named tuple the part's reference function and kernel receive for one run: its
        parameters as typed scalars, then its arrays."""
        scalars = {name: p.to_kernel(getattr(self, name)) for name, p in self._params.items() if p.kernel}
        arrays = self.arrays(mdp)
        if tuple(arrays) != tuple(self.ARRAYS):
            raise TypeError(
                f"{type(self).__name__}.arrays() must return the arrays named in ARRAYS "
                f"{tuple(self.ARRAYS)}, in that order; got {tuple(arrays)}"
            )
        arrays = {name: np.ascontiguousarray(arr) for name, arr in arrays.items()}
        return self.Workspace(**scalars, **arrays)


# -- the registry ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Entry:
    """What the registry knows of one part."""

    part: type
    role: str  # "learner" or "strategy"
    reference: dict  # role function name -> plain Python function
    kernel: dict | None  # role function name -> (module, name) or compiled function; None: no kernel

    @property
    def name(self) -> str:
        return self.part.__name__

    @property
    def has_kernel(self) -> bool:
        return self.kernel is not None

    def kernel_function(self, role_function: str):
        """The compiled twin of one role function (imported on first use)."""
        ref = self.kernel[role_function]
        if not isinstance(ref, tuple):
            return ref
        module, name = ref
        return getattr(importlib.import_module(module), name)


REGISTRY: dict[type, Entry] = {}

# The functions each role provides: required ones first, then optional ones.
# A learner's optional functions are the pieces its episode asks for: ``one_step_episode``
# (rlbook/agents/onestep.py) asks for a ``target`` or an ``update``.
ROLES = {
    "learner": (("episode",), ("target", "update")),
    "strategy": (("select",), ("observe", "policy")),
}


def register(*, kernel="auto", **functions):
    """Class decorator: register a part with its reference functions and its kernel.

    ``kernel``: the kernel function name(s) in the mirrored ``rlbook.fast`` module (a string for the
    one required function, e.g. ``"dyna_q_episode"``, or a dict of role function -> name), or
    ``"module:name"``, or compiled function objects; ``"auto"`` takes the reference functions'
    own names; ``None`` registers a reference-only part.
    """

    def decorate(cls):
        role = "learner" if _is_learner(cls) else "strategy" if _is_strategy(cls) else None
        if role is None:
            raise TypeError(f"register() takes a Learner or Strategy subclass, got {cls!r}")
        required, optional = ROLES[role]
        missing = [f for f in required if f not in functions]
        unknown = [f for f in functions if f not in required + optional]
        if missing or unknown:
            raise TypeError(
                f"register({cls.__name__}) needs {', '.join(required)} "
                f"(optional: {', '.join(optional) or 'none'}); "
                f"missing {missing or 'nothing'}, unknown {unknown or 'nothing'}"
            )
        for key, fn in functions.items():
            if not callable(fn):
                raise TypeError(f"register({cls.__name__}): {key} must be a function, got {fn!r}")
        # An episode that is a shared skeleton names the pieces it needs (one of them at least).
        needs = getattr(functions.get("episode"), "needs_one_of", ())
        if needs and not any(f in functions for f in needs):
            raise TypeError(
                f"register({cls.__name__}): its episode, {functions['episode'].__name__}, needs "
                f"{' or '.join(needs)}= as well (the piece it asks the learner for)"
            )
        REGISTRY[cls] = Entry(cls, role, dict(functions), _resolve_kernel(cls, kernel, functions))
        return cls

    return decorate


def entry(part) -> Entry:
    """The registry entry of a part (instance or class), or a TypeError that says how to register."""
    cls = part if isinstance(part, type) else type(part)
    # A subclass of a registered part inherits its registration (the nearest registered class).
    found = next((REGISTRY[c] for c in cls.__mro__ if c in REGISTRY), None)
    if found is None:
        raise TypeError(
            f"{cls.__name__} is not registered: decorate the class with "
            f"@rl.register(...) giving its reference function(s) (see rlbook/parts.py)"
        )
    return found


def missing_roles(learner_cls, strategy_cls) -> list:
    """The strategy roles a learner needs (its ``STRATEGY_ROLES``, e.g. Expected SARSA's ``policy``)
    that the strategy does not register."""
    have = entry(strategy_cls).reference
    return [role for role in getattr(learner_cls, "STRATEGY_ROLES", ()) if role not in have]


def check_roles(agent) -> None:
    """Refuse, by name, a learner paired with a strategy that lacks a role the learner needs."""
    missing = missing_roles(type(agent), type(agent.explore))
    if missing:
        raise TypeError(
            f"{type(agent).__name__} needs its strategy's {' and '.join(missing)} role, which "
            f"{type(agent.explore).__name__} does not register: use a built-in strategy, or register "
            f"{', '.join(f'{m}=...' for m in missing)} for it (rlbook/explore.py lists the roles)"
        )


def registered(role: str | None = None) -> list[Entry]:
    """Every registered part (of one role), in registration order."""
    return [e for e in REGISTRY.values() if role is None or e.role == role]


def _resolve_kernel(cls, kernel, functions):
    if kernel is None:
        return None
    if kernel == "auto":
        kernel = {key: fn.__name__ for key, fn in functions.items()}
    elif not isinstance(kernel, dict):
        first = ROLES["learner" if _is_learner(cls) else "strategy"][0][0]
        kernel = {first: kernel}
    resolved = {}
    for key, ref in kernel.items():
        if key not in functions:
            raise TypeError(f"register({cls.__name__}): a kernel for {key!r} needs a reference {key} too")
        if callable(ref):
            resolved[key] = ref
            continue
        module, _, name = ref.rpartition(":")
        module = module or _mirror_module(functions[key])
        _check_defined(cls, module, name)
        resolved[key] = (module, name)
    uncovered = [key for key in functions if key not in resolved]
    if uncovered:
        raise TypeError(
            f"register({cls.__name__}): kernel= gives no kernel for {', '.join(map(repr, uncovered))}; "
            "give one for every function registered (a dict of role -> kernel), or kernel=None to run "
            "on the reference backend only"
        )
    return resolved


def _mirror_module(fn) -> str:
    """``rlbook.agents.onestep`` -> ``rlbook.fast.onestep``; ``rlbook.explore`` -> ``rlbook.fast.explore``."""
    module = fn.__module__
    parts = module.split(".")
    if parts[0] != "rlbook":
        raise TypeError(
            f"{fn.__qualname__} lives outside rlbook: name its kernel as 'module:name' or pass the compiled function"
        )
    leaf = parts[-1]
    return f"rlbook.fast.{leaf}"


def _check_defined(cls, module, name):
    """Fail at registration if ``module`` does not define ``name``, without importing it (the
    kernel modules import numba, which ``import rlbook`` does not pay for)."""
    spec = importlib.util.find_spec(module)
    if spec is None or spec.origin is None:
        raise ImportError(f"register({cls.__name__}): kernel module {module!r} not found")
    with open(spec.origin, encoding="utf-8") as f:
        tree = ast.parse(f.read(), spec.origin)
    defined = {node.name for node in tree.body if isinstance(node, (ast.FunctionDef, ast.ClassDef))}
    defined |= {
        t.id for node in tree.body if isinstance(node, ast.Assign) for t in node.targets if isinstance(t, ast.Name)
    }
    if name not in defined:
        raise ImportError(f"register({cls.__name__}): {module} defines no kernel named {name!r}")


def _is_learner(cls) -> bool:
    return any(k.__name__ == "Learner" and k.__module__ == "rlbook.agents.base" for k in cls.__mro__)


def _is_strategy(cls) -> bool:
    return any(k.__name__ == "Strategy" and k.__module__ == "rlbook.explore" for k in cls.__mro__)


def kernel_missing(parts) -> list[str]:
    """Names of the parts (among ``parts``) that have no kernel."""
    return [entry(p).name for p in parts if not entry(p).has_kernel]


def is_number(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, bool)
