"""Keep BLAS single-threaded around the panel method's many small dense solves.

The matrices are at most a few hundred wide; on a shared machine a multi-threaded BLAS makes each
LU factorisation tens of times slower.  Uses threadpoolctl when it is installed, otherwise does nothing.
"""

from __future__ import annotations

import contextlib


@contextlib.contextmanager
def single_blas_thread():
    """Context manager limiting BLAS/OpenMP pools to one thread (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        yield
        return
    with threadpool_limits(limits=1):
        yield
