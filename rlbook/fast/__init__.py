"""Numba twins of the reference learners: module for module, name for name (DESIGN.md principle 2).

Every function here is ``@njit(cache=True, nogil=True)``; the cache directory is set by the
Makefile (``NUMBA_CACHE_DIR``). The kernels trust their input: ``rl.run`` validates it first.

Randomness: a kernel does not receive the run's ``numpy.random.Generator`` but a ``Stream``
(``fast/core.py``) holding a copy of its PCG64 state; ``stream.random()`` is compiled inline and
draws exactly what ``Generator.random()`` would, and ``Stream.restore()`` hands the state back.
Only ``random()`` exists in compiled code: every draw the learners make is one uniform number.

The run kernels are compiled with ``_nrt=False`` (no reference counting): they allocate nothing,
and numba's per-step reference counting of the arrays passed to inlined helpers otherwise
doubled the cost of a step. A kernel that allocates arrays must not use it.
"""
