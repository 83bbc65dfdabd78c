"""Does an explicit step size keep a stable closed loop stable?  Warn with the numbers if not."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .._validate import choice
from ._integrators import Method, stability_polynomial, step_matrix


class StepStabilityWarning(UserWarning):
    """An explicit integrator step lies outside the method's stability region for some mode."""


@dataclass(frozen=True)
class StepStability:
    """Outcome of :func:`check_step_stability`."""

    stable: bool  #: every asymptotically stable mode stays stable in discrete time
    method: str
    dt: float  #: s
    worst_eigenvalue: complex | None  #: the mode furthest outside the region (1/s)
    amplification: float  #: largest |R(lambda dt)| (or spectral radius of the step map)
    max_stable_dt: float  #: s, largest step that keeps every stable mode stable

    def message(self) -> str:
        lam = self.worst_eigenvalue
        lam_s = f"eigenvalue {lam.real:.4g}{lam.imag:+.4g}j 1/s" if lam is not None else "the closed loop"
        return (f"{self.method} with dt = {self.dt:.3g} s is unstable for {lam_s} "
                f"(amplification {self.amplification:.4g} > 1 per step); the largest stable dt is "
                f"{self.max_stable_dt:.3g} s. Fixes: use dt < {self.max_stable_dt:.3g} s, exact discretization "
                f"(hoverlab.sim.c2d) for a linear plant, RK4 instead of Euler, or an adaptive/implicit method "
                f"(hoverlab.sim.simulate_adaptive(..., method='Radau')).")


def _largest_stable_h(method: Method, lam: complex) -> float:
    if method is Method.EULER:
        return -2 * lam.real / abs(lam) ** 2
    ok = lambda h: abs(stability_polynomial(method, lam * h)) <= 1.0  # noqa: E731
    hi = 3.0 / abs(lam)  # RK4's region lies inside |z| < 2.8
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def check_step_stability(A_closed: np.ndarray, dt: float, method: Method | str = "rk4",
                         velocity_mask=None, warn: bool = True, tol: float = 1e-9) -> StepStability | None:
    """Check whether ``method`` with step ``dt`` (s) keeps the stable modes of ``x_dot = A x`` stable.

    Returns ``None`` when there is nothing to check (semi-implicit Euler on a closed loop that is not
    asymptotically stable). Warns :class:`StepStabilityWarning` when ``warn`` and a mode goes unstable.
    """
    method = choice("method", method, Method)
    A = np.asarray(A_closed, float)
    eig = np.linalg.eigvals(A)
    if method is Method.SEMI_IMPLICIT:
        if np.max(eig.real) >= -tol:
            return None
        rho = lambda h: np.max(np.abs(np.linalg.eigvals(step_matrix(method, A, h, velocity_mask))))  # noqa: E731
        r = rho(dt)
        if r <= 1 + tol:
            return StepStability(True, method.value, dt, None, r, np.inf)
        # largest h in (0, dt) with rho(h) <= 1, by bracketing from below
        h_max = scipy.optimize.brentq(lambda h: rho(h) - 1 - tol, 1e-12, dt) if rho(1e-12) <= 1 + tol else 0.0
        result = StepStability(False, method.value, dt, None, r, h_max)
    else:
        stable_modes = eig[eig.real < -tol]
        if stable_modes.size == 0:
            return StepStability(True, method.value, dt, None, 0.0, np.inf)
        amp = np.abs(stability_polynomial(method, stable_modes * dt))
        h_max = min(_largest_stable_h(method, lam) for lam in stable_modes)
        worst = stable_modes[np.argmax(amp)]
        result = StepStability(bool(amp.max() <= 1 + tol), method.value, dt, complex(worst), float(amp.max()), h_max)
    if warn and not result.stable:
        warnings.warn(result.message(), StepStabilityWarning, stacklevel=3)
    return result
