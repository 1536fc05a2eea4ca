"""One BLAS thread for the small dense linear algebra flapsim does.

OpenBLAS starts a thread per core for every call.  For the few-hundred-square matrices of the
wing model that only costs, and when the cores are busy (a sweep's worker processes, or any
other load) its threads spin against each other: a 200×200 Cholesky factorisation took 1 s
instead of 3 ms on this project's 2-core machine.  :func:`single_blas_thread` limits the
BLAS libraries NumPy and SciPy use to one thread for the duration of a block, with
threadpoolctl, and restores them afterwards.
"""

from __future__ import annotations

import contextlib
import functools

__all__ = ["single_blas_thread"]


@functools.lru_cache(maxsize=None)
def _controller():
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()  # finds the loaded BLAS libraries once


@contextlib.contextmanager
def single_blas_thread():
    """Context manager: one BLAS thread inside the block (nested use is fine)."""
    with _controller().limit(limits=1, user_api="blas"):
        yield
