"""The one definition of the inner loops: attitude controller, position controller, mixer, actuator.

Scalar style like ``_physics``: the flight stack's blocks (``hoverlab.control``) broadcast these functions
over their batches, the engine's kernels compile them per vehicle. Gains are in acceleration units
(1/s^2, 1/s), so they do not change with the vehicle's mass; the controllers use *nominal* parameters
(what the controller believes), the plant the true ones.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel


@kernel(inline=True)
def clip(x, lo, hi):
    """``min(max(x, lo), hi)`` for numbers and arrays alike."""
    return np.minimum(np.maximum(x, lo), hi)


@kernel
def wrap_angle(a):
    """Angle wrapped to [-pi, pi), rad."""
    return (a + np.pi) % (2.0 * np.pi) - np.pi


# -- attitude: attitude error -> rate setpoint -> rate PI -> moments ------------------------------------------
@kernel
def planar_attitude(theta, omega, theta_sp, rate_integral, kp_att, kp_rate, ki_rate, inertia, dt):
    """Pitch loop of the planar quadrotor. Returns ``(moment (N*m), new rate integral (rad/s^2))``."""
    e_rate = kp_att * (theta_sp - theta) - omega
    alpha = kp_rate * e_rate + rate_integral
    return inertia * alpha, rate_integral + ki_rate * e_rate * dt


@kernel
def quat_to_rotvec(qw, qx, qy, qz):
    """Rotation vector (axis * angle, rad) of a unit quaternion, the shorter rotation."""
    sign = 1.0 - 2.0 * (qw < 0.0)
    qw, qx, qy, qz = sign * qw, sign * qx, sign * qy, sign * qz
    s = np.sqrt(qx * qx + qy * qy + qz * qz)
    big = s > 1e-8
    # angle/s -> 2 as s -> 0; the series keeps small angles exact
    scale = big * (2.0 * np.arctan2(s, qw) / (s + (1.0 - big))) + (1.0 - big) * (2.0 + s * s / 3.0)
    return qx * scale, qy * scale, qz * scale


@kernel
def quat_from_euler(roll, pitch, yaw):
    """Quaternion of Z-Y-X Euler angles (rad), scalar first."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    cy, sy = np.cos(0.5 * yaw), np.sin(0.5 * yaw)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy)


@kernel
def quad_attitude(qw, qx, qy, qz, wx, wy, wz, roll_sp, pitch_sp, yaw_sp, ix, iy, iz, jx, jy, jz,
                  kpa_x, kpa_y, kpa_z, kpr_x, kpr_y, kpr_z, kir_x, kir_y, kir_z, dt):
    """3D attitude loop from Euler setpoints (rad); see :func:`quad_attitude_q`."""
    dw, dx, dy, dz = quat_from_euler(roll_sp, pitch_sp, yaw_sp)
    return quad_attitude_q(qw, qx, qy, qz, wx, wy, wz, dw, dx, dy, dz, ix, iy, iz, jx, jy, jz,
                           kpa_x, kpa_y, kpa_z, kpr_x, kpr_y, kpr_z, kir_x, kir_y, kir_z, dt)


@kernel
def quad_attitude_q(qw, qx, qy, qz, wx, wy, wz, dw, dx, dy, dz, ix, iy, iz, jx, jy, jz,
                    kpa_x, kpa_y, kpa_z, kpr_x, kpr_y, kpr_z, kir_x, kir_y, kir_z, dt):
    """3D attitude loop: error ``rotvec(q^-1 q_sp)`` -> rate setpoint -> rate P(I) -> torque, with the
    gyroscopic term ``w x J w`` cancelled; ``(dw, dx, dy, dz)`` is the setpoint quaternion, ``(ix, iy, iz)``
    the rate integral (rad/s^2) and ``(jx, jy, jz)`` the nominal inertia (kg*m^2).
    Returns ``(tx, ty, tz, ix', iy', iz')``."""
    # q_err = conj(q) * q_des
    ew = qw * dw + qx * dx + qy * dy + qz * dz
    ex = qw * dx - qx * dw - qy * dz + qz * dy
    ey = qw * dy + qx * dz - qy * dw - qz * dx
    ez = qw * dz - qx * dy + qy * dx - qz * dw
    rx, ry, rz = quat_to_rotvec(ew, ex, ey, ez)
    erx, ery, erz = kpa_x * rx - wx, kpa_y * ry - wy, kpa_z * rz - wz
    tx, ty, tz = quad_torque(jx, jy, jz, wx, wy, wz, kpr_x * erx + ix, kpr_y * ery + iy, kpr_z * erz + iz)
    return tx, ty, tz, ix + kir_x * erx * dt, iy + kir_y * ery * dt, iz + kir_z * erz * dt


@kernel
def quad_torque(jx, jy, jz, wx, wy, wz, ax, ay, az):
    """Torque ``J alpha + w x (J w)`` for a diagonal inertia ``(jx, jy, jz)`` (kg*m^2)."""
    return (jx * ax + (wy * jz * wz - wz * jy * wy), jy * ay + (wz * jx * wx - wx * jz * wz),
            jz * az + (wx * jy * wy - wy * jx * wx))


# -- position: PID on position (derivative on the measured velocity, clamping anti-windup) ------------------
@kernel
def pid_axis(error, velocity, integral, kp, ki, kd, lo, hi, dt):
    """One axis of the position PID: ``u = clip(kp e + I - kd v, lo, hi)``; the integral stops while the
    output is saturated in the error's direction. Returns ``(u, new integral)``."""
    u_free = kp * error + integral - kd * velocity
    u = clip(u_free, lo, hi)
    inc = ki * error * dt
    pushing_out = ((u_free > hi) & (inc > 0.0)) | ((u_free < lo) & (inc < 0.0))
    return u, integral + inc * (1.0 - pushing_out)


@kernel
def planar_thrust_attitude(ay, az, gravity, thrust_per_accel, tilt_max, thrust_max):
    """Desired acceleration (m/s^2) -> collective thrust (N) and pitch setpoint (rad), tilt limited.

    ``thrust_per_accel`` (kg) is the mass the controller believes, or the trimmed equivalent."""
    azg = az + gravity
    theta = clip(np.arctan2(-ay, azg), -tilt_max, tilt_max)
    thrust = clip(thrust_per_accel * np.sqrt(ay * ay + azg * azg), 0.0, thrust_max)
    return thrust, theta


@kernel
def quad_thrust_attitude(ax, ay, az, yaw, gravity, thrust_per_accel, tilt_max, thrust_max):
    """Desired acceleration (m/s^2) and yaw (rad) -> ``(thrust (N), roll, pitch, yaw)`` setpoint."""
    azg = az + gravity
    norm = np.sqrt(ax * ax + ay * ay + azg * azg)
    thrust = clip(thrust_per_accel * norm, 0.0, thrust_max)
    zx, zy, zz = ax / norm, ay / norm, azg / norm
    cx, cy = np.cos(yaw), np.sin(yaw)
    # yb = zb x xc (xc = [cos yaw, sin yaw, 0]), normalized; xb = yb x zb
    yx, yy, yz = -zz * cy, zz * cx, zx * cy - zy * cx
    yn = np.sqrt(yx * yx + yy * yy + yz * yz)
    yx, yy, yz = yx / yn, yy / yn, yz / yn
    xz = yx * zy - yy * zx
    roll = clip(np.arctan2(yz, zz), -tilt_max, tilt_max)
    pitch = clip(np.arcsin(clip(-xz, -1.0, 1.0)), -tilt_max, tilt_max)
    return thrust, roll, pitch, yaw


# -- mixer: wrench -> rotor thrusts, attitude first -------------------------------------------------------
@kernel
def _room(c, d, f_max):
    """Largest s >= 0 with 0 <= c + s d <= f_max for one rotor (huge when d = 0)."""
    num = 0.5 * f_max + np.sign(d) * (0.5 * f_max - c)
    return num / np.maximum(np.abs(d), 1e-300)


@kernel
def planar_mix(thrust, moment, arm, f_max):
    """``[F, M]`` -> ``[f1, f2]`` (N) with the nominal arm (m). When the request cannot be met the moment is
    scaled down before the collective thrust is touched (the firmware's thrust capping)."""
    c = 0.5 * thrust
    d = 0.5 * moment / arm
    s = clip(np.minimum(_room(c, -d, f_max), _room(c, d, f_max)), 0.0, 1.0)
    return clip(c - s * d, 0.0, f_max), clip(c + s * d, 0.0, f_max)


@kernel
def quad_mix(thrust, tx, ty, tz, arm, torque_per_thrust, f_max):
    """``[F, tau_x, tau_y, tau_z]`` -> ``[f1..f4]`` (N), X configuration, attitude first."""
    a = arm / np.sqrt(2.0)
    c = 0.25 * thrust
    px, py, pz = 0.25 * tx / a, 0.25 * ty / a, 0.25 * tz / torque_per_thrust
    d1, d2, d3, d4 = -px - py + pz, -px + py - pz, px + py + pz, px - py - pz
    s = np.minimum(np.minimum(_room(c, d1, f_max), _room(c, d2, f_max)),
                   np.minimum(_room(c, d3, f_max), _room(c, d4, f_max)))
    s = clip(s, 0.0, 1.0)
    return (clip(c + s * d1, 0.0, f_max), clip(c + s * d2, 0.0, f_max), clip(c + s * d3, 0.0, f_max),
            clip(c + s * d4, 0.0, f_max))


# -- actuator: motor gain, first-order lag, true limits ------------------------------------------------------
@kernel
def actuate(u_prev, command, gain, lag_alpha, f_max_true):
    """True rotor thrust (N): ``gain * command`` clipped to ``[0, f_max_true]``, reached through a first-order
    lag (``lag_alpha = 1 - exp(-dt/tau)``; 1 for no lag)."""
    target = clip(gain * command, 0.0, f_max_true)
    return u_prev + lag_alpha * (target - u_prev)
