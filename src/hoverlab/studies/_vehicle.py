"""A realistic Crazyflie below the controller: what the nominal model leaves out.

* :class:`ImperfectState` — the state estimate the controller gets: delayed by a sensing latency, with
  white noise and a constant per-vehicle bias (attitude and gyro), as a state estimator's output would be.
* :class:`FirmwareMotors` — the way a thrust command reaches the air: an actuation latency, the
  firmware's thrust -> PWM map (the inverse of the calibrated curve), PWM quantization, the true
  nonlinear PWM -> thrust curve (Förster 2015, scaled per motor), battery sag, first-order motor lag,
  and the true limits.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from .._block import Block
from .._validate import HoverlabError, positive
from ..models import Quadrotor, quat_multiply, rotvec_to_quat

#: Förster (2015), eq. 3.4: one motor's thrust (N) = a pwm^2 + b pwm + c, pwm in 0..65535, full battery
PWM_CURVE = (2.130295e-11, 1.032633e-6, 5.484560e-4)
PWM_FULL = 65535


@dataclass(frozen=True)
class RealisticVehicle:
    """The effects, in SI units. ``RealisticVehicle.nominal()`` turns every one off."""

    motor_tau: float = 0.03  #: first-order motor time constant, s
    sensing_latency: float = 0.003  #: age of the state estimate, s (simulated as the nearest whole number of ticks)
    actuation_latency: float = 0.002  #: command -> motor, s (simulated as the nearest whole number of ticks)
    pwm_bits: int = 8  #: resolution of the motor PWM (Crazyflie timers count to 255)
    curve_scale_std: float = 0.05  #: per-motor spread of the true PWM -> thrust curve (fraction)
    battery_full: float = 4.2  #: cell voltage at take-off, V
    battery_calibrated: float = 4.0  #: voltage at which the PWM curve was measured, V
    battery_sag_rate: float = 0.04  #: voltage lost per second of flight, V/s
    battery_load_drop: float = 0.3  #: voltage drop at full thrust (internal resistance), V
    mass_spread: float = 0.10  #: true mass = nominal * U(1 - spread, 1 + spread)
    position_noise: float = 0.002  #: m
    velocity_noise: float = 0.01  #: m/s
    attitude_noise: float = 0.005  #: rad
    attitude_bias_std: float = 0.015  #: rad, constant per vehicle
    gyro_noise: float = 0.02  #: rad/s
    gyro_bias_std: float = 0.005  #: rad/s, constant per vehicle

    def __post_init__(self):
        for name in ("motor_tau", "sensing_latency", "actuation_latency", "curve_scale_std", "battery_sag_rate",
                     "battery_load_drop", "mass_spread", "position_noise", "velocity_noise", "attitude_noise",
                     "attitude_bias_std", "gyro_noise", "gyro_bias_std"):
            positive(name, getattr(self, name), allow_zero=True)
        positive("battery_full", self.battery_full, unit="V")
        positive("battery_calibrated", self.battery_calibrated, unit="V")
        if int(self.pwm_bits) != self.pwm_bits or not 1 <= self.pwm_bits <= 16:
            raise HoverlabError(f"pwm_bits must be a whole number in 1..16, got {self.pwm_bits}")
        if self.mass_spread >= 1:
            raise HoverlabError(f"mass_spread must be < 1 (a fraction of the nominal mass), got {self.mass_spread}")

    @classmethod
    def nominal(cls) -> "RealisticVehicle":
        """No effect at all (16-bit PWM, exact curve, no sag or lag): the model the gains were designed on."""
        return cls(motor_tau=0.0, sensing_latency=0.0, actuation_latency=0.0, pwm_bits=16, curve_scale_std=0.0,
                   battery_full=4.0, battery_calibrated=4.0, battery_sag_rate=0.0, battery_load_drop=0.0,
                   mass_spread=0.0, position_noise=0.0, velocity_noise=0.0, attitude_noise=0.0,
                   attitude_bias_std=0.0, gyro_noise=0.0, gyro_bias_std=0.0)

    def sample_mass(self, nominal_mass: float, n: int, rng: np.random.Generator) -> np.ndarray:
        """True masses of ``n`` vehicles, kg."""
        return nominal_mass * rng.uniform(1 - self.mass_spread, 1 + self.mass_spread, n)


def pwm_to_thrust(pwm, curve=PWM_CURVE):
    """One motor's thrust (N) at PWM ``pwm`` (0..65535), full calibrated battery."""
    a, b, c = curve
    pwm = np.asarray(pwm, float)
    return np.where(pwm > 0, a * pwm**2 + b * pwm + c, 0.0)


def thrust_to_pwm(thrust, curve=PWM_CURVE):
    """The inverse of :func:`pwm_to_thrust` (what the firmware computes), clipped to 0..65535."""
    a, b, c = curve
    f = np.asarray(thrust, float)
    pwm = (-b + np.sqrt(np.maximum(b * b - 4 * a * (c - f), 0.0))) / (2 * a)
    return np.clip(np.where(f > c, pwm, 0.0), 0, PWM_FULL)


def _delay_ticks(latency, rate_hz):
    return int(round(latency * rate_hz))


class FirmwareMotors(Block):
    """Replaces the ideal :class:`~hoverlab.control.Actuator` (name ``actuator``): reads ``rotor_cmd`` (N),
    writes the true rotor thrusts ``u`` (N). The limits are those of the true curve at the present voltage."""

    name = "actuator"

    def __init__(self, plant: Quadrotor, vehicle: RealisticVehicle, rate_hz: float = 1000.0):
        self.plant, self.v = plant, vehicle
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        self.delay = _delay_ticks(vehicle.actuation_latency, rate_hz)
        self.outputs = {"u": (plant.input.names, ("N",) * plant.nu), "battery_V": (("V",), ("V",))}

    def reset(self, bus, rng):
        shape = bus["u"].shape
        self.scale = 1.0 + self.v.curve_scale_std * rng.standard_normal(shape)
        self.queue = deque([bus["u"].copy()] * (self.delay + 1), maxlen=self.delay + 1)
        self.t = 0.0
        return {"battery_V": np.full(shape[:-1] + (1,), self.v.battery_full)}

    def voltage(self, t, u):
        load = np.sum(u, axis=-1, keepdims=True) / (u.shape[-1] * pwm_to_thrust(PWM_FULL))
        return self.v.battery_full - self.v.battery_sag_rate * t - self.v.battery_load_drop * load

    def update(self, t, bus):
        self.queue.append(np.asarray(bus["rotor_cmd"], float).copy())
        cmd = self.queue[0]
        step = PWM_FULL / (2 ** self.v.pwm_bits - 1)
        pwm = np.round(thrust_to_pwm(cmd) / step) * step
        volts = self.voltage(t, bus["u"])
        target = pwm_to_thrust(pwm) * self.scale * (volts / self.v.battery_calibrated) ** 2
        if self.v.motor_tau == 0:
            u = target
        else:
            a = 1.0 - np.exp(-1.0 / (self.rate_hz * self.v.motor_tau))
            u = bus["u"] + a * (target - bus["u"])
        return {"u": np.maximum(u, 0.0), "battery_V": volts}


class ImperfectState(Block):
    """The estimate ``x_hat`` (name ``estimator``): the true state ``sensing_latency`` ago, with white noise
    and a per-vehicle constant bias on attitude and gyro (drawn at reset from the loop's generator)."""

    name = "estimator"

    def __init__(self, model: Quadrotor, vehicle: RealisticVehicle, rate_hz: float = 500.0):
        if not isinstance(model, Quadrotor):
            raise HoverlabError(f"ImperfectState is written for the 3D quadrotor, got {model.name}")
        self.v = vehicle
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        self.delay = _delay_ticks(vehicle.sensing_latency, rate_hz)
        self.outputs = {"x_hat": (model.state.names, model.state.units)}

    def reset(self, bus, rng):
        self.rng = rng
        b = bus["x"].shape[:-1]
        self.att_bias = self.v.attitude_bias_std * rng.standard_normal(b + (3,))
        self.gyro_bias = self.v.gyro_bias_std * rng.standard_normal(b + (3,))
        self.queue = deque([bus["x"].copy()] * (self.delay + 1), maxlen=self.delay + 1)
        return {"x_hat": self._corrupt(bus["x"])}

    def _corrupt(self, x):
        v, r = self.v, self.rng
        z = np.array(x, float)
        z[..., 0:3] += v.position_noise * r.standard_normal(z[..., 0:3].shape)
        z[..., 3:6] += v.velocity_noise * r.standard_normal(z[..., 3:6].shape)
        err = self.att_bias + v.attitude_noise * r.standard_normal(self.att_bias.shape)
        z[..., 6:10] = quat_multiply(z[..., 6:10], rotvec_to_quat(err))
        z[..., 10:13] += self.gyro_bias + v.gyro_noise * r.standard_normal(self.gyro_bias.shape)
        return z

    def update(self, t, bus):
        self.queue.append(bus["x"].copy())
        return {"x_hat": self._corrupt(self.queue[0])}
