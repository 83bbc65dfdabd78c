"""The course's own demo code, kept verbatim in behaviour, so the lecture demos can compare its printed
claims with what hoverlab computes. Each function returns what the seed's script prints."""

from __future__ import annotations

import warnings

import numpy as np


def lec2_rollouts():
    m, I, g, d = 0.03, 1.4e-5, 9.81, 0.046
    dt = 0.001

    def f(x, u):
        y, z, th, vy, vz, om = x
        F, M = u[0] + u[1], (u[1] - u[0]) * d
        return np.array([vy, vz, om, -F / m * np.sin(th), F / m * np.cos(th) - g, M / I])

    def rollout(u_func, T=2.0):
        x = np.zeros(6)
        for _ in range(int(T / dt)):
            x = x + dt * f(x, u_func(x))
        return x

    return {"off": rollout(lambda x: np.array([0, 0]))[:3],
            "hover": rollout(lambda x: np.array([m * g / 2, m * g / 2]))[:3],
            "imbalance": rollout(lambda x: np.array([m * g / 2 * 1.01, m * g / 2 * 0.99]))[:3]}


def lec3_sim():
    dt, T = 0.01, 8.0

    def sim(controller, wind=0.3):
        p, v, log = 0.0, 0.0, []
        for _ in range(int(T / dt)):
            u = controller(p, v)
            a = u + wind
            v += a * dt
            p += v * dt
            log.append(p)
        return np.array(log)

    target = 1.0
    return {"openloop": sim(lambda p, v: 0.0), "pctrl": sim(lambda p, v: 4.0 * (target - p))}


def lec4_sweep():
    dt, T, kp = 0.01, 6.0, 9.0

    def pd(kd):
        p, v, log = 0.0, 0.0, []
        for _ in range(int(T / dt)):
            u = kp * (1.0 - p) - kd * v
            v += u * dt
            p += v * dt
            log.append(p)
        return np.array(log)

    return {name: pd(kd) for kd, name in [(1.5, "under"), (6.0, "critical"), (14.0, "over")]}


def lec5_lqr():
    from scipy.linalg import solve_continuous_are

    m, I, g, d = 0.03, 1.4e-5, 9.81, 0.046  # noqa: F841 (d as in the course's listing)
    A = np.zeros((6, 6))
    A[0, 3] = A[1, 4] = A[2, 5] = 1.0
    A[3, 2] = -g
    B = np.zeros((6, 2))
    B[4, 0] = 1 / m
    B[5, 1] = 1 / I
    Q = np.diag([10, 10, 1, 1, 1, 0.1])
    R = np.diag([1.0, 0.1])
    P = solve_continuous_are(A, B, Q, R)
    K = np.linalg.solve(R, B.T @ P)
    eig = np.linalg.eigvals(A - B @ K)
    dt, x = 0.002, np.array([1.0, -0.5, 0, 0, 0, 0.0])
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        for _ in range(int(4 / dt)):
            u = -K @ x
            x = x + dt * (A @ x + B @ u)
    return {"A": A, "B": B, "Q": Q, "R": R, "K": K, "eig": eig, "final": x}
