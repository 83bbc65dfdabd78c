"""One place for input validation, so every error names the parameter and what was expected."""

from __future__ import annotations

import numpy as np


class HoverlabError(ValueError):
    """Base class of hoverlab's errors about bad input (a ``ValueError``)."""


class ShapeError(HoverlabError):
    """An array has the wrong shape."""


class DivergenceError(RuntimeError):
    """A simulation left the finite, bounded region of state space.

    Attributes ``t`` (s) and ``x`` hold the time and the state at which it was detected.
    """

    def __init__(self, message: str, t: float, x: np.ndarray):
        super().__init__(message)
        self.t = t
        self.x = x


def as_matrix(name: str, value, shape: tuple[int, int] | None = None, *, what: str = "") -> np.ndarray:
    """Return ``value`` as a finite 2-D float array, checking its shape."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and shape is not None and shape[0] == shape[1] and arr.shape[0] == shape[0]:
        raise ShapeError(f"{name} must be a {shape[0]}x{shape[1]} matrix{what}, got a vector of length "
                         f"{arr.shape[0]} (use np.diag for a diagonal weight)")
    if arr.ndim != 2:
        raise ShapeError(f"{name} must be a 2-D matrix{what}, got an array with shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ShapeError(f"{name} must be {shape[0]}x{shape[1]}{what}, got {arr.shape[0]}x{arr.shape[1]}")
    if not np.all(np.isfinite(arr)):
        raise HoverlabError(f"{name} must contain only finite numbers, got NaN or inf")
    return arr


def as_vector(name: str, value, size: int | None = None, *, what: str = "", batched: bool = False) -> np.ndarray:
    """Return ``value`` as a finite float array whose last axis has ``size`` entries."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 or (not batched and arr.ndim != 1):
        raise ShapeError(f"{name} must be a vector of length {size}{what}, got shape {arr.shape}")
    if size is not None and arr.shape[-1] != size:
        raise ShapeError(f"{name} must have {size} entries{what} on its last axis, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise HoverlabError(f"{name} must contain only finite numbers, got {arr}")
    return arr


def positive(name: str, value, *, unit: str = "", allow_zero: bool = False, allow_inf: bool = False):
    """Check that a scalar or array parameter is finite (or +inf if allowed) and > 0 (or >= 0)."""
    arr = np.asarray(value, dtype=float)
    in_range = np.all(arr >= 0) if allow_zero else np.all(arr > 0)
    ok = not np.any(np.isnan(arr)) and (allow_inf or np.all(np.isfinite(arr))) and in_range
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        finite = "" if allow_inf else "finite and "
        raise HoverlabError(f"{name} must be {finite}{bound}{' ' + unit if unit else ''}, got {value}")
    return value


def symmetric_psd(name: str, M: np.ndarray, *, definite: bool = False, tol: float = 1e-10) -> np.ndarray:
    """Check that a weight matrix is symmetric positive semidefinite (or definite)."""
    scale = max(1.0, float(np.max(np.abs(M))))
    if not np.allclose(M, M.T, rtol=0, atol=tol * scale):
        raise HoverlabError(f"{name} must be symmetric, got max |{name} - {name}^T| = {np.max(np.abs(M - M.T)):.3g}")
    eig = np.linalg.eigvalsh(0.5 * (M + M.T))
    if definite and eig.min() <= tol * scale:
        raise HoverlabError(f"{name} must be positive definite, got smallest eigenvalue {eig.min():.3g}")
    if not definite and eig.min() < -tol * scale:
        raise HoverlabError(f"{name} must be positive semidefinite, got smallest eigenvalue {eig.min():.3g}")
    return M


def choice(name: str, value, enum_cls):
    """Convert ``value`` to a member of the ``str`` Enum ``enum_cls`` or list the valid ones."""
    if isinstance(value, enum_cls):
        return value
    try:
        return enum_cls(value)
    except ValueError:
        valid = ", ".join(repr(m.value) for m in enum_cls)
        raise HoverlabError(f"unknown {name} {value!r}; expected one of {valid}") from None
