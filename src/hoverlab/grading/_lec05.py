"""Lecture 5 exercises: scalar LQR by hand, pole placement, the Kalman gain."""

import numpy as np
import scipy.linalg

from ..analysis import linearize
from ..models import PlanarQuadrotor, PlanarQuadrotorParams
from ._core import Exercise, Wrong, close


def check_scalar(fn):
    for a, b, q, r in ((0.0, 1.0, 1.0, 1.0), (1.0, 2.0, 3.0, 0.5), (-2.0, 1.0, 10.0, 1.0)):
        out = fn(a, b, q, r)
        if not isinstance(out, tuple) or len(out) != 2:
            raise Wrong(f"scalar_lqr must return (p, k), got {out!r}")
        p = scipy.linalg.solve_continuous_are([[a]], [[b]], [[q]], [[r]])[0, 0]
        close(f"p of scalar_lqr({a}, {b}, {q}, {r})", out[0], p,
              hint="2ap − p²b²/r + q = 0: take the root with p > 0")
        close(f"k of scalar_lqr({a}, {b}, {q}, {r})", out[1], b * p / r, hint="k = r⁻¹ b p")
    return "p and k match SciPy's Riccati solver"


def _lateral():
    A, B = linearize(PlanarQuadrotor(PlanarQuadrotorParams.seed()))
    idx = [0, 2, 3, 5]  # y, theta, vy, omega
    return A[np.ix_(idx, idx)], B[idx] @ np.array([[-1.0], [1.0]])  # input: the moment-making difference F2 - F1


def check_place(fn):
    A, B = _lateral()
    poles = np.array([-2.0, -3.0, -4.0, -5.0])
    K = np.asarray(fn(A, B, poles), float).reshape(1, -1)
    got = np.sort_complex(np.linalg.eigvals(A - B @ K))
    if not np.allclose(got, np.sort_complex(poles), rtol=1e-5, atol=1e-6):
        raise Wrong(f"eig(A − B K) = {np.array2string(got, precision=4)}, expected {poles}: u = −K x, so place the "
                    "eigenvalues of A − B K (check the sign of K)")
    return "eig(A − B K) are the requested poles"


def check_kalman(fn):
    A = np.array([[0.0, 1.0], [0.0, 0.0]])
    C = np.array([[1.0, 0.0]])
    for W, V in ((np.diag([0.0, 1.0]), np.array([[0.01]])), (np.diag([0.1, 2.0]), np.array([[1.0]]))):
        S = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)
        close("L", np.asarray(fn(A, C, W, V), float).reshape(2, 1), S @ C.T @ np.linalg.inv(V), rtol=1e-6,
              hint="the dual of LQR: solve the Riccati equation with (Aᵀ, Cᵀ, W, V), then L = S Cᵀ V⁻¹")
    return "L matches the steady-state Kalman–Bucy gain"


EXERCISES = [
    Exercise(5, 1, "scalar_lqr", "LQR vô hướng bằng giấy bút", check_scalar),
    Exercise(5, 2, "place_gain", "đặt cực cho kênh ngang (controllability)", check_place),
    Exercise(5, 3, "kalman_gain", "gain Kalman trạng thái dừng (đối ngẫu của LQR)", check_kalman),
]
