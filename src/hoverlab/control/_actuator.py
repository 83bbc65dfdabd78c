"""Can the motors deliver what a gain asks for?  Worst-case input over a box of states."""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .._validate import HoverlabError, ShapeError, as_array, as_matrix, as_vector, describe


class ActuatorLimitWarning(UserWarning):
    """A gain asks for more input than the actuators can give over the states considered."""


@dataclass(frozen=True)
class ActuatorDemand:
    """Worst-case input a linear gain asks for when ``|x_i| <= x_max_i``."""

    input_names: tuple[str, ...]
    demand: np.ndarray  #: largest |K dx| per input, in the input's unit
    headroom: np.ndarray  #: min(u_max - u_ref, u_ref - u_min) per input
    ratio: np.ndarray  #: demand / headroom (> 1: the motors saturate)
    worst_state: np.ndarray  #: the corner of the box that asks the most of each input

    @property
    def feasible(self) -> bool:
        return bool(np.all(self.ratio <= 1.0))

    def message(self) -> str:
        j = int(np.argmax(self.ratio))
        return (f"the gain asks for up to {self.demand[j]:.4g} on {self.input_names[j]} but only {self.headroom[j]:.4g} "
                f"is available from the operating point ({self.ratio[j]:.3g}x the actuator's range). Lower Q or "
                f"raise R for that input (Bryson's rule with u_max = the headroom), or shrink the region x_max.")

    def as_dict(self):
        return {"inputs": list(self.input_names), "demand": self.demand.tolist(), "headroom": self.headroom.tolist(),
                "ratio": self.ratio.tolist(), "feasible": self.feasible}


def actuator_demand(K, x_max, u_ref, u_min, u_max, input_names=None, warn: bool = True) -> ActuatorDemand:
    """Largest input deviation ``|K dx|`` over the box ``|dx_i| <= x_max_i`` against the limits.

    The maximum of a linear function over a box sits at a corner: ``sum_i |K_ji| x_max_i``. With
    ``warn`` an :class:`ActuatorLimitWarning` says which input saturates and by how much.
    """
    K = as_matrix("K", K, what=" (inputs x states)")
    m, n = K.shape
    x_max = as_vector("x_max", x_max, what=" (one bound per state, columns of K)")
    if x_max.shape[-1] != n:
        if K.shape[0] == x_max.shape[-1]:
            raise ShapeError(f"K must be inputs x states ({K.shape[1]}x{K.shape[0]} for {x_max.shape[-1]} states in "
                             f"x_max), got {m}x{n}; pass K, not K.T", "K")
        raise ShapeError(f"x_max must have {n} entries (columns of K), got shape {x_max.shape}", "x_max")
    if np.any(x_max < 0):
        raise HoverlabError(f"x_max must be >= 0, got {x_max}", "x_max")
    vals = []
    for name, v in (("u_ref", u_ref), ("u_min", u_min), ("u_max", u_max)):
        arr = as_array(name, v, what=" (N)", finite=name == "u_ref")
        if np.any(np.isnan(arr)):
            raise HoverlabError(f"{name} must not contain NaN, got {describe(arr)}", name)
        try:
            vals.append(np.broadcast_to(arr, (m,)))
        except ValueError:
            raise ShapeError(f"{name} must be a number or have {m} entries (rows of K), got shape {arr.shape}",
                             name) from None
    u_ref, u_min, u_max = vals
    if np.any(u_min > u_max):
        j = int(np.argmax(u_min > u_max))
        raise HoverlabError(f"u_min must be below u_max, got u_min = {u_min[j]:g} > u_max = {u_max[j]:g} (input "
                            f"{j})", "u_min")
    if input_names is not None:
        if isinstance(input_names, str) or len(input_names) != m:
            raise ShapeError(f"input_names must have {m} entries (rows of K), got {describe(input_names)}",
                             "input_names")
    demand = np.abs(K) @ x_max
    headroom = np.minimum(u_max - u_ref, u_ref - u_min)
    if np.any(headroom < 0):
        raise HoverlabError(f"u_ref {u_ref} lies outside the limits [{u_min}, {u_max}]", "u_ref")
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(headroom > 0, demand / headroom, np.where(demand > 0, np.inf, 0.0))
    worst = np.sign(K) * x_max
    names = tuple(input_names) if input_names is not None else tuple(f"u{j}" for j in range(m))
    report = ActuatorDemand(names, demand, headroom, ratio, worst)
    if warn and not report.feasible:
        warnings.warn(report.message(), ActuatorLimitWarning, stacklevel=2)
    return report


def scale_input_weight(A, B, Q, R, x_max, u_ref, u_min, u_max, max_factor: float = 1e8, dt: float | None = None):
    """Smallest scaling ``rho >= 1`` of ``R`` whose LQR gain the actuators can deliver over the box
    ``|x_i| <= x_max_i`` (bisection on log rho). Returns ``(LQRResult, rho, ActuatorDemand)``.
    ``dt`` (s) designs the sampled-data LQR of a digital loop at that period (see :func:`lqr`).

    This is the principled fix when a gain "needs more than the motors have": pay more for input
    until the worst-case demand fits the headroom, instead of clipping and hoping.
    """
    from ._lqr import lqr

    def demand_at(rho):
        res = lqr(A, B, Q, np.asarray(R, float) * rho, dt=dt)
        return res, actuator_demand(res.K, x_max, u_ref, u_min, u_max, warn=False)

    res, rep = demand_at(1.0)
    if rep.feasible:
        return res, 1.0, rep
    lo, hi = 0.0, np.log10(max_factor)
    res_hi, rep_hi = demand_at(10**hi)
    if not rep_hi.feasible:
        raise HoverlabError(f"even R x {max_factor:g} asks too much of the actuators ({rep_hi.message()}); the "
                            f"region x_max is larger than the motors can correct linearly")
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        res_mid, rep_mid = demand_at(10**mid)
        if rep_mid.feasible:
            hi, res_hi, rep_hi = mid, res_mid, rep_mid
        else:
            lo = mid
    return res_hi, float(10**hi), rep_hi
