"""The one definition of each vehicle's dynamics, in scalar style.

Each right-hand side takes the state entries, the inputs, the external force and the parameters as
separate numbers and returns the derivatives as a tuple. The same function

* broadcasts over NumPy arrays (any leading shape, complex too): ``hoverlab.models`` builds ``f(x, u)``
  from it, and ``linearize`` differentiates it with the complex step;
* compiles with Numba for one vehicle: the engine's kernels inline it in their integration loops.

Units are SI: m, m/s, rad, rad/s, N, N*m, kg, kg*m^2. No ``abs``/``clip``/branches here, so the complex
step stays exact.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel

# NumPy's (complex-safe, for the complex step); the compiled twins use the vectorizable ones of _mathfn
sin, cos = np.sin, np.cos


def double_integrator_rhs(p, v, force, f_ext, mass):
    """``p_dot = v``, ``v_dot = (F + f_ext) / m``."""
    return v, (force + f_ext) / mass


def pendulum_rhs(theta, omega, torque, tau_ext, mass, length, gravity, damping):
    """``theta_ddot = -g/l sin(theta) - b/(m l^2) omega + (tau + tau_ext)/(m l^2)``; theta = 0 hangs down."""
    ml2 = mass * length**2
    alpha = -gravity / length * sin(theta) - damping / ml2 * omega + (torque + tau_ext) / ml2
    return omega, alpha


@kernel(inline=True)
def planar_rhs(theta, vy, vz, omega, f1, f2, fy, fz, mass, inertia, arm, gravity):
    """Planar quadrotor ``[y, z, theta, vy, vz, omega]`` under rotor thrusts ``f1, f2`` (N) and a world
    force ``(fy, fz)`` (N): ``y_ddot = -(F/m) sin(theta) + fy/m``, ``z_ddot = (F/m) cos(theta) - g + fz/m``,
    ``theta_ddot = (f2 - f1) d / I``."""
    thrust = f1 + f2
    ay = -thrust / mass * sin(theta) + fy / mass
    az = thrust / mass * cos(theta) - gravity + fz / mass
    return vy, vz, omega, ay, az, (f2 - f1) * arm / inertia


@kernel(inline=True)
def quadrotor_rhs(vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, f1, f2, f3, f4, fx, fy, fz,
                  mass, ixx, iyy, izz, arm, torque_per_thrust, gravity):
    """Rigid-body quadrotor, X configuration (Crazyflie M1..M4), body FLU, world z up, quaternion
    body->world scalar first, body rates. Returns the 13 derivatives ``[p, v, q, w]``."""
    a = arm / np.sqrt(2.0)
    thrust = f1 + f2 + f3 + f4
    tx = a * (-f1 - f2 + f3 + f4)
    ty = a * (-f1 + f2 + f3 - f4)
    tz = torque_per_thrust * (f1 - f2 + f3 - f4)
    acc = thrust / mass
    # third column of the rotation matrix: the body z axis in the world frame
    ax = acc * 2.0 * (qx * qz + qw * qy) + fx / mass
    ay = acc * 2.0 * (qy * qz - qw * qx) + fy / mass
    az = acc * (1.0 - 2.0 * (qx * qx + qy * qy)) - gravity + fz / mass
    dqw = -0.5 * (qx * wx + qy * wy + qz * wz)
    dqx = 0.5 * (qw * wx + qy * wz - qz * wy)
    dqy = 0.5 * (qw * wy + qz * wx - qx * wz)
    dqz = 0.5 * (qw * wz + qx * wy - qy * wx)
    # Euler's equation for a diagonal inertia: J w_dot = tau - w x (J w)
    dwx = (tx - (izz - iyy) * wy * wz) / ixx
    dwy = (ty - (ixx - izz) * wz * wx) / iyy
    dwz = (tz - (iyy - ixx) * wx * wy) / izz
    return vx, vy, vz, ax, ay, az, dqw, dqx, dqy, dqz, dwx, dwy, dwz
