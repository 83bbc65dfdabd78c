"""Compilation switch: Numba when it is installed and ``HOVERLAB_JIT`` is not ``0``, plain Python otherwise.

Every kernel of the engine is written once, in a scalar style that Numba compiles for one vehicle and
NumPy broadcasts over a whole batch (the per-vehicle functions index their arrays with ``i``, an integer
under Numba and ``slice(None)`` in the NumPy fallback). So both paths run the same lines of code.
"""

from __future__ import annotations

import os

try:  # Numba is optional: without it the NumPy fallback gives the same numbers, only slower
    import numba
except ImportError:  # pragma: no cover - exercised by HOVERLAB_JIT=0 in the tests instead
    numba = None

#: True when the kernels are compiled by Numba
ENABLED = numba is not None and os.environ.get("HOVERLAB_JIT", "1") != "0"

# Fast-math without 'nnan'/'ninf': divergence detection must still see NaN and inf.
_FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def jit(fn=None, *, parallel: bool = False, inline: str = "never"):
    """``numba.njit(cache=True)`` with the engine's fast-math flags, or the function itself."""
    def wrap(f):
        if not ENABLED:
            return f
        return numba.njit(cache=True, fastmath=_FASTMATH, parallel=parallel, error_model="numpy", inline=inline)(f)
    return wrap if fn is None else wrap(fn)


def kernel_loop():
    """``numba.prange`` when compiling (a parallel loop where the kernel asks for it), else ``range``."""
    return numba.prange if ENABLED else range


def set_num_threads(n: int) -> None:
    """Threads for the parallel kernels (Numba only)."""
    if ENABLED:
        numba.set_num_threads(int(n))
