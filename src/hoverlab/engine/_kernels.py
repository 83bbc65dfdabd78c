"""Compiled kernels: per-vehicle steps of the flight stack's inner loops and physics, and batch drivers.

Levels (Lecture 1's plug-in points, :class:`hoverlab.engine.Level`): 0 motors (the action is the rotor
command), 1 attitude (collective thrust + attitude setpoint for the attitude loop), 2 waypoint (position
setpoint for the position loop). Within one policy step of ``n_sub`` physics steps the position loop runs
every ``pos_every`` and the attitude loop + mixer every ``att_every`` physics steps (zero-order hold in
between); the actuator and the plant run every physics step. The cost ``e'Qe + du'R du`` is integrated with
the trapezoid rule on each physics step (input held on the step).
"""

from __future__ import annotations

import numpy as np

from . import _layout as L
from ._inner import (actuate, clip, pid_axis, planar_attitude, planar_mix, planar_thrust_attitude, quad_attitude_q,
                     quad_mix, quad_thrust_attitude, quat_from_euler, quat_to_rotvec, wrap_angle)
from ._integrate import planar_step, quadrotor_step
import sys

from . import _inner, _integrate, _mathfn, _physics
from ._jit import ENABLED, kernel, kernel_loop, threads, twins

_prange = kernel_loop()


@kernel
def _planar_cost_rate(G, y, z, th, vy, vz, om, u1, u2, uref, ry, rz, rvy, rvz):
    ey, ez, eth, evy, evz = y - ry, z - rz, wrap_angle(th), vy - rvy, vz - rvz
    d1, d2 = u1 - uref, u2 - uref
    return (G[L.PG_Q] * ey * ey + G[L.PG_Q + 1] * ez * ez + G[L.PG_Q + 2] * eth * eth + G[L.PG_Q + 3] * evy * evy
            + G[L.PG_Q + 4] * evz * evz + G[L.PG_Q + 5] * om * om + G[L.PG_R] * d1 * d1 + G[L.PG_R + 1] * d2 * d2)


@kernel
def planar_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt):
    """One policy step of planar vehicle ``i`` (an index, or ``slice(None)`` for all in NumPy)."""
    y, z, th = B[L.P_X, i] * 1.0, B[L.P_X + 1, i] * 1.0, B[L.P_X + 2, i] * 1.0
    vy, vz, om = B[L.P_X + 3, i] * 1.0, B[L.P_X + 4, i] * 1.0, B[L.P_X + 5, i] * 1.0
    u1, u2 = B[L.P_U, i] * 1.0, B[L.P_U + 1, i] * 1.0
    a0, a1 = clip(B[L.P_ACT, i], -1.0, 1.0), clip(B[L.P_ACT + 1, i], -1.0, 1.0)
    f_sp, th_sp = B[L.P_SP, i] * 1.0, B[L.P_SP + 1, i] * 1.0
    c1, c2 = B[L.P_RC, i] * 1.0, B[L.P_RC + 1, i] * 1.0
    iy, iz, ir = B[L.P_PI, i] * 1.0, B[L.P_PI + 1, i] * 1.0, B[L.P_RI, i] * 1.0
    mass, inertia, arm, g = B[L.P_MASS, i], B[L.P_INERTIA, i], B[L.P_ARM, i], B[L.P_GRAV, i]
    fmax, gain, fy, fz, uref = B[L.P_FMAX, i], B[L.P_GAIN, i], B[L.P_FEXT, i], B[L.P_FEXT + 1, i], B[L.P_UREF, i]
    fmax_nom = G[L.PG_FMAX]
    if level == 0:
        c1 = clip(B[L.P_HOVER_CMD, i] + a0 * B[L.P_ROTOR_SCALE, i], 0.0, fmax_nom)
        c2 = clip(B[L.P_HOVER_CMD, i] + a1 * B[L.P_ROTOR_SCALE, i], 0.0, fmax_nom)
    elif level == 1:
        f_sp = B[L.P_F_HOVER, i] + a0 * B[L.P_F_SPREAD, i]
        th_sp = a1 * G[L.PG_TILT_RANGE]
    cost = 0.0 * y
    for k in range(n_sub):
        if level == 2 and k % pos_every == 0:
            dtp = pos_every * dt
            ty = T[k, 0, i] + a0 * G[L.PG_WP_RANGE]
            tz = T[k, 1, i] + a1 * G[L.PG_WP_RANGE]
            acc_y, iy = pid_axis(ty - y, vy, iy, G[L.PG_KP], G[L.PG_KI], G[L.PG_KD], G[L.PG_ACC_LO], G[L.PG_ACC_HI],
                                 dtp)
            acc_z, iz = pid_axis(tz - z, vz, iz, G[L.PG_KP + 1], G[L.PG_KI + 1], G[L.PG_KD + 1], G[L.PG_ACC_LO + 1],
                                 G[L.PG_ACC_HI + 1], dtp)
            f_sp, th_sp = planar_thrust_attitude(acc_y, acc_z, G[L.PG_GRAV], B[L.P_TPA, i], G[L.PG_TILT_MAX],
                                                 G[L.PG_THRUST_MAX])
        if level >= 1 and k % att_every == 0:
            moment, ir = planar_attitude(th, om, th_sp, ir, G[L.PG_KP_ATT], G[L.PG_KP_RATE], G[L.PG_KI_RATE],
                                         G[L.PG_INERTIA], att_every * dt)
            c1, c2 = planar_mix(f_sp, moment, G[L.PG_ARM], fmax_nom)
        u1 = actuate(u1, c1, gain, G[L.PG_LAG], fmax)
        u2 = actuate(u2, c2, gain, G[L.PG_LAG], fmax)
        cr0 = _planar_cost_rate(G, y, z, th, vy, vz, om, u1, u2, uref, T[k, 0, i], T[k, 1, i], T[k, 2, i],
                                T[k, 3, i])
        y, z, th, vy, vz, om = planar_step(method, y, z, th, vy, vz, om, u1, u2, fy, fz, mass, inertia, arm, g, dt)
        cr1 = _planar_cost_rate(G, y, z, th, vy, vz, om, u1, u2, uref, T[k + 1, 0, i], T[k + 1, 1, i],
                                T[k + 1, 2, i], T[k + 1, 3, i])
        cost = cost + 0.5 * dt * (cr0 + cr1)
    bound = G[L.PG_DIV]
    ok = (np.isfinite(y) & np.isfinite(z) & np.isfinite(th) & np.isfinite(vy) & np.isfinite(vz) & np.isfinite(om)
          & (np.abs(y) <= bound) & (np.abs(z) <= bound) & (np.abs(vy) <= bound) & (np.abs(vz) <= bound)
          & (np.abs(om) <= bound))
    B[L.P_X, i], B[L.P_X + 1, i], B[L.P_X + 2, i] = y, z, th
    B[L.P_X + 3, i], B[L.P_X + 4, i], B[L.P_X + 5, i] = vy, vz, om
    B[L.P_U, i], B[L.P_U + 1, i] = u1, u2
    B[L.P_SP, i], B[L.P_SP + 1, i] = f_sp, th_sp
    B[L.P_RC, i], B[L.P_RC + 1, i] = c1, c2
    B[L.P_PI, i], B[L.P_PI + 1, i], B[L.P_RI, i] = iy, iz, ir
    B[L.P_COST, i] = cost
    B[L.P_STATUS, i] = 1.0 - ok
    return cost


@kernel
def _quad_state_cost(G, x, r0, r1, r2, r3, r4, r5):
    rx, ry, rz = quat_to_rotvec(x[6], x[7], x[8], x[9])
    e0, e1, e2, e3, e4, e5 = x[0] - r0, x[1] - r1, x[2] - r2, x[3] - r3, x[4] - r4, x[5] - r5
    q = L.QG_Q
    return (G[q] * e0 * e0 + G[q + 1] * e1 * e1 + G[q + 2] * e2 * e2 + G[q + 3] * e3 * e3 + G[q + 4] * e4 * e4
            + G[q + 5] * e5 * e5 + G[q + 6] * rx * rx + G[q + 7] * ry * ry + G[q + 8] * rz * rz
            + G[q + 9] * x[10] * x[10] + G[q + 10] * x[11] * x[11] + G[q + 11] * x[12] * x[12])


@kernel
def _quad_input_cost(G, u1, u2, u3, u4, uref):
    d1, d2, d3, d4 = u1 - uref, u2 - uref, u3 - uref, u4 - uref
    return G[L.QG_R] * d1 * d1 + G[L.QG_R + 1] * d2 * d2 + G[L.QG_R + 2] * d3 * d3 + G[L.QG_R + 3] * d4 * d4


@kernel
def quad_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt):
    """One policy step of 3D vehicle ``i`` (an index, or ``slice(None)`` for all in NumPy)."""
    x = (B[0, i] * 1.0, B[1, i] * 1.0, B[2, i] * 1.0, B[3, i] * 1.0, B[4, i] * 1.0, B[5, i] * 1.0, B[6, i] * 1.0,
         B[7, i] * 1.0, B[8, i] * 1.0, B[9, i] * 1.0, B[10, i] * 1.0, B[11, i] * 1.0, B[12, i] * 1.0)
    u1, u2, u3, u4 = B[L.Q_U, i] * 1.0, B[L.Q_U + 1, i] * 1.0, B[L.Q_U + 2, i] * 1.0, B[L.Q_U + 3, i] * 1.0
    a0, a1 = clip(B[L.Q_ACT, i], -1.0, 1.0), clip(B[L.Q_ACT + 1, i], -1.0, 1.0)
    a2, a3 = clip(B[L.Q_ACT + 2, i], -1.0, 1.0), clip(B[L.Q_ACT + 3, i], -1.0, 1.0)
    sf, sr, sp, sy = B[L.Q_SP, i] * 1.0, B[L.Q_SP + 1, i] * 1.0, B[L.Q_SP + 2, i] * 1.0, B[L.Q_SP + 3, i] * 1.0
    c1, c2, c3, c4 = B[L.Q_RC, i] * 1.0, B[L.Q_RC + 1, i] * 1.0, B[L.Q_RC + 2, i] * 1.0, B[L.Q_RC + 3, i] * 1.0
    px_i, py_i, pz_i = B[L.Q_PI, i] * 1.0, B[L.Q_PI + 1, i] * 1.0, B[L.Q_PI + 2, i] * 1.0
    rx_i, ry_i, rz_i = B[L.Q_RI, i] * 1.0, B[L.Q_RI + 1, i] * 1.0, B[L.Q_RI + 2, i] * 1.0
    m, ixx, iyy, izz = B[L.Q_MASS, i], B[L.Q_IXX, i], B[L.Q_IYY, i], B[L.Q_IZZ, i]
    arm, kt, g, fmax, gain = B[L.Q_ARM, i], B[L.Q_KT, i], B[L.Q_GRAV, i], B[L.Q_FMAX, i], B[L.Q_GAIN, i]
    fx, fy, fz, uref = B[L.Q_FEXT, i], B[L.Q_FEXT + 1, i], B[L.Q_FEXT + 2, i], B[L.Q_UREF, i]
    fmax_nom = G[L.QG_FMAX]
    if level == 0:
        h, s = B[L.Q_HOVER_CMD, i], B[L.Q_ROTOR_SCALE, i]
        c1, c2 = clip(h + a0 * s, 0.0, fmax_nom), clip(h + a1 * s, 0.0, fmax_nom)
        c3, c4 = clip(h + a2 * s, 0.0, fmax_nom), clip(h + a3 * s, 0.0, fmax_nom)
    elif level == 1:
        sf = B[L.Q_F_HOVER, i] + a0 * B[L.Q_F_SPREAD, i]
        sr, sp, sy = a1 * G[L.QG_TILT_RANGE], a2 * G[L.QG_TILT_RANGE], a3 * G[L.QG_YAW_RANGE]
    cost = 0.0 * x[0]
    # the setpoint quaternion changes only when the setpoint does (each policy step, or each position update)
    dw, dx, dy, dz = quat_from_euler(sr, sp, sy)
    sc0 = _quad_state_cost(G, x, T[0, 0, i], T[0, 1, i], T[0, 2, i], T[0, 3, i], T[0, 4, i], T[0, 5, i])
    for k in range(n_sub):
        if level == 2 and k % pos_every == 0:
            dtp = pos_every * dt
            w = G[L.QG_WP_RANGE]
            ax, px_i = pid_axis(T[k, 0, i] + a0 * w - x[0], x[3], px_i, G[L.QG_KP], G[L.QG_KI], G[L.QG_KD],
                                G[L.QG_ACC_LO], G[L.QG_ACC_HI], dtp)
            ay, py_i = pid_axis(T[k, 1, i] + a1 * w - x[1], x[4], py_i, G[L.QG_KP + 1], G[L.QG_KI + 1],
                                G[L.QG_KD + 1], G[L.QG_ACC_LO + 1], G[L.QG_ACC_HI + 1], dtp)
            az, pz_i = pid_axis(T[k, 2, i] + a2 * w - x[2], x[5], pz_i, G[L.QG_KP + 2], G[L.QG_KI + 2],
                                G[L.QG_KD + 2], G[L.QG_ACC_LO + 2], G[L.QG_ACC_HI + 2], dtp)
            sf, sr, sp, sy = quad_thrust_attitude(ax, ay, az, 0.0 * ax, G[L.QG_GRAV], B[L.Q_TPA, i],
                                                  G[L.QG_TILT_MAX], G[L.QG_THRUST_MAX])
            dw, dx, dy, dz = quat_from_euler(sr, sp, sy)
        if level >= 1 and k % att_every == 0:
            a = L.QG_KP_ATT
            tx, ty, tz, rx_i, ry_i, rz_i = quad_attitude_q(
                x[6], x[7], x[8], x[9], x[10], x[11], x[12], dw, dx, dy, dz, rx_i, ry_i, rz_i,
                G[L.QG_INERTIA], G[L.QG_INERTIA + 1], G[L.QG_INERTIA + 2], G[a], G[a + 1], G[a + 2],
                G[L.QG_KP_RATE], G[L.QG_KP_RATE + 1], G[L.QG_KP_RATE + 2], G[L.QG_KI_RATE], G[L.QG_KI_RATE + 1],
                G[L.QG_KI_RATE + 2], att_every * dt)
            c1, c2, c3, c4 = quad_mix(sf, tx, ty, tz, G[L.QG_ARM], G[L.QG_KT], fmax_nom)
        lag = G[L.QG_LAG]
        u1, u2 = actuate(u1, c1, gain, lag, fmax), actuate(u2, c2, gain, lag, fmax)
        u3, u4 = actuate(u3, c3, gain, lag, fmax), actuate(u4, c4, gain, lag, fmax)
        x = quadrotor_step(method, x, u1, u2, u3, u4, fx, fy, fz, m, ixx, iyy, izz, arm, kt, g, dt)
        sc1 = _quad_state_cost(G, x, T[k + 1, 0, i], T[k + 1, 1, i], T[k + 1, 2, i], T[k + 1, 3, i],
                               T[k + 1, 4, i], T[k + 1, 5, i])
        # trapezoid on the step, the input held: 0.5 (c(x_k, u_k) + c(x_k+1, u_k))
        cost = cost + 0.5 * dt * (sc0 + sc1) + dt * _quad_input_cost(G, u1, u2, u3, u4, uref)
        sc0 = sc1
    bound = G[L.QG_DIV]
    ok = np.isfinite(cost)
    for j in range(13):
        B[j, i] = x[j]
        ok = ok & np.isfinite(x[j]) & (np.abs(x[j]) <= bound)
    B[L.Q_U, i], B[L.Q_U + 1, i], B[L.Q_U + 2, i], B[L.Q_U + 3, i] = u1, u2, u3, u4
    B[L.Q_SP, i], B[L.Q_SP + 1, i], B[L.Q_SP + 2, i], B[L.Q_SP + 3, i] = sf, sr, sp, sy
    B[L.Q_RC, i], B[L.Q_RC + 1, i], B[L.Q_RC + 2, i], B[L.Q_RC + 3, i] = c1, c2, c3, c4
    B[L.Q_PI, i], B[L.Q_PI + 1, i], B[L.Q_PI + 2, i] = px_i, py_i, pz_i
    B[L.Q_RI, i], B[L.Q_RI + 1, i], B[L.Q_RI + 2, i] = rx_i, ry_i, rz_i
    B[L.Q_COST, i] = cost
    B[L.Q_STATUS, i] = 1.0 - ok
    return cost


@kernel
def _planar_batch(B, G, T, level, n_sub, att_every, pos_every, method, dt):
    for i in _prange(B.shape[1]):
        planar_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt)


@kernel
def _quad_batch(B, G, T, level, n_sub, att_every, pos_every, method, dt):
    for i in _prange(B.shape[1]):
        quad_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt)




#: batches at least this large use the parallel loops (below, starting threads costs more than it saves)
PARALLEL_MIN = 512


def planar_batch_step(B, G, T, level, n_sub, att_every, pos_every, method, dt):
    """All planar vehicles of ``B`` one policy step (compiled loop, or one broadcast NumPy call)."""
    if ENABLED:
        fn = _PARALLEL["_planar_batch"] if B.shape[1] >= PARALLEL_MIN and threads() > 1 else COMPILED["_planar_batch"]
        fn(B, G, T, level, n_sub, att_every, pos_every, method, dt)
    else:
        planar_vehicle_step(B, G, T, slice(None), level, n_sub, att_every, pos_every, method, dt)


def quad_batch_step(B, G, T, level, n_sub, att_every, pos_every, method, dt):
    """All 3D vehicles of ``B`` one policy step."""
    if ENABLED:
        fn = _PARALLEL["_quad_batch"] if B.shape[1] >= PARALLEL_MIN and threads() > 1 else COMPILED["_quad_batch"]
        fn(B, G, T, level, n_sub, att_every, pos_every, method, dt)
    else:
        quad_vehicle_step(B, G, T, slice(None), level, n_sub, att_every, pos_every, method, dt)


# -- linear state feedback at the physics rate (the benchmark's fused loop, and simulate's fast path) -------
@kernel(inline=True)
def _planar_feedback_one(X, P, K, i, method, dt):
    y, z, th, vy, vz, om = X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i]
    h, fmax = P[4, i], P[5, i]
    f1 = clip(h - (K[0, 0] * y + K[0, 1] * z + K[0, 2] * th + K[0, 3] * vy + K[0, 4] * vz + K[0, 5] * om), 0.0, fmax)
    f2 = clip(h - (K[1, 0] * y + K[1, 1] * z + K[1, 2] * th + K[1, 3] * vy + K[1, 4] * vz + K[1, 5] * om), 0.0, fmax)
    y, z, th, vy, vz, om = planar_step(method, y, z, th, vy, vz, om, f1, f2, 0.0, 0.0, P[0, i], P[1, i], P[2, i],
                                       P[3, i], dt)
    X[0, i], X[1, i], X[2, i], X[3, i], X[4, i], X[5, i] = y, z, th, vy, vz, om


@kernel
def _planar_feedback_loop(X, P, K, steps, method, dt):
    n = X.shape[1]
    # one loop nest per method, so the integrator is a constant inside the vehicle loop
    if method == 0:
        for _ in range(steps):
            for i in range(n):
                _planar_feedback_one(X, P, K, i, 0, dt)
    elif method == 1:
        for _ in range(steps):
            for i in range(n):
                _planar_feedback_one(X, P, K, i, 1, dt)
    else:
        for _ in range(steps):
            for i in range(n):
                _planar_feedback_one(X, P, K, i, 2, dt)


def planar_feedback_rollout(X, P, K, steps, method, dt):
    """``steps`` physics steps of ``u = clip(u_hover - K x, 0, f_max)`` for every planar vehicle, in place.

    ``X`` is ``(6, N)`` (error from hover), ``P`` is ``(6, N)``: mass, inertia, arm, g, hover rotor thrust,
    rotor limit (SI). One fused loop over vehicles innermost, so the compiler can vectorize it."""
    if ENABLED:
        COMPILED["_planar_feedback_loop"](X, P, K, int(steps), int(method), float(dt))
    else:
        for _ in range(int(steps)):
            _planar_feedback_one(X, P, K, slice(None), int(method), float(dt))


# -- one plant step for the generic simulators (FlightLoop, simulate): states in the models' (..., nx) layout --
@kernel
def _planar_plant(X, U, W, P, method, dt, out):
    for i in range(X.shape[0]):
        r = planar_step(method, X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5], U[i, 0], U[i, 1], W[i, 0], W[i, 1],
                        P[i, 0], P[i, 1], P[i, 2], P[i, 3], dt)
        for j in range(6):
            out[i, j] = r[j]


@kernel
def _quad_plant(X, U, W, P, method, dt, out):
    for i in range(X.shape[0]):
        x = (X[i, 0], X[i, 1], X[i, 2], X[i, 3], X[i, 4], X[i, 5], X[i, 6], X[i, 7], X[i, 8], X[i, 9], X[i, 10],
             X[i, 11], X[i, 12])
        r = quadrotor_step(method, x, U[i, 0], U[i, 1], U[i, 2], U[i, 3], W[i, 0], W[i, 1], W[i, 2], P[i, 0], P[i, 1],
                           P[i, 2], P[i, 3], P[i, 4], P[i, 5], P[i, 6], dt)
        for j in range(13):
            out[i, j] = r[j]

#: the compiled twins of the engine's functions (physics, integrators, inner loops, kernels), by name
COMPILED = twins(_mathfn, _physics, _integrate, _inner, sys.modules[__name__],
                 swap={"sin": "fast_sin", "cos": "fast_cos"})  # vectorizable sine and cosine in the kernels
_PARALLEL = {name: COMPILED.parallel(name) for name in ("_planar_batch", "_quad_batch")}
