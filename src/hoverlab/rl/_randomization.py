"""Domain randomization: per-episode vehicle parameters and wind, drawn from the env's generator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import HoverlabError, as_array, scalar


def _check_range(name, r):
    arr = as_array(name, r, what=" (a range (low, high) of scale factors)")
    if arr.shape != (2,):
        raise HoverlabError(f"{name} must be a range (low, high) of positive scale factors, got {r!r}", name)
    lo, hi = arr
    if not (0 < lo <= hi):
        raise HoverlabError(f"{name} must be a range (low, high) of positive scale factors with low <= high, "
                            f"got {r}")


@dataclass(frozen=True)
class DomainRandomization:
    """Uniform scale factors on the nominal parameters, drawn once per episode and vehicle.

    ``motor`` scales the true thrust per commanded thrust (a weaker motor or battery); ``wind`` is the
    standard deviation of a constant wind force per axis, N. ``(1, 1)`` switches a factor off.
    """

    mass: tuple[float, float] = (0.8, 1.2)
    inertia: tuple[float, float] = (0.8, 1.2)
    arm: tuple[float, float] = (0.9, 1.1)
    motor: tuple[float, float] = (0.85, 1.15)
    wind: float = 0.0  #: N, std of the constant wind force per axis

    def __post_init__(self):
        for name in ("mass", "inertia", "arm", "motor"):
            _check_range(name, getattr(self, name))
        scalar("wind", self.wind, unit="N", low=0.0)
        if not np.isfinite(self.wind) or self.wind < 0:
            raise HoverlabError(f"wind must be a force std >= 0 (N), got {self.wind}")

    def sample(self, rng: np.random.Generator, n: int, wind_dim: int = 2) -> dict[str, np.ndarray]:
        """Scale factors (and wind forces, ``(n, wind_dim)``) for ``n`` vehicles."""
        out = {k: rng.uniform(*getattr(self, k), size=n) for k in ("mass", "inertia", "arm", "motor")}
        out["wind"] = self.wind * rng.standard_normal((n, wind_dim))
        return out

    @classmethod
    def off(cls) -> "DomainRandomization":
        return cls(mass=(1, 1), inertia=(1, 1), arm=(1, 1), motor=(1, 1), wind=0.0)
