"""Cascaded flight control in the structure of the Crazyflie/PX4 firmware, as blocks of the loop.

position (outer, ~100 Hz) -> attitude setpoint + collective thrust -> attitude (inner, ~500 Hz)
-> thrust and moments -> mixer -> rotor thrusts -> actuator (limits, motor lag) -> plant.
Gains are in acceleration units (1/s^2, 1/s), so they do not change with the vehicle's mass.
"""

from __future__ import annotations

import numpy as np

from .._block import Block
from .._validate import HoverlabError, positive
from ..models import PlanarQuadrotor, Quadrotor
from ..engine import AttitudeGains, PositionGains
from ..engine._inner import (actuate, pid_axis, planar_attitude, planar_mix, planar_thrust_attitude, quad_attitude,
                             quad_mix, quad_thrust_attitude)

_POS, _ATT = PositionGains(), AttitudeGains()

_PLANAR_SP = (("F", "theta"), ("N", "rad"))
_SP_3D = (("F", "roll", "pitch", "yaw"), ("N", "rad", "rad", "rad"))


def _wrench_names(planar):
    return (("F", "M"), ("N", "N*m")) if planar else (("F", "tau_x", "tau_y", "tau_z"), ("N",) + ("N*m",) * 3)


class PositionController(Block):
    """Outer loop: PID on position error (derivative on the measured velocity, clamping anti-windup) ->
    desired acceleration -> collective thrust and attitude setpoint, tilt limited to ``tilt_max`` (rad).

    Reads ``x_hat`` and ``waypoint`` (planar ``[y, z]``, 3D ``[x, y, z]`` or ``[x, y, z, yaw]``); writes
    ``attitude_sp``: planar ``[F, theta]``, 3D ``[F, roll, pitch, yaw]`` (N, rad). Default gains:
    :class:`hoverlab.engine.PositionGains`. The arithmetic is the engine's (``hoverlab.engine._inner``), so the
    stack and the compiled environments fly the same controller.
    """

    name = "position"

    def __init__(self, model, rate_hz: float = 100.0, kp=_POS.kp, ki=_POS.ki, kd=_POS.kd, tilt_max: float = _POS.tilt_max,
                 thrust_per_accel=None):
        self.planar = isinstance(model, PlanarQuadrotor)
        if not (self.planar or isinstance(model, Quadrotor)):
            raise HoverlabError(f"PositionController needs a quadrotor model, got {model.name}")
        self.p = model.params  # nominal parameters: what the controller believes
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        self.tilt_max = positive("tilt_max", tilt_max, unit="rad")
        dim = 2 if self.planar else 3
        self.gains = tuple(np.broadcast_to(np.asarray(g, float), (dim,)).copy() for g in (kp, ki, kd))
        #: kg: thrust per unit of desired acceleration (the nominal mass unless trimmed)
        self.thrust_per_accel = self.p.mass if thrust_per_accel is None else thrust_per_accel
        self.outputs = {"attitude_sp": _PLANAR_SP if self.planar else _SP_3D}
        self.dim = dim
        g = self.p.gravity
        a_lim = g * np.tan(self.tilt_max)
        n_rot = 2 if self.planar else 4
        a_up = n_rot * np.max(self.p.rotor_thrust_max) / np.min(self.p.mass) - g
        self.acc_lo = np.array([-a_lim] * (dim - 1) + [-g])
        self.acc_hi = np.array([a_lim] * (dim - 1) + [a_up])

    def reset(self, bus, rng):
        self.integral = np.zeros(bus["x"].shape[:-1] + (self.dim,))
        return {"attitude_sp": self._setpoint(np.zeros(bus["x"].shape[:-1] + (self.dim,)), 0.0)}

    def _setpoint(self, acc, yaw):
        p = self.p
        if self.planar:
            thrust, theta = planar_thrust_attitude(acc[..., 0], acc[..., 1], p.gravity, self.thrust_per_accel,
                                                   self.tilt_max, 2 * np.asarray(p.rotor_thrust_max))
            return np.stack(np.broadcast_arrays(thrust, theta), axis=-1)
        yaw = np.broadcast_to(np.asarray(yaw, float), acc.shape[:-1])
        out = quad_thrust_attitude(acc[..., 0], acc[..., 1], acc[..., 2], yaw, p.gravity, self.thrust_per_accel,
                                   self.tilt_max, 4 * np.asarray(p.rotor_thrust_max))
        return np.stack(np.broadcast_arrays(*out), axis=-1)

    def reset_indices(self, idx):
        self.integral[idx] = 0.0

    def update(self, t, bus):
        x = bus["x_hat"]
        wp = np.asarray(bus["waypoint"], float)
        if self.planar:
            pos, vel, target, yaw = x[..., 0:2], x[..., 3:5], wp[..., 0:2], 0.0
        else:
            pos, vel, target = x[..., 0:3], x[..., 3:6], wp[..., 0:3]
            yaw = wp[..., 3] if wp.shape[-1] > 3 else 0.0
        kp, ki, kd = self.gains
        acc, self.integral = pid_axis(target - pos, vel, self.integral, kp, ki, kd, self.acc_lo, self.acc_hi,
                                      1.0 / self.rate_hz)
        return {"attitude_sp": self._setpoint(acc, yaw)}


class AttitudeController(Block):
    """Inner loop: attitude error -> rate setpoint -> rate P(I) -> moments (N*m), collective thrust passed
    through. Equivalent to a PD on attitude with ``wn^2 = kp_rate * kp_att`` and ``2 zeta wn = kp_rate``
    (defaults: :class:`hoverlab.engine.AttitudeGains`).

    Reads ``x_hat`` and ``attitude_sp``; writes ``wrench_cmd`` (planar ``[F, M]``, 3D ``[F, tx, ty, tz]``).
    """

    name = "attitude"

    def __init__(self, model, rate_hz: float = 500.0, kp_att=_ATT.kp_att, kp_rate=_ATT.kp_rate, ki_rate=_ATT.ki_rate,
                 yaw_gain_scale: float = _ATT.yaw_gain_scale):
        self.planar = isinstance(model, PlanarQuadrotor)
        if not (self.planar or isinstance(model, Quadrotor)):
            raise HoverlabError(f"AttitudeController needs a quadrotor model, got {model.name}")
        self.p = model.params
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        gains = AttitudeGains(kp_att, kp_rate, ki_rate, yaw_gain_scale)
        self.kp_att, self.kp_rate, self.ki_rate = gains.per_axis(1 if self.planar else 3)
        self.outputs = {"wrench_cmd": _wrench_names(self.planar)}

    def reset(self, bus, rng):
        shape = bus["x"].shape[:-1]
        self.integral = np.zeros(shape + ((1,) if self.planar else (3,)))
        hover = np.zeros(shape + ((2,) if self.planar else (4,)))
        hover[..., 0] = self.p.hover_thrust
        return {"wrench_cmd": hover}

    def reset_indices(self, idx):
        self.integral[idx] = 0.0

    def update(self, t, bus):
        x, sp = bus["x_hat"], bus["attitude_sp"]
        dt = 1.0 / self.rate_hz
        if self.planar:
            moment, integral = planar_attitude(x[..., 2], x[..., 5], sp[..., 1], self.integral[..., 0], self.kp_att[0],
                                               self.kp_rate[0], self.ki_rate[0], self.p.inertia, dt)
            self.integral = np.asarray(integral, float)[..., None]
            return {"wrench_cmd": np.stack(np.broadcast_arrays(sp[..., 0], moment), axis=-1)}
        p, i = self.p, self.integral
        out = quad_attitude(*(x[..., k] for k in range(6, 13)), sp[..., 1], sp[..., 2], sp[..., 3], i[..., 0], i[..., 1],
                            i[..., 2], p.ixx, p.iyy, p.izz, *self.kp_att, *self.kp_rate, *self.ki_rate, dt)
        out = np.broadcast_arrays(sp[..., 0], *out)
        self.integral = np.stack(out[4:], axis=-1)
        return {"wrench_cmd": np.stack(out[:4], axis=-1)}


class Mixer(Block):
    """Thrust and moments -> rotor thrusts (N) with the nominal geometry, clipped to [0, f_max].

    When the request cannot be met, the moments are scaled down before the collective thrust is
    touched (attitude first, as in the firmware's thrust capping)."""

    name = "mixer"

    def __init__(self, model, rate_hz: float = 500.0):
        self.planar = isinstance(model, PlanarQuadrotor)
        self.p = model.params
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        names = model.input.names
        self.outputs = {"rotor_cmd": (names, ("N",) * len(names))}

    def reset(self, bus, rng):
        return {"rotor_cmd": bus["u"].copy()}

    def update(self, t, bus):
        w, p = bus["wrench_cmd"], self.p
        f_max = np.asarray(p.rotor_thrust_max)
        if self.planar:
            rotors = planar_mix(w[..., 0], w[..., 1], p.arm, f_max)
        else:
            rotors = quad_mix(w[..., 0], w[..., 1], w[..., 2], w[..., 3], p.arm, p.torque_per_thrust, f_max)
        return {"rotor_cmd": np.stack(np.broadcast_arrays(*rotors), axis=-1)}


class Actuator(Block):
    """The motors: rotor thrust follows ``gain * command`` through a first-order lag ``motor_tau`` (s; 0 for
    none), exactly discretized, and saturates at the true vehicle's limits ``[0, f_max]``.

    ``gain`` (scalar or one per vehicle) is the true thrust per commanded thrust: 0.9 is a motor (or a
    battery) 10 % weaker than the controller believes."""

    name = "actuator"

    def __init__(self, plant, rate_hz: float = 1000.0, motor_tau: float = 0.0, gain=1.0):
        self.plant = plant
        self.rate_hz = positive("rate_hz", rate_hz, unit="Hz")
        self.motor_tau = positive("motor_tau", motor_tau, unit="s", allow_zero=True)
        self.gain = np.asarray(positive("gain", gain), float)
        self.outputs = {"u": (plant.input.names, ("N",) * plant.nu)}

    def update(self, t, bus):
        lag = 1.0 if self.motor_tau == 0 else 1.0 - np.exp(-1.0 / (self.rate_hz * self.motor_tau))
        f_max = np.asarray(self.plant.params.rotor_thrust_max, float)[..., None]
        return {"u": actuate(bus["u"], bus["rotor_cmd"], self.gain[..., None], lag, f_max)}


class LQRHover(Block):
    """LQR about hover as the inner loop: ``rotor_cmd = u* - K (x_hat - x_ref)`` with the reference at the
    ``waypoint`` position. For the 3D quadrotor the error is the 12-D error state."""

    name = "attitude"

    def __init__(self, model, K, rate_hz: float = 500.0):
        self.model = model
        self.three_d = isinstance(model, Quadrotor)
        self.K = np.asarray(K, float)
        n = 12 if self.three_d else model.nx
        if self.K.shape != (model.nu, n):
            raise HoverlabError(f"K must be {model.nu}x{n} for {model.name}, got {self.K.shape}")
        self.rate_hz = rate_hz
        self.x_eq, self.u_eq = model.equilibrium()
        self.outputs = {"rotor_cmd": (model.input.names, ("N",) * model.nu)}

    def reset(self, bus, rng):
        return {"rotor_cmd": np.broadcast_to(self.u_eq, bus["u"].shape).copy()}

    def update(self, t, bus):
        x = bus["x_hat"]
        ref = np.broadcast_to(self.x_eq, x.shape).copy()
        wp = bus.get("waypoint")
        if wp is not None:
            k = 3 if self.three_d else 2
            ref[..., 0:k] = np.asarray(wp)[..., 0:k]
        err = self.model.to_error_state(x, ref) if self.three_d else x - ref
        return {"rotor_cmd": self.u_eq - err @ self.K.T}
