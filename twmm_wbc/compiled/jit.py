"""Compilation of the per-tick kernels with numba, and a plain-Python fallback.

The control tick works on arrays of 2 to 10 numbers, where one NumPy call costs more than the
arithmetic it does. The small kernels of the hot path (reduced terms, CoG kinematics, DOBs,
the pseudo-inverse, the RK4 stages) are therefore written as loops over scalars and compiled
with numba (``cache=True``: compiled once per machine, then loaded from ``__pycache__``).

Set ``TWMM_NO_JIT=1`` (or numba's ``NUMBA_DISABLE_JIT=1``) to run the same functions as plain
Python, e.g. under a debugger; without numba installed they run as plain Python as well. Each
compiled kernel keeps its Python source as ``kernel.py_func``, which the tests compare with.
:func:`watch_compiles` tells when numba compiles (a kernel missing from the on-disk cache), so
that a first run can say why it is slow.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterator

try:
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a dependency; this keeps a broken install usable
    _numba = None

#: True when the kernels are compiled (numba importable and not disabled by TWMM_NO_JIT).
ENABLED = _numba is not None and os.environ.get("TWMM_NO_JIT", "") in ("", "0")


def kernel(func: Callable | None = None, *, inline: bool = False) -> Callable:
    """Compile ``func`` in nopython mode (cached on disk), or return it unchanged.

    ``@kernel(inline=True)``: a kernel called from other kernels is inlined into them in
    numba's IR (``inline="always"``), not called: the arrays it is handed are then not
    reference-counted at each call, which is most of the cost of a call of a few-number kernel
    with many array arguments. The arithmetic is the same operations in the same order (no
    fast-math), so the results are the same to the last bit. Called from Python it is an
    ordinary kernel.
    """
    if func is None:
        return lambda f: kernel(f, inline=inline)
    if not ENABLED:
        func.py_func = func  # same attribute as a numba dispatcher
        return func
    options = {"inline": "always"} if inline else {}
    return _numba.njit(cache=True, nogil=True, boundscheck=False, **options)(func)


@contextlib.contextmanager
def watch_compiles(on_start: Callable[[], None], on_end: Callable[[], None]) -> Iterator[None]:
    """Within the block, call ``on_start()`` when numba starts compiling a kernel and
    ``on_end()`` when it is done (numba's ``"numba:compile"`` event).

    numba raises the event only for a kernel it has to compile: one whose on-disk cache entry
    is missing or stale (a first run on a machine, a changed source, a new numba, an empty
    ``NUMBA_CACHE_DIR``). A kernel loaded from the cache, or already compiled in this process,
    calls neither. A kernel that calls other kernels compiles them inside its own compile: the
    calls nest. Without compiled kernels (``TWMM_NO_JIT``, no numba) nothing is called.

    Args:
        on_start: called as a compile starts.
        on_end: called as it ends (also when it fails).
    """
    if not ENABLED:
        yield
        return
    from numba.core import event

    class _Listener(event.Listener):
        def on_start(self, _event: event.Event) -> None:
            on_start()

        def on_end(self, _event: event.Event) -> None:
            on_end()

    with event.install_listener("numba:compile", _Listener()):
        yield
