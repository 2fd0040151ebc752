"""One BLAS/OpenMP thread per worker, so that every executor computes the same numbers."""

from __future__ import annotations

import os

#: Environment read by OpenMP, OpenBLAS, MKL, BLIS and Accelerate when they load.
THREAD_ENV = {
    name: "1"
    for name in (
        "OMP_NUM_THREADS",
        "OPENBLAS_NUM_THREADS",
        "MKL_NUM_THREADS",
        "BLIS_NUM_THREADS",
        "VECLIB_MAXIMUM_THREADS",
        "NUMEXPR_NUM_THREADS",
    )
}


def pin_threads() -> None:
    """Set the thread variables (for libraries not loaded yet) and limit the loaded ones."""
    os.environ.update(THREAD_ENV)
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
