"""Test-session settings: one BLAS/OpenMP thread per process.

The suite runs on two pytest-xdist workers on a 2-core machine, and several tests start
process pools, Dask workers or notebook kernels of their own; with the BLAS default (one
thread per core in every process) they oversubscribe the cores many times over (measured:
a fresh-venv CI run stalled for minutes in the notebooks). The variables are set before any
subprocess starts; ``threadpool_limits`` caps this process's already-loaded libraries.
"""

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from threadpoolctl import threadpool_limits  # noqa: E402

threadpool_limits(1)

# Shared case generators that are no test files (tests/diagnosis_cases.py) are imported by name;
# with --import-mode=importlib pytest does not put tests/ on sys.path itself.
import sys  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
