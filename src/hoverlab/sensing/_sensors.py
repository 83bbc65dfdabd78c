"""Sensors ``z = h(x) + bias + noise``, sampled at their own rate with a latency of whole samples."""

from __future__ import annotations

from collections import deque

import numpy as np

from .._block import Block
from .._validate import HoverlabError, as_array, describe, integer, scalar
from ..models import PlanarQuadrotor, Quadrotor, quat_to_matrix, quat_to_rotvec


def _levels(name, value, size):
    arr = as_array(name, value)
    try:
        arr = np.broadcast_to(arr, (size,)).copy()
    except ValueError:
        raise HoverlabError(f"{name} must be one number or {size} (one per entry), got shape {arr.shape}", name) from None
    if np.any(arr < 0):
        raise HoverlabError(f"{name} must be noise levels >= 0 (one per entry or one for all), got {value}", name)
    return arr


def _quadrotor(cls_name, model):
    if not isinstance(model, (PlanarQuadrotor, Quadrotor)):
        raise HoverlabError(f"{cls_name} needs a planar or 3D quadrotor model, got "
                            f"{getattr(model, 'name', None) or describe(model)}", "model")


class Sensor(Block):
    """Base: ``measure(bus)`` gives the true reading; adds a constant bias and white Gaussian noise of
    standard deviation ``noise_std`` (per entry), then delays by ``latency`` samples. Publishes
    ``<signal>`` and ``<signal>_stamp`` (a counter that tells estimators a new sample arrived)."""

    signal = "z"

    def __init__(self, names, units, rate_hz, noise_std=0.0, bias=0.0, latency: int = 0, name=None):
        self.rate_hz = scalar("rate_hz", rate_hz, unit="Hz", low=0.0, low_open=True)
        self.name = name or self.name
        n = len(names)
        self.noise_std = _levels("noise_std", noise_std, n)
        bias_arr = as_array("bias", bias)
        try:
            self.bias = np.broadcast_to(bias_arr, (n,)).copy()
        except ValueError:
            raise HoverlabError(f"bias must be one number or {n} (one per entry), got shape {bias_arr.shape}",
                                "bias") from None
        self.latency = integer("latency", latency, low=0, what=" (samples)")
        self.outputs = {self.signal: (tuple(names), tuple(units))}

    def measure(self, bus) -> np.ndarray:
        raise NotImplementedError

    def reset(self, bus, rng):
        self.rng = rng
        first = self.measure(bus)
        self.queue = deque([first] * (self.latency + 1), maxlen=self.latency + 1)
        self.count = 0
        return {self.signal: first, f"{self.signal}_stamp": 0}

    def update(self, t, bus):
        clean = self.measure(bus)
        noisy = clean + self.bias + self.noise_std * self.rng.standard_normal(clean.shape)
        self.queue.append(noisy)
        self.count += 1
        return {self.signal: self.queue[0], f"{self.signal}_stamp": self.count}


class MotionCapture(Sensor):
    """Pose from an external tracker. Planar: ``[y, z, theta]``; 3D: ``[px, py, pz, rx, ry, rz]`` with
    the attitude as a rotation vector (rad). ``noise_std`` in m and rad."""

    name = "mocap"
    signal = "pose_meas"

    def __init__(self, model, rate_hz=100.0, noise_std=0.0, bias=0.0, latency=0):
        _quadrotor("MotionCapture", model)
        self.planar = isinstance(model, PlanarQuadrotor)
        names = ("y", "z", "theta") if self.planar else ("px", "py", "pz", "rx", "ry", "rz")
        units = ("m", "m", "rad") if self.planar else ("m",) * 3 + ("rad",) * 3
        super().__init__(names, units, rate_hz, noise_std, bias, latency)

    def measure(self, bus):
        x = bus["x"]
        if self.planar:
            return x[..., 0:3].copy()
        return np.concatenate([x[..., 0:3], quat_to_rotvec(x[..., 6:10])], axis=-1)


class Gyro(Sensor):
    """Body angular rate (rad/s): planar ``[omega]``, 3D ``[wx, wy, wz]``."""

    name = "gyro"
    signal = "gyro"

    def __init__(self, model, rate_hz=500.0, noise_std=0.0, bias=0.0, latency=0):
        _quadrotor("Gyro", model)
        self.planar = isinstance(model, PlanarQuadrotor)
        names = ("omega",) if self.planar else ("wx", "wy", "wz")
        super().__init__(names, ("rad/s",) * len(names), rate_hz, noise_std, bias, latency)

    def measure(self, bus):
        x = bus["x"]
        return x[..., 5:6].copy() if self.planar else x[..., 10:13].copy()


class Accelerometer(Sensor):
    """Specific force in the body frame (m/s^2): what an IMU measures, ``R^T (a + g e_z)``.

    Planar entries are ``[side, up]`` along the body axes. Note that for a quadrotor without rotor
    drag the reading is the thrust direction alone, so it does not reveal the tilt in flight.
    """

    name = "accelerometer"
    signal = "accel"

    def __init__(self, model, rate_hz=500.0, noise_std=0.0, bias=0.0, latency=0):
        _quadrotor("Accelerometer", model)
        self.model = model
        self.planar = isinstance(model, PlanarQuadrotor)
        names = ("a_side", "a_up") if self.planar else ("ax", "ay", "az")
        super().__init__(names, ("m/s^2",) * len(names), rate_hz, noise_std, bias, latency)

    def measure(self, bus):
        x = bus["x"]
        xdot = self.model.f(x, bus["u"], bus.get("f_ext"))
        g = self.model.params.gravity
        if self.planar:
            sy, sz = xdot[..., 3], xdot[..., 4] + g
            th = x[..., 2]
            return np.stack([np.cos(th) * sy + np.sin(th) * sz, -np.sin(th) * sy + np.cos(th) * sz], axis=-1)
        a = xdot[..., 3:6] + np.array([0.0, 0.0, 1.0]) * np.asarray(g)[..., None]
        return np.einsum("...ji,...j->...i", quat_to_matrix(x[..., 6:10]), a)
