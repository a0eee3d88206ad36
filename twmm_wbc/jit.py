"""Compilation of the per-tick kernels with numba, and a plain-Python fallback.

The control tick works on arrays of 2 to 10 numbers, where one NumPy call costs more than the
arithmetic it does. The small kernels of the hot path (reduced terms, CoG kinematics, DOBs,
the pseudo-inverse, the RK4 stages) are therefore written as loops over scalars and compiled
with numba (``cache=True``: compiled once per machine, then loaded from ``__pycache__``).

Set ``TWMM_NO_JIT=1`` (or numba's ``NUMBA_DISABLE_JIT=1``) to run the same functions as plain
Python, e.g. under a debugger; without numba installed they run as plain Python as well. Each
compiled kernel keeps its Python source as ``kernel.py_func``, which the tests compare with.
"""

from __future__ import annotations

import os
from collections.abc import Callable

try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a dependency; this keeps a broken install usable
    _numba = None

#: True when the kernels are compiled (numba importable and not disabled by TWMM_NO_JIT).
ENABLED = _numba is not None and os.environ.get("TWMM_NO_JIT", "") in ("", "0")


def kernel(func: Callable) -> Callable:
    """Compile ``func`` in nopython mode (cached on disk), or return it unchanged."""
    if not ENABLED:
        func.py_func = func  # same attribute as a numba dispatcher
        return func
    return _numba.njit(cache=True, nogil=True, boundscheck=False)(func)
