"""Planners (the slow "Think" box) and user policies plugged into the stack."""

from __future__ import annotations

from typing import Callable

import numpy as np

from .._block import Block
from .._validate import HoverlabError, positive
from ..engine import ActionLevel


#: Lecture 1's three plug-in points: the one enum of the stack and the RL environments
PolicyLevel = ActionLevel

#: the signal each level writes
LEVEL_OUTPUT = {ActionLevel.WAYPOINT: "waypoint", ActionLevel.ATTITUDE: "attitude_sp", ActionLevel.MOTORS: "rotor_cmd"}
#: the block of the stack each level replaces (its rate is that block's rate)
REPLACED_BLOCK = {ActionLevel.WAYPOINT: "planner", ActionLevel.ATTITUDE: "position", ActionLevel.MOTORS: "attitude"}


class Waypoints(Block):
    """Piecewise-constant position setpoints: ``schedule`` is a list of ``(t_start, position)``.

    Planar positions are ``[y, z]``, 3D ``[x, y, z]`` or ``[x, y, z, yaw]`` (m, rad)."""

    name = "planner"

    def __init__(self, schedule, rate_hz: float = 5.0):
        if not schedule:
            raise HoverlabError("schedule must hold at least one (t_start, position) pair")
        self.times = np.array([float(t) for t, _ in schedule])
        if np.any(np.diff(self.times) < 0):
            raise HoverlabError(f"schedule times must be increasing, got {self.times}")
        self.points = [np.asarray(p, float) for _, p in schedule]
        self.rate_hz = rate_hz
        dim = self.points[0].size
        names = {2: ("y", "z"), 3: ("x", "y", "z"), 4: ("x", "y", "z", "yaw")}.get(dim, tuple(f"p{i}" for i in range(dim)))
        self.outputs = {"waypoint": (names, ("m",) * min(dim, 3) + ("rad",) * (dim == 4))}

    def _at(self, t, bus):
        k = max(0, int(np.searchsorted(self.times, t, side="right")) - 1)
        return np.broadcast_to(self.points[k], bus["batch_shape"] + self.points[k].shape).copy()

    def reset(self, bus, rng):
        return {"waypoint": self._at(0.0, bus)}

    def update(self, t, bus):
        return {"waypoint": self._at(t, bus)}


class PolicyBlock(Block):
    """A user's callable ``policy(t, x_hat, waypoint) -> output`` in place of a block of the stack.

    Its output is checked: shape ``batch + (size,)`` and finite, or a clear error naming the block.
    """

    def __init__(self, policy: Callable, level: PolicyLevel, size: int, rate_hz: float, names=(), units=()):
        if not callable(policy):
            raise HoverlabError(f"policy must be callable as policy(t, x_hat, waypoint), got {type(policy).__name__}")
        self.policy = policy
        self.level = level
        self.signal = LEVEL_OUTPUT[level]
        self.name = REPLACED_BLOCK[level]
        self.size = size
        self.rate_hz = rate_hz
        self.outputs = {self.signal: (tuple(names), tuple(units))}

    def reset(self, bus, rng):
        if hasattr(self.policy, "reset"):
            self.policy.reset()
        return {}

    def update(self, t, bus):
        out = np.asarray(self.policy(t, bus["x_hat"], bus.get("waypoint")), float)
        expected = bus["batch_shape"] + (self.size,)
        if out.shape != expected:
            raise HoverlabError(f"the policy at level {self.level.value!r} must return shape {expected} "
                                f"({self.signal}), got {out.shape}")
        if not np.all(np.isfinite(out)):
            raise HoverlabError(f"the policy at level {self.level.value!r} returned a non-finite {self.signal} "
                                f"at t = {t:.4g} s: {out}")
        return {self.signal: out}


def circle_reference(radius: float, speed: float):
    """A planned reference ``t -> (position, velocity)``: a circle through the origin in the y-z plane, radius
    ``radius`` (m) flown at ``speed`` (m/s); ``t`` (s) may be an array."""
    radius = float(positive("radius", radius, unit="m"))
    speed = float(positive("speed", speed, unit="m/s"))
    w = speed / radius

    def reference(t):
        t = np.asarray(t, float)
        return (np.array([radius * np.sin(w * t), radius * (1 - np.cos(w * t))]),
                np.array([speed * np.cos(w * t), speed * np.sin(w * t)]))

    return reference
