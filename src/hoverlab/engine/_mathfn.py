"""Sine and cosine that the compiler can vectorize, for the compiled kernels.

The kernels' loops over vehicles vectorize only if every operation in them does; Numba's ``np.sin`` calls the
scalar C library (its SIMD library, SVML, is not in the PyPI build of llvmlite). These are the Cephes
polynomials on ``[-pi/4, pi/4]`` after a Cody-Waite reduction by ``pi/2`` (three-part constant), branch-free:
within 2.3e-16 (absolute) of ``np.sin``/``np.cos`` for ``|x| < 1e5`` rad (tested). The plain NumPy functions (the reference
``f``, the fallback) keep ``np.sin``/``np.cos``; :mod:`._kernels` swaps these in for the compiled twins.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel

_TWO_OVER_PI = 0.63661977236758134308
# pi/2 in three parts (Cephes DP1..DP3 scaled by 2): exact products q * DP1 for |q| < 2^26
_DP1, _DP2, _DP3 = 1.5707963267341256e+00, 6.0771005065061922e-11, 2.0222662487959506e-21
_S = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
      -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)
_C = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
      2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)


@kernel(inline=True)
def fast_sin_cos(x):
    """``(sin x, cos x)`` of a float (rad), as selects and polynomials only."""
    q = np.floor(x * _TWO_OVER_PI + 0.5)
    r = ((x - q * _DP1) - q * _DP2) - q * _DP3
    z = r * r
    s = r + r * z * (((((_S[0] * z + _S[1]) * z + _S[2]) * z + _S[3]) * z + _S[4]) * z + _S[5])
    c = 1.0 - 0.5 * z + z * z * (((((_C[0] * z + _C[1]) * z + _C[2]) * z + _C[3]) * z + _C[4]) * z + _C[5])
    qi = np.int64(q)
    odd = (qi & 1) != 0  # quadrant 1 or 3: sine and cosine swap
    negative = (qi & 2) != 0  # quadrant 2 or 3: both change sign
    sn = c if odd else s
    cs = -s if odd else c
    return (-sn if negative else sn), (-cs if negative else cs)


@kernel(inline=True)
def fast_sin(x):
    return fast_sin_cos(x)[0]


@kernel(inline=True)
def fast_cos(x):
    return fast_sin_cos(x)[1]
