"""``run`` and ``compare``: many independent seeded runs of an agent on a world.

Seeds (DESIGN.md principle 3): run ``r`` draws from the PCG64 stream of
``SeedSequence(seed).spawn(runs)[r]``, the stream ``numpy.random.default_rng`` of that child would
give. ``spawn`` hands out children by index, so run ``r`` draws the same numbers whether 1 or 1000
runs were asked for, in whatever order or on whatever thread they are computed. ``compare`` gives
every agent the same per-run seeds (common random numbers), which makes their differences less
noisy.

Backends: ``"numba"`` runs the compiled run loop (``rlbook/fast/loop.py``) on worker threads,
``"reference"`` the readable Python loop (``rlbook/agents/loop.py``) in the calling thread; both
give identical records and Q tables. ``"auto"`` (the default) takes numba when every part (the
learner and its strategy) has a kernel, and the reference otherwise. Either way Jupyter's
interrupt stops the call within a second and raises ``KeyboardInterrupt`` (``rlbook/workers.py``).

Without numba (a browser's Python has none) everything still works: ``"auto"`` picks the reference
for every agent and, the first time, issues one ``rl.ReferenceBackendWarning`` per process
(``rlbook/scale.py``); the numbers are the ones numba would give, only slower to get, which is why
the chapters size their heavy experiments with ``rl.sized``. An explicit ``backend="numba"``
raises an ImportError that says numba is missing and how to install it or use the reference.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from copy import deepcopy

import numpy as np

from ._validate import MAX_STEPS, check_choice, check_int
from .agents.base import Learner
from .agents.core import before_step
from .agents.loop import Records, final_storage, raise_if_diverged, run_runs
from .parts import check_roles, entry, kernel_missing
from .results import Comparison, RunResult
from .scale import note_reference_backend, numba_available
from .workers import new_control, progress, run_workers
from .worlds.changing import PhaseSwitch

BACKENDS = ("auto", "numba", "reference")
MAX_RECORD_BYTES = 4 * 2**30  # the records of one call (runs x episodes, or the per-step buffers)
DEFAULT_STEP_CAP = 100_000  # per-step records kept per run when step_records=True


def _check_world(world):
    if not hasattr(world, "to_mdp"):
        raise TypeError(f"world must be a GridWorld or an MDP (anything with .to_mdp()), got {world!r}")
    return world.to_mdp()


def _check_agent(name, agent):
    if not isinstance(agent, Learner):
        raise TypeError(f"{name} must be an agent such as rl.QLearning(...), got {agent!r}")
    for part in agent.parts():
        entry(part)  # a TypeError that says how to register an unregistered part
    return agent


def _check_common(episodes, runs, seed, backend, n_jobs, max_steps, step_records):
    episodes = check_int("episodes", episodes, 1)
    runs = check_int("runs", runs, 1)
    seed = check_int("seed", seed, 0)
    check_choice("backend", backend, BACKENDS)
    n_jobs = check_int("n_jobs", n_jobs, -1)
    if n_jobs == 0:
        raise ValueError("n_jobs must be >= 1, or -1 for all cores, got 0")
    if max_steps is not None:
        max_steps = check_int("max_steps", max_steps, 1, MAX_STEPS)
    if runs * episodes * 41 > MAX_RECORD_BYTES:
        raise ValueError(
            f"runs x episodes = {runs * episodes:,} records would take over "
            f"{MAX_RECORD_BYTES // 2**30} GiB; run fewer runs or episodes per call"
        )
    if step_records is True:
        step_records = DEFAULT_STEP_CAP
    elif step_records is False or step_records is None:
        step_records = 0
    else:
        step_records = check_int("step_records", step_records, 0)
        if runs * step_records * 8 > MAX_RECORD_BYTES:
            raise ValueError(
                f"step_records={step_records:,} per run x {runs} runs would take over {MAX_RECORD_BYTES // 2**30} GiB"
            )
    return episodes, runs, seed, n_jobs, max_steps, step_records


def choose_backend(agent, backend: str) -> str:
    """The backend a call runs on: ``"auto"`` takes numba when numba imports and every part has a
    kernel; without numba it takes the reference (and says so once per process)."""
    check_roles(agent)
    missing = kernel_missing(agent.parts())
    if backend == "auto":
        if missing:
            return "reference"
        if not numba_available():
            note_reference_backend()
            return "reference"
        return "numba"
    if backend == "numba":
        if missing:
            raise ValueError(
                f"{', '.join(missing)} has no numba kernel; run it with backend='reference' "
                f"(or backend='auto', which picks the reference for it)"
            )
        from .fast import require_numba

        require_numba("backend='numba'")
    return backend


# NumPy's SeedSequence (bit_generator.pyx) and PCG64 seeding constants, for ``seed_streams``.
_M32 = 0xFFFFFFFF
_INIT_A, _MULT_A, _INIT_B, _MULT_B = 0x43B0D7E5, 0x931E8875, 0x8B51F9DD, 0x58F38DED
_MIX_L, _MIX_R = 0xCA01F9DD, 0x4973F715
_POOL = 4
_PCG_MULT_HI, _PCG_MULT_LO = 2549297995355413924, 4865540595714422341


def _words(n):
    """An integer's 32-bit words, least significant first (SeedSequence's ``_int_to_uint32_array``)."""
    out = [0] if n == 0 else []
    while n > 0:
        out.append(n & _M32)
        n >>= 32
    return out


class _Hash:
    """SeedSequence's hashmix on uint32 arrays, with its running multiplier."""

    def __init__(self):
        self.const = _INIT_A

    def __call__(self, value):
        value = value ^ np.uint32(self.const)
        self.const = (self.const * _MULT_A) & _M32
        value = value * np.uint32(self.const)
        return value ^ (value >> np.uint32(16))


def _mix(x, y):
    result = x * np.uint32(_MIX_L) - y * np.uint32(_MIX_R)
    return result ^ (result >> np.uint32(16))


def _mul64(a, b):
    """Full 64 x 64 -> 128-bit products of uint64 arrays: (high, low)."""
    m = np.uint64(_M32)
    s32 = np.uint64(32)
    a0, a1, b0, b1 = a & m, a >> s32, b & m, b >> s32
    p00, p01, p10, p11 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p00 >> s32) + (p01 & m) + (p10 & m)
    return p11 + (p01 >> s32) + (p10 >> s32) + (mid >> s32), (p00 & m) | (mid << s32)


def _pcg_step(hi, lo, inc_hi, inc_lo):
    """state * multiplier + increment, mod 2**128, on uint64 word arrays."""
    c_hi, c_lo = np.uint64(_PCG_MULT_HI), np.uint64(_PCG_MULT_LO)
    p_hi, p_lo = _mul64(lo, np.full_like(lo, c_lo))
    p_hi = p_hi + lo * c_hi + hi * c_lo
    new_lo = p_lo + inc_lo
    return p_hi + inc_hi + (new_lo < p_lo).astype(np.uint64), new_lo


# Kept (BENCHMARKS.md section 14): one SeedSequence and PCG64 per run instead costs 6-7 % of rl.run.
def seed_streams(seed: int, runs: int) -> np.ndarray:
    """The PCG64 state of every run, ``(runs, 4)`` uint64: state low, high word; increment low, high.

    Row ``r`` is the state of ``PCG64(SeedSequence(seed).spawn(runs)[r])``, computed for all runs at
    once with numpy's wrapping integer arithmetic: SeedSequence's entropy mixing and
    ``generate_state``, then PCG64's seeding (two LCG steps in 128 bits, as 64-bit words). Building
    one SeedSequence and one PCG64 per run cost about 10 us a run, 5 % of a cliff-walk call;
    this takes well under 1 us a run. tests/test_stream.py checks it against NumPy itself.
    """
    if runs >= 2**32:  # a child index of two words; never reached (the records' size bound is lower)
        raise ValueError(f"runs must be below 2**32, got {runs}")
    run_entropy = _words(seed)
    run_entropy += [0] * (_POOL - len(run_entropy))  # spawned children pad the seed to the pool size
    children = np.arange(runs, dtype=np.uint32)
    hashmix = _Hash()
    # SeedSequence.mix_entropy over run_entropy + [child]: the first pool words are the same for
    # every child, the later words (the seed's beyond 128 bits, then the child's index) differ.
    pool = [hashmix(np.full(runs, w, dtype=np.uint32)) for w in run_entropy[:_POOL]]
    for i_src in range(_POOL):
        for i_dst in range(_POOL):
            if i_src != i_dst:
                pool[i_dst] = _mix(pool[i_dst], hashmix(pool[i_src]))
    for word in [np.full(runs, w, dtype=np.uint32) for w in run_entropy[_POOL:]] + [children]:
        for i_dst in range(_POOL):
            pool[i_dst] = _mix(pool[i_dst], hashmix(word))
    # generate_state(4, uint64): 8 hashed words cycling over the pool, paired little-endian.
    const = _INIT_B
    out = []
    for i in range(8):
        v = pool[i % _POOL] ^ np.uint32(const)
        const = (const * _MULT_B) & _M32
        v = v * np.uint32(const)
        out.append((v ^ (v >> np.uint32(16))).astype(np.uint64))
    val = [out[2 * k] | (out[2 * k + 1] << np.uint64(32)) for k in range(4)]
    # PCG64's seeding: state = (val[0] << 64) | val[1], inc = ((val[2] << 64) | val[3]) * 2 + 1;
    # pcg_setseq_128_srandom_r: state = 0, step, state += seed, step.
    one = np.uint64(1)
    inc_hi = (val[2] << one) | (val[3] >> np.uint64(63))
    inc_lo = (val[3] << one) | one
    zero = np.zeros(runs, dtype=np.uint64)
    hi, lo = _pcg_step(zero, zero, inc_hi, inc_lo)
    lo2 = lo + val[1]
    hi = hi + val[0] + (lo2 < lo).astype(np.uint64)
    hi, lo = _pcg_step(hi, lo2, inc_hi, inc_lo)
    return np.stack([lo, hi, inc_lo, inc_hi], axis=1)


def new_records(runs, episodes, agent, step_cap) -> Records:
    n_episode, n_step = len(agent.EPISODE_RECORDS), len(agent.STEP_RECORDS)
    return Records(
        steps=np.zeros((runs, episodes), dtype=np.int64),
        reward=np.zeros((runs, episodes)),
        cpu_time=np.zeros((runs, episodes)),
        updates=np.zeros((runs, episodes), dtype=np.int64),
        truncated=np.zeros((runs, episodes), dtype=np.bool_),
        episode_extra=np.zeros((runs, episodes, n_episode)),
        step_extra=np.zeros((runs, step_cap if n_step else 0, n_step)),
        step_count=np.zeros((runs, n_step), dtype=np.int64),
        step_cut=np.zeros((runs, n_step), dtype=np.bool_),
    )


def _uses_outside_kernels(agent) -> bool:
    """Whether a part or its kernel lives outside the package (then the run loop is not cached:
    the cache watches the package's files only)."""
    for part in agent.parts():
        if not type(part).__module__.startswith("rlbook."):
            return True
        for ref in entry(part).kernel.values():
            module = ref[0] if isinstance(ref, tuple) else getattr(ref, "__module__", "")
            if not module.startswith("rlbook."):
                return True
    return False


# With progress=None a bar appears only once a call has taken this long: quick runs (sliders,
# tests) print nothing, long experiments show how far they are.
PROGRESS_DELAY = 2.0


def _progress(total, progress_arg, desc):
    if callable(progress_arg):
        return _Callback(total, progress_arg)
    if progress_arg is not None and not isinstance(progress_arg, bool):
        raise TypeError(
            "progress must be True, False, None (a bar for long runs only) or a function "
            f"progress(done, total) of episodes, got {progress_arg!r}"
        )
    if progress_arg is False or (progress_arg is None and os.environ.get("RLBOOK_PROGRESS") == "0"):
        return None
    return _Bar(total, desc, forced=bool(progress_arg))


def _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, step_cap, bar):
    changing = getattr(mdp, "changing", None)  # a ChangingWorld's first phase (rlbook/worlds/changing.py)
    if changing is not None:
        if backend == "numba":
            raise ValueError(
                f"{changing!r} runs on the reference backend only (the kernels read fixed tables); "
                "use backend='auto' or 'reference'"
            )
        backend = "reference"
    backend = choose_backend(agent, backend)
    tables = mdp.tables(as_lists=backend == "reference")
    if changing is not None:  # the run's own copy, overwritten at each phase's step
        tables = deepcopy(tables)
    world = tables._replace(max_steps=mdp.max_steps if max_steps is None else max_steps)
    streams = seed_streams(seed, runs)
    Q = np.empty((runs, mdp.n_states, mdp.n_actions))
    Q[:] = agent.initial_q(mdp.n_states, mdp.n_actions, mdp.terminal)
    records = new_records(runs, episodes, agent, step_cap)
    learner0, explore0 = agent.workspace(mdp), agent.explore.workspace(mdp)
    cores = max(2, os.cpu_count() or 1)  # the worker pool's size (rlbook/workers.py)
    workers = 1 if backend == "reference" else min(runs, cores if n_jobs == -1 else min(n_jobs, cores))
    control = new_control(workers)

    def copy(ws):  # each worker its own workspace, restored from the pristine one at every run start
        return type(ws)(*(a.copy() if isinstance(a, np.ndarray) else a for a in ws))

    if backend != "reference":
        from .fast.explore import for_kernel

        explore0 = for_kernel(explore0)  # the built-in strategies share one compiled loop per learner
    learner_names, explore_names = type(agent).FINAL_STATE, type(agent.explore).FINAL_STATE
    if set(learner_names) & set(explore_names):
        raise ValueError(
            f"{agent!r}: the learner and its strategy both keep {sorted(set(learner_names) & set(explore_names))}"
        )
    records = records._replace(
        learner_final=final_storage(learner0, learner_names, runs),
        explore_final=final_storage(explore0, explore_names, runs),
    )

    if backend == "reference":
        tick = bar.start().update if bar is not None else None
        switch = None if changing is None else PhaseSwitch(world, changing.phase_tables())
        before_step.switch = switch
        try:
            run_runs(world, copy(learner0), learner0, copy(explore0), explore0, Q, streams, records, control, 0, tick)
        finally:
            before_step.switch = None
    else:
        from .fast import loop

        kernel = loop.run_runs_uncached if _uses_outside_kernels(agent) else loop.run_runs_for(type(agent))
        args = [
            (world, copy(learner0), learner0, copy(explore0), explore0, Q, streams, records, control, w)
            for w in range(workers)
        ]
        _compile(kernel, args[0])  # before the bar starts: compile time is not run time
        live = bar.start() if bar is not None else None
        shown = [0]

        def on_poll():
            if live is not None:
                done = progress(control)
                if done > shown[0]:
                    live.update(done - shown[0])
                    shown[0] = done

        run_workers([lambda a=a: kernel(*a) for a in args], control, on_poll)

    raise_if_diverged(records, Q, agent)  # a run whose numbers left the floats: DivergenceError
    names = agent.EPISODE_RECORDS
    episode_records = {n: records.episode_extra[:, :, k] for k, n in enumerate(names)}
    step_records = {}
    if step_cap:
        for k, n in enumerate(agent.STEP_RECORDS):
            step_records[n] = (records.step_extra[:, :, k], records.step_count[:, k], records.step_cut[:, k])
    return RunResult(
        steps=records.steps,
        reward=records.reward,
        cpu_time=records.cpu_time,
        updates=records.updates,
        truncated=records.truncated,
        Q=Q,
        agent=repr(agent),
        world=mdp.name,
        seed=seed,
        backend=backend,
        episode_records=episode_records,
        step_records=step_records,
        final_state={
            **{n: getattr(records.learner_final, n) for n in learner_names},
            **{n: getattr(records.explore_final, n) for n in explore_names},
        },
    )


def _compile(kernel, args):
    """Compile (or load from the on-disk cache) the loop for these argument types, in this thread.
    Compilation cannot be interrupted anyway; doing it here keeps it out of the progress bar."""
    from numba import typeof
    from numba.core.errors import TypingError

    signature = tuple(typeof(a) for a in args)
    if signature not in kernel.overloads:
        try:
            kernel.compile(signature)
        except TypingError as error:
            raise _kernel_error(error, args) from None


# numba's words when code compiled without reference counting (``_nrt=False``) makes an array.
_ALLOCATES = "Only accept returning of array passed into the function as argument"


def _kernel_error(error, args) -> Exception:
    """numba's 50-line TypingError in one paragraph that says what to change; numba's own text
    stays on ``.numba_message``."""
    import re

    text = str(error)
    places = [
        (len(indent), f"{file}, line {line}")
        for indent, file, line in re.findall(r'(?m)^(\s*)File "([^"]+)", line (\d+):', text)
        if "site-packages" not in file and "rlbook/fast/" not in file
    ]
    where = f" (at {max(places)[1]})" if places else ""
    parts = ", ".join(type(ws).part.__name__ for ws in (args[1], args[3]) if hasattr(type(ws), "part"))
    if _ALLOCATES in text:
        message = (
            f"a numba kernel of {parts or 'this agent'} allocates an array{where}. The run loop is compiled "
            "without numba's reference counting, so that no step pays for it, and nothing may be allocated "
            "inside it: declare the array in the part's ARRAYS and arrays(mdp), and each run gets it, "
            "allocated once, in its workspace. Or run with backend='reference'."
        )
    else:
        last = [line.strip() for line in text.splitlines() if line.strip()][-12:]
        message = (
            f"numba could not compile the run loop for {parts or 'this agent'}{where}: a kernel uses something "
            "numba cannot type, or a role's kernel does not take the arguments its reference takes "
            f"(rlbook/parts.py lists the roles). numba's last words: {' | '.join(last[:4])}"
        )
    exc = TypeError(message)
    exc.numba_message = text
    return exc


class _Callback:
    """``progress=fn``: ``fn(done, total)`` with the episodes done so far, from the calling thread,
    as often as a bar would be updated (every episode on the reference backend, every poll of the
    worker threads on numba). The Simulator draws its own bar with it."""

    def __init__(self, total, fn):
        self.total, self.fn, self.done = total, fn, 0

    def start(self):
        return self

    def update(self, n):
        self.done += n
        self.fn(self.done, self.total)

    def close(self):
        pass


class _Bar:
    """A progress bar that appears only once ``start()`` is called (after compilation), only on
    calls that run longer than ``PROGRESS_DELAY`` unless asked for, and never when the environment
    says so (``RLBOOK_PROGRESS=0``: ``make execute`` sets it, so no bar lands in a stored notebook)."""

    def __init__(self, total, desc, forced):
        self.total, self.desc, self.forced, self.bar = total, desc, forced, None

    def start(self):
        if self.bar is None:
            from tqdm import tqdm  # text bar on stderr: nbval ignores stderr, widgets would not be ignored

            self.bar = tqdm(
                total=self.total,
                desc=self.desc,
                unit="ep",
                file=sys.stderr,
                leave=False,
                delay=0.0 if self.forced else PROGRESS_DELAY,
            )
        return self.bar

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run(
    world,
    agent,
    *,
    episodes: int,
    runs: int = 1,
    seed: int = 0,
    backend: str = "auto",
    n_jobs: int = 1,
    max_steps: int | None = None,
    progress: bool | Callable[[int, int], object] | None = None,
    step_records: bool | int = False,
) -> RunResult:
    """Run ``agent`` on ``world`` for ``episodes`` episodes, ``runs`` times from independent seeds.

    ``backend``: ``"numba"`` runs the compiled kernels, ``"reference"`` the readable Python, and
    ``"auto"`` (default) numba whenever numba is installed and every part has a kernel, else the
    reference (without numba: one ``rl.ReferenceBackendWarning`` per process); both give identical
    records and Q tables. ``n_jobs`` spreads runs over threads (-1: every core) with identical results.
    ``max_steps`` overrides the world's episode bound. ``progress``: True shows a progress bar (on
    stderr), False never, None (default) only once the call has run 2 s; a function is called as
    ``progress(done, total)`` with the episodes done instead. ``step_records``: keep the
    learner's per-step series (``True``: up to 100,000 entries a run, or that many), flagged where
    the cap cut them short. Jupyter's interrupt stops the call (``KeyboardInterrupt``).
    """
    mdp = _check_world(world)
    agent = _check_agent("agent", agent)
    episodes, runs, seed, n_jobs, max_steps, step_cap = _check_common(
        episodes, runs, seed, backend, n_jobs, max_steps, step_records
    )
    bar = _progress(episodes * runs, progress, type(agent).__name__)
    try:
        return _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, step_cap, bar)
    finally:
        if bar is not None:
            bar.close()


def compare(
    world,
    agents: dict,
    *,
    episodes: int,
    runs: int = 1,
    seed: int = 0,
    backend: str = "auto",
    n_jobs: int = 1,
    max_steps: int | None = None,
    progress: bool | Callable[[int, int], object] | None = None,
    step_records: bool | int = False,
) -> Comparison:
    """Run several named agents on the same world with the same per-run seeds."""
    mdp = _check_world(world)
    if not isinstance(agents, dict) or not agents:
        raise TypeError(f"agents must be a non-empty dict of name -> agent, got {agents!r}")
    for name, agent in agents.items():
        if not isinstance(name, str):
            raise TypeError(f"agent names must be strings, got {name!r}")
        _check_agent(f"agents[{name!r}]", agent)
    episodes, runs, seed, n_jobs, max_steps, step_cap = _check_common(
        episodes, runs, seed, backend, n_jobs, max_steps, step_records
    )
    for agent in agents.values():
        if getattr(mdp, "changing", None) is None and choose_backend(agent, backend) == "numba":  # refuses first
            # Compile every agent's loop first, so that no compile happens while the bar runs.
            _run_many(mdp, agent, 1, 1, seed, "numba", 1, 1, 0, None)
    bar = _progress(episodes * runs * len(agents), progress, "compare")
    try:
        results = {
            name: _run_many(mdp, agent, episodes, runs, seed, backend, n_jobs, max_steps, step_cap, bar)
            for name, agent in agents.items()
        }
    finally:
        if bar is not None:
            bar.close()
    return Comparison(results)
