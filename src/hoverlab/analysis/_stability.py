"""Stability from eigenvalues, per-mode frequency and damping, and scale-robust controllability."""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

import numpy as np
import scipy.linalg

from .._validate import ShapeError, as_matrix, scalar


def _square(name, A):
    A = as_matrix(name, A)
    if A.shape[0] != A.shape[1]:
        raise ShapeError(f"{name} must be square (n x n), got {A.shape[0]}x{A.shape[1]}", name)
    return A


class StabilityClass(str, Enum):
    ASYMPTOTICALLY_STABLE = "asymptotically stable"
    MARGINALLY_STABLE = "marginally stable"
    UNSTABLE = "unstable"


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of ``x_dot = A x`` read as a mode."""

    eigenvalue: complex  #: 1/s
    natural_frequency: float  #: |lambda|, rad/s
    damping_ratio: float  #: -Re(lambda)/|lambda| (1 for a real stable pole, -1 real unstable)
    time_constant: float  #: -1/Re(lambda), s (inf on the imaginary axis, negative if unstable)

    def as_dict(self):
        return {"eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag], "natural_frequency": self.natural_frequency,
                "damping_ratio": self.damping_ratio, "time_constant": self.time_constant}


def modes(A) -> list[Mode]:
    """Modes of a continuous-time ``A`` sorted from slowest to fastest."""
    eig = np.linalg.eigvals(_square("A", A))
    out = []
    for lam in sorted(eig, key=lambda z: (abs(z.real), abs(z.imag))):
        wn = abs(lam)
        zeta = -lam.real / wn + 0.0 if wn > 0 else np.nan  # + 0.0: no '-0'
        tau = -1.0 / lam.real if lam.real != 0 else np.inf
        out.append(Mode(complex(lam), float(wn), float(zeta), float(tau)))
    return out


def classify(A, tol: float = 1e-9, discrete: bool = False) -> StabilityClass:
    """Asymptotically stable / marginally stable / unstable for ``x_dot = A x`` (or ``x[k+1] = A x[k]``).

    An eigenvalue on the boundary (|Re| <= tol, or ||z| - 1| <= tol) counts as marginal only if it is
    semisimple; a Jordan block there (the double integrator's repeated zero) grows and is unstable.
    """
    A = _square("A", A)
    tol = scalar("tol", tol, low=0.0)
    eig = np.linalg.eigvals(A)
    margin = np.abs(eig) - 1 if discrete else eig.real
    scale = max(1.0, np.max(np.abs(eig)))
    if np.all(margin < -tol * scale):
        return StabilityClass.ASYMPTOTICALLY_STABLE
    if np.any(margin > tol * scale):
        return StabilityClass.UNSTABLE
    n = A.shape[0]
    for lam in eig[np.abs(margin) <= tol * scale]:
        algebraic = int(np.sum(np.abs(eig - lam) <= 1e-6 * scale))
        geometric = n - np.linalg.matrix_rank(A - lam * np.eye(n), tol=1e-8 * scale)
        if geometric < algebraic:
            return StabilityClass.UNSTABLE
    return StabilityClass.MARGINALLY_STABLE


@dataclass(frozen=True)
class Controllability:
    controllable: bool
    rank: int  #: numerical rank of the (scaled) controllability matrix
    n: int
    uncontrollable_eigenvalues: tuple[complex, ...]  #: modes the input cannot move (PBH test)

    def stabilizable(self, tol: float = 1e-9) -> bool:
        """True when every uncontrollable mode is asymptotically stable."""
        return all(lam.real < -tol for lam in self.uncontrollable_eigenvalues)


def _scaled(A, B):
    # Balancing A and normalizing B's columns makes the rank test independent of units
    # (a quadrotor's B spans 1 ... 7e4).
    A_bal, (scale, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    B_bal = B / scale[:, None]
    norms = np.linalg.norm(B_bal, axis=0)
    return A_bal, B_bal / np.where(norms > 0, norms, 1.0)


def controllability(A, B, tol: float = 1e-9) -> Controllability:
    """Controllability of ``(A, B)`` by the PBH test on balanced, column-normalized matrices."""
    A = _square("A", A)
    n = A.shape[0]
    B = as_matrix("B", B)
    if B.shape[0] != n:
        raise ShapeError(f"B must have {n} rows (A is {n}x{n}), got {B.shape[0]}x{B.shape[1]}", "B")
    As, Bs = _scaled(A, B)
    eig = np.linalg.eigvals(As)
    scale = max(1.0, np.linalg.norm(As, 2))
    bad = []
    for lam in _distinct(eig):
        s = np.linalg.svd(np.hstack([lam * np.eye(n) - As, Bs]), compute_uv=False)
        if s[-1] <= tol * scale:
            bad.append(complex(lam))
    # rank of the Krylov matrix with each block normalized, for reporting
    blocks, Mk = [], Bs
    for _ in range(n):
        blocks.append(Mk / max(np.linalg.norm(Mk), 1e-300))
        Mk = As @ Mk
    rank = int(np.linalg.matrix_rank(np.hstack(blocks), tol=1e-10))
    return Controllability(not bad, rank if not bad else min(rank, n - len(bad)), n, tuple(bad))


def observability(A, C, tol: float = 1e-9) -> Controllability:
    """Observability of ``(A, C)``: controllability of ``(A^T, C^T)``."""
    A = _square("A", A)
    C = as_matrix("C", C)
    if C.shape[1] != A.shape[0]:
        raise ShapeError(f"C must have {A.shape[0]} columns (A is {A.shape[0]}x{A.shape[0]}), got "
                         f"{C.shape[0]}x{C.shape[1]}", "C")
    return controllability(A.T, C.T, tol)


def _distinct(eig, tol=1e-7):
    out = []
    for lam in eig:
        if all(abs(lam - o) > tol * max(1.0, abs(o)) for o in out):
            out.append(lam)
    return out
