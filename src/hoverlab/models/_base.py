"""What every plant shares: named, unit-carrying states and inputs, limits, and a pure ``f(x, u)``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import as_vector


def _stack(parts) -> np.ndarray:
    """Derivatives as one array ``(..., n)``; entries that do not depend on every input are broadcast."""
    try:
        return np.stack(parts, axis=-1)
    except ValueError:  # e.g. a constant input against a batch of states
        return np.stack(np.broadcast_arrays(*parts), axis=-1)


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
