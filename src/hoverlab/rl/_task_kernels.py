"""What the hover/tracking tasks compute from the engine's state: observation and crash, once, in scalar style.

The same functions serve the batched NumPy path (``observe(x, t)`` on arrays) and the compiled environment
step, which fuses the engine's vehicle step with them so one call per policy step does all the work.
"""

from __future__ import annotations

import sys

import numpy as np

from ..engine import _layout as L
from ..engine._inner import quat_to_rotvec, wrap_angle
from ..engine._jit import ENABLED, kernel, kernel_loop, threads, twins
from ..engine import _kernels as _engine_kernels
from ..engine._kernels import planar_vehicle_step, quad_vehicle_step

_prange = kernel_loop()

#: observations are errors in units of x_max, clipped to +-OBS_BOUND (far beyond any recoverable state)
OBS_BOUND = 50.0


@kernel
def _bounded(v):
    """NaN -> 0, then clipped to +-OBS_BOUND (a diverged state still gives a valid observation)."""
    return np.minimum(np.maximum(np.nan_to_num(v), -OBS_BOUND), OBS_BOUND)


@kernel
def planar_errors(y, z, th, vy, vz, om, ry, rz, rvy, rvz):
    """Error ``[y, z, theta, vy, vz, omega] - reference`` (theta wrapped to [-pi, pi)), m, rad, m/s, rad/s."""
    return y - ry, z - rz, wrap_angle(th), vy - rvy, vz - rvz, om


@kernel
def planar_crashed(ey, ez, th, limit):
    """More than ``limit`` (m) from the reference on an axis, or tilted past 90 degrees, or not finite."""
    ok = (np.abs(ey) <= limit) & (np.abs(ez) <= limit) & (np.abs(th) <= 0.5 * np.pi)
    return ~ok


@kernel
def quad_errors(x0, x1, x2, x3, x4, x5, qw, qx, qy, qz, wx, wy, wz, r0, r1, r2, r3, r4, r5):
    """12-D error ``[p, v, r, w]`` (r: rotation vector of the attitude, rad) about a hover reference."""
    rx, ry, rz = quat_to_rotvec(qw, qx, qy, qz)
    return x0 - r0, x1 - r1, x2 - r2, x3 - r3, x4 - r4, x5 - r5, rx, ry, rz, wx, wy, wz


@kernel
def quad_crashed(e0, e1, e2, qx, qy, limit):
    """More than ``limit`` (m) from the reference on an axis, or the thrust axis below the horizon."""
    cos_tilt = 1.0 - 2.0 * (qx * qx + qy * qy)
    ok = (np.abs(e0) <= limit) & (np.abs(e1) <= limit) & (np.abs(e2) <= limit) & (cos_tilt >= 0.0)
    return ~ok


@kernel
def _planar_observe(B, T, O, i, k, xinv, track, limit):
    e = planar_errors(B[0, i], B[1, i], B[2, i], B[3, i], B[4, i], B[5, i], T[k, 0, i], T[k, 1, i], T[k, 2, i],
                      T[k, 3, i])
    for j in range(6):
        O[j, i] = _bounded(e[j] * xinv[j])
    if track:
        O[6, i] = _bounded(T[k, 2, i] * xinv[3])
        O[7, i] = _bounded(T[k, 3, i] * xinv[4])
    return planar_crashed(e[0], e[1], B[2, i], limit) | (B[L.P_STATUS, i] != 0.0)


@kernel
def _quad_observe(B, T, O, i, k, xinv, limit):
    e = quad_errors(B[0, i], B[1, i], B[2, i], B[3, i], B[4, i], B[5, i], B[6, i], B[7, i], B[8, i], B[9, i],
                    B[10, i], B[11, i], B[12, i], T[k, 0, i], T[k, 1, i], T[k, 2, i], T[k, 3, i], T[k, 4, i],
                    T[k, 5, i])
    for j in range(12):
        O[j, i] = _bounded(e[j] * xinv[j])
    return quad_crashed(e[0], e[1], e[2], B[7, i], B[8, i], limit) | (B[L.Q_STATUS, i] != 0.0)


@kernel
def _actions_finite(B, row, n):
    for i in range(B.shape[1]):
        for j in range(n):
            if not np.isfinite(B[row + j, i]):
                return False
    return True


@kernel
def _planar_step_all(B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt, xinv, track, limit):
    if not _actions_finite(B, L.P_ACT, 2):
        return np.nan, True
    for i in _prange(B.shape[1]):
        planar_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt)
        C[i] = _planar_observe(B, T, O, i, n_sub, xinv, track, limit)
    return B[L.P_COST, 0], C[0]


@kernel
def _quad_step_all(B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt, xinv, limit):
    if not _actions_finite(B, L.Q_ACT, 4):
        return np.nan, True
    for i in _prange(B.shape[1]):
        quad_vehicle_step(B, G, T, i, level, n_sub, att_every, pos_every, method, dt)
        C[i] = _quad_observe(B, T, O, i, n_sub, xinv, limit)
    return B[L.Q_COST, 0], C[0]


@kernel
def _planar_observe_all(B, T, O, C, k, xinv, track, limit):
    for i in _prange(B.shape[1]):
        C[i] = _planar_observe(B, T, O, i, k, xinv, track, limit)


@kernel
def _quad_observe_all(B, T, O, C, k, xinv, limit):
    for i in _prange(B.shape[1]):
        C[i] = _quad_observe(B, T, O, i, k, xinv, limit)


#: batches at least this large use the parallel kernels
PARALLEL_MIN = 512


def _kernel(name, n):
    return _PARALLEL[name] if n >= PARALLEL_MIN and threads() > 1 else COMPILED[name]


def step_all(planar, B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt, xinv, track, limit):
    """Engine step + observation + crash flags for every vehicle; returns ``(cost, crashed)`` of vehicle 0, or
    ``(nan, True)`` without stepping when an action is not finite."""
    if not ENABLED and not np.all(np.isfinite(B[L.P_ACT:L.P_ACT + 2] if planar else B[L.Q_ACT:L.Q_ACT + 4])):
        return np.nan, True
    if planar:
        if ENABLED:
            return _kernel("_planar_step_all", B.shape[1])(B, G, T, O, C, level, n_sub, att_every, pos_every, method,
                                                            dt, xinv, track, limit)
        s = slice(None)
        planar_vehicle_step(B, G, T, s, level, n_sub, att_every, pos_every, method, dt)
        C[:] = _planar_observe(B, T, O, s, n_sub, xinv, track, limit)
        return B[L.P_COST, 0], C[0]
    if ENABLED:
        return _kernel("_quad_step_all", B.shape[1])(B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt,
                                                      xinv, limit)
    s = slice(None)
    quad_vehicle_step(B, G, T, s, level, n_sub, att_every, pos_every, method, dt)
    C[:] = _quad_observe(B, T, O, s, n_sub, xinv, limit)
    return B[L.Q_COST, 0], C[0]


def single_kernel(planar, B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt, xinv, track, limit):
    """``(callable, args)`` with ``callable(*args) == step_all(...)``: the compiled kernel itself when there is
    one (no Python in between), else :func:`step_all`."""
    args = (planar, B, G, T, O, C, level, n_sub, att_every, pos_every, method, dt, xinv, track, limit)
    if not ENABLED:
        return step_all, args
    if planar:
        return _kernel("_planar_step_all", B.shape[1]), args[1:]
    return _kernel("_quad_step_all", B.shape[1]), args[1:5] + args[5:13] + args[14:]


def observe_all(planar, B, T, O, C, k, xinv, track, limit):
    """Observation and crash flags from the buffer's current state against reference row ``k`` of ``T``."""
    if ENABLED:
        if planar:
            _kernel("_planar_observe_all", B.shape[1])(B, T, O, C, k, xinv, track, limit)
        else:
            _kernel("_quad_observe_all", B.shape[1])(B, T, O, C, k, xinv, limit)
        return
    s = slice(None)
    C[:] = (_planar_observe(B, T, O, s, k, xinv, track, limit) if planar else _quad_observe(B, T, O, s, k, xinv, limit))


# compiled twins on top of the engine's (serial for small batches: no thread start-up; parallel for large)
COMPILED = twins(sys.modules[__name__], base=_engine_kernels.COMPILED)
_PARALLEL = {name: COMPILED.parallel(name) for name in ("_planar_step_all", "_quad_step_all", "_planar_observe_all",
                                                        "_quad_observe_all")}
