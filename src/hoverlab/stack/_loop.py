"""The multi-rate loop of Lecture 1: blocks at their own rates on integer ticks of the plant step."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._validate import DivergenceError, HoverlabError, InputTypeError, choice, describe, positive, scalar
from ..sim._simulate import MAX_WORK
from ..models import Model
from ..engine._plant import plant_step
from ..sim import Method, step
from .._block import Block


@dataclass
class Series:
    """A logged signal: the times (s) its block wrote it, the values, and entry names and units."""

    t: list = field(default_factory=list)
    values: list = field(default_factory=list)
    names: tuple[str, ...] = ()
    units: tuple[str, ...] = ()

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.asarray(self.t), np.asarray(self.values)


class FlightLog:
    """Every block's outputs over time, plus which block ran at which tick."""

    def __init__(self):
        self.series: dict[str, Series] = {}
        self.ticks: dict[str, list[int]] = {}
        self.dt = None

    def record(self, signal, t, value, names=(), units=()):
        s = self.series.setdefault(signal, Series(names=tuple(names), units=tuple(units)))
        s.t.append(t)
        s.values.append(np.array(value, float, copy=True))

    def __getitem__(self, signal) -> tuple[np.ndarray, np.ndarray]:
        if signal not in self.series:
            raise KeyError(f"no signal {signal!r} in the log; logged: {', '.join(self.series)}")
        return self.series[signal].arrays()

    def entry(self, signal: str, name: str) -> tuple[np.ndarray, np.ndarray]:
        """One named entry of a signal, e.g. ``log.entry("x", "z")``."""
        t, v = self[signal]
        return t, v[..., self.series[signal].names.index(name)]

    def to_npz(self, path):
        """Save as ``.npz``: ``<signal>/t``, ``<signal>/values``, ``<signal>/names``, ``<signal>/units``."""
        data = {}
        for k, s in self.series.items():
            t, v = s.arrays()
            data[f"{k}/t"], data[f"{k}/values"] = t, v
            data[f"{k}/names"], data[f"{k}/units"] = np.array(s.names), np.array(s.units)
        for k, ticks in self.ticks.items():
            data[f"ticks/{k}"] = np.asarray(ticks)
        np.savez(path, **data)

    def to_csv(self, folder):
        """One CSV per signal (first column t in s; headers carry the units). Batched runs write the first
        vehicle only."""
        import pathlib

        folder = pathlib.Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        written = []
        for k, s in self.series.items():
            t, v = s.arrays()
            v = v.reshape(len(t), -1, v.shape[-1])[:, 0] if v.ndim > 2 else v.reshape(len(t), -1)
            names = s.names or tuple(f"{k}{i}" for i in range(v.shape[-1]))
            units = s.units or ("",) * len(names)
            header = ",".join(["t [s]"] + [f"{n} [{u}]" for n, u in zip(names, units)])
            path = folder / f"{k}.csv"
            np.savetxt(path, np.column_stack([t, v]), delimiter=",", header=header, comments="")
            written.append(path)
        return written


def tilt(model: Model, x: np.ndarray) -> np.ndarray:
    """Angle between the body's thrust axis and the world vertical, rad (quadrotors)."""
    if model.nx == 6:
        return np.abs(x[..., 2])
    qx, qy = x[..., 7], x[..., 8]
    return np.arccos(np.clip(1 - 2 * (qx * qx + qy * qy), -1.0, 1.0))


def _rng(seed) -> np.random.Generator:
    """``seed`` as a Generator: an int, a Generator or None (fresh entropy)."""
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is not None and (isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer))):
        raise InputTypeError(f"seed must be an int, a numpy Generator or None, got {describe(seed)}", "seed")
    if seed is not None and seed < 0:
        raise HoverlabError(f"seed must be >= 0, got {seed}", "seed")
    return np.random.default_rng(seed)


class FlightLoop:
    """Runs a plant at ``plant_rate_hz`` and each block at its own rate, which must divide it.

    Blocks run in list order at each tick where they are due; the plant then integrates one step
    with the bus's ``"u"`` (rotor thrusts, N) and ``"f_ext"`` (world force, N). Set
    ``max_tilt`` (rad) is the flight envelope of a quadrotor: past it the vehicle has flipped and the
    run stops with :class:`~hoverlab.DivergenceError`, as it does for non-finite states or states
    beyond ``divergence_bound``.
    """

    def __init__(self, plant: Model, blocks: list[Block], plant_rate_hz: float = 1000.0,
                 method: Method | str = "rk4", divergence_bound: float = 1e4, max_tilt: float | None = None):
        if isinstance(blocks, Block) or isinstance(blocks, (str, bytes)) or not hasattr(blocks, "__iter__"):
            raise InputTypeError(f"blocks must be a list of flight-loop blocks, got {type(blocks).__name__} "
                                 f"{describe(blocks)}", "blocks")
        self.blocks = list(blocks)
        for i, b in enumerate(self.blocks):
            if not all(hasattr(b, a) for a in ("name", "rate_hz", "update", "reset")):
                raise InputTypeError(f"blocks must be a list of flight-loop blocks (hoverlab Block), got "
                                     f"{describe(b)} at index {i}", "blocks")
        self.plant = plant
        self.plant_rate_hz = positive("plant_rate_hz", plant_rate_hz, unit="Hz")
        self.dt = 1.0 / plant_rate_hz
        self.method = choice("method", method, Method)
        self.divergence_bound = divergence_bound
        self.max_tilt = None if max_tilt is None else positive("max_tilt", max_tilt, unit="rad")
        self.every = {}
        names = [b.name for b in self.blocks]
        if len(set(names)) != len(names):
            raise HoverlabError(f"block names must be unique, got {names}")
        for b in self.blocks:
            positive(f"{b.name}.rate_hz", b.rate_hz, unit="Hz")
            ratio = plant_rate_hz / b.rate_hz
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                divisors = [plant_rate_hz / k for k in range(1, 51)
                            if abs(plant_rate_hz / k - round(plant_rate_hz / k)) < 1e-9][:8]
                raise HoverlabError(f"block {b.name!r} runs at {b.rate_hz:g} Hz, which does not divide the plant rate "
                                    f"{plant_rate_hz:g} Hz; use a rate like {', '.join(f'{d:g}' for d in divisors)} Hz")
            self.every[b.name] = int(round(ratio))

    def _check_envelope(self, t, x):
        if self.max_tilt is None:
            return
        tilts = tilt(self.plant, x)
        if np.any(tilts > self.max_tilt):
            worst = float(np.max(tilts))
            # enough digits that the two printed numbers differ (3 would print "1.57 > 1.57" near pi/2)
            digits = next((n for n in range(3, 13) if f"{worst:.{n}g}" != f"{self.max_tilt:.{n}g}"), 13)
            raise DivergenceError(f"the vehicle left its flight envelope at t = {t:.4g} s: tilt "
                                  f"{worst:.{digits}g} rad > max_tilt = {self.max_tilt:.{digits}g} rad (it flipped); "
                                  f"state {np.array2string(np.asarray(x).reshape(-1, x.shape[-1])[0], precision=3)}",
                                  t, x)

    def start(self, x0, seed: int | np.random.Generator | None = 0, log: bool = True) -> dict:
        """Reset every block and put the plant at ``x0``; returns the bus. Use :meth:`advance` to step."""
        rng = _rng(seed)
        x = self.plant.check_state(x0).astype(float).copy()
        _, u_eq = self.plant.equilibrium()
        try:
            u0 = np.broadcast_to(u_eq, x.shape[:-1] + (self.plant.nu,))
            self.plant.f(x, u0)
        except ValueError:
            raise HoverlabError(f"batch sizes do not match: x0 has batch shape {x.shape[:-1]} but the plant's "
                                f"parameters describe {np.shape(u_eq)[:-1]} vehicles; give one state per vehicle"
                                ) from None
        self.bus = {"x": x, "u": np.broadcast_to(u_eq, x.shape[:-1] + (self.plant.nu,)).copy(),
                    "f_ext": None, "batch_shape": x.shape[:-1]}
        self.log = FlightLog() if log else None
        if self.log is not None:
            self.log.dt = self.dt
        self.k = 0
        for b in self.blocks:
            self.bus.update(b.reset(self.bus, rng))
            if self.log is not None:
                self.log.ticks[b.name] = []
        return self.bus

    def advance(self, ticks: int) -> dict:
        """Run ``ticks`` plant steps (blocks update where they are due); returns the bus."""
        bus, log, plant = self.bus, self.log, self.plant
        for _ in range(ticks):
            k = self.k
            t = k * self.dt
            for b in self.blocks:
                if k % self.every[b.name] == 0:
                    out = b.update(t, bus)
                    if log is not None:
                        for key, value in out.items():
                            names, units = b.outputs.get(key, ((), ()))
                            log.record(key, t, value, names, units)
                        log.ticks[b.name].append(k)
                    bus.update(out)
            if log is not None:
                log.record("x", t, bus["x"], plant.state.names, plant.state.units)
            u, w = bus["u"], bus["f_ext"]
            x = plant_step(plant, bus["x"], u, w, self.dt, self.method)  # compiled for the quadrotors
            if x is None:
                x = plant.project(step(self.method, lambda z: plant.f(z, u, w), bus["x"], self.dt, plant.velocity_mask))
            if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > self.divergence_bound:
                raise DivergenceError(f"the closed loop diverged at t = {t + self.dt:.4g} s: state "
                                      f"{np.array2string(np.asarray(x).reshape(-1, x.shape[-1])[0], precision=3)} "
                                      f"left the region |x| <= {self.divergence_bound:g}", t + self.dt, x)
            self._check_envelope(t + self.dt, x)
            bus["x"] = x
            self.k = k + 1
        return bus

    def run(self, x0, T: float, seed: int | np.random.Generator | None = 0) -> FlightLog:
        """Fly from ``x0`` (``(nx,)`` or ``(N, nx)``) for ``T`` seconds; returns the :class:`FlightLog`."""
        T = scalar("T", T, unit="s", low=0.0, low_open=True)
        _rng(seed)  # checked before any work
        steps = int(np.ceil(T / self.dt - 1e-9))
        batch = int(np.prod(np.shape(self.plant.check_state(x0))[:-1]))
        if steps * batch > MAX_WORK:
            per = f" x {batch} vehicles" if batch > 1 else ""
            raise HoverlabError(f"T = {T:g} s is {steps:.3g} plant steps{per} at {self.plant_rate_hz:g} Hz, over the "
                                f"limit of {MAX_WORK:.3g}; shorten T", "T")
        self.start(x0, seed)
        self.advance(steps)
        self.log.record("x", self.k * self.dt, self.bus["x"], self.plant.state.names, self.plant.state.units)
        return self.log
