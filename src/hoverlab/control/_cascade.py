"""Cascaded flight control in the structure of the Crazyflie/PX4 firmware, as blocks of the loop.

position (outer, ~100 Hz) -> attitude setpoint + collective thrust -> attitude (inner, ~500 Hz)
-> thrust and moments -> mixer -> rotor thrusts -> actuator (limits, motor lag) -> plant.
Gains are in acceleration units (1/s^2, 1/s), so they do not change with the vehicle's mass.
"""

from __future__ import annotations

import numpy as np

from .._block import Block
from .._validate import HoverlabError, positive
from ..models import PlanarQuadrotor, Quadrotor, quat_from_euler, quat_multiply, quat_to_rotvec
from ._pid import PID

_PLANAR_SP = (("F", "theta"), ("N", "rad"))
_SP_3D = (("F", "roll", "pitch", "yaw"), ("N", "rad", "rad", "rad"))


def _wrench_names(planar):
    return (("F", "M"), ("N", "N*m")) if planar else (("F", "tau_x", "tau_y", "tau_z"), ("N",) + ("N*m",) * 3)


class PositionController(Block):
    """Outer loop: PID on position error (derivative on the measured velocity) -> desired acceleration
    -> collective thrust and attitude setpoint, tilt limited to ``tilt_max`` (rad).

    Reads ``x_hat`` and ``waypoint`` (planar ``[y, z]``, 3D ``[x, y, z]`` or ``[x, y, z, yaw]``); writes
    ``attitude_sp``: planar ``[F, theta]``, 3D ``[F, roll, pitch, yaw]`` (N, rad).

    Default gains place the poles of ``s^3 + kd s^2 + kp s + ki`` at ``-1`` and ``wn = 2.5 rad/s,
    zeta = 0.8``: ``kd = 2 zeta wn + 1``, ``kp = wn^2 + 2 zeta wn``, ``ki = wn^2``.
    """

    name = "position"

    def __init__(self, model, rate_hz: float = 100.0, kp=10.25, ki=6.25, kd=5.0, tilt_max: float = 0.5):
        self.planar = isinstance(model, PlanarQuadrotor)
        if not (self.planar or isinstance(model, Quadrotor)):
            raise HoverlabError(f"PositionController needs a quadrotor model, got {model.name}")
        self.p = model.params  # nominal parameters: what the controller believes
        self.rate_hz = rate_hz
        self.tilt_max = positive("tilt_max", tilt_max, unit="rad")
        dim = 2 if self.planar else 3
        self.gains = tuple(np.broadcast_to(np.asarray(g, float), (dim,)).copy() for g in (kp, ki, kd))
        self.outputs = {"attitude_sp": _PLANAR_SP if self.planar else _SP_3D}
        self.dim = dim

    def reset(self, bus, rng):
        g = self.p.gravity
        a_lim = g * np.tan(self.tilt_max)
        n_rot = 2 if self.planar else 4
        a_up = n_rot * np.max(self.p.rotor_thrust_max) / np.min(self.p.mass) - g
        lo = np.array([-a_lim] * (self.dim - 1) + [-g])
        hi = np.array([a_lim] * (self.dim - 1) + [a_up])
        kp, ki, kd = self.gains
        self.pid = PID(kp, ki, kd, dt=1.0 / self.rate_hz, u_min=lo, u_max=hi, anti_windup="clamp")
        return {"attitude_sp": self._setpoint(np.zeros(bus["x"].shape[:-1] + (self.dim,)), bus["x"], 0.0)}

    def _setpoint(self, acc, x, yaw):
        g, m = self.p.gravity, np.asarray(self.p.mass)
        if self.planar:
            ay, az = acc[..., 0], acc[..., 1] + g
            theta = np.clip(np.arctan2(-ay, az), -self.tilt_max, self.tilt_max)
            thrust = m * np.hypot(ay, az)
            return np.stack([np.clip(thrust, 0, 2 * np.asarray(self.p.rotor_thrust_max)), theta], axis=-1)
        a = acc + np.array([0.0, 0.0, 1.0]) * g
        thrust = m * np.linalg.norm(a, axis=-1)
        zb = a / np.linalg.norm(a, axis=-1, keepdims=True)
        xc = np.stack([np.cos(yaw), np.sin(yaw), 0 * np.asarray(yaw)], axis=-1) * np.ones_like(zb)
        yb = np.cross(zb, xc)
        yb /= np.linalg.norm(yb, axis=-1, keepdims=True)
        xb = np.cross(yb, zb)
        roll = np.arctan2(yb[..., 2], zb[..., 2])
        pitch = np.arcsin(np.clip(-xb[..., 2], -1, 1))
        return np.stack([np.clip(thrust, 0, 4 * np.asarray(self.p.rotor_thrust_max)),
                         np.clip(roll, -self.tilt_max, self.tilt_max),
                         np.clip(pitch, -self.tilt_max, self.tilt_max), np.broadcast_to(yaw, thrust.shape)], axis=-1)

    def reset_indices(self, idx):
        self.pid.reset_indices(idx)

    def update(self, t, bus):
        x = bus["x_hat"]
        wp = np.asarray(bus["waypoint"], float)
        if self.planar:
            pos, vel, target, yaw = x[..., 0:2], x[..., 3:5], wp[..., 0:2], 0.0
        else:
            pos, vel, target = x[..., 0:3], x[..., 3:6], wp[..., 0:3]
            yaw = wp[..., 3] if wp.shape[-1] > 3 else 0.0
        acc = self.pid.update(target, pos, measurement_rate=vel)
        return {"attitude_sp": self._setpoint(acc, x, yaw)}


class AttitudeController(Block):
    """Inner loop: attitude error -> rate setpoint -> rate PID -> moments (N*m), collective thrust passed
    through. Equivalent to a PD on attitude with ``wn^2 = kp_rate * kp_att`` and ``2 zeta wn = kp_rate``.

    Reads ``x_hat`` and ``attitude_sp``; writes ``wrench_cmd`` (planar ``[F, M]``, 3D ``[F, tx, ty, tz]``).
    """

    name = "attitude"

    def __init__(self, model, rate_hz: float = 500.0, kp_att=17.9, kp_rate=35.0, ki_rate=0.0,
                 yaw_gain_scale: float = 0.3):
        self.planar = isinstance(model, PlanarQuadrotor)
        if not (self.planar or isinstance(model, Quadrotor)):
            raise HoverlabError(f"AttitudeController needs a quadrotor model, got {model.name}")
        self.p = model.params
        self.rate_hz = rate_hz
        dim = 1 if self.planar else 3
        scale = np.ones(dim) if self.planar else np.array([1.0, 1.0, yaw_gain_scale])
        self.kp_att = np.broadcast_to(np.asarray(kp_att, float), (dim,)) * scale
        self.kp_rate = np.broadcast_to(np.asarray(kp_rate, float), (dim,)) * np.sqrt(scale)
        self.ki_rate = np.broadcast_to(np.asarray(ki_rate, float), (dim,)).copy()
        self.outputs = {"wrench_cmd": _wrench_names(self.planar)}

    def reset(self, bus, rng):
        self.rate_pid = PID(self.kp_rate, self.ki_rate, 0.0, dt=1.0 / self.rate_hz)
        shape = bus["x"].shape[:-1]
        n = 2 if self.planar else 4
        hover = np.zeros(shape + (n,))
        hover[..., 0] = self.p.hover_thrust
        return {"wrench_cmd": hover}

    def reset_indices(self, idx):
        self.rate_pid.reset_indices(idx)

    def update(self, t, bus):
        x, sp = bus["x_hat"], bus["attitude_sp"]
        if self.planar:
            err = sp[..., 1:2] - x[..., 2:3]
            rate = x[..., 5:6]
            inertia = np.asarray(self.p.inertia)[..., None]
        else:
            q_des = quat_from_euler(sp[..., 1], sp[..., 2], sp[..., 3])
            q_conj = x[..., 6:10] * np.array([1.0, -1.0, -1.0, -1.0])
            err = quat_to_rotvec(quat_multiply(q_conj, q_des))
            rate = x[..., 10:13]
            inertia = np.stack(np.broadcast_arrays(self.p.ixx, self.p.iyy, self.p.izz), axis=-1)
        rate_sp = self.kp_att * err
        alpha = self.rate_pid.update(rate_sp, rate)
        torque = inertia * alpha
        if not self.planar:
            torque = torque + np.cross(rate, inertia * rate)  # cancel the gyroscopic term
        return {"wrench_cmd": np.concatenate([sp[..., 0:1], torque], axis=-1)}


class Mixer(Block):
    """Thrust and moments -> rotor thrusts (N) with the nominal geometry, clipped to [0, f_max].

    When the request cannot be met, the moments are scaled down before the collective thrust is
    touched (attitude first, as in the firmware's thrust capping)."""

    name = "mixer"

    def __init__(self, model, rate_hz: float = 500.0):
        self.planar = isinstance(model, PlanarQuadrotor)
        self.p = model.params
        self.rate_hz = rate_hz
        self.inv = np.linalg.inv(model.mixer_matrix)
        names = model.input.names
        self.outputs = {"rotor_cmd": (names, ("N",) * len(names))}

    def reset(self, bus, rng):
        return {"rotor_cmd": bus["u"].copy()}

    def update(self, t, bus):
        w = bus["wrench_cmd"]
        f_max = np.asarray(self.p.rotor_thrust_max)[..., None]
        base = w.copy()
        base[..., 1:] = 0.0
        collective = base @ self.inv.T
        differential = (w - base) @ self.inv.T
        # largest scale s in [0, 1] with 0 <= collective + s*differential <= f_max, per vehicle
        with np.errstate(divide="ignore", invalid="ignore"):
            up = np.where(differential > 0, (f_max - collective) / differential, np.inf)
            down = np.where(differential < 0, -collective / differential, np.inf)
        s = np.clip(np.min(np.minimum(up, down), axis=-1, keepdims=True), 0.0, 1.0)
        rotors = np.clip(collective + s * differential, 0.0, f_max)
        return {"rotor_cmd": rotors}


class Actuator(Block):
    """The motors: rotor thrust follows the command through a first-order lag ``motor_tau`` (s; 0 for
    none), exactly discretized, and saturates at the true vehicle's limits ``[0, f_max]``.

    ``gain`` (scalar or one per vehicle) is the true thrust per commanded thrust: 0.9 is a motor (or a
    battery) 10 % weaker than the controller believes."""

    name = "actuator"

    def __init__(self, plant, rate_hz: float = 1000.0, motor_tau: float = 0.0, gain=1.0):
        self.plant = plant
        self.rate_hz = rate_hz
        self.motor_tau = positive("motor_tau", motor_tau, unit="s", allow_zero=True)
        self.gain = np.asarray(positive("gain", gain), float)
        self.outputs = {"u": (plant.input.names, ("N",) * plant.nu)}

    def update(self, t, bus):
        cmd = self.plant.clip_input(np.asarray(self.gain)[..., None] * bus["rotor_cmd"])
        if self.motor_tau == 0:
            return {"u": cmd}
        a = 1.0 - np.exp(-1.0 / (self.rate_hz * self.motor_tau))
        return {"u": bus["u"] + a * (cmd - bus["u"])}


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
