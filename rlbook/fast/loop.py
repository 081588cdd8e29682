"""Numba twin of ``rlbook/agents/loop.py``: the one run loop every learner shares.

``run_runs`` is compiled once per (learner, strategy) pair: the learner's episode kernel and the
strategy's select kernel are found from their workspaces' classes at compile time (``episode``
and ``restore`` below, ``rlbook/fast/explore.py``) and inlined, so the loop runs with no dispatch.

It is compiled with ``_nrt=False`` (no reference counting): it allocates nothing, and the arrays
it is given stay alive for the call, held by the Python caller. Otherwise each inlined helper that
takes an array (Q, the stream's state, a workspace's arrays) costs an atomic increment and
decrement of that array's count at every call, which numba's pruning does not remove once the
helper has branches: two to four per step, as much as the step itself.

One clock reading per episode: the end of one episode is the start of the next. The loop is
resumable at run boundaries only; a stop request abandons the runs in progress.

``run_runs_uncached`` is the same loop without the on-disk cache, for parts whose kernels live
outside the package (a test's or a notebook's): numba's cache checks only this file, so a cached
loop would keep running an edited kernel's old code.
"""

from __future__ import annotations

from numba import njit
from numba.extending import overload

from ..agents.core import NEXT_RUN, PROGRESS, STOP
from ..agents.loop import Context
from .core import atomic_add, atomic_load, clock_ns, stream_of
from .registry import kernel_of


def episode(world, learner, explore, Q, rng, ctx):
    """Compiled code only: one episode of the learner whose workspace ``learner`` is."""
    raise NotImplementedError("rlbook.fast.loop.episode is called from compiled kernels only")


def restore(workspace, pristine):
    """Compiled code only: copy every array of ``pristine`` back into ``workspace``."""
    raise NotImplementedError("rlbook.fast.loop.restore is called from compiled kernels only")


@overload(episode, inline="never")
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


@overload(restore, inline="never")
def _restore(workspace, pristine):
    # The workspace's fields are known at compile time: write the copy of each array field out.
    arrays = [i for i, t in enumerate(workspace.types) if hasattr(t, "ndim")]
    lines = [f"    _copy(workspace[{i}], pristine[{i}])" for i in arrays] or ["    return None"]
    namespace = {"_copy": _copy}
    exec("def impl(workspace, pristine):\n" + "\n".join(lines) + "\n", namespace)  # noqa: S102
    return namespace["impl"]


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
        t0 = clock_ns()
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
            t1 = clock_ns()
            cpu_time[r, e] = (t1 - t0) * 1e-9
            t0 = t1
            atomic_add(control, PROGRESS + worker, 1)
            if atomic_load(control, STOP) != 0:
                return


run_runs = njit(cache=True, nogil=True, _nrt=False)(_run_runs)
run_runs_uncached = njit(cache=False, nogil=True, _nrt=False)(_run_runs)
