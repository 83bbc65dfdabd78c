"""One fixed step of each integrator for each vehicle, in scalar style (compiled and broadcast alike).

``method``: 0 explicit Euler, 1 semi-implicit (symplectic) Euler, 2 classical RK4 — the codes of
:data:`METHOD_CODE`, matching :class:`hoverlab.sim.Method`. The input is held over the step (zero-order hold).
"""

from __future__ import annotations

from enum import Enum

import numpy as np

from ._jit import kernel
from ._physics import planar_rhs, quadrotor_rhs



class Method(str, Enum):
    """Fixed-step integration methods (``hoverlab.sim.ORDER`` gives each one's order)."""

    EULER = "euler"
    SEMI_IMPLICIT = "semi_implicit"
    RK4 = "rk4"


#: integrator name -> kernel code
METHOD_CODE = {"euler": 0, "semi_implicit": 1, "rk4": 2}


@kernel(inline=True)
def planar_step(method, y, z, th, vy, vz, om, f1, f2, fy, fz, mass, inertia, arm, g, dt):
    """Advance the planar quadrotor by ``dt`` (s); returns the new ``(y, z, theta, vy, vz, omega)``."""
    d1 = planar_rhs(th, vy, vz, om, f1, f2, fy, fz, mass, inertia, arm, g)
    if method == 0:
        return (y + dt * d1[0], z + dt * d1[1], th + dt * d1[2], vy + dt * d1[3], vz + dt * d1[4],
                om + dt * d1[5])
    if method == 1:
        vy1, vz1, om1 = vy + dt * d1[3], vz + dt * d1[4], om + dt * d1[5]
        return y + dt * vy1, z + dt * vz1, th + dt * om1, vy1, vz1, om1
    h = 0.5 * dt
    d2 = planar_rhs(th + h * d1[2], vy + h * d1[3], vz + h * d1[4], om + h * d1[5], f1, f2, fy, fz, mass, inertia,
                      arm, g)
    d3 = planar_rhs(th + h * d2[2], vy + h * d2[3], vz + h * d2[4], om + h * d2[5], f1, f2, fy, fz, mass, inertia,
                      arm, g)
    d4 = planar_rhs(th + dt * d3[2], vy + dt * d3[3], vz + dt * d3[4], om + dt * d3[5], f1, f2, fy, fz, mass,
                      inertia, arm, g)
    s = dt / 6.0
    return (y + s * (d1[0] + 2.0 * (d2[0] + d3[0]) + d4[0]), z + s * (d1[1] + 2.0 * (d2[1] + d3[1]) + d4[1]),
            th + s * (d1[2] + 2.0 * (d2[2] + d3[2]) + d4[2]), vy + s * (d1[3] + 2.0 * (d2[3] + d3[3]) + d4[3]),
            vz + s * (d1[4] + 2.0 * (d2[4] + d3[4]) + d4[4]), om + s * (d1[5] + 2.0 * (d2[5] + d3[5]) + d4[5]))


@kernel
def _quad_rhs_x(x, f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g):
    return quadrotor_rhs(x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10], x[11], x[12], f1, f2, f3, f4, fx, fy, fz,
                           m, ixx, iyy, izz, arm, kt, g)


@kernel
def _axpy(x, h, d):
    return (x[0] + h * d[0], x[1] + h * d[1], x[2] + h * d[2], x[3] + h * d[3], x[4] + h * d[4], x[5] + h * d[5],
            x[6] + h * d[6], x[7] + h * d[7], x[8] + h * d[8], x[9] + h * d[9], x[10] + h * d[10],
            x[11] + h * d[11], x[12] + h * d[12])


@kernel
def _normalized(x):
    n = np.sqrt(x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9])
    return (x[0], x[1], x[2], x[3], x[4], x[5], x[6] / n, x[7] / n, x[8] / n, x[9] / n, x[10], x[11], x[12])


@kernel
def quadrotor_step(method, x, f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g, dt):
    """Advance the 13-state quadrotor ``x`` (a tuple) by ``dt`` (s), then renormalize the quaternion."""
    d1 = _quad_rhs_x(x, f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g)
    if method == 0:
        return _normalized(_axpy(x, dt, d1))
    if method == 1:
        # velocities and rates first, then positions and attitude from the updated ones
        v = (x[0], x[1], x[2], x[3] + dt * d1[3], x[4] + dt * d1[4], x[5] + dt * d1[5], x[6], x[7], x[8], x[9],
             x[10] + dt * d1[10], x[11] + dt * d1[11], x[12] + dt * d1[12])
        d2 = _quad_rhs_x(v, f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g)
        return _normalized((v[0] + dt * d2[0], v[1] + dt * d2[1], v[2] + dt * d2[2], v[3], v[4], v[5],
                            v[6] + dt * d2[6], v[7] + dt * d2[7], v[8] + dt * d2[8], v[9] + dt * d2[9],
                            v[10], v[11], v[12]))
    h = 0.5 * dt
    d2 = _quad_rhs_x(_axpy(x, h, d1), f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g)
    d3 = _quad_rhs_x(_axpy(x, h, d2), f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g)
    d4 = _quad_rhs_x(_axpy(x, dt, d3), f1, f2, f3, f4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g)
    s = dt / 6.0
    return _normalized((
        x[0] + s * (d1[0] + 2.0 * (d2[0] + d3[0]) + d4[0]), x[1] + s * (d1[1] + 2.0 * (d2[1] + d3[1]) + d4[1]),
        x[2] + s * (d1[2] + 2.0 * (d2[2] + d3[2]) + d4[2]), x[3] + s * (d1[3] + 2.0 * (d2[3] + d3[3]) + d4[3]),
        x[4] + s * (d1[4] + 2.0 * (d2[4] + d3[4]) + d4[4]), x[5] + s * (d1[5] + 2.0 * (d2[5] + d3[5]) + d4[5]),
        x[6] + s * (d1[6] + 2.0 * (d2[6] + d3[6]) + d4[6]), x[7] + s * (d1[7] + 2.0 * (d2[7] + d3[7]) + d4[7]),
        x[8] + s * (d1[8] + 2.0 * (d2[8] + d3[8]) + d4[8]), x[9] + s * (d1[9] + 2.0 * (d2[9] + d3[9]) + d4[9]),
        x[10] + s * (d1[10] + 2.0 * (d2[10] + d3[10]) + d4[10]),
        x[11] + s * (d1[11] + 2.0 * (d2[11] + d3[11]) + d4[11]),
        x[12] + s * (d1[12] + 2.0 * (d2[12] + d3[12]) + d4[12])))
