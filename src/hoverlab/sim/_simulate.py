"""Closed-loop simulation of a model under a controller, with divergence detection."""

from __future__ import annotations

import math
from enum import Enum
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.integrate

from .._validate import DivergenceError, HoverlabError, choice, positive
from ..models import Model
from ._integrators import Method, step
from ._stability_region import check_step_stability

Controller = Callable[[float, np.ndarray], np.ndarray]


@dataclass
class Trajectory:
    """A simulated run: ``t`` (s) of shape ``(K+1,)``, ``x`` of shape ``(K+1, ..., nx)`` and the input
    ``u`` applied on each interval, shape ``(K, ..., nu)``."""

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    info: dict = field(default_factory=dict)

    def state(self, name: str) -> np.ndarray:
        """The time series of one state by name, e.g. ``traj.state("z")``."""
        return self.x[..., self.state_names.index(name)]

    def input(self, name: str) -> np.ndarray:
        return self.u[..., self.input_names.index(name)]

    @property
    def final(self) -> np.ndarray:
        return self.x[-1]


def time_grid(T: float, dt: float, t0: float = 0.0) -> np.ndarray:
    """``t0 + k*dt`` for k = 0..K with ``K*dt`` the first multiple of dt reaching ``T`` (no float drift)."""
    positive("dt", dt, unit="s")
    positive("T", T, unit="s")
    steps = math.ceil(T / dt - 1e-9)
    return t0 + dt * np.arange(steps + 1)


def _as_controller(controller) -> Controller:
    if controller is None:
        return None
    if not callable(controller):
        u_const = np.asarray(controller, float)
        return lambda t, x: u_const
    return controller


def _check_finite(x, t, bound, name="state"):
    if not np.all(np.isfinite(x)) or np.max(np.abs(x)) > bound:
        bad = ~np.all(np.isfinite(x) & (np.abs(x) <= bound), axis=-1)
        where = f" (batch entries {np.argwhere(bad).ravel()[:5].tolist()})" if np.ndim(bad) else ""
        first = np.array2string(np.asarray(x).reshape(-1, x.shape[-1])[0], precision=4)
        raise DivergenceError(f"simulation diverged at t = {t:.4g} s{where}: {name} {first} "
                              f"is not finite or exceeds {bound:g}. Check the controller's gains, the step dt "
                              f"(see hoverlab.sim.check_step_stability) and the actuator limits.", t, np.array(x))


def simulate(model: Model, x0, controller=None, T: float = 1.0, dt: float = 1e-3, method: Method | str = "rk4",
             control_dt: float | None = None, clip: bool = True, f_ext=None, divergence_bound: float = 1e6,
             check_stability: bool = True) -> Trajectory:
    """Integrate ``model`` from ``x0`` for ``T`` seconds with fixed step ``dt`` (s).

    ``controller(t, x) -> u`` is called every ``control_dt`` (a multiple of ``dt``, default ``dt``) and
    its output held in between (zero-order hold); a constant array or ``None`` (the model's
    equilibrium input) also work. With ``clip`` the input is saturated to the model's limits.
    ``f_ext(t, x) -> force`` (or a constant array) is an external force on the plant, N.
    Raises :class:`hoverlab.DivergenceError` when the state becomes non-finite or exceeds
    ``divergence_bound``. When the controller has a gain ``K`` (with ``x_ref``/``u_ref``), the linearized
    closed loop is checked against the method's stability region first.
    """
    method = choice("method", method, Method)
    x = model.check_state(x0).astype(float).copy()
    t = time_grid(T, dt)
    hold = 1
    if control_dt is not None:
        positive("control_dt", control_dt, unit="s")
        hold = round(control_dt / dt)
        if hold < 1 or abs(hold * dt - control_dt) > 1e-9 * control_dt:
            raise HoverlabError(f"control_dt must be a whole multiple of dt = {dt:g} s, got {control_dt:g} s")
    if controller is None:
        controller = np.broadcast_to(model.equilibrium()[1], x.shape[:-1] + (model.nu,))
    ctrl = _as_controller(controller)
    force = _as_controller(f_ext)
    if check_stability and method is not Method.SEMI_IMPLICIT and hasattr(controller, "K") and hold == 1:
        _check_linear_feedback(model, controller, dt, method)
    xs = np.empty((len(t),) + x.shape)
    us = np.empty((len(t) - 1,) + x.shape[:-1] + (model.nu,))
    xs[0] = x
    u = None
    for k in range(len(t) - 1):
        if k % hold == 0:
            u = np.asarray(ctrl(t[k], x), float)
            if u.shape[-1:] != (model.nu,):
                raise HoverlabError(f"controller must return {model.nu} inputs ({', '.join(model.input.names)}), "
                                    f"got shape {u.shape}")
            if not np.all(np.isfinite(u)):
                raise DivergenceError(f"controller returned a non-finite input {u} at t = {t[k]:.4g} s", t[k], x)
            if clip:
                u = model.clip_input(u)
            u = np.broadcast_to(u, x.shape[:-1] + (model.nu,))
        w = None if force is None else np.asarray(force(t[k], x), float)
        x = model.project(step(method, lambda z: model.f(z, u, w), x, dt, model.velocity_mask))
        _check_finite(x, t[k + 1], divergence_bound)
        xs[k + 1] = x
        us[k] = u
    return Trajectory(t, xs, us, model.state.names, model.input.names,
                      {"method": method.value, "dt": dt, "control_dt": hold * dt})


def _check_linear_feedback(model, controller, dt, method):
    from ..models import linearize

    K = np.asarray(controller.K, float)
    if K.ndim != 2 or K.shape != (model.nu, model.nx):
        return
    x_ref = getattr(controller, "x_ref", None)
    u_ref = getattr(controller, "u_ref", None)
    try:
        A, B = linearize(model, x_ref, u_ref)
    except Exception:  # a model with no natural equilibrium: nothing to check
        return
    check_step_stability(A - B @ K, dt, method)


def simulate_linear(model, x0, K, T: float, dt: float) -> Trajectory:
    """Exact response of the linear closed loop ``x_dot = (A - B K) x``, ``u = -K x`` on ``t0 + k dt``;
    the continuous input is recorded at every sample (``len(u) == len(t)``).

    For an autonomous linear system the matrix exponential is exact at any step, so this is the
    reference against which integrators and sampled controllers are judged.
    """
    import scipy.linalg

    K = np.asarray(K, float)
    Acl = model.A - model.B @ K
    x = model.check_state(x0).astype(float)
    t = time_grid(T, dt)
    phi = scipy.linalg.expm(Acl * dt)
    xs = np.empty((len(t),) + x.shape)
    xs[0] = x
    for k in range(1, len(t)):
        xs[k] = xs[k - 1] @ phi.T
    us = -(xs @ K.T)
    return Trajectory(t, xs, us, model.state.names, model.input.names, {"method": "expm", "dt": dt})


class AdaptiveMethod(str, Enum):
    """SciPy ``solve_ivp`` methods: explicit RK45/DOP853, stiff Radau/BDF, and LSODA (switches)."""

    RK45 = "RK45"
    DOP853 = "DOP853"
    RADAU = "Radau"
    BDF = "BDF"
    LSODA = "LSODA"


def simulate_adaptive(model: Model, x0, controller=None, T: float = 1.0, t_eval=None,
                      method: AdaptiveMethod | str = "RK45", rtol: float = 1e-9, atol: float = 1e-12,
                      clip: bool = True) -> Trajectory:
    """Reference solution with SciPy's adaptive ``solve_ivp`` (``Radau``/``BDF`` for stiff loops).

    The controller is evaluated continuously, so it must be a memoryless ``u(t, x)``. Returns the
    solution on ``t_eval`` (default 1001 points over ``[0, T]``); ``u`` holds the input at those points.
    """
    method = choice("method", method, AdaptiveMethod)
    x0 = model.check_state(x0, "x0")
    if x0.ndim != 1:
        raise HoverlabError("simulate_adaptive takes a single state x0 of shape (nx,), not a batch")
    positive("T", T, unit="s")
    if controller is None:
        controller = model.equilibrium()[1]
    ctrl = _as_controller(controller)

    def input_at(t, x):
        u = np.asarray(ctrl(t, x), float)
        return model.clip_input(u) if clip else u

    def rhs(t, x):
        return model.f(x, input_at(t, x))

    t_eval = np.linspace(0.0, T, 1001) if t_eval is None else np.asarray(t_eval, float)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, float(t_eval[-1])), x0, method=method.value, t_eval=t_eval,
                                    rtol=rtol, atol=atol)
    if not sol.success:
        raise DivergenceError(f"solve_ivp ({method.value}) failed: {sol.message}", float(sol.t[-1]), sol.y[:, -1])
    xs = sol.y.T
    us = np.array([input_at(tk, xk) for tk, xk in zip(sol.t[:-1], xs[:-1])]).reshape(len(sol.t) - 1, model.nu)
    return Trajectory(sol.t, xs, us, model.state.names, model.input.names,
                      {"method": method.value, "nfev": sol.nfev})
