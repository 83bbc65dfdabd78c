"""Reference solution, Lecture 2 exercises. Check: hoverlab grade Lec02 Lectures/Lec02_Dynamics/exercises/solution.py"""

import numpy as np


def hover_jacobians(m, I, d, g):
    A = np.zeros((6, 6))
    A[0, 3] = A[1, 4] = A[2, 5] = 1.0
    A[3, 2] = -g  # ∂(−F sinθ / m)/∂θ at θ = 0, F = m g
    B = np.zeros((6, 2))
    B[4] = [1 / m, 1 / m]
    B[5] = [-d / I, d / I]
    return A, B


def tilt_thrust(m, g, theta):
    return m * g / np.cos(theta)


def euler_free_fall_error(g, T, dt):
    # z_N = −g dt² N(N−1)/2 with N = T/dt, exact −g T²/2: the difference is g T dt / 2
    return g * T * dt / 2
