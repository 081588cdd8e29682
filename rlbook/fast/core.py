"""Numba twin of ``rlbook/agents/core.py``, plus the clock the kernels time episodes with."""

from __future__ import annotations

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

CLOCK_MONOTONIC = 1  # Linux <time.h>; the clock behind Python's time.perf_counter_ns()


@intrinsic
def clock_ns(typingctx):
    """The monotonic clock in nanoseconds, read inside compiled code.

    An episode's compute time is measured with it around the episode, inside the compiled loop.
    The thread CPU clock (CLOCK_THREAD_CPUTIME_ID) would exclude time the thread is descheduled
    but costs a system call of about 0.2 us here: more than ten steps of the cliff walk. Calls
    libc's ``clock_gettime`` by name, so the compiled function can still be cached (a ctypes
    function pointer would bake an address into the code and forbid caching).
    """

    def codegen(context, builder, signature, args):
        i32, i64 = ir.IntType(32), ir.IntType(64)
        timespec = ir.LiteralStructType([i64, i64])
        fnty = ir.FunctionType(i32, [i32, timespec.as_pointer()])
        clock_gettime = cgutils.get_or_insert_function(builder.module, fnty, "clock_gettime")
        ts = cgutils.alloca_once(builder, timespec)
        builder.call(clock_gettime, [ir.Constant(i32, CLOCK_MONOTONIC), ts])
        sec = builder.load(cgutils.gep_inbounds(builder, ts, 0, 0))
        nsec = builder.load(cgutils.gep_inbounds(builder, ts, 0, 1))
        return builder.add(builder.mul(sec, ir.Constant(i64, 1_000_000_000)), nsec)

    return types.int64(), codegen


@njit(cache=True, nogil=True)
def sample_start(tables, rng):
    if tables.first_start >= 0:
        return tables.first_start
    u = rng.random()
    s = 0
    while u >= tables.start_cum[s]:
        s += 1
    return s


# The learners write the draw inline, ``k = 0 if n_outcomes[s, a] == 1 else sample_outcome(...)``:
# numba compiles a helper that takes the Generator and draws conditionally into code about twice
# as slow as the same draw written in the caller (measured on the cliff walk).
@njit(cache=True, nogil=True)
def sample_outcome(cum_prob, s, a, u):
    k = 0
    while u >= cum_prob[s, a, k]:
        k += 1
    return k


@njit(cache=True, nogil=True)
def record(records, e, outcome, t0):
    """Store one episode's (steps, reward, updates, truncated) and its CPU time."""
    steps, reward, cpu_time, updates, truncated = records
    cpu_time[e] = (clock_ns() - t0) * 1e-9
    steps[e] = outcome[0]
    reward[e] = outcome[1]
    updates[e] = outcome[2]
    truncated[e] = outcome[3]
