"""Lecture 1 exercises: loop rates, the sampled attitude loop, one Kalman update."""

import numpy as np

from ..sim import c2d
from ._core import Exercise, Wrong, close


def check_ticks(fn):
    for rate, plant, ticks in ((500.0, 1000.0, 2), (100.0, 1000.0, 10), (5.0, 1000.0, 200), (12.5, 1000.0, 80)):
        close(f"ticks_per_update({rate:g}, {plant:g})", fn(rate, plant), ticks,
              hint="a block at f Hz runs every plant_hz / f plant steps")
    try:
        fn(300.0, 1000.0)
    except ValueError:
        return "ticks right; 300 Hz on a 1 kHz plant rejected"
    raise Wrong("ticks_per_update(300, 1000) must raise ValueError: 1000/300 is not a whole number of ticks")


def _radius(kp, kd, rate):
    Ad, Bd = c2d(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), 1.0 / rate)
    return float(np.max(np.abs(np.linalg.eigvals(Ad - Bd @ np.array([[kp, kd]])))))


def check_radius(fn):
    for kp, kd, rate in ((626.5, 35.0, 10.0), (626.5, 35.0, 20.0), (626.5, 35.0, 500.0), (9.0, 6.0, 2.0)):
        close(f"sampled_pd_spectral_radius({kp:g}, {kd:g}, {rate:g})", fn(kp, kd, rate), _radius(kp, kd, rate),
              rtol=1e-6, hint="discretize theta_ddot = alpha exactly (ZOH: Ad = [[1, T], [0, 1]], the column "
                              "Bd = [T²/2, T]ᵀ) and take max |eig(Ad - Bd K)|, K = [kp, kd]")
    return "matches the eigenvalues of the exact sampled loop (ρ(10 Hz) > 1: it flips)"


def check_kalman(fn):
    for x, P, z, R in ((0.0, 1.0, 2.0, 1.0), (1.0, 4.0, 0.0, 1.0), (0.5, 0.01, 3.0, 100.0)):
        out = fn(x, P, z, R)
        if not isinstance(out, tuple) or len(out) != 2:
            raise Wrong(f"kalman_update must return a tuple (x_new, P_new), got {out!r}")
        K = P / (P + R)
        close(f"x_new of kalman_update({x}, {P}, {z}, {R})", out[0], x + K * (z - x), hint="x + K (z - x), K = P/(P+R)")
        close(f"P_new of kalman_update({x}, {P}, {z}, {R})", out[1], (1 - K) * P,
              hint="the variance shrinks: (1 - K) P = P R / (P + R)")
    return "the update weighs prediction and measurement by the inverses of their variances"


EXERCISES = [
    Exercise(1, 1, "ticks_per_update", "số tick plant giữa hai lần cập nhật của một khối", check_ticks),
    Exercise(1, 2, "sampled_pd_spectral_radius", "bán kính phổ của vòng PD lấy mẫu (giữ bậc 0)", check_radius),
    Exercise(1, 3, "kalman_update", "một bước cập nhật Kalman vô hướng", check_kalman),
]
