"""A linear plant ``x_dot = A x + B u``, e.g. a model linearized at hover."""

from __future__ import annotations

import numpy as np

from .._validate import ShapeError, as_matrix
from ._base import Model, Signal


class LinearModel(Model):
    """``x_dot = A x + B u`` (deviation coordinates), batched over leading dimensions.

    ``state``/``input`` name the entries (defaults ``x0..``, ``u0..``, units unknown). ``u_min``/``u_max``
    bound the deviation input, e.g. ``[0, f_max] - u_hover`` for a linearized quadrotor.
    """

    name = "linear"

    def __init__(self, A, B, state: Signal | None = None, input: Signal | None = None,
                 u_min=None, u_max=None, velocity_mask=None):
        self.A = as_matrix("A", A)
        n = self.A.shape[0]
        if self.A.shape != (n, n):
            raise ShapeError(f"A must be square (n x n, n states), got {self.A.shape[0]}x{self.A.shape[1]}", "A")
        self.B = as_matrix("B", B, (n, np.asarray(B).shape[-1] if np.ndim(B) == 2 else 0), what=" (n x m)")
        m = self.B.shape[1]
        self.state = state or Signal(tuple(f"x{i}" for i in range(n)), ("?",) * n)
        self.input = input or Signal(tuple(f"u{i}" for i in range(m)), ("?",) * m)
        self._u_min = np.full(m, -np.inf) if u_min is None else np.asarray(u_min, float)
        self._u_max = np.full(m, np.inf) if u_max is None else np.asarray(u_max, float)
        self.velocity_mask = (np.zeros(n, bool) if velocity_mask is None else np.asarray(velocity_mask, bool))
        self.params = {"A": self.A, "B": self.B}

    @property
    def u_min(self):
        return self._u_min

    @property
    def u_max(self):
        return self._u_max

    def f(self, x, u, f_ext=None):
        return x @ self.A.T + u @ self.B.T

    def equilibrium(self):
        return np.zeros(self.nx), np.zeros(self.nu)

    def __repr__(self):
        return f"LinearModel(nx={self.nx}, nu={self.nu})"
