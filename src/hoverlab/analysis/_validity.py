"""Where does the linearization stop describing the plant?  Linear vs nonlinear closed loops."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._validate import DivergenceError, HoverlabError, as_matrix, as_vector, integer
from ..models import LinearModel, Model
from ..models import linearize


@dataclass(frozen=True)
class ValidityMap:
    """Relative departure of the nonlinear closed loop from its linearization over a grid of starts.

    ``error[i, j]`` is ``max_t |x_nl - x_lin| / max_t |x_lin|`` (states weighted by ``scale``) for
    initial tilt ``tilts[i]`` (rad) and offset ``offsets[j]`` (m); ``nan`` where the nonlinear loop
    diverged.
    """

    tilts: np.ndarray
    offsets: np.ndarray
    error: np.ndarray
    saturated: np.ndarray  #: the nonlinear loop hit an actuator limit

    def largest_tilt_within(self, tolerance: float = 0.1, offset_index: int = 0) -> float:
        """Largest initial tilt (rad) below which the relative error stays under ``tolerance``."""
        ok = np.nan_to_num(self.error[:, offset_index], nan=np.inf) <= tolerance
        bad = np.nonzero(~ok)[0]
        return float(self.tilts[bad[0] - 1]) if bad.size and bad[0] > 0 else (
            float(self.tilts[-1]) if not bad.size else 0.0)


class _Gain:
    """``u = u_ref - K (x - x_ref)``: the one law both loops of :func:`validity_map` fly (analysis does not
    depend on ``hoverlab.control``)."""

    def __init__(self, K, x_ref, u_ref):
        self.K, self.x_ref, self.u_ref = K, x_ref, u_ref

    def __call__(self, t, x):
        return self.u_ref - (np.asarray(x) - self.x_ref) @ self.K.T


def validity_map(model: Model, controller_gain: np.ndarray, tilts, offsets, T: float = 3.0, dt: float = 1e-3,
                 tilt_index: int = 2, offset_index: int = 0, scale=None) -> ValidityMap:
    """Run the nonlinear model and its hover linearization under the same gain ``u = u* - K dx`` from
    each start (tilt, offset) and measure how far they part. Inputs of the nonlinear loop are clipped
    to the model's limits (the linear model has none), so saturation shows as departure."""
    from ..sim import simulate

    x_eq, u_eq = model.equilibrium()
    A, B = linearize(model, x_eq, u_eq)
    lin = LinearModel(A, B)
    K = as_matrix("controller_gain", controller_gain, (model.nu, model.nx), what=" (inputs x states)")
    w = np.ones(model.nx) if scale is None else as_vector("scale", scale, model.nx, what=" (one per state)")
    if np.any(w <= 0):
        raise HoverlabError(f"scale must be > 0 for every state, got {w}", "scale")
    tilts, offsets = as_vector("tilts", tilts, what=" (rad)"), as_vector("offsets", offsets, what=" (m)")
    tilt_index = integer("tilt_index", tilt_index, low=0, high=model.nx - 1)
    offset_index = integer("offset_index", offset_index, low=0, high=model.nx - 1)
    err = np.full((tilts.size, offsets.size), np.nan)
    sat = np.zeros_like(err, dtype=bool)
    nl_ctrl, lin_ctrl = _Gain(K, x_eq, u_eq), _Gain(K, np.zeros(model.nx), np.zeros(model.nu))
    for i, th in enumerate(tilts):
        for j, off in enumerate(offsets):
            dx0 = np.zeros(model.nx)
            dx0[tilt_index], dx0[offset_index] = th, off
            ref = simulate(lin, dx0, lin_ctrl, T=T, dt=dt, check_stability=False)
            try:
                nl = simulate(model, x_eq + dx0, nl_ctrl, T=T, dt=dt, check_stability=False, divergence_bound=1e4)
            except DivergenceError:
                continue
            diff = np.max(np.linalg.norm((nl.x - x_eq - ref.x) / w, axis=-1))
            size = np.max(np.linalg.norm(ref.x / w, axis=-1))
            err[i, j] = diff / size if size > 0 else 0.0
            commanded = nl_ctrl(0, nl.x[:-1])
            sat[i, j] = bool(np.any(np.abs(commanded - nl.u) > 1e-12))
    return ValidityMap(tilts, offsets, err, sat)
