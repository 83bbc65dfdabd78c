"""LQR (continuous CARE, discrete DARE on the ZOH plant), Bryson's rule, quadratic cost."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .._validate import HoverlabError, ShapeError, as_array, as_matrix, as_vector, scalar, symmetric_psd
from ..analysis import controllability, observability


@dataclass(frozen=True)
class LQRResult:
    """``u = -K x`` minimizing ``integral(x'Qx + u'Ru) dt``; ``x0' P x0`` is the optimal cost-to-go."""

    K: np.ndarray
    P: np.ndarray
    closed_loop_eigenvalues: np.ndarray  #: of A - B K (1/s); for discrete, of Ad - Bd K (per step)
    dt: float | None  #: None for continuous time, else the ZOH sample period, s

    def cost_to_go(self, x0) -> float:
        """Optimal cost ``x0' P x0`` from state ``x0``."""
        x0 = as_vector("x0", x0, self.P.shape[0])
        return float(x0 @ self.P @ x0)

    @property
    def continuous_eigenvalues(self) -> np.ndarray:
        """Closed-loop eigenvalues in 1/s (for discrete: log(z)/dt)."""
        if self.dt is None:
            return self.closed_loop_eigenvalues
        return np.log(self.closed_loop_eigenvalues.astype(complex)) / self.dt


def _check_lqr_inputs(A, B, Q, R):
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise HoverlabError(f"A must be square, got {A.shape[0]}x{A.shape[1]}")
    B = as_array("B", B)
    if B.ndim == 1:
        B = B[:, None]
    B = as_matrix("B", B)
    if B.shape[0] != n:
        raise HoverlabError(f"B must have {n} rows (state dimension), got {B.shape[0]}x{B.shape[1]}")
    m = B.shape[1]
    Q = symmetric_psd("Q", as_matrix("Q", Q, (n, n), what=" (state dimension)"))
    R = symmetric_psd("R", as_matrix("R", R, (m, m), what=" (input dimension)"), definite=True)
    ctrb = controllability(A, B)
    if not ctrb.stabilizable():
        lam = [f"{z.real:.4g}{z.imag:+.4g}j" for z in ctrb.uncontrollable_eigenvalues if z.real >= -1e-9]
        raise HoverlabError(f"(A, B) is not stabilizable: the modes {', '.join(lam)} 1/s are not stable and the "
                            f"input cannot move them, so no gain K makes A - B K stable")
    w, V = np.linalg.eigh(Q)
    obs = observability(A, np.sqrt(np.clip(w, 0, None))[:, None] * V.T)  # C with C'C = Q
    hidden = [z for z in obs.uncontrollable_eigenvalues if abs(z.real) <= 1e-9]
    if hidden:
        lam = ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in hidden)
        raise HoverlabError(f"Q does not weigh the marginal modes {lam} 1/s ((A, Q^1/2) is not detectable); "
                            f"the Riccati equation has no stabilizing solution. Put weight on those states.")
    return A, B, Q, R


def lqr(A, B, Q, R, dt: float | None = None) -> LQRResult:
    """Linear-quadratic regulator for ``x_dot = A x + B u``.

    Continuous (``dt=None``): solves ``A'P + PA - PBR^-1B'P + Q = 0`` and ``K = R^-1 B' P``.
    Discrete (``dt`` in s): the sampled-data LQR. The plant is ZOH-discretized and the integral cost
    over each held step is computed exactly (Van Loan), so ``x0' P x0`` is the continuous cost of the
    loop that holds ``u = -K x[k]`` for ``dt``, and ``K -> K_continuous`` as dt -> 0.
    Refuses (HoverlabError) non-square or mismatched shapes, non-symmetric or indefinite Q, R not
    positive definite, and unstabilizable (A, B).
    """
    A, B, Q, R = _check_lqr_inputs(A, B, Q, R)
    if dt is None:
        P = scipy.linalg.solve_continuous_are(A, B, Q, R)
        K = np.linalg.solve(R, B.T @ P)
        eig = np.linalg.eigvals(A - B @ K)
    else:
        dt = scalar("dt", dt, unit="s", low=0.0, low_open=True)
        Ad, Bd, Qd, Rd, Nd = sampled_data_weights(A, B, Q, R, dt)
        try:
            P = scipy.linalg.solve_discrete_are(Ad, Bd, Qd, Rd, s=Nd)
        except (np.linalg.LinAlgError, ValueError):
            # SciPy's balancing can make the Schur reordering fail for poles close to the unit circle (a large
            # R at a slow rate); the unbalanced pencil solves those cases
            P = scipy.linalg.solve_discrete_are(Ad, Bd, Qd, Rd, s=Nd, balanced=False)
        K = np.linalg.solve(Rd + Bd.T @ P @ Bd, Bd.T @ P @ Ad + Nd.T)
        eig = np.linalg.eigvals(Ad - Bd @ K)
    return LQRResult(K, 0.5 * (P + P.T), eig, dt)


def sampled_data_weights(A, B, Q, R, dt):
    """ZOH plant ``(Ad, Bd)`` and the exact per-step weights ``(Qd, Rd, Nd)`` of ``integral(x'Qx + u'Ru)``
    over one step with the input held (Van Loan, "Computing integrals involving the matrix
    exponential", 1978)."""
    n, m = B.shape
    F = np.zeros((n + m, n + m))
    F[:n, :n], F[:n, n:] = A, B
    W0 = scipy.linalg.block_diag(Q, R)
    big = np.zeros((2 * (n + m), 2 * (n + m)))
    big[:n + m, :n + m] = -F.T
    big[:n + m, n + m:] = W0
    big[n + m:, n + m:] = F
    E = scipy.linalg.expm(big * dt)
    phi = E[n + m:, n + m:]
    W = phi.T @ E[:n + m, n + m:]
    W = 0.5 * (W + W.T)
    return phi[:n, :n], phi[:n, n:], W[:n, :n], W[n:, n:], W[:n, n:]


def bryson(x_max, u_max) -> tuple[np.ndarray, np.ndarray]:
    """Bryson's rule: ``Q = diag(1/x_max^2)``, ``R = diag(1/u_max^2)``.

    Each entry is the largest acceptable deviation of that state or input in its own unit; ``inf``
    means "do not penalize" (weight 0; inputs must stay finite).
    """
    x_max = as_vector("x_max", x_max, what=" (largest acceptable deviation of each state, in its unit; inf for "
                      "none)", finite=False)
    if np.any(np.isnan(x_max)) or np.any(x_max <= 0) or np.all(np.isinf(x_max)):
        raise HoverlabError(f"x_max must be values > 0 in each state's unit (inf: do not penalize; not all inf), "
                            f"got {x_max}", "x_max")
    u_max = as_vector("u_max", u_max, what=" (largest acceptable input of each channel, in its unit)")
    if np.any(u_max <= 0):
        raise HoverlabError(f"u_max must be finite values > 0 (largest acceptable input of each channel), got {u_max}",
                            "u_max")
    q = 1.0 / np.square(np.where(np.isinf(x_max), 1.0, x_max)) * np.isfinite(x_max)
    return np.diag(q), np.diag(1.0 / u_max**2)


def quadratic_cost(traj, Q, R, x_ref=None, u_ref=None, error=None) -> float:
    """``integral(x'Qx + u'Ru) dt`` along a :class:`~hoverlab.sim.Trajectory`, in deviation coordinates.

    The state term uses the trapezoid rule; the input term uses the trapezoid rule too when the
    trajectory records the input at every sample (``len(u) == len(t)``), else it is exact for an input
    held over each step. ``error(x)``
    maps states to the coordinates of Q (e.g. the quadrotor's 12-D error state).
    """
    if not (hasattr(traj, "x") and hasattr(traj, "u") and hasattr(traj, "t")):
        raise HoverlabError(f"traj must be a hoverlab.sim.Trajectory (with t, x, u), got {type(traj).__name__}", "traj")
    x = as_array("traj.x", traj.x)
    u = as_array("traj.u", traj.u)
    if x.shape[0] != len(traj.t) or u.shape[0] not in (len(traj.t), len(traj.t) - 1):
        raise ShapeError(f"traj must have len(x) == len(t) and len(u) == len(t) or len(t) - 1, got {x.shape[0]}, "
                         f"{u.shape[0]} and {len(traj.t)}", "traj")
    dx = error(x) if error is not None else (x - (0.0 if x_ref is None else np.asarray(x_ref, float)))
    du = u - (0.0 if u_ref is None else np.asarray(u_ref, float))
    Q = as_matrix("Q", Q, (dx.shape[-1], dx.shape[-1]))
    R = as_matrix("R", R, (du.shape[-1], du.shape[-1]))
    dt = np.diff(traj.t)
    state_term = np.einsum("...i,ij,...j->...", dx, Q, dx)
    input_term = np.einsum("...i,ij,...j->...", du, R, du)
    dt_b = dt.reshape((-1,) + (1,) * (state_term.ndim - 1))
    if len(input_term) == len(state_term):
        input_term = 0.5 * (input_term[1:] + input_term[:-1])
    return np.sum(0.5 * (state_term[1:] + state_term[:-1]) * dt_b + input_term * dt_b, axis=0)
