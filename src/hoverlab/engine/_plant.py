"""One integrator step of a quadrotor model through the compiled kernels, for the generic simulators.

``hoverlab.stack.FlightLoop`` and ``hoverlab.sim.simulate`` integrate any :class:`~hoverlab.models.Model`
through its ``f``; for the planar and 3D quadrotors (real states, fixed-step methods) they take this path
instead, which runs the same definition of the dynamics compiled (``None`` means: use the generic path).
"""

from __future__ import annotations

import numpy as np

from ._integrate import METHOD_CODE
from ._jit import ENABLED
from ._kernels import COMPILED

_FIELDS = {"planar_quadrotor": ("mass", "inertia", "arm", "gravity"),
           "quadrotor": ("mass", "ixx", "iyy", "izz", "arm", "torque_per_thrust", "gravity")}
_NX = {"planar_quadrotor": 6, "quadrotor": 13}
_NW = {"planar_quadrotor": 2, "quadrotor": 3}


def plant_step(model, x, u, f_ext, dt: float, method: str):
    """``x`` advanced by ``dt`` (s) under rotor thrusts ``u`` and world force ``f_ext`` (N), or ``None``."""
    name = getattr(model, "name", None)
    if not ENABLED or name not in _FIELDS or np.iscomplexobj(x):
        return None
    nx = _NX[name]
    x = np.asarray(x, float)
    batch = x.shape[:-1]
    X = np.ascontiguousarray(x.reshape(-1, nx))
    n = X.shape[0]
    try:
        U = np.ascontiguousarray(np.broadcast_to(np.asarray(u, float), batch + (model.nu,)).reshape(n, model.nu))
        W = (np.zeros((n, _NW[name])) if f_ext is None else np.ascontiguousarray(
            np.broadcast_to(np.asarray(f_ext, float), batch + (_NW[name],)).reshape(n, _NW[name])))
        p = model.params
        P = np.ascontiguousarray(np.stack([np.broadcast_to(np.asarray(getattr(p, f), float), batch).reshape(n)
                                           for f in _FIELDS[name]], axis=1))
    except ValueError:
        return None  # shapes the generic path will explain
    out = np.empty_like(X)
    kern = COMPILED["_planar_plant" if nx == 6 else "_quad_plant"]
    kern(X, U, W, P, METHOD_CODE[getattr(method, "value", method)], float(dt), out)
    return out.reshape(x.shape)
