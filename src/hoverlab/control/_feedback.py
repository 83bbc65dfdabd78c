"""Linear state feedback about an operating point, and open-loop input schedules."""

from __future__ import annotations

from typing import Callable

import numpy as np

from .._validate import HoverlabError, InputTypeError, ShapeError, as_array, as_matrix, callable_, describe


class StateFeedback:
    """``u = u_ref - K (x - x_ref)`` as a ``(t, x) -> u`` controller (batched over leading dims).

    ``error(x)`` replaces ``x - x_ref`` when the gain lives in other coordinates, e.g. the 3D
    quadrotor's 12-D error state (``lambda x: model.to_error_state(x, x_ref)``).
    """

    def __init__(self, K, x_ref=None, u_ref=None, error: Callable[[np.ndarray], np.ndarray] | None = None):
        self.K = as_matrix("K", K)
        m, n = self.K.shape
        self.x_ref = np.zeros(n) if x_ref is None else as_array("x_ref", x_ref)
        self.u_ref = np.zeros(m) if u_ref is None else as_array("u_ref", u_ref)
        if self.u_ref.ndim == 0 or self.u_ref.shape[-1] != m:
            raise HoverlabError(f"u_ref must have {m} entries (rows of K), got shape {self.u_ref.shape}", "u_ref")
        if error is None and (self.x_ref.ndim == 0 or self.x_ref.shape[-1] != n):
            raise HoverlabError(f"x_ref must have {n} entries (columns of K), got shape {self.x_ref.shape}", "x_ref")
        self.error = None if error is None else callable_("error", error, "error(x) -> dx")

    def __call__(self, t, x):
        try:
            dx = self.error(x) if self.error is not None else np.asarray(x) - self.x_ref
            return self.u_ref - dx @ self.K.T
        except (ValueError, TypeError) as err:
            raise self._bad_state(x, err) from None

    def _bad_state(self, x, err):
        """The error for a state ``__call__`` could not use (the slow path, off the hot loop)."""
        n = self.K.shape[1]
        if x is None or isinstance(x, (str, bytes)) or np.asarray(x).dtype.kind not in "iufc":
            return InputTypeError(f"x must be an array of {n} numbers (columns of K), got {describe(x)}", "x")
        shape = np.shape(x) if self.error is None else np.shape(self.error(x))
        name = "x" if self.error is None else "error(x)"
        if len(shape) == 0 or shape[-1] != n:
            return ShapeError(f"{name} must have {n} entries (columns of K), got shape {tuple(shape)}", "x")
        return ShapeError(f"x must have a batch shape that matches x_ref {self.x_ref.shape} and u_ref "
                          f"{self.u_ref.shape}, got shape {tuple(shape)}: {err}", "x")


class OpenLoop:
    """An input schedule ``u(t)`` that ignores the state (or a constant input)."""

    def __init__(self, u):
        if u is None:
            raise HoverlabError(f"u must be a function u(t) or a constant input, got {describe(u)}", "u")
        self._u = u if callable(u) else (lambda t, _u=as_array("u", u): _u)

    def __call__(self, t, x):
        return np.asarray(self._u(t), float)
