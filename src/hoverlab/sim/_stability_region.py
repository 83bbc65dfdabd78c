"""Does an explicit step size keep a stable closed loop stable?  Warn with the numbers if not.

The check works on the eigenvalues of a closed-loop matrix ``A`` (for Euler and RK4, whose one-step
map on ``x_dot = A x`` has the scalar amplification ``R(lambda dt)``) or on the one-step map itself
(semi-implicit Euler, which treats positions and velocities differently). Its suggested fixes are
computed for the actual matrix: the largest stable step of every fixed-step method, so the message
says which one works at the current ``dt`` and which ``dt`` each one needs.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .._validate import HoverlabError, ShapeError, as_array, as_matrix, choice, positive, scalar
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
    max_stable_dt: float  #: s, largest step of ``method`` that keeps every stable mode stable
    #: s, the largest stable step of every fixed-step method for the same matrix (semi-implicit only
    #: when a velocity mask was given)
    max_stable_dt_by_method: dict = field(default_factory=dict)

    def fixes(self) -> str:
        """The computed alternatives: which methods are stable at this ``dt``, and the ``dt`` each needs."""
        others = {m: h for m, h in self.max_stable_dt_by_method.items() if m != self.method}
        ok = [m for m, h in others.items() if h >= self.dt]
        limits = ", ".join(f"{m} dt <= {_fmt(h)} s" for m, h in self.max_stable_dt_by_method.items())
        text = f"Largest stable dt for these eigenvalues: {limits}. "
        if ok:
            text += f"At dt = {self.dt:.3g} s, {' or '.join(ok)} is stable. "
        else:
            text += f"No fixed-step method here is stable at dt = {self.dt:.3g} s: shrink dt, "
        return text + ("or use an implicit/adaptive solver (hoverlab.sim.simulate_adaptive(..., method='Radau')), "
                       "or exact discretization (hoverlab.sim.c2d) for a linear plant.")

    def message(self) -> str:
        lam = self.worst_eigenvalue
        lam_s = f"eigenvalue {lam.real:.4g}{lam.imag:+.4g}j 1/s" if lam is not None else "the closed loop"
        return (f"{self.method} with dt = {self.dt:.3g} s is unstable for {lam_s} "
                f"(amplification {self.amplification:.4g} > 1 per step); the largest stable dt is "
                f"{self.max_stable_dt:.3g} s. " + self.fixes())


def _fmt(h: float) -> str:
    return "inf" if not np.isfinite(h) else f"{h:.3g}"


def _largest_stable_h(method: Method, lam: complex) -> float:
    """Largest h with |R(lambda h')| <= 1 for all 0 < h' <= h (one stable eigenvalue)."""
    if method is Method.EULER:
        return -2 * lam.real / abs(lam) ** 2
    ok = lambda h: abs(stability_polynomial(method, lam * h)) <= 1.0  # noqa: E731
    hi = 3.0 / abs(lam)  # RK4's region lies inside |z| < 2.9
    lo = 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


def _largest_stable_map(rho, scale: float, tol: float) -> float:
    """Largest h with rho(h') <= 1 + tol for all h' on a fine geometric grid up to h, then bisected."""
    grid = scale * 2.0 ** (np.arange(-40, 41) / 4.0)
    prev = 0.0
    for h in grid:
        if rho(h) > 1 + tol:
            lo, hi = prev, h
            for _ in range(50):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if rho(mid) <= 1 + tol else (lo, mid)
            return lo
        prev = h
    return np.inf


def _spectral_radius(method, A, h, mask):
    return float(np.max(np.abs(np.linalg.eigvals(step_matrix(method, A, h, mask)))))


def _stable_dt_all(mats, eig_stable, velocity_mask, tol) -> dict:
    """The largest stable step of each method for the stable modes (Euler, RK4) or the step maps."""
    out = {}
    for m in (Method.EULER, Method.RK4):
        out[m.value] = min((_largest_stable_h(m, lam) for lam in eig_stable), default=np.inf)
    if velocity_mask is not None:
        hs = []
        for A in mats:
            eig = np.linalg.eigvals(A)
            if np.max(eig.real) >= -tol:
                continue  # semi-implicit Euler only has a stability limit for asymptotically stable loops
            scale = 1.0 / max(np.max(np.abs(eig)), 1e-12)
            hs.append(_largest_stable_map(lambda h, A=A: _spectral_radius(Method.SEMI_IMPLICIT, A, h, velocity_mask),
                                          scale, tol))
        out[Method.SEMI_IMPLICIT.value] = min(hs, default=np.inf)
    return out


def check_step_stability(A_closed, dt: float, method: Method | str = "rk4", velocity_mask=None,
                         warn: bool = True, tol: float = 1e-9, stacklevel: int = 3) -> StepStability | None:
    """Check whether ``method`` with step ``dt`` (s) keeps the stable modes of ``x_dot = A x`` stable.

    ``A_closed`` is an ``n x n`` closed-loop matrix (1/s), or a stack ``(N, n, n)`` of them (one per
    vehicle of a batch; the worst one counts). ``velocity_mask`` (which states are velocities) is needed
    for ``semi_implicit`` and lets the suggested fixes include it. Returns ``None`` when there is nothing
    to check (semi-implicit Euler on a closed loop that is not asymptotically stable). Warns
    :class:`StepStabilityWarning` when ``warn`` and a mode goes unstable; the message lists the largest
    stable ``dt`` of every method for these eigenvalues.
    """
    method = choice("method", method, Method)
    positive("dt", dt, unit="s")
    tol = scalar("tol", tol, low=0.0)
    if np.ndim(A_closed) == 3:
        A = as_array("A_closed", A_closed)
    else:
        A = as_matrix("A_closed", A_closed)[None]
    if A.shape[-1] != A.shape[-2]:
        raise ShapeError(f"A_closed must be square (n x n, 1/s), got {A.shape[-2]}x{A.shape[-1]}", "A_closed")
    mask = None if velocity_mask is None else np.asarray(velocity_mask, bool)
    if mask is not None and mask.shape != (A.shape[-1],):
        raise ShapeError(f"velocity_mask must have {A.shape[-1]} entries (one per state), got shape {mask.shape}",
                         "velocity_mask")
    if method is Method.SEMI_IMPLICIT and mask is None:
        raise HoverlabError("method 'semi_implicit' needs velocity_mask (which states are velocities)", "velocity_mask")
    eig_all = np.linalg.eigvals(A).ravel()
    stable_modes = eig_all[eig_all.real < -tol]
    by_method = _stable_dt_all(A, stable_modes, mask, tol)
    if method is Method.SEMI_IMPLICIT:
        if np.max(eig_all.real) >= -tol:
            return None
        r = max(_spectral_radius(method, a, dt, mask) for a in A)
        result = StepStability(bool(r <= 1 + tol), method.value, dt, None, r, by_method[method.value], by_method)
    else:
        if stable_modes.size == 0:
            return StepStability(True, method.value, dt, None, 0.0, np.inf, by_method)
        amp = np.abs(stability_polynomial(method, stable_modes * dt))
        worst = stable_modes[np.argmax(amp)]
        result = StepStability(bool(amp.max() <= 1 + tol), method.value, dt, complex(worst), float(amp.max()),
                               by_method[method.value], by_method)
    if warn and not result.stable:
        warnings.warn(result.message(), StepStabilityWarning, stacklevel=stacklevel)
    return result
