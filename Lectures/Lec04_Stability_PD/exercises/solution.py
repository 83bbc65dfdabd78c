"""Reference solution, Lecture 4 exercises. Check: hoverlab grade Lec04 Lectures/Lec04_Stability_PD/exercises/solution.py"""

import numpy as np
import scipy.linalg


def kd_for_damping(kp, zeta, m=1.0):
    return 2 * zeta * np.sqrt(kp * m)


def overshoot_pct(zeta):
    if zeta >= 1:
        return 0.0
    return float(100 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2)))


def lyapunov_matrix(A, Q):
    # SciPy solves A X + X Aᴴ = Q; ours is Aᵀ P + P A = −Q
    return scipy.linalg.solve_continuous_lyapunov(np.asarray(A).T, -np.asarray(Q))
