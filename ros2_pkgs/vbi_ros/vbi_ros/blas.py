"""One BLAS thread per process unless the user asked otherwise.

The solver's dense algebra is small (60 modal unknowns, 4-DOF vehicles, 120 contact rows):
OpenBLAS threads only contend for it, and on a 2-core machine a threaded run was 2x slower
in wall time than a single-threaded one (``make bench``). The ``vbi`` command and every
node import this module before numpy; an explicit ``OPENBLAS_NUM_THREADS`` (or OMP/MKL)
in the environment wins, and child processes of ``vbi launch`` inherit the setting.
"""

from __future__ import annotations

import os

THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def single_threaded_blas_by_default() -> None:
    """Set each of :data:`THREAD_VARIABLES` to 1 where the environment leaves it unset."""
    for name in THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
