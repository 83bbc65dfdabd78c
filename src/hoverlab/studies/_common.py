"""What the studies share: batched closed-loop flights of one inner controller, costs, claims, figures."""

from __future__ import annotations

import pathlib

import numpy as np

from ..control import Actuator, bryson
from ..models import PlanarQuadrotor, Quadrotor
from ..sensing import PerfectEstimator
from ..stack import FlightLoop
from ..stack._planning import Waypoints

#: Bryson maxima of the error state (planar [y, z, theta, vy, vz, omega]; 3D [p, v, r, w]), SI units
X_MAX_PLANAR = np.array([0.5, 0.5, 0.3, 1.0, 1.0, 3.0])
X_MAX_3D = np.array([0.5] * 3 + [1.0] * 3 + [0.3, 0.3, 0.5] + [3.0] * 3)


def bryson_weights(model):
    """Bryson ``Q, R`` on the error state and the rotor thrusts (headroom about hover), per second."""
    x_eq, u_eq = model.equilibrium()
    x_max = X_MAX_3D if isinstance(model, Quadrotor) else X_MAX_PLANAR
    return bryson(x_max, np.minimum(model.u_max - u_eq, u_eq - model.u_min))


def error_of(model, x):
    """Error state about hover at the origin (planar: ``x``, theta wrapped; 3D: the 12-D error state)."""
    if isinstance(model, Quadrotor):
        return model.to_error_state(x)
    e = np.array(x, float)
    e[..., 2] = (e[..., 2] + np.pi) % (2 * np.pi) - np.pi
    return e


def tilt_of(model, x):
    """Tilt of the thrust axis from the vertical, rad."""
    if isinstance(model, PlanarQuadrotor):
        return np.abs((x[..., 2] + np.pi) % (2 * np.pi) - np.pi)
    return np.arccos(np.clip(1 - 2 * (x[..., 7] ** 2 + x[..., 8] ** 2), -1.0, 1.0))


def fly(plant, controller, x0, T: float, blocks_before=(), actuator=None, plant_rate_hz: float = 1000.0, seed=0):
    """Fly a batch ``x0`` (``(B, nx)``) with ``controller`` as the inner loop (a block named "attitude" that
    writes ``rotor_cmd``) toward hover at the origin; returns the :class:`~hoverlab.stack.FlightLog`.

    The envelope check of the loop is off (a batch would stop at the first vehicle that flips); judge
    recovery from the log with :func:`recovered`."""
    dim = 3 if isinstance(plant, Quadrotor) else 2
    est = list(blocks_before) or [PerfectEstimator(plant, rate_hz=controller.rate_hz)]
    blocks = est + [Waypoints([(0.0, np.zeros(dim))], rate_hz=controller.rate_hz), controller,
                    actuator if actuator is not None else Actuator(plant, rate_hz=plant_rate_hz)]
    loop = FlightLoop(plant, blocks, plant_rate_hz=plant_rate_hz, max_tilt=None, divergence_bound=1e6)
    return loop.run(np.asarray(x0, float), T, seed=seed)


def recovered(model, log, pos_tol: float = 0.1, tilt_tol: float = 0.1, floor: float = 1.0) -> np.ndarray:
    """Per vehicle: back within ``pos_tol`` (m) of the target and ``tilt_tol`` (rad) of level at the end, and
    never more than ``floor`` (m) below the target height (the ground under a hover at 1 m)."""
    _, xs = log["x"]
    e = error_of(model, xs[-1])
    k = 3 if isinstance(model, Quadrotor) else 2
    z = xs[..., k - 1]
    return (np.linalg.norm(e[..., :k], axis=-1) < pos_tol) & (tilt_of(model, xs[-1]) < tilt_tol) & \
        (np.min(z, axis=0) > -floor) & np.all(np.isfinite(xs[-1]), axis=-1)


def cost(model, log, Q, R) -> np.ndarray:
    """``integral(e'Qe + du'R du) dt`` per vehicle (trapezoid on the plant ticks), ``du`` about hover."""
    t, xs = log["x"]
    _, us = log["u"]
    _, u_eq = model.equilibrium()
    e = error_of(model, xs)
    n = min(len(us), len(xs))
    rate = np.einsum("...i,ij,...j->...", e[:n], Q, e[:n]) + \
        np.einsum("...i,ij,...j->...", us[:n] - u_eq, R, us[:n] - u_eq)
    return np.trapezoid(rate, t[:n], axis=0)


def peak_command_ratio(model, log) -> np.ndarray:
    """Largest commanded rotor thrust over the limit ``f_max``, per vehicle (> 1: the command saturated)."""
    _, cmd = log["rotor_cmd"]
    return np.max(cmd, axis=(0, -1)) / float(np.max(model.u_max))


def claim(lecture: int, seed_says: str, measured: str, verdict: str, why: str = "") -> dict:
    """A claim row shaped like the tour's (``hoverlab.lectures`` ``Claim.as_dict``)."""
    if verdict not in ("holds", "partly", "fails"):
        raise ValueError(f"verdict must be holds, partly or fails, got {verdict!r}")
    return {"lecture": lecture, "seed_says": seed_says, "measured": measured, "verdict": verdict, "why": why}


def pyplot():
    """matplotlib's pyplot on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path
