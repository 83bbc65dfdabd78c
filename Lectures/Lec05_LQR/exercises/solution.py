"""Reference solution, Lecture 5 exercises. Check: hoverlab grade Lec05 Lectures/Lec05_LQR/exercises/solution.py"""

import numpy as np
import scipy.linalg
import scipy.signal


def scalar_lqr(a, b, q, r):
    p = r * (a + np.sqrt(a**2 + b**2 * q / r)) / b**2  # positive root of 2ap − p²b²/r + q = 0
    return p, b * p / r


def place_gain(A, B, poles):
    return scipy.signal.place_poles(A, B, poles).gain_matrix


def kalman_gain(A, C, W, V):
    S = scipy.linalg.solve_continuous_are(np.asarray(A).T, np.asarray(C).T, W, V)
    return S @ np.asarray(C).T @ np.linalg.inv(V)
