"""Numba twins of the reference learners: module for module, name for name (DESIGN.md principle 2).

Every function here is ``@njit(cache=True, nogil=True)``; the cache directory is set by the
Makefile (``NUMBA_CACHE_DIR``). The kernels trust their input: ``rl.run`` validates it first.
"""
