"""P, PD and PID at a fixed rate: derivative filter, output limits, anti-windup, reset."""

from __future__ import annotations

from enum import Enum

import numpy as np

from .._validate import HoverlabError, as_array, batch_shape, choice, positive, scalar


class DerivativeOn(str, Enum):
    MEASUREMENT = "measurement"  #: -kd dy/dt: no derivative kick when the setpoint jumps
    ERROR = "error"  #: kd de/dt


class AntiWindup(str, Enum):
    NONE = "none"
    CLAMP = "clamp"  #: stop integrating while the output is saturated in the error's direction
    BACK_CALCULATION = "back_calculation"  #: bleed the integral by kb (u_sat - u) (Astrom & Hagglund)


class PID:
    """A discrete PID controller updated every ``dt`` seconds; gains may be arrays (one per channel).

    ``u = kp e + ki * integral(e) + D`` with ``e = setpoint - measurement`` and ``D = -kd dy/dt``
    (``derivative_on="measurement"``) or ``kd de/dt``; ``derivative_tau`` (s) low-pass filters D.
    Pass ``measurement_rate`` to :meth:`update` to use a measured derivative (a velocity or a gyro)
    instead of a finite difference. The output is clipped to ``[u_min, u_max]``.
    """

    def __init__(self, kp, ki=0.0, kd=0.0, dt: float = 0.01, *, u_min=-np.inf, u_max=np.inf,
                 derivative_on: DerivativeOn | str = "measurement", derivative_tau: float = 0.0,
                 anti_windup: AntiWindup | str = "clamp", back_calculation_gain=None):
        self.kp, self.ki, self.kd = (as_array(n, g, what=" (gain per channel)") for n, g in
                                     (("kp", kp), ("ki", ki), ("kd", kd)))
        self.dt = scalar("dt", dt, unit="s", low=0.0, low_open=True)
        self.u_min = as_array("u_min", u_min, finite=False)
        self.u_max = as_array("u_max", u_max, finite=False)
        batch_shape(kp=self.kp.shape, ki=self.ki.shape, kd=self.kd.shape, u_min=self.u_min.shape,
                    u_max=self.u_max.shape)
        if np.any(np.isnan(self.u_min)) or np.any(np.isnan(self.u_max)) or np.any(self.u_min >= self.u_max):
            raise HoverlabError(f"u_min must be below u_max, got u_min={u_min}, u_max={u_max}", "u_min")
        self.derivative_on = choice("derivative_on", derivative_on, DerivativeOn)
        self.derivative_tau = scalar("derivative_tau", derivative_tau, unit="s", low=0.0)
        self.anti_windup = choice("anti_windup", anti_windup, AntiWindup)
        if back_calculation_gain is None:
            # tracking time constant Tt = sqrt(Ti Td) (Ti = kp/ki, Td = kd/kp), Tt = Ti when there is no D
            with np.errstate(divide="ignore", invalid="ignore"):
                ti = np.where(self.ki != 0, self.kp / np.where(self.ki != 0, self.ki, 1), np.inf)
                td = np.where(self.kp != 0, self.kd / np.where(self.kp != 0, self.kp, 1), 0.0)
                tt = np.where(td > 0, np.sqrt(ti * td), ti)
                back_calculation_gain = np.where(np.isfinite(tt) & (tt > 0), 1.0 / tt, 0.0)
        self.kb = np.asarray(positive("back_calculation_gain", back_calculation_gain, unit="1/s", allow_zero=True),
                             float)
        self.reset()

    def reset(self):
        """Forget the integral, the previous measurement and the derivative filter."""
        self.integral = 0.0
        self._prev = None
        self._d = 0.0
        self.saturated = False

    def reset_indices(self, idx):
        """Forget the integral and derivative state of some channels or vehicles (leading index)."""
        if np.ndim(self.integral):
            self.integral = np.array(self.integral, float)
            self.integral[idx] = 0.0
        if np.ndim(self._d):
            self._d = np.array(self._d, float)
            self._d[idx] = 0.0
        self._prev = None

    def update(self, setpoint, measurement, measurement_rate=None, setpoint_rate=0.0):
        """One controller step; returns the (clipped) output."""
        sp, y = as_array("setpoint", setpoint), as_array("measurement", measurement)
        batch_shape(setpoint=sp.shape, measurement=y.shape, kp=self.kp.shape)
        e = sp - y
        if measurement_rate is not None:
            rate = as_array("measurement_rate", measurement_rate)
            d_raw = (-self.kd * rate if self.derivative_on is DerivativeOn.MEASUREMENT
                     else self.kd * (np.asarray(setpoint_rate, float) - rate))
        elif self._prev is None:
            d_raw = np.zeros_like(e)
        else:
            prev_sp, prev_y = self._prev
            d_raw = (-self.kd * (y - prev_y) / self.dt if self.derivative_on is DerivativeOn.MEASUREMENT
                     else self.kd * ((sp - y) - (prev_sp - prev_y)) / self.dt)
        self._prev = (sp, y)
        alpha = self.derivative_tau / (self.derivative_tau + self.dt)
        self._d = alpha * self._d + (1 - alpha) * d_raw
        u_free = self.kp * e + self.integral + self._d
        u = np.clip(u_free, self.u_min, self.u_max)
        increment = self.ki * e * self.dt
        if self.anti_windup is AntiWindup.CLAMP:
            pushing_out = ((u_free > self.u_max) & (increment > 0)) | ((u_free < self.u_min) & (increment < 0))
            increment = np.where(pushing_out, 0.0, increment)
        elif self.anti_windup is AntiWindup.BACK_CALCULATION:
            increment = increment + self.kb * (u - u_free) * self.dt
        self.integral = self.integral + increment
        self.saturated = np.any(u != u_free)
        return u

    def as_controller(self, setpoint, measured: int = 0, rate: int | None = None, u_offset=0.0):
        """A ``(t, x) -> u`` callable for :func:`hoverlab.sim.simulate`, reading state ``x[measured]``
        (and its rate ``x[rate]``); ``setpoint`` may be a number or a function of time."""
        sp = setpoint if callable(setpoint) else (lambda t: setpoint)
        self.reset()

        def control(t, x):
            x = np.asarray(x)
            r = None if rate is None else x[..., rate]
            return np.asarray(np.asarray(u_offset) + self.update(sp(t), x[..., measured], r))[..., None]

        control.reset = self.reset
        return control
