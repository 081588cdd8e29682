"""Numba twin of ``rlbook/agents/core.py``, plus the clock and the random stream the kernels use.

``Stream`` holds a run's random numbers for the kernels: the state of the run's
``numpy.random.Generator`` (PCG64) copied into a small array, advanced in place by ``.random()``
compiled inline into the kernel. It draws exactly the numbers ``Generator.random()`` would draw,
and ``Stream.restore()`` puts the advanced state back into the Generator. Why not pass the
Generator itself: numba unboxes a Generator with three ``ctypes.cast`` calls (about 7 us a kernel
call, more than a short chunk of episodes takes) and every draw is an indirect call into NumPy
that the compiler cannot see through (about 2.5x the cost of the inline draw).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import (
    NativeValue,
    intrinsic,
    make_attribute_wrapper,
    models,
    overload_method,
    register_model,
    typeof_impl,
    unbox,
)

from ..agents.core import POLL_MASK, STOP

CLOCK_MONOTONIC = 1  # Linux <time.h>; the clock behind Python's time.perf_counter_ns()


# Not a speed piece: nopython code has no clock of its own, and the episodes' times are taken inside.
@intrinsic
def clock_ns(typingctx):
    """The monotonic clock in nanoseconds, read inside compiled code.

    An episode's compute time is measured with it inside the compiled loop. The thread CPU clock
    (CLOCK_THREAD_CPUTIME_ID) would exclude time the thread is descheduled but costs a system call
    of about 0.2 us here: more than ten steps of the cliff walk. Calls libc's ``clock_gettime`` by
    name, so the compiled function can still be cached (a ctypes function pointer would bake an
    address into the code and forbid caching).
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


# Kept (BENCHMARKS.md section 14, benchmarks/ablation.py): the plain identity costs 11-13 % of rl.run.
@intrinsic
def nonnegative(typingctx, x):
    """``x``, with the promise to the compiler that it is >= 0 (an ``llvm.assume``): a state or
    action used as an index then skips numba's negative-index wraparound (a compare and an add
    on every index, on the step's critical path). Only for values that are indices by
    construction (states read from the tables, actions chosen by a strategy)."""
    if not isinstance(x, types.Integer):
        return None

    def codegen(context, builder, signature, args):
        value = args[0]
        assume = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [ir.IntType(1)]), "llvm.assume"
        )
        builder.call(assume, [builder.icmp_signed(">=", value, ir.Constant(value.type, 0))])
        return value

    return x(x), codegen


# Kept (BENCHMARKS.md section 14): a clock_gettime per episode instead costs 6 % of a Q-learning rl.run.
@intrinsic
def cycle_count(typingctx):
    """The processor's cycle counter (``llvm.readcyclecounter``: rdtsc on x86), a few nanoseconds to
    read where ``clock_gettime`` takes 25-50: the run loop times episodes with it and converts the
    ticks to seconds with the monotonic clock read at the run's start and end. 0 on a processor
    without one; the loop then falls back to the clock."""

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i64, []), "llvm.readcyclecounter")
        return builder.call(fn, [])

    return types.int64(), codegen


# -- the random stream ---------------------------------------------------------------------------

_MASK64 = (1 << 64) - 1
# NumPy's PCG64 (pcg_setseq_128_xsl_rr_64): 128-bit LCG, output xor-shift-low + random rotation.
_PCG_MULTIPLIER = (2549297995355413924 << 64) + 4865540595714422341


class Stream:
    """The random numbers of one run, for the kernels: ``Stream(generator)`` ... ``.restore()``.

    ``state`` is ``uint64[4]``: the PCG64 state (low, high word) and increment (low, high word).
    Only ``.random()`` is compiled (the only draw the learners make); the Generator's buffered
    32-bit half-word, used by small ``integers()`` draws, is left untouched and restored as it was.
    """

    def __init__(self, generator: np.random.Generator):
        bit_generator = generator.bit_generator
        if type(bit_generator) is not np.random.PCG64:
            raise TypeError(f"the kernels draw from a PCG64 Generator, got {type(bit_generator).__name__}")
        self.generator = generator
        self._saved = bit_generator.state
        pcg = self._saved["state"]
        self.state = np.array(
            [pcg["state"] & _MASK64, pcg["state"] >> 64, pcg["inc"] & _MASK64, pcg["inc"] >> 64], dtype=np.uint64
        )

    def restore(self) -> np.random.Generator:
        """Write the advanced state back into the Generator (which then continues the stream)."""
        lo, hi, inc_lo, inc_hi = (int(x) for x in self.state)
        state = dict(self._saved, state={"state": lo | hi << 64, "inc": inc_lo | inc_hi << 64})
        self.generator.bit_generator.state = state
        return self.generator

    def random(self) -> float:
        """The next ``Generator.random()`` draw, in plain Python (for checking the compiled one)."""
        lo, hi, inc_lo, inc_hi = (int(x) for x in self.state)
        s = ((lo | hi << 64) * _PCG_MULTIPLIER + (inc_lo | inc_hi << 64)) & ((1 << 128) - 1)
        self.state[0], self.state[1] = s & _MASK64, s >> 64
        x = ((s >> 64) ^ s) & _MASK64
        rot = s >> 122
        out = ((x >> rot) | (x << (-rot & 63))) & _MASK64
        return (out >> 11) * (1.0 / 9007199254740992.0)


class StreamType(types.Type):
    def __init__(self):
        super().__init__(name="Stream")


stream_type = StreamType()
_STATE_ARRAY = types.Array(types.uint64, 1, "C")


@typeof_impl.register(Stream)
def _typeof_stream(val, c):
    return stream_type


@register_model(StreamType)
class _StreamModel(models.StructModel):
    def __init__(self, dmm, fe_type):
        super().__init__(dmm, fe_type, [("state", _STATE_ARRAY)])


make_attribute_wrapper(StreamType, "state", "state")


@unbox(StreamType)
def _unbox_stream(typ, obj, c):
    # Unboxing costs one attribute lookup and one array: well under a microsecond.
    state_obj = c.pyapi.object_getattr_string(obj, "state")
    state = c.unbox(_STATE_ARRAY, state_obj)
    c.pyapi.decref(state_obj)
    stream = cgutils.create_struct_proxy(typ)(c.context, c.builder)
    stream.state = state.value
    return NativeValue(stream._getvalue(), is_error=state.is_error, cleanup=state.cleanup)


# Kept (BENCHMARKS.md section 14): the same step in 64-bit numba words costs 7-10 % of rl.run.
@intrinsic
def _pcg64_next(typingctx, state):
    """Advance the 128-bit state in place and return the next 64-bit output (LLVM's i128 does the
    multiply in three machine instructions)."""

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        i64, i128 = ir.IntType(64), ir.IntType(128)
        words = builder.bitcast(data, i128.as_pointer())
        inc = builder.load(builder.gep(words, [ir.Constant(ir.IntType(32), 1)]), align=8)
        s = builder.add(builder.mul(builder.load(words, align=8), ir.Constant(i128, _PCG_MULTIPLIER)), inc)
        builder.store(s, words, align=8)
        high = builder.trunc(builder.lshr(s, ir.Constant(i128, 64)), i64)
        x = builder.xor(high, builder.trunc(s, i64))
        rot = builder.lshr(high, ir.Constant(i64, 58))
        left = builder.and_(builder.sub(ir.Constant(i64, 0), rot), ir.Constant(i64, 63))
        return builder.or_(builder.lshr(x, rot), builder.shl(x, left))  # rotate right by rot

    return types.uint64(state), codegen


@overload_method(StreamType, "random", inline="always")
def _stream_random(stream):
    def impl(stream):
        # NumPy's next_double: the top 53 bits of the next output, scaled to [0, 1).
        return (_pcg64_next(stream.state) >> np.uint64(11)) * (1.0 / 9007199254740992.0)

    return impl


# Kept (BENCHMARKS.md section 14): drawing from the row itself, not a copy, costs 3-6 % of rl.run.
@intrinsic
def stream_of(typingctx, state):
    """A Stream over a private copy of one row of a ``(runs, 4)`` array of PCG64 states, made inside
    compiled code (the run loop takes run ``r``'s stream as ``stream_of(streams[r])``).

    The copy lives on the kernel's stack, where nothing else can point: the compiler keeps the
    state in registers across the episode instead of storing and reloading it at every draw
    (the row itself could alias Q or the records, as far as it can tell). ``stream_save`` writes
    the advanced state back into the row when the run ends.
    """
    if state != _STATE_ARRAY:
        return None

    def codegen(context, builder, signature, args):
        aryty = signature.args[0]
        row = context.make_array(aryty)(context, builder, args[0])
        i64 = ir.IntType(64)
        local = cgutils.alloca_once(builder, ir.ArrayType(i64, 4))
        for k in range(4):
            word = builder.load(builder.gep(row.data, [ir.Constant(ir.IntType(32), k)]))
            builder.store(word, builder.gep(local, [ir.Constant(ir.IntType(32), 0), ir.Constant(ir.IntType(32), k)]))
        copy = context.make_array(aryty)(context, builder)
        data = builder.bitcast(local, row.data.type)
        context.populate_array(
            copy, data=data, shape=row.shape, strides=row.strides, itemsize=row.itemsize, meminfo=None, parent=None
        )
        stream = cgutils.create_struct_proxy(signature.return_type)(context, builder)
        stream.state = copy._getvalue()
        return stream._getvalue()

    return stream_type(state), codegen


@intrinsic
def stream_save(typingctx, stream, state):
    """Write a stream's advanced state back into its row (the run loop does it when a run ends)."""
    if stream != stream_type or state != _STATE_ARRAY:
        return None

    def codegen(context, builder, signature, args):
        source = context.make_array(_STATE_ARRAY)(
            context, builder, cgutils.create_struct_proxy(stream_type)(context, builder, args[0]).state
        )
        row = context.make_array(signature.args[1])(context, builder, args[1])
        for k in range(4):
            index = [ir.Constant(ir.IntType(32), k)]
            builder.store(builder.load(builder.gep(source.data, index)), builder.gep(row.data, index))
        return context.get_dummy_value()

    return types.none(stream, state), codegen


# -- the control array: stop flag, work queue and progress, shared with Python threads -------------
# Not a speed piece: numba has no atomic loads or adds on arrays, and without them the kernel could
# keep the stop flag in a register for the whole loop (a stop request would never be seen).
# Monotonic atomics: the Python thread that sets the stop flag, and the one that reads progress,
# see the kernel's memory without the compiler caching a value in a register across the loop.
def _element_pointer(context, builder, signature, args):
    arrty = signature.args[0]
    arr = context.make_array(arrty)(context, builder, args[0])
    return cgutils.get_item_pointer(context, builder, arrty, arr, [args[1]])


@intrinsic
def atomic_load(typingctx, arr, i):
    """``arr[i]`` (int64) read atomically."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        return builder.load_atomic(_element_pointer(context, builder, signature, args), "monotonic", 8)

    return types.int64(arr, i), codegen


@intrinsic
def atomic_add(typingctx, arr, i, value):
    """``arr[i] += value`` (int64) atomically; returns the value before."""
    if not (isinstance(arr, types.Array) and arr.dtype == types.int64 and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ptr = _element_pointer(context, builder, signature, args)
        inc = context.cast(builder, args[2], signature.args[2], types.int64)
        return builder.atomic_rmw("add", ptr, inc, "monotonic")

    return types.int64(arr, i, value), codegen


# -- episodes --------------------------------------------------------------------------------------


@njit(cache=True, nogil=True, inline="always")
def sample_start(tables, rng):
    if tables.first_start >= 0:
        return tables.first_start
    u = rng.random()
    s = 0
    while u >= tables.start_cum[s]:
        s += 1
    return s


@njit(cache=True, nogil=True, inline="always")
def step_size(learner, s, a):
    if learner.beta == 0.0:
        return learner.alpha
    learner.visits[s, a] += 1.0
    return learner.alpha / math.pow(learner.visits[s, a], learner.beta)


@njit(cache=True, nogil=True, inline="always")
def stop_requested(ctx, t):
    return (t & POLL_MASK) == POLL_MASK and atomic_load(ctx.control, STOP) != 0


@njit(cache=True, nogil=True, inline="always")
def record_step(ctx, k, value):
    i = ctx.step_count[k]
    if i < ctx.step_extra.shape[0]:
        ctx.step_extra[i, k] = value
        ctx.step_count[k] = i + 1
    else:
        ctx.step_cut[k] = True


# The learners write the draw inline, ``k = 0 if n_outcomes[s, a] == 1 else sample_outcome(...)``:
# numba compiled a helper that takes the Generator and draws conditionally into code about twice
# as slow as the same draw written in the caller (measured on the cliff walk, numba Generator).
@njit(cache=True, nogil=True, inline="always")
def sample_outcome(cum_prob, s, a, u):
    k = 0
    while u >= cum_prob[s, a, k]:
        k += 1
    return k
