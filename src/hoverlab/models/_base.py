"""What every plant shares: named, unit-carrying states and inputs, limits, and a pure ``f(x, u)``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import InputTypeError, ShapeError, HoverlabError, as_vector, describe


def _stack(parts) -> np.ndarray:
    """Derivatives as one array ``(..., n)``; entries that do not depend on every input are broadcast."""
    try:
        return np.stack(parts, axis=-1)
    except ValueError:  # e.g. a constant input against a batch of states
        return np.stack(np.broadcast_arrays(*parts), axis=-1)


def _params_or_default(model_name: str, params, cls, kwargs):
    """``params`` checked to be a ``cls`` (with ``kwargs`` applied), or ``cls(**kwargs)``."""
    if params is None:
        return cls(**kwargs)
    if not isinstance(params, cls):
        kind = type(params).__name__
        got = f"{kind} {describe(params)}" if isinstance(params, (int, float, str, bytes, np.generic)) else kind
        raise InputTypeError(f"params must be a {cls.__name__} (parameters of {model_name}), got {got}", "params")
    if kwargs:
        from dataclasses import replace
        params = replace(params, **kwargs)
    return params


def _check_hover(params, per_rotor) -> None:
    """Refuse a hover that needs more than ``rotor_thrust_max`` per rotor."""
    h = np.asarray(params.hover_rotor_thrust, float)
    fmax = np.asarray(params.rotor_thrust_max, float)
    bad = np.broadcast_to(h > fmax, np.broadcast_shapes(h.shape, fmax.shape))
    if np.any(bad):
        i = tuple(int(k) for k in np.argwhere(bad)[0]) if bad.ndim else ()
        hf, ff = float(np.broadcast_to(h, bad.shape)[i]), float(np.broadcast_to(fmax, bad.shape)[i])
        mf = float(np.broadcast_to(np.asarray(params.mass, float), bad.shape)[i])
        where = f" (vehicle {i[0]} of the batch)" if i else ""
        raise HoverlabError(f"rotor_thrust_max = {ff:g} N cannot hover mass {mf:g} kg{where} (needs {hf:.3g} N per "
                            f"{per_rotor}): no hover equilibrium within the rotor limits; raise rotor_thrust_max or lower "
                            f"mass", "rotor_thrust_max")


def _coerce_xu(model, x, u):
    """The slow path of ``f``'s cheap shape check: convert sequences, or raise naming ``x`` / ``u``."""
    out = []
    for name, v, sig in (("x", x, model.state), ("u", u, model.input)):
        what = f"{'state' if name == 'x' else 'input'} of {model.name}: {', '.join(sig.names)}"
        if v is None or isinstance(v, (str, bytes)):
            raise InputTypeError(f"{name} must be an array of {len(sig)} numbers ({what}), got {describe(v)}", name)
        try:
            arr = v if hasattr(v, "shape") and hasattr(v, "dtype") else np.asarray(v)
        except ValueError:
            raise ShapeError(f"{name} must be a rectangular array ({what}), got {describe(v)}", name) from None
        if getattr(arr.dtype, "kind", "f") not in "iufc":
            raise InputTypeError(f"{name} must contain numbers ({what}), got {describe(v)}", name)
        if arr.ndim == 0 or arr.shape[-1] != len(sig):
            raise ShapeError(f"{name} must have {len(sig)} entries ({what}) on its last axis, got shape "
                             f"{tuple(arr.shape)}", name)
        out.append(arr)
    return out[0], out[1]


def _broadcast_error(x, u, f_ext, err):
    """A ShapeError for batches of ``x``, ``u`` (and ``f_ext``) that do not broadcast."""
    shapes = f"x {tuple(np.shape(x))}, u {tuple(np.shape(u))}"
    if f_ext is not None:
        shapes += f", f_ext {tuple(np.shape(f_ext))}"
    return ShapeError(f"x and u must have matching batch shapes (one row per vehicle, or one shared vector), got "
                      f"{shapes}: {err}", "u")


@dataclass(frozen=True)
class Signal:
    """Names and SI units of the entries of a state or input vector, in order."""

    names: tuple[str, ...]
    units: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        try:
            return self.names.index(name)
        except ValueError:
            raise KeyError(f"no entry {name!r}; expected one of {', '.join(self.names)}") from None

    def describe(self) -> list[str]:
        return [f"{n} [{u}]" for n, u in zip(self.names, self.units)]


class Model:
    """A plant ``x_dot = f(x, u)``.

    Subclasses set ``state``, ``input``, ``params`` and implement :meth:`f`, which must be pure and
    batched: ``x`` of shape ``(..., nx)`` and ``u`` of shape ``(..., nu)`` give ``(..., nx)``. It must
    also accept complex arrays (no ``abs``/``clip`` inside), so Jacobians can use the complex step.
    """

    name: str = "model"
    state: Signal
    input: Signal
    #: True for entries whose derivative is an acceleration (used by semi-implicit Euler).
    velocity_mask: np.ndarray

    @property
    def nx(self) -> int:
        return len(self.state)

    @property
    def nu(self) -> int:
        return len(self.input)

    # -- limits ---------------------------------------------------------------------------
    @property
    def u_min(self) -> np.ndarray:
        return np.full(self.nu, -np.inf)

    @property
    def u_max(self) -> np.ndarray:
        return np.full(self.nu, np.inf)

    def clip_input(self, u: np.ndarray) -> np.ndarray:
        """Saturate ``u`` to the actuator limits ``[u_min, u_max]``."""
        return np.clip(u, self.u_min, self.u_max)

    # -- dynamics -------------------------------------------------------------------------
    def f(self, x: np.ndarray, u: np.ndarray, f_ext: np.ndarray | None = None) -> np.ndarray:
        """``x_dot`` (..., nx) for states ``x`` (..., nx), inputs ``u`` (..., nu) and an external force ``f_ext``.

        The shape check is one comparison on the hot path; anything else (sequences, strings, wrong sizes,
        batches that do not broadcast) takes the slow path and gets an error naming ``x`` or ``u``."""
        try:
            ok = x.shape[-1] == len(self.state) and u.shape[-1] == len(self.input)
        except (AttributeError, IndexError):
            ok = False
        if not ok:
            x, u = _coerce_xu(self, x, u)
        try:
            return _stack(self._derivatives(x, u, f_ext))
        except ValueError as err:
            raise _broadcast_error(x, u, f_ext, err) from None

    def _derivatives(self, x, u, f_ext):
        """The entries of ``x_dot`` as a tuple (subclasses; ``x``, ``u`` already checked)."""
        raise NotImplementedError

    def project(self, x: np.ndarray) -> np.ndarray:
        """Map a state back onto the model's manifold after a step (identity unless overridden)."""
        return x

    def equilibrium(self) -> tuple[np.ndarray, np.ndarray]:
        """A natural equilibrium ``(x*, u*)`` (hover for the quadrotors)."""
        raise NotImplementedError(f"{self.name} has no default equilibrium; pass x and u to trim()")

    def check_state(self, x, name: str = "x0") -> np.ndarray:
        return as_vector(name, x, self.nx, what=f" (state of {self.name}: {', '.join(self.state.names)})",
                         batched=True)

    def check_input(self, u, name: str = "u") -> np.ndarray:
        return as_vector(name, u, self.nu, what=f" (input of {self.name}: {', '.join(self.input.names)})",
                         batched=True)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"
