"""Numba twin of ``rlbook/agents/loop.py``: the one run loop every learner shares.

``run_runs`` is compiled once per learner: the learner's episode kernel is found from its
workspace's class at compile time (``episode`` and ``restore`` below) and inlined. The built-in
strategies arrive as one shared workspace type and are told apart by a switch on their kind
(``Builtin`` in ``rlbook/fast/explore.py``); any other strategy gets a loop of its own.

It is compiled with ``_nrt=False`` (no reference counting): it allocates nothing, and the arrays
it is given stay alive for the call, held by the Python caller. Otherwise each inlined helper that
takes an array (Q, the stream's state, a workspace's arrays) costs an atomic increment and
decrement of that array's count at every call, which numba's pruning does not remove once the
helper has branches: two to four per step. Kept: with reference counting the cliff walk's rl.run
takes 8x as long (BENCHMARKS.md section 14).

One cycle-counter reading per episode (the end of one episode is the start of the next), turned
into seconds with two clock readings per run. The loop is
resumable at run boundaries only; a stop request abandons the runs in progress. The finiteness
check after each episode, and the mark of a diverged run, are the reference's (``rlbook/agents/loop.py``).

``run_runs_uncached`` is the same loop without the on-disk cache, for parts whose kernels live
outside the package (a test's or a notebook's): numba's cache checks only this file, so a cached
loop would keep running an edited kernel's old code.
"""

from __future__ import annotations

import functools
import inspect
import math
import types

from numba import njit
from numba.core import types as nbtypes
from numba.extending import overload

from ..agents.core import LINE, NEXT_RUN, PROGRESS, STOP
from ..agents.loop import Context
from .core import atomic_add, atomic_load, clock_ns, cycle_count, stream_of, stream_save
from .registry import kernel_of


def episode(world, learner, explore, Q, rng, ctx):
    """Compiled code only: one episode of the learner whose workspace ``learner`` is."""
    raise NotImplementedError("rlbook.fast.loop.episode is called from compiled kernels only")


def restore(workspace, pristine):
    """Compiled code only: copy every array of ``pristine`` back into ``workspace``."""
    raise NotImplementedError("rlbook.fast.loop.restore is called from compiled kernels only")


def _inline_episode(expr, caller_info, callee_info):
    """Whether numba inlines this learner's episode into the loop: the learner's ``INLINE_EPISODE``
    (the one-step learners set it).

    Left to LLVM, the episode stayed a call that passed its ~120 words of arguments on the stack at
    every episode: a tenth of a cliff-walk episode of 20 steps. The other learners' steps cost far
    more than that, and numba's IR inliner fails on the trace kernels (an unsupported op-code).
    """
    part = callee_info.signature.args[1].instance_class.part
    return bool(getattr(part, "INLINE_EPISODE", False))


@overload(episode, inline=_inline_episode)
def _episode(world, learner, explore, Q, rng, ctx):
    fn = kernel_of(learner, "episode")

    def impl(world, learner, explore, Q, rng, ctx):
        return fn(world, learner, explore, Q, rng, ctx)

    return impl


@njit(cache=True, nogil=True, inline="never")
def _copy(dst, src):
    flat_dst, flat_src = dst.reshape(dst.size), src.reshape(src.size)
    for i in range(flat_dst.shape[0]):
        flat_dst[i] = flat_src[i]


def _copy_fields(dst, src):
    """Compiled code only: ``_copy`` each array field of tuple ``src`` into the same field of ``dst``."""
    raise NotImplementedError("rlbook.fast.loop._copy_fields is called from compiled kernels only")


@overload(_copy_fields, inline="never")
def _copy_fields_impl(dst, src):
    # A workspace mixes arrays and numbers, and a loop over a tuple of mixed types does not compile:
    # copy the first field and recurse on the rest (each tail is a shorter tuple type, so it ends).
    if len(dst) == 0:
        return lambda dst, src: None
    if isinstance(dst[0], nbtypes.Array):

        def impl(dst, src):
            _copy(dst[0], src[0])
            _copy_fields(dst[1:], src[1:])

        return impl
    return lambda dst, src: _copy_fields(dst[1:], src[1:])


@overload(restore, inline="never")
def _restore(workspace, pristine):
    return lambda workspace, pristine: _copy_fields(workspace, pristine)


def keep_final(workspace, final, r):
    """Compiled code only: copy run ``r``'s final arrays into ``final`` (``rlbook/agents/loop.py``)."""
    raise NotImplementedError("rlbook.fast.loop.keep_final is called from compiled kernels only")


@overload(keep_final, inline="never")
def _keep_final(workspace, final, r):
    # ``final`` is () when the caller keeps nothing; an array without a runs axis (size 0) is not kept.
    if len(final) == 0:
        return lambda workspace, final, r: None
    if isinstance(final[0], nbtypes.Array):

        def impl(workspace, final, r):
            if final[0].shape[0] > 0:
                _copy(final[0][r], workspace[0])
            keep_final(workspace[1:], final[1:], r)

        return impl
    return lambda workspace, final, r: keep_final(workspace[1:], final[1:], r)


@njit(cache=True, nogil=True, inline="never")
def _finite_table(Q_r):
    for s in range(Q_r.shape[0]):
        for a in range(Q_r.shape[1]):
            if not math.isfinite(Q_r[s, a]):
                return False
    return True


@njit(cache=True, nogil=True, inline="always")
def _diverged(reward, extra, Q_r, look):
    if not math.isfinite(reward):
        return True
    for k in range(extra.shape[0]):
        if not math.isfinite(extra[k]):
            return True
    return look and not _finite_table(Q_r)


def _run_runs(world, learner, learner0, explore, explore0, Q, streams, records, control, worker):
    n_runs, n_episodes = records.steps.shape
    steps, reward, cpu_time, updates, truncated = (
        records.steps,
        records.reward,
        records.cpu_time,
        records.updates,
        records.truncated,
    )
    while True:
        r = atomic_add(control, NEXT_RUN, 1)
        if r >= n_runs or atomic_load(control, STOP) != 0:
            return
        restore(learner, learner0)
        restore(explore, explore0)
        rng = stream_of(streams[r])
        Q_r = Q[r]
        table_size, unchecked = Q_r.shape[0] * Q_r.shape[1], 0
        start, c0 = clock_ns(), cycle_count()
        c_start, done = c0, 0
        for e in range(n_episodes):
            ctx = Context(
                e,
                records.episode_extra[r, e],
                records.step_extra[r],
                records.step_count[r],
                records.step_cut[r],
                control,
            )
            steps[r, e], reward[r, e], updates[r, e], truncated[r, e] = episode(world, learner, explore, Q_r, rng, ctx)
            c1 = cycle_count()
            cpu_time[r, e] = c1 - c0  # ticks, in seconds at the run's end (_ticks_to_seconds)
            c0, done = c1, e + 1
            unchecked += steps[r, e] + updates[r, e]
            look = unchecked >= table_size or e == n_episodes - 1
            if look:
                unchecked = 0
            if _diverged(reward[r, e], records.episode_extra[r, e], Q_r, look):
                steps[r, n_episodes - 1] = -1 - e
                break
            atomic_add(control, PROGRESS + LINE * worker, 1)
            if atomic_load(control, STOP) != 0:
                stream_save(rng, streams[r])
                _ticks_to_seconds(cpu_time[r], done, start, c_start)
                return
        stream_save(rng, streams[r])  # the stream is a private copy (fast/core.py): hand its state back
        _ticks_to_seconds(cpu_time[r], done, start, c_start)
        keep_final(learner, records.learner_final, r)
        keep_final(explore, records.explore_final, r)


@njit(cache=True, nogil=True, inline="always")
def _ticks_to_seconds(times, done, start, c_start):
    # One clock reading per run instead of one per episode (clock_gettime costs 25-50 ns, a tenth of a
    # cliff-walk episode): the cycle counter's ticks, scaled by the clock's nanoseconds over the run.
    ticks = cycle_count() - c_start
    seconds = (clock_ns() - start) * 1e-9
    if ticks <= 0:  # no usable cycle counter: spread the run's time evenly
        for e in range(done):
            times[e] = seconds / done
        return
    scale = seconds / ticks
    for e in range(done):
        times[e] *= scale


@functools.cache
def run_runs_for(learner_class):
    """The run loop compiled for one learner, on the disk cache under the files it depends on: this
    file, the learner's module and its kernel's module, with what they import
    (``rlbook/fast/cache.py``). Editing one learner's kernel then recompiles that learner's loop only."""
    from ..parts import entry

    kernel = entry(learner_class).kernel_function("episode")
    kernel = getattr(kernel, "py_func", kernel)
    loop = types.FunctionType(_run_runs.__code__, _run_runs.__globals__, _run_runs.__name__)
    loop.__qualname__ = _run_runs.__qualname__
    loop.cache_roots = (__file__, inspect.getfile(learner_class), inspect.getfile(kernel))
    loop.cache_name = learner_class.__name__
    return njit(cache=True, nogil=True, _nrt=False)(loop)


run_runs_uncached = njit(cache=False, nogil=True, _nrt=False)(_run_runs)
