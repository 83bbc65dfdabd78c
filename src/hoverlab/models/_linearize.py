"""Trim and Jacobians ``A = df/dx``, ``B = df/du`` at an operating point, to machine precision."""

from __future__ import annotations

import numpy as np
import scipy.optimize

from .._validate import HoverlabError, InputTypeError, as_array, callable_, describe, scalar
from ._base import Model
from ._quadrotor import Quadrotor

_COMPLEX_STEP = 1e-30


def jacobian(fun, z: np.ndarray) -> np.ndarray:
    """Jacobian of ``fun`` at ``z`` by the complex step (no subtractive cancellation, ~1e-16 relative).

    Falls back to central differences when ``fun`` does not accept complex input.
    """
    callable_("fun", fun, "fun(z) -> array")
    z = as_array("z", z)
    if z.ndim != 1:
        raise HoverlabError(f"z must be a 1-D point, got shape {z.shape}", "z")
    n = z.size
    try:
        probe = z[None, :] + 1j * _COMPLEX_STEP * np.eye(n)
        out = np.asarray(fun(probe))
        if np.iscomplexobj(out):
            return (out.imag / _COMPLEX_STEP).T
    except (TypeError, ValueError):
        pass
    h = 1e-6 * np.maximum(1.0, np.abs(z))
    plus = np.array([fun(z + h[i] * e) for i, e in enumerate(np.eye(n))])
    minus = np.array([fun(z - h[i] * e) for i, e in enumerate(np.eye(n))])
    return ((plus - minus) / (2 * h[:, None])).T


def _check_model(model):
    if not isinstance(model, Model):
        raise InputTypeError(f"model must be a hoverlab model (hoverlab.models), got {describe(model)}", "model")


def _operating_point(model: Model, x, u):
    _check_model(model)
    if x is None or u is None:
        x_eq, u_eq = model.equilibrium()
        x = x_eq if x is None else x
        u = u_eq if u is None else u
    return model.check_state(x, "x").astype(float), model.check_input(u, "u").astype(float)


def linearize(model: Model, x=None, u=None, error_state: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of ``model`` at ``(x, u)`` (default: its equilibrium, hover for the quadrotors).

    For :class:`~hoverlab.models.Quadrotor`, ``error_state=True`` returns the 12-state linearization in
    ``model.error_state`` coordinates (attitude as a rotation vector), which is controllable; the
    13-state quaternion form has an uncontrollable direction along the unit-norm constraint.
    """
    x, u = _operating_point(model, x, u)
    A = jacobian(lambda z: model.f(z, np.broadcast_to(u, z.shape[:-1] + u.shape).astype(z.dtype)), x)
    B = jacobian(lambda w: model.f(np.broadcast_to(x, w.shape[:-1] + x.shape).astype(w.dtype), w), u)
    if not error_state:
        return A, B
    if not isinstance(model, Quadrotor):
        raise HoverlabError(f"error_state=True is for the 3D quadrotor, not {model.name}")
    if not np.allclose(x[6:10], [1, 0, 0, 0], atol=1e-9):
        raise HoverlabError("error_state linearization is defined at the identity attitude q = [1, 0, 0, 0]")
    # at q = [1, 0, 0, 0]: q = [1, r/2] to first order, r = 2 q_vec
    T_in = np.zeros((13, 12))
    T_out = np.zeros((12, 13))
    for i in (0, 1, 2, 3, 4, 5):
        T_in[i, i] = T_out[i, i] = 1.0
    for i in range(3):
        T_in[7 + i, 6 + i] = 0.5
        T_out[6 + i, 7 + i] = 2.0
        T_in[10 + i, 9 + i] = T_out[9 + i, 10 + i] = 1.0
    return T_out @ A @ T_in, T_out @ B


def trim(model: Model, x=None, u_guess=None, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """The input ``u*`` that makes ``x`` an equilibrium, ``f(x, u*) = 0``, within the actuator limits.

    ``x`` defaults to the model's natural equilibrium state (hover). Raises when no admissible input
    makes ``x`` an equilibrium (e.g. a tilted quadrotor, or hover beyond the thrust limit).
    """
    _check_model(model)
    tol = scalar("tol", tol, low=0.0, low_open=True)
    x_eq, u_eq = model.equilibrium()
    x = x_eq if x is None else model.check_state(x, "x")
    if x.ndim != 1:
        raise HoverlabError(f"x must be a single state of shape ({model.nx},), got shape {x.shape}", "x")
    u0 = u_eq if u_guess is None else model.check_input(u_guess, "u_guess")
    lo, hi = np.broadcast_arrays(model.u_min, model.u_max)
    u0 = np.clip(u0, lo, hi)
    bounds = (np.where(np.isfinite(lo), lo, -np.inf), np.where(np.isfinite(hi), hi, np.inf))
    sol = scipy.optimize.least_squares(lambda w: model.f(x, w), u0, bounds=bounds, xtol=1e-15, ftol=1e-15,
                                       gtol=1e-15)
    residual = np.max(np.abs(model.f(x, sol.x)))
    if residual > tol:
        raise HoverlabError(f"no input within [u_min, u_max] makes x an equilibrium of {model.name}: "
                            f"best max |f(x, u)| = {residual:.3g} at u = {np.round(sol.x, 6)}")
    return np.asarray(x, float), sol.x
