"""Compilation: plain NumPy functions, and their Numba twins for the kernels.

Every function of the engine is written once, in a scalar style that NumPy broadcasts over arrays (any
leading shape; the flight stack's blocks and the reference ``f`` call these plain functions) and that
Numba compiles for one vehicle. :func:`twins` builds the compiled versions: a copy of each marked function
whose global names point at the other compiled copies, so a compiled kernel calls compiled helpers while
the plain functions stay plain NumPy (no compilation when the flight stack or a test calls them). The
per-vehicle functions index their arrays with ``i``: an integer in the compiled loops, ``slice(None)`` in the
NumPy fallback (``HOVERLAB_JIT=0``, or Numba missing), which therefore runs the same lines of code.
"""

from __future__ import annotations

import os
import types

# Numba's OpenMP workers spin between parallel regions by default; on a machine shared with other work (or a
# single env stepping between vector-env calls) the spinning threads steal the cores. Sleep instead.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

try:  # Numba is optional: without it the NumPy fallback gives the same numbers, only slower
    import numba
except ImportError:  # pragma: no cover - exercised by HOVERLAB_JIT=0 in the tests instead
    numba = None

#: True when the kernels are compiled by Numba
ENABLED = numba is not None and os.environ.get("HOVERLAB_JIT", "1") != "0"

# Fast-math without 'nnan'/'ninf': divergence detection must still see NaN and inf.
_FASTMATH = {"nsz", "arcp", "contract", "afn"}  # no "reassoc": Cody-Waite reductions stay exact
_MARK = "_hoverlab_kernel"


def kernel(fn=None, *, inline: bool = False):
    """Mark a plain function for compilation by :func:`twins` (it is returned unchanged). ``inline``: Numba
    inlines it into its callers (small helpers in hot loops)."""
    def mark(f):
        setattr(f, _MARK, {"inline": "always" if inline else "never"})
        return f
    return mark if fn is None else mark(fn)


class Twins:
    """Compiled copies of the marked functions of some modules, by name (the plain functions without Numba)."""

    def __init__(self, modules, base: "Twins | None" = None, swap: dict | None = None):
        self._plain = dict(base._plain) if base else {}
        self._globals = dict(base._globals) if base else {}
        new = {}
        for m in modules:
            # a name that already holds a compiled twin keeps it (modules import each other's plain functions)
            self._globals.update({k: v for k, v in vars(m).items()
                                  if not k.startswith("__") and not (k in self._plain and self._plain[k] is v)})
            for name, f in vars(m).items():
                if isinstance(f, types.FunctionType) and hasattr(f, _MARK) and f.__module__ == m.__name__:
                    if name in self._plain and self._plain[name] is not f:
                        raise RuntimeError(f"two engine kernels are named {name!r}")
                    self._plain[name] = new[name] = f
        if ENABLED:
            for name, f in new.items():  # names resolve lazily, so the order does not matter
                self._globals[name] = self._compile(f, parallel=False)
            # ``swap``: a global name the compiled code should resolve to another kernel (e.g. sin -> fast_sin)
            for name, other in (swap or {}).items():
                self._globals[name] = self._globals[other]

    def _compile(self, f, parallel):
        copy = types.FunctionType(f.__code__, self._globals, f.__name__, f.__defaults__, f.__closure__)
        copy.__qualname__, copy.__module__ = f.__qualname__ + ("_parallel" if parallel else ""), f.__module__
        return numba.njit(cache=True, fastmath=_FASTMATH, error_model="numpy", parallel=parallel,
                          inline=getattr(f, _MARK)["inline"])(copy)

    def __getitem__(self, name):
        """The compiled function (the plain one without Numba)."""
        return self._globals[name] if ENABLED else self._plain[name]

    def parallel(self, name):
        """A ``parallel=True`` compilation of ``name`` (its ``prange`` loops run on Numba's threads)."""
        return self._compile(self._plain[name], parallel=True) if ENABLED else self._plain[name]


def twins(*modules, base: Twins | None = None, swap: dict | None = None) -> Twins:
    return Twins(modules, base, swap)


def kernel_loop():
    """``numba.prange`` (a parallel loop in the kernels compiled with ``parallel=True``, a plain loop in the
    others), else ``range``."""
    return numba.prange if numba is not None else range


def threads() -> int:
    """Threads the parallel kernels would use (1 without Numba): with 1 the serial kernels run instead."""
    return numba.get_num_threads() if ENABLED else 1


def set_num_threads(n: int) -> None:
    """Threads for the parallel kernels (Numba only)."""
    if ENABLED:
        numba.set_num_threads(int(n))
