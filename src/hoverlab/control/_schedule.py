"""Gain scheduling: LQR gains designed at a grid of operating points and interpolated between them.

The operating points are tilted attitudes at hover thrust. A tilted quadrotor is not an equilibrium, so
each design is the frozen-point (Jacobian) linearization at that attitude — the classical way to
schedule on a fast-varying variable (Rugh & Shamma, "Research on gain scheduling", Automatica 2000):
at a tilt the collective thrust also pushes sideways, and the gain there knows it.
"""

from __future__ import annotations

import numpy as np
import scipy.interpolate

from .._validate import HoverlabError, as_vector, describe
from ..models import Quadrotor
from ._lqr import lqr
from ._mpc import _InnerLoop


def _rotvec_rate(r, w):
    """``d r / dt`` of the rotation vector ``r`` (rad) of a body turning at body rates ``w`` (rad/s)."""
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    safe = np.where(theta > 1e-4, theta, 1.0)
    c = np.where(theta > 1e-4, (1.0 - 0.5 * safe * np.sin(safe) / (1.0 - np.cos(safe))) / safe**2,
                 1.0 / 12.0 + theta**2 / 720.0)
    rxw = np.cross(r, w)
    return w + 0.5 * rxw + c * np.cross(r, rxw)


def error_state_rate(model: Quadrotor, e, u) -> np.ndarray:
    """``d e / dt`` of the 3D quadrotor's 12-D error state ``e = [p, v, r, w]`` under rotor thrusts ``u`` (N),
    valid at any attitude (not only near hover)."""
    e = np.asarray(e, float)
    xdot = model.f(model.from_error_state(e), np.asarray(u, float))
    return np.concatenate([e[..., 3:6], xdot[..., 3:6], _rotvec_rate(e[..., 6:9], e[..., 9:12]), xdot[..., 10:13]],
                          axis=-1)


def error_state_jacobians(model: Quadrotor, e0, u0, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` of :func:`error_state_rate` at ``(e0, u0)`` by central differences (step ``h``)."""
    e0, u0 = np.asarray(e0, float), np.asarray(u0, float)
    A = np.column_stack([(error_state_rate(model, e0 + h * d, u0) - error_state_rate(model, e0 - h * d, u0)) / (2 * h)
                         for d in np.eye(12)])
    B = np.column_stack([(error_state_rate(model, e0, u0 + h * d) - error_state_rate(model, e0, u0 - h * d)) / (2 * h)
                         for d in np.eye(model.nu)])
    return A, B


class GainScheduled(_InnerLoop):
    """``rotor_cmd = u* - K(s) (x_hat - x_ref)`` with ``K(s)`` interpolated (multilinear) over a grid.

    ``grid`` is a tuple of increasing 1-D arrays of the scheduling variable (planar: tilt ``theta``;
    3D: ``(rx, ry)`` of the error state, rad) and ``gains`` has shape ``grid shape + (nu, n_error)``.
    Outside the grid the nearest edge is used. Build the tilt schedule with :meth:`tilt`.
    A block of the flight stack (name ``attitude``) and a ``policy(t, x_hat, waypoint)``.
    """

    def __init__(self, model, grid, gains, rate_hz: float = 500.0):
        self._setup(model, rate_hz)
        self.grid = tuple(np.asarray(g, float) for g in (grid if isinstance(grid, (tuple, list)) else (grid,)))
        dims = 2 if self.three_d else 1
        if len(self.grid) != dims:
            raise HoverlabError(f"grid must have {dims} axes for {model.name} (scheduling on "
                                f"{'(rx, ry)' if self.three_d else 'theta'}), got {len(self.grid)}")
        for g in self.grid:
            if g.ndim != 1 or g.size < 2 or np.any(np.diff(g) <= 0) or not np.all(np.isfinite(g)):
                raise HoverlabError(f"each grid axis must be an increasing finite vector of >= 2 points (rad), got {g}")
        n = 12 if self.three_d else model.nx
        shape = tuple(g.size for g in self.grid) + (model.nu, n)
        self.gains = np.asarray(gains, float)
        if self.gains.shape != shape:
            raise HoverlabError(f"gains must have shape {shape} (grid, inputs, error states), got {self.gains.shape}")
        self._interp = scipy.interpolate.RegularGridInterpolator(self.grid, self.gains.reshape(shape[:-2] + (-1,)))
        self._lo = np.array([g[0] for g in self.grid])
        self._hi = np.array([g[-1] for g in self.grid])

    @classmethod
    def tilt(cls, model, Q, R, tilts, rate_hz: float = 500.0) -> "GainScheduled":
        """Discrete LQR (sampled at ``rate_hz``) at each tilt of ``tilts`` (rad) at hover thrust: planar on
        ``theta``, 3D on the grid ``tilts x tilts`` of ``(rx, ry)``."""
        from ..analysis import linearize

        tilts = as_vector("tilts", tilts, what=" (rad, the tilt grid)")
        if tilts.size < 2 or np.any(np.diff(tilts) <= 0):
            raise HoverlabError(f"tilts must be an increasing vector of >= 2 tilts (rad), got {describe(tilts)}",
                                "tilts")
        x_eq, u_eq = model.equilibrium()
        dt = 1.0 / rate_hz
        if isinstance(model, Quadrotor):
            gains = np.empty((tilts.size, tilts.size, model.nu, 12))
            for i, rx in enumerate(tilts):
                for j, ry in enumerate(tilts):
                    e0 = np.zeros(12)
                    e0[6:8] = rx, ry
                    gains[i, j] = lqr(*error_state_jacobians(model, e0, u_eq), Q, R, dt=dt).K
            return cls(model, (tilts, tilts), gains, rate_hz)
        gains = np.empty((tilts.size, model.nu, model.nx))
        for i, th in enumerate(tilts):
            x0 = x_eq.copy()
            x0[2] = th
            gains[i] = lqr(*linearize(model, x0, u_eq), Q, R, dt=dt).K
        return cls(model, (tilts,), gains, rate_hz)

    def scheduling_variable(self, e) -> np.ndarray:
        """The point on the grid for error states ``e``: planar ``theta`` wrapped to [-pi, pi], 3D ``(rx, ry)``,
        clipped to the grid."""
        e = np.asarray(e, float)
        s = e[..., 6:8] if self.three_d else ((e[..., 2:3] + np.pi) % (2 * np.pi) - np.pi)
        return np.clip(s, self._lo, self._hi)

    def gain(self, s) -> np.ndarray:
        """``K(s)``, shape ``s.shape[:-1] + (nu, n_error)``."""
        s = np.clip(np.asarray(s, float), self._lo, self._hi)
        return self._interp(s.reshape(-1, len(self.grid))).reshape(s.shape[:-1] + self.gains.shape[-2:])

    def __call__(self, t, x_hat, waypoint=None):
        e = self.error(x_hat, waypoint)
        K = self.gain(self.scheduling_variable(e))
        return self.u_eq - np.einsum("...ij,...j->...i", K, e)
