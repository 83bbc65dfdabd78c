"""One place for input validation, so every error names the parameter, the expected form and what it got.

Every public constructor and function of hoverlab checks what it receives with these helpers, once, at the
boundary: types (a string is never silently turned into a number), shapes, batch sizes, finiteness and
ranges. Messages follow one form, ``"<name> must be <expected form> [unit], got <what it got>"``, e.g.
``"Q must be 6x6 (state dimension), got 5x5"``. The exceptions subclass ``ValueError`` (bad values) or
``TypeError`` (wrong kinds of object), so ``except ValueError`` keeps working.
"""

from __future__ import annotations

import difflib
import numbers

import numpy as np


class HoverlabError(ValueError):
    """Base class of hoverlab's errors about bad input (a ``ValueError``).

    ``option`` (optional) names the CLI option or parameter at fault, for ``--json`` error documents.
    """

    def __init__(self, message: str = "", option: str | None = None):
        super().__init__(message)
        self.option = option


class ShapeError(HoverlabError):
    """An array has the wrong shape (or is empty, ragged, or of a batch size that does not fit)."""


class InputTypeError(HoverlabError, TypeError):
    """A value of the wrong kind: a string, ``None``, a complex or boolean array where real numbers belong,
    or something that is not callable where a function belongs. Both a ``ValueError`` and a ``TypeError``."""


class DivergenceError(RuntimeError):
    """A simulation left the finite, bounded region of state space.

    Attributes ``t`` (s) and ``x`` hold the time and the state at which it was detected.
    """

    def __init__(self, message: str, t: float, x: np.ndarray):
        super().__init__(message)
        self.t = t
        self.x = x


class WorkLimitError(DivergenceError):
    """A simulation needed more work (steps or right-hand-side evaluations) than its limit allowed.

    A subclass of :class:`DivergenceError`: a solver that keeps shrinking its step is the adaptive
    solvers' way of diverging. ``t`` and ``x`` hold where it stopped.
    """


# -- describing what we got ------------------------------------------------------------------------

def describe(value, limit: int = 60) -> str:
    """A short description of ``value`` for error messages: the string with quotes, an array's shape and
    a few entries, ``None``, or the type name."""
    if value is None:
        return "None"
    if isinstance(value, (str, bytes)):
        text = repr(value)
        return f"the string {text[:limit] + '…' if len(text) > limit else text}"
    if isinstance(value, (bool, np.bool_)):
        return f"the boolean {bool(value)}"
    if isinstance(value, numbers.Number):
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, np.ndarray):
        if value.ndim == 0:
            return repr(value.item())
        body = np.array2string(value.ravel()[:6], precision=4, separator=", ")
        more = "…" if value.size > 6 else ""
        return f"an array of shape {value.shape} ({body[:limit]}{more})"
    text = repr(value)
    return text[:limit] + "…" if len(text) > limit else text


def _numeric(name: str, value, what: str = "") -> np.ndarray:
    """``value`` as a float array, refusing strings, None, booleans, complex numbers and ragged nesting."""
    if value is None or isinstance(value, (str, bytes)):
        raise InputTypeError(f"{name} must be a number or an array of numbers{what}, got {describe(value)} "
                             f"(strings are not converted; pass a float)", name)
    try:
        arr = np.asarray(value)
    except ValueError:
        raise ShapeError(f"{name} must be a rectangular array of numbers{what}, got a ragged sequence "
                         f"(rows of different lengths): {describe(value)}", name) from None
    if arr.dtype.kind in "USb" or arr.dtype == object:
        if arr.dtype == object:
            try:
                return arr.astype(float)
            except (TypeError, ValueError):
                pass
        kind = {"U": "strings", "S": "bytes", "b": "booleans"}.get(arr.dtype.kind, "non-numeric objects")
        raise InputTypeError(f"{name} must contain real numbers{what}, got {kind}: {describe(value)}", name)
    if arr.dtype.kind == "c":
        raise InputTypeError(f"{name} must be real{what}, got complex values: {describe(value)}", name)
    if arr.dtype.kind not in "iuf":
        raise InputTypeError(f"{name} must contain real numbers{what}, got dtype {arr.dtype}", name)
    return arr.astype(float)


def all_finite(arr: np.ndarray) -> bool:
    """True when every entry of an array is finite (the method form: half the cost of ``np.all`` on a hot path)."""
    return bool(np.isfinite(arr).all())


def _check_finite(name: str, arr: np.ndarray, what: str = "", unit: str = "") -> None:
    if not np.all(np.isfinite(arr)):
        bad = "NaN" if np.any(np.isnan(arr)) else "inf"
        where = "" if arr.ndim == 0 else f" at index {tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])}"
        raise HoverlabError(f"{name} must contain only finite numbers{what}{' in ' + unit if unit else ''}, "
                            f"got {bad}{where}", name)


# -- arrays ------------------------------------------------------------------------------------------

def as_array(name: str, value, *, what: str = "", finite: bool = True, allow_empty: bool = False) -> np.ndarray:
    """``value`` as a float array of any shape: numbers only, not empty, finite (unless told otherwise)."""
    arr = _numeric(name, value, what)
    if arr.size == 0 and not allow_empty:
        raise ShapeError(f"{name} must not be empty{what}, got an empty array of shape {arr.shape}", name)
    if finite:
        _check_finite(name, arr, what)
    return arr


def as_matrix(name: str, value, shape: tuple[int, int] | None = None, *, what: str = "") -> np.ndarray:
    """Return ``value`` as a finite 2-D float array, checking its shape (``None`` in ``shape``: any size)."""
    arr = _numeric(name, value, what)
    if arr.ndim == 1 and shape is not None and shape[0] == shape[1] and arr.shape[0] == shape[0]:
        raise ShapeError(f"{name} must be a {shape[0]}x{shape[1]} matrix{what}, got a vector of length "
                         f"{arr.shape[0]} (use np.diag for a diagonal weight)", name)
    if arr.ndim != 2:
        expected = f"a {shape[0]}x{shape[1]} matrix" if shape is not None else "a 2-D matrix"
        raise ShapeError(f"{name} must be {expected}{what}, got an array with shape {arr.shape}", name)
    if arr.size == 0:
        raise ShapeError(f"{name} must not be empty{what}, got shape {arr.shape}", name)
    if shape is not None and any(s is not None and a != s for a, s in zip(arr.shape, shape)):
        want = "x".join("n" if s is None else str(s) for s in shape)
        raise ShapeError(f"{name} must be {want}{what}, got {arr.shape[0]}x{arr.shape[1]}", name)
    _check_finite(name, arr, what)
    return arr


def as_vector(name: str, value, size: int | None = None, *, what: str = "", batched: bool = False,
              finite: bool = True) -> np.ndarray:
    """Return ``value`` as a finite float array whose last axis has ``size`` entries (a batch ``(..., size)``
    when ``batched``)."""
    arr = _numeric(name, value, what)
    length = f" of length {size}" if size is not None else ""
    if arr.ndim == 0 or (not batched and arr.ndim != 1):
        got = f"the scalar {describe(value)}" if arr.ndim == 0 else f"shape {arr.shape}"
        form = f"a vector{length} or a batch of shape (N, {size})" if batched else f"a vector{length}"
        raise ShapeError(f"{name} must be {form}{what}, got {got}", name)
    if arr.size == 0:
        raise ShapeError(f"{name} must not be empty{what}, got shape {arr.shape}", name)
    if size is not None and arr.shape[-1] != size:
        raise ShapeError(f"{name} must have {size} entries{what} on its last axis, got shape {arr.shape}", name)
    if finite:
        _check_finite(name, arr, what)
    return arr


def batch_shape(**named_shapes) -> tuple[int, ...]:
    """The common batch shape of several parameters (``name=shape``), or an error naming the two that clash."""
    shape: tuple[int, ...] = ()
    owner = None
    for name, s in named_shapes.items():
        try:
            new = np.broadcast_shapes(shape, tuple(s))
        except ValueError:
            raise ShapeError(f"{name} has batch shape {tuple(s)}, which does not match {owner}'s {shape}; give one "
                             f"value for all vehicles or one per vehicle", name) from None
        if new != shape:
            owner = name
        shape = new
    return shape


# -- scalars -----------------------------------------------------------------------------------------

def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def scalar(name: str, value, *, unit: str = "", low: float | None = None, high: float | None = None,
           low_open: bool = False, high_open: bool = False, allow_inf: bool = False) -> float:
    """A real number (not a string, not an array) in ``[low, high]`` (open ends if told), finite unless
    ``allow_inf``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)) or \
            (isinstance(value, np.ndarray) and value.ndim != 0):
        if isinstance(value, np.ndarray) or isinstance(value, (list, tuple)):
            raise ShapeError(f"{name} must be a single number{_unit(unit)}, got {describe(value)}", name)
        raise InputTypeError(f"{name} must be a number{_unit(unit)}, got {describe(value)}", name)
    v = float(_numeric(name, value))
    if np.isnan(v) or (np.isinf(v) and not allow_inf):
        raise HoverlabError(f"{name} must be a finite number{_unit(unit)}, got {v}", name)
    lo_bad = low is not None and (v <= low if low_open else v < low)
    hi_bad = high is not None and (v >= high if high_open else v > high)
    if lo_bad or hi_bad:
        parts = []
        if low is not None:
            parts.append(f"{'>' if low_open else '>='} {low:g}")
        if high is not None:
            parts.append(f"{'<' if high_open else '<='} {high:g}")
        raise HoverlabError(f"{name} must be {' and '.join(parts)}{_unit(unit)}, got {v:g}", name)
    return v


def integer(name: str, value, *, low: int | None = None, high: int | None = None, what: str = "") -> int:
    """A whole number (an ``int`` or an integral float, not a bool or a string) in ``[low, high]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.integer)):
        raise InputTypeError(f"{name} must be a whole number{what}, got {describe(value)}", name)
    if not np.isfinite(float(value)) or float(value) != int(value):
        raise HoverlabError(f"{name} must be a whole number{what}, got {describe(value)}", name)
    v = int(value)
    if (low is not None and v < low) or (high is not None and v > high):
        rng = f">= {low}" if high is None else (f"<= {high}" if low is None else f"in {low}..{high}")
        raise HoverlabError(f"{name} must be a whole number {rng}{what}, got {v}", name)
    return v


def positive(name: str, value, *, unit: str = "", allow_zero: bool = False, allow_inf: bool = False):
    """Check that a scalar or array parameter is a real number (not a string), finite (or +inf if allowed)
    and > 0 (or >= 0). Returns ``value`` unchanged."""
    arr = _numeric(name, value, f" ({unit})" if unit else "")
    if arr.size == 0:
        raise ShapeError(f"{name} must not be empty, got an empty array", name)
    in_range = np.all(arr >= 0) if allow_zero else np.all(arr > 0)
    ok = not np.any(np.isnan(arr)) and (allow_inf or np.all(np.isfinite(arr))) and in_range
    if not ok:
        bound = ">= 0" if allow_zero else "> 0"
        finite = "" if allow_inf else "finite and "
        raise HoverlabError(f"{name} must be {finite}{bound}{_unit(unit)}, got {describe(value)}", name)
    return value


def callable_(name: str, value, form: str) -> object:
    """Check that ``value`` can be called (``form`` says how, e.g. ``"u(t, x)"``)."""
    if not callable(value):
        raise InputTypeError(f"{name} must be a function {form}, got {describe(value)}", name)
    return value


# -- matrices with structure --------------------------------------------------------------------------

def symmetric_psd(name: str, M: np.ndarray, *, definite: bool = False, tol: float = 1e-10) -> np.ndarray:
    """Check that a weight matrix is symmetric positive semidefinite (or definite)."""
    scale = max(1.0, float(np.max(np.abs(M))))
    if not np.allclose(M, M.T, rtol=0, atol=tol * scale):
        raise HoverlabError(f"{name} must be symmetric, got max |{name} - {name}^T| = {np.max(np.abs(M - M.T)):.3g}",
                            name)
    eig = np.linalg.eigvalsh(0.5 * (M + M.T))
    if definite and eig.min() <= tol * scale:
        raise HoverlabError(f"{name} must be positive definite, got smallest eigenvalue {eig.min():.3g}", name)
    if not definite and eig.min() < -tol * scale:
        raise HoverlabError(f"{name} must be positive semidefinite, got smallest eigenvalue {eig.min():.3g}", name)
    return M


def choice(name: str, value, enum_cls):
    """Convert ``value`` to a member of the ``str`` Enum ``enum_cls`` or list the valid ones."""
    if isinstance(value, enum_cls):
        return value
    valid = [m.value for m in enum_cls]
    if not isinstance(value, str):
        raise InputTypeError(f"{name} must be one of {', '.join(map(repr, valid))}, got {describe(value)}", name)
    try:
        return enum_cls(value)
    except ValueError:
        close = difflib.get_close_matches(value, valid, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise HoverlabError(f"unknown {name} {value!r}; expected one of {', '.join(map(repr, valid))}{hint}",
                            name) from None
