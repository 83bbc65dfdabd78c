"""Fixed-step integrators, exact discretization of linear systems, and their stability regions."""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.linalg

from .._validate import ShapeError, as_matrix, choice, positive


from ..engine._integrate import Method  # noqa: E402  (one enum for the engine and the simulators)


#: global order of accuracy of each method (measured in the tests against ``expm``)
ORDER = {Method.EULER: 1, Method.SEMI_IMPLICIT: 1, Method.RK4: 4}


def step(method: Method | str, deriv: Callable[[np.ndarray], np.ndarray], x: np.ndarray, dt: float,
         velocity_mask: np.ndarray | None = None) -> np.ndarray:
    """Advance ``x`` by ``dt`` (s) under ``x_dot = deriv(x)`` (input held constant over the step).

    ``semi_implicit`` (symplectic) Euler first updates the entries in ``velocity_mask`` with the
    derivative at ``x``, then the others with the derivative at the updated velocities.
    """
    method = choice("method", method, Method)
    if method is Method.EULER:
        return x + dt * deriv(x)
    if method is Method.RK4:
        k1 = deriv(x)
        k2 = deriv(x + (0.5 * dt) * k1)
        k3 = deriv(x + (0.5 * dt) * k2)
        k4 = deriv(x + dt * k3)
        return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    if velocity_mask is None:
        raise ValueError("method 'semi_implicit' needs velocity_mask (which states are velocities)")
    x_new = x + dt * np.where(velocity_mask, deriv(x), 0.0)
    return x_new + dt * np.where(velocity_mask, 0.0, deriv(x_new))


def c2d(A, B, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretization: ``x[k+1] = Ad x[k] + Bd u[k]`` for a step ``dt`` (s)."""
    A = as_matrix("A", A)
    n = A.shape[0]
    B = as_matrix("B", B)
    if A.shape != (n, n) or B.shape[0] != n:
        name = "A" if A.shape != (n, n) else "B"
        raise ShapeError(f"A must be square and B must have {A.shape[0]} rows (n x n and n x m), got A "
                         f"{A.shape[0]}x{A.shape[1]}, B {B.shape[0]}x{B.shape[1]}", name)
    positive("dt", dt, unit="s")
    m = B.shape[1]
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = A, B
    E = scipy.linalg.expm(block * dt)
    return E[:n, :n], E[:n, n:]


def step_matrix(method: Method | str, A: np.ndarray, dt: float, velocity_mask=None) -> np.ndarray:
    """The one-step map ``x[k+1] = M x[k]`` of ``method`` applied to ``x_dot = A x``."""
    method = choice("method", method, Method)
    n = A.shape[0]
    eye = np.eye(n)
    if method is Method.EULER:
        return eye + dt * A
    if method is Method.RK4:
        hA = dt * A
        return eye + hA @ (eye + hA / 2 @ (eye + hA / 3 @ (eye + hA / 4)))
    if velocity_mask is None:
        raise ValueError("method 'semi_implicit' needs velocity_mask")
    Dv = np.diag(np.asarray(velocity_mask, float))
    first = eye + dt * Dv @ A
    return (eye + dt * (eye - Dv) @ A) @ first


def stability_polynomial(method: Method | str, z: np.ndarray) -> np.ndarray:
    """Amplification factor R(z), z = lambda*dt, of an explicit Runge-Kutta method (|R| <= 1 is stable)."""
    method = choice("method", method, Method)
    if method is Method.EULER:
        return 1 + z
    if method is Method.RK4:
        return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24
    raise ValueError("semi_implicit Euler has no scalar stability polynomial; use step_matrix")
