"""The world around the plant: wind as a force, gusts, impulses."""

from __future__ import annotations

import numpy as np

from .._block import Block
from .._validate import HoverlabError, as_vector, describe, positive, scalar


def _force_names(dim):
    return (("Fy", "Fz"), ("N", "N")) if dim == 2 else (("Fx", "Fy", "Fz"), ("N",) * 3)


class Disturbance(Block):
    """Writes the external world-frame force ``f_ext`` (N) on the plant. Several add up."""

    name = "wind"
    rate_hz = 1000.0

    def __init__(self, dim: int, rate_hz: float = 1000.0, name: str | None = None):
        if isinstance(dim, bool) or dim not in (2, 3):
            raise HoverlabError(f"force must have 2 entries (planar: Fy, Fz) or 3 (Fx, Fy, Fz), N, got {dim}", "force")
        self.dim = dim
        self.rate_hz = scalar("rate_hz", rate_hz, unit="Hz", low=0.0, low_open=True)
        self.name = name or self.name
        self.outputs = {"f_ext": _force_names(dim)}

    def force(self, t, bus) -> np.ndarray:
        raise NotImplementedError

    def update(self, t, bus):
        return {"f_ext": self.force(t, bus)}


class ConstantWind(Disturbance):
    """A steady push: ``force`` in N (world frame), or ``acceleration`` in m/s^2 times the true mass."""

    name = "constant_wind"

    def __init__(self, force=None, acceleration=None, mass=None, rate_hz: float = 1000.0):
        if (force is None) == (acceleration is None):
            raise HoverlabError("ConstantWind takes exactly one of force (N) or acceleration (m/s^2, with mass)")
        if acceleration is not None:
            if mass is None:
                raise HoverlabError("ConstantWind(acceleration=...) needs mass (kg) to turn it into a force", "mass")
            acc = as_vector("acceleration", acceleration, what=" (m/s^2, world frame)", batched=True)
            positive("mass", mass, unit="kg")
            force = acc * np.asarray(mass, float)[..., None]
        self.f = as_vector("force", force, what=" (N, world frame: planar [Fy, Fz] or 3D [Fx, Fy, Fz])", batched=True)
        super().__init__(self.f.shape[-1], rate_hz)

    def force(self, t, bus):
        try:
            return np.broadcast_to(self.f, bus["batch_shape"] + (self.dim,))
        except ValueError:
            raise HoverlabError(f"ConstantWind force has shape {self.f.shape}, which does not fit the batch of "
                                f"{bus['batch_shape']} vehicles; give one force or one per vehicle") from None


class Gusts(Disturbance):
    """Gusts as first-order Gauss-Markov noise: ``std`` (N) per axis and correlation time ``tau`` (s),
    exactly discretized at ``rate_hz``; seeded by the loop's generator. A simple stand-in for the
    Dryden spectrum (which it equals for one shaping filter of first order)."""

    name = "gusts"

    def __init__(self, std, tau: float = 0.5, mean=None, rate_hz: float = 100.0):
        self.std = as_vector("std", std, what=" (N per axis: planar 2, 3D 3)")
        if np.any(self.std < 0):
            raise HoverlabError(f"std must be a vector of noise levels >= 0 (N), got {std}", "std")
        self.tau = positive("tau", tau, unit="s")
        self.mean = np.zeros_like(self.std) if mean is None else as_vector("mean", mean, self.std.size)
        super().__init__(self.std.size, rate_hz)

    def reset(self, bus, rng):
        self.rng = rng
        self.state = self.std * rng.standard_normal(bus["batch_shape"] + (self.dim,))
        return {}

    def force(self, t, bus):
        a = np.exp(-1.0 / (self.rate_hz * self.tau))
        noise = self.rng.standard_normal(self.state.shape)
        self.state = a * self.state + self.std * np.sqrt(1 - a * a) * noise
        return self.mean + self.state


class Impulse(Disturbance):
    """A push of ``force`` (N) from ``t0`` for ``duration`` seconds (e.g. a hit)."""

    name = "impulse"

    def __init__(self, force, t0: float, duration: float = 0.02, rate_hz: float = 1000.0):
        self.f = as_vector("force", force, what=" (N, world frame: planar [Fy, Fz] or 3D [Fx, Fy, Fz])")
        self.t0 = scalar("t0", t0, unit="s", low=0.0)
        self.duration = scalar("duration", duration, unit="s", low=0.0, low_open=True)
        super().__init__(self.f.size, rate_hz)

    def force(self, t, bus):
        on = self.t0 <= t < self.t0 + self.duration
        return np.broadcast_to(self.f * on, bus["batch_shape"] + (self.dim,))


class SumOfDisturbances(Disturbance):
    """Several disturbances as one block (they must share the loop's plant rate)."""

    name = "world"

    def __init__(self, parts: list[Disturbance], rate_hz: float = 1000.0):
        parts = list(parts)
        for p in parts:
            if not isinstance(p, Disturbance):
                raise HoverlabError(f"disturbances must be hoverlab.world blocks (ConstantWind, Gusts, Impulse), got "
                                    f"{describe(p)}", "disturbances")
        if not parts:
            raise HoverlabError("parts must hold at least one disturbance, got none", "parts")
        dims = {p.dim for p in parts}
        if len(dims) != 1:
            raise HoverlabError(f"disturbances must all be planar or all 3D, got dimensions {dims}")
        self.parts = parts
        super().__init__(dims.pop(), rate_hz)

    def reset(self, bus, rng):
        for p in self.parts:
            p.reset(bus, rng)
        return {}

    def force(self, t, bus):
        return sum(p.force(t, bus) for p in self.parts)
