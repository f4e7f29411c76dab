"""One BLAS thread for the package's small dense algebra.

The package's dense problems are small (SVDs of a few hundred rows, 13,000 x 33 normal
equations): OpenBLAS's threads gain nothing on them, and as soon as anything else runs on
the machine — numba threads, the package's own sweep threads, Dask workers — they spin
against it, 10-20x slower (docs/performance.md). The functions that do such algebra run under
:func:`one_blas_thread`, which limits BLAS to one thread while any of them runs, through
threadpoolctl.

OpenBLAS (0.3.30 and 0.3.31, as numpy's and scipy's wheels ship it) takes its thread count
from the main thread: a limit set from another thread has no effect (measured: a 1500 x 1500
product in a worker thread runs as fast limited as not). So the limit is one for the process
and counted — the first caller in sets it, the last one out restores the user's — and the
functions that hand work to threads (sweeps, calibration's Jacobian) hold it in the thread
that calls them while their workers compute.
"""

import contextlib
import functools
import threading

import numpy  # noqa: F401  (loaded before the controller looks for BLAS libraries)
import scipy.linalg  # noqa: F401
from threadpoolctl import ThreadpoolController

_lock = threading.Lock()
_depth = 0
_limiter = None


@functools.lru_cache(maxsize=1)
def _controller():
    return ThreadpoolController()


@contextlib.contextmanager
def one_blas_thread():
    """Run the block (or, as a decorator, the function) with BLAS limited to one thread."""
    global _depth, _limiter
    with _lock:
        if _depth == 0:
            _limiter = _controller().limit(limits=1, user_api="blas")
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                _limiter.restore_original_limits()
                _limiter = None
