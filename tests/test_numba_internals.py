"""The numba internals the kernels rely on, and the source-keyed kernel cache (rlbook/fast/__init__.py).

The kernels use parts of numba that are not its stable public API: ``njit(_nrt=False)``, llvmlite IR
built inside ``numba.extending.intrinsic`` (atomic loads and stores among it), ``overload`` dispatch
on ``typing.NamedTuple`` classes, custom types (``typeof_impl``, ``register_model``, ``unbox``,
``make_attribute_wrapper``) and the on-disk cache. numba is pinned to the tested minor version in
pyproject.toml; when one of these tests fails after an upgrade, it says in plain words which of
these broke, so the kernels can be ported (or the pin kept) knowingly.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
import threading
import time
import tomllib
from contextlib import contextmanager
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np
import pytest
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic, overload

ROOT = Path(__file__).resolve().parent.parent
ADVICE = (
    f"rlbook/fast relies on this numba internal, which numba {numba.__version__} has changed. "
    "Install the tested versions (make test uses constraints.txt) or port rlbook/fast to the new "
    "numba and then widen the numba pin in pyproject.toml."
)


@contextmanager
def relied_on(what):
    """Turn any error inside into a failure that names the internal and what to do."""
    try:
        yield
    except Exception as exc:  # any error here means the internal changed
        pytest.fail(f"{what} no longer works: {type(exc).__name__}: {exc}\n{ADVICE}", pytrace=False)


def run_python(code, env, cwd):
    proc = subprocess.run([sys.executable, "-c", code], env=env, cwd=cwd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, f"child Python failed:\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


# -- the version ---------------------------------------------------------------------------------


def test_numba_version_is_the_tested_one():
    from packaging.requirements import Requirement

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    (spec,) = [Requirement(d).specifier for d in deps if Requirement(d).name == "numba"]
    assert spec.contains(numba.__version__), (
        f"numba {numba.__version__} is installed but the kernels are tested with numba{spec} "
        "(pyproject.toml). Run `make test` (it installs from constraints.txt), or port rlbook/fast "
        "and widen the pin."
    )


# -- njit(_nrt=False) ----------------------------------------------------------------------------


@njit(inline="always")
def _twice(a, i):
    return a[i] * 2.0


def test_njit_without_reference_counting_compiles_and_runs():
    with relied_on("njit(_nrt=False) (the run kernels compile without reference counting)"):

        @njit(nogil=True, _nrt=False)
        def total(a):
            t = 0.0
            for i in range(a.shape[0]):
                t += _twice(a, i)  # an array passed to an inlined helper: refcounted unless _nrt=False
            return t

        assert total(np.arange(5.0)) == 20.0
        llvm = "\n".join(total.inspect_llvm().values())
    assert total.targetoptions.get("_nrt") is False, f"njit dropped the _nrt=False option. {ADVICE}"
    assert "NRT_incref" not in llvm and "NRT_decref" not in llvm, (
        f"a function compiled with _nrt=False still counts references (NRT_incref/decref in its IR). {ADVICE}"
    )


# -- intrinsic with llvmlite atomics (the stop flag) ---------------------------------------------


@intrinsic
def _load_monotonic(typingctx, arr, i):
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        aryty, ity = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        idx = context.cast(builder, args[1], ity, types.intp)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [idx])
        return builder.load_atomic(ptr, "monotonic", 8)

    return types.int64(arr, i), codegen


@intrinsic
def _store_monotonic(typingctx, arr, i, value):
    if not (
        isinstance(arr, types.Array)
        and arr.dtype == types.int64
        and isinstance(i, types.Integer)
        and isinstance(value, types.Integer)
    ):
        return None

    def codegen(context, builder, signature, args):
        aryty, ity, vty = signature.args
        ary = context.make_array(aryty)(context, builder, args[0])
        idx = context.cast(builder, args[1], ity, types.intp)
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [idx])
        builder.store_atomic(context.cast(builder, args[2], vty, types.int64), ptr, "monotonic", 8)
        return context.get_dummy_value()

    return types.void(arr, i, value), codegen


def test_intrinsic_atomic_load_and_store_poll_a_flag():
    limit = 10**11  # unreachable in the test's time unless the load was hoisted out of the loop

    with relied_on("numba.extending.intrinsic with llvmlite load_atomic/store_atomic (the stop flag)"):

        @njit(nogil=True, _nrt=False)
        def spin(flag, limit):
            n = 0
            while n < limit and _load_monotonic(flag, 0) == 0:
                n += 1
            _store_monotonic(flag, 1, n + 1)
            return n

        warm = np.array([1, 0], dtype=np.int64)
        assert spin(warm, limit) == 0 and warm[1] == 1  # compiles; the flag is already up
        llvm = "\n".join(spin.inspect_llvm().values())

    assert "load atomic" in llvm and "store atomic" in llvm and "monotonic" in llvm, (
        f"the atomic load/store did not reach the LLVM IR. {ADVICE}"
    )

    flag = np.zeros(2, dtype=np.int64)
    result = []
    worker = threading.Thread(target=lambda: result.append(spin(flag, limit)), daemon=True)
    worker.start()
    time.sleep(0.05)
    flag[0] = 1  # what the Python side does to stop a running kernel
    worker.join(timeout=20)
    assert not worker.is_alive() and result, f"a kernel polling an atomic flag did not see it set. {ADVICE}"
    assert 0 <= result[0] < limit, (
        f"the kernel's loop ran to its limit: the atomic load was hoisted out of the loop. {ADVICE}"
    )
    assert flag[1] == result[0] + 1, f"the atomic store did not reach the array. {ADVICE}"


# -- overload dispatch on NamedTuple classes -----------------------------------------------------


class _Scale(NamedTuple):  # homogeneous: numba types it as NamedUniTuple
    factor: float


class _Shift(NamedTuple):  # heterogeneous: numba types it as NamedTuple
    by: float
    times: int


def _apply(params, x):
    raise NotImplementedError("compiled only")


@overload(_apply, inline="always")
def _apply_impl(params, x):
    cls = getattr(params, "instance_class", None)
    if cls is _Scale:
        return lambda params, x: x * params.factor
    if cls is _Shift:
        return lambda params, x: (x + params.by) * params.times
    return None


def test_overload_dispatches_on_namedtuple_class():
    with relied_on("overload(..., inline='always') dispatch on a NamedTuple type's instance_class"):

        @njit(nogil=True, _nrt=False)
        def total(params, xs):
            t = 0.0
            for x in xs:
                t += _apply(params, x)
            return t

        xs = np.array([1.0, 2.0, 3.0])
        scaled, shifted = total(_Scale(2.0), xs), total(_Shift(1.0, 3), xs)
        kinds = {type(sig[0]).__name__ for sig in total.signatures}
    assert (scaled, shifted) == (12.0, 27.0), (
        f"overload picked the wrong implementation for a NamedTuple class: got {scaled}, {shifted}. {ADVICE}"
    )
    assert kinds == {"NamedUniTuple", "NamedTuple"}, f"NamedTuple arguments are typed as {kinds}. {ADVICE}"


# -- a NamedTuple argument through the on-disk cache ---------------------------------------------

CACHED_MODULE = """
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload


class Scale(NamedTuple):
    factor: float


class Shift(NamedTuple):
    by: float
    times: int


def apply(params, x):
    raise NotImplementedError


@overload(apply, inline="always")
def _apply(params, x):
    cls = getattr(params, "instance_class", None)
    if cls is Scale:
        return lambda params, x: x * params.factor
    if cls is Shift:
        return lambda params, x: (x + params.by) * params.times
    return None


@njit(cache=True, nogil=True, _nrt=False)
def total(params, xs):
    t = 0.0
    for x in xs:
        t += apply(params, x)
    return t
"""

CACHED_CHILD = """
import json
import numpy as np
import cached_mod as m
xs = np.array([1.0, 2.0, 3.0])
out = [m.total(m.Scale(2.0), xs), m.total(m.Shift(1.0, 3), xs)]
stats = m.total.stats
print(json.dumps({"out": out, "hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values()),
                  "path": stats.cache_path}))
"""


def test_namedtuple_argument_round_trips_through_the_disk_cache(tmp_path):
    (tmp_path / "cached_mod.py").write_text(CACHED_MODULE)
    cache = tmp_path / "cache"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), PYTHONPATH=str(tmp_path))
    first = run_python(CACHED_CHILD, env, tmp_path)
    second = run_python(CACHED_CHILD, env, tmp_path)
    assert first["out"] == second["out"] == [12.0, 27.0], f"wrong results from a cached kernel: {first}, {second}"
    assert first["misses"] == 2 and first["hits"] == 0, f"the first run should compile both signatures: {first}"
    assert Path(first["path"]).is_relative_to(cache), f"numba ignored NUMBA_CACHE_DIR: {first['path']}"
    assert second["hits"] == 2 and second["misses"] == 0, (
        f"a kernel taking NamedTuple arguments was compiled again instead of loaded from numba's on-disk "
        f"cache ({second}); every start-up would recompile the kernels. {ADVICE}"
    )


# -- the source-keyed cache folder (rlbook/fast/__init__.py) -------------------------------------


def test_rlbook_kernels_are_cached_under_the_hash_of_what_they_depend_on():
    import importlib
    import pkgutil

    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher

    import rlbook.fast as fast
    from rlbook.fast import cache

    assert len(fast.SOURCE_HASH) == 16 and Path(fast.CACHE_DIR).name == fast.SOURCE_HASH
    assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"] == fast.CACHE_DIR
    cached = {}
    for info in pkgutil.iter_modules(fast.__path__, "rlbook.fast."):
        module = importlib.import_module(info.name)
        for name, obj in vars(module).items():
            if isinstance(obj, Dispatcher) and not isinstance(obj._cache, NullCache):
                cached[f"{info.name}.{name}"] = (Path(obj.stats.cache_path), obj.py_func.__code__.co_filename)
    assert len(cached) > 10, f"found too few cached kernels in rlbook.fast: {sorted(cached)}"
    wrong = {
        name: str(path)
        for name, (path, file) in cached.items()
        if path != fast.cache_base() / "modules" / cache.closure_hash((str(Path(file).resolve()),))
    }
    assert not wrong, f"kernels not cached under the hash of their own file's closure: {wrong}"


def test_each_loop_depends_on_its_own_learner_and_no_chapter_code():
    import rlbook as rl
    from rlbook.fast import cache, loop

    root = cache.PACKAGE_ROOT

    def files(learner):
        return {p.relative_to(root).as_posix() for p in cache.closure(loop.run_runs_for(learner).py_func.cache_roots)}

    one_step, traces, planning = files(rl.Sarsa), files(rl.SarsaLambda), files(rl.DynaQ)
    shared = {"fast/loop.py", "fast/core.py", "fast/explore.py", "fast/greedy.py", "explore.py", "parts.py"}
    assert shared <= one_step & traces & planning
    assert "fast/onestep.py" in one_step and "fast/traces.py" in traces and "fast/planning.py" in planning
    assert "fast/traces.py" not in one_step | planning and "fast/onestep.py" not in traces | planning
    for closure in (one_step, traces, planning):
        assert not {f for f in closure if f.split("/")[0] in ("figures", "widgets", "check", "plot.py")}, closure
    assert files(rl.Sarsa) == files(rl.QLearning)  # one module, one key


def test_a_relative_import_resolves_to_the_module_or_the_package(tmp_path):
    from rlbook.fast import cache

    core = cache.PACKAGE_ROOT / "fast" / "core.py"
    found = {p.relative_to(cache.PACKAGE_ROOT).as_posix() for p in cache.imported_files(core)}
    assert "agents/core.py" in found  # from ..agents.core import ...
    assert "fast/__init__.py" not in found and "agents/__init__.py" not in found


EDIT_CHILD = """
import json, rlbook as rl
from rlbook.fast import loop
world = rl.GridWorld.from_text("S.\\n.G")
out = {}
for learner in (rl.Sarsa, rl.SarsaLambda):
    rl.run(world, learner(), episodes=2, backend="numba", progress=False)
    stats = loop.run_runs_for(learner).stats
    out[learner.__name__] = [sum(stats.cache_hits.values()), sum(stats.cache_misses.values())]
print(json.dumps(out))
"""


def test_an_edit_recompiles_only_the_kernels_that_depend_on_it(tmp_path):
    copy = tmp_path / "rlbook"
    shutil.copytree(ROOT / "rlbook", copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path), MPLBACKEND="Agg")
    env.pop("RLBOOK_PROGRESS", None)

    def run():
        proc = subprocess.run(
            [sys.executable, "-c", EDIT_CHILD], env=env, cwd=tmp_path, capture_output=True, text=True, timeout=400
        )
        assert proc.returncode == 0, proc.stderr[-3000:]
        return json.loads(proc.stdout.strip().splitlines()[-1])

    assert run() == {"Sarsa": [0, 1], "SarsaLambda": [0, 1]}  # cold: both compile
    with open(copy / "fast" / "traces.py", "a") as f:
        f.write("# an edit\n")
    assert run() == {"Sarsa": [1, 0], "SarsaLambda": [0, 1]}  # only the trace learner's loop compiles again
    with open(copy / "figures" / "ch2.py", "a") as f:
        f.write("# an edit\n")
    assert run() == {"Sarsa": [1, 0], "SarsaLambda": [1, 0]}  # a chapter module: nothing compiles


def test_cache_files_land_in_the_hashed_folder(tmp_path):
    (tmp_path / "user_mod.py").write_text(
        "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n"
    )
    base = tmp_path / "base"
    child = textwrap.dedent("""
        import json, rlbook.fast as fast, user_mod
        user_mod.twice(21)
        print(json.dumps({"hash": fast.SOURCE_HASH, "path": user_mod.twice.stats.cache_path}))
    """)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(base), PYTHONPATH=str(tmp_path))
    got = run_python(child, env, ROOT)
    assert Path(got["path"]).parent == base / got["hash"]
    assert [p.name for p in base.iterdir()] == [got["hash"]]
    assert list((base / got["hash"]).rglob("*.twice-*.nbi")), "no cache index was written in the hashed folder"
    # A child that inherits the hashed NUMBA_CACHE_DIR (as a worker process would) does not nest it.
    env["NUMBA_CACHE_DIR"] = str(base / got["hash"])
    again = run_python(child, env, ROOT)
    assert again["path"] == got["path"]


def test_source_hash_follows_every_source_byte(tmp_path):
    import rlbook.fast as fast

    copy = tmp_path / "rlbook"
    shutil.copytree(fast.PACKAGE_ROOT, copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    original = fast.source_hash(copy)
    assert original == fast.source_hash(fast.PACKAGE_ROOT)
    # A helper the kernels inline lives outside the file that defines them: it must count too.
    helper = copy / "fast" / "core.py"
    data = bytearray(helper.read_bytes())
    data[-2] ^= 1
    helper.write_bytes(bytes(data))
    changed = fast.source_hash(copy)
    assert changed != original
    (copy / "agents" / "new_learner.py").write_text("")
    assert fast.source_hash(copy) not in (changed, original)
    # A chapter module holds no kernel code: editing it keeps the cache.
    before = fast.source_hash(copy)
    (copy / "figures" / "ch99.py").write_text("x = 1\n")
    assert fast.source_hash(copy) == before


def test_cache_base_from_the_environment(monkeypatch, tmp_path):
    import rlbook.fast as fast

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    assert fast.cache_base() == tmp_path
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "0123456789abcdef"))
    assert fast.cache_base() == tmp_path
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    assert fast.cache_base() == ROOT / ".numba_cache"  # run from this checkout: its own folder
    monkeypatch.setattr(fast, "checkout_cache", lambda: None)  # as an installed wheel
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert fast.cache_base() == tmp_path / "xdg" / "rlbook-numba"


def test_only_a_writable_checkout_has_a_local_cache(tmp_path):
    import rlbook.fast as fast

    assert fast.checkout_cache(ROOT) == ROOT / ".numba_cache"
    site = tmp_path / "site-packages"  # where a wheel puts rlbook/: no pyproject.toml, no Makefile
    (site / "rlbook").mkdir(parents=True)
    assert fast.checkout_cache(site) is None
    (tmp_path / "pyproject.toml").write_text("")
    assert fast.checkout_cache(tmp_path) is None  # a Makefile too, or it is not this repository
    (tmp_path / "Makefile").write_text("")
    assert fast.checkout_cache(tmp_path) == tmp_path / ".numba_cache"


CACHE_CHILD = """
import json, sys
import rlbook  # no numba yet: the command and `import rlbook` stay quick
light = "numba" not in sys.modules
from rlbook import fast, warmup
print(json.dumps({"light": light, "cache": fast.CACHE_DIR, "stamp": str(warmup.STAMP)}))
"""


@pytest.mark.timeout(300)
def test_make_and_the_rlbook_command_share_one_cache():
    # issue 21: `make` set NUMBA_CACHE_DIR=.numba_cache, the installed command (no variable) used
    # ~/.cache/rlbook-numba, so `rlbook doctor` right after `make lab` said the cache was cold.
    plain = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    as_make = dict(plain, NUMBA_CACHE_DIR=str(ROOT / ".numba_cache"))  # the Makefile's export
    elsewhere = ROOT.parent  # the command run from another folder: the same cache
    by_command, by_make = run_python(CACHE_CHILD, plain, elsewhere), run_python(CACHE_CHILD, as_make, ROOT)
    assert by_command["light"] and by_make["light"]
    assert by_command == by_make
    assert Path(by_command["cache"]).parent == ROOT / ".numba_cache"
    assert Path(by_command["stamp"]).parent == Path(by_command["cache"])


def test_numba_never_uses_intel_svml_for_exp():
    """The kernels' exp must be the C library's, as the reference's math.exp (bit-identical
    Boltzmann draws): rlbook turns SVML off before numba loads, whatever the environment."""
    import subprocess
    import sys

    code = "import rlbook.fast, numba; print(int(numba.config.DISABLE_INTEL_SVML))"
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_DISABLE_INTEL_SVML"}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "1"
