"""Closed-loop simulation of a model under a controller, with divergence detection."""

from __future__ import annotations

import math
from enum import Enum
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.integrate

from .._validate import (DivergenceError, HoverlabError, InputTypeError, ShapeError, WorkLimitError, as_array,
                         as_matrix, as_vector, choice, describe, integer, scalar)
from ..models import Model
from ..engine._plant import plant_step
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

    @staticmethod
    def _index(kind: str, names: tuple[str, ...], name) -> int:
        if not isinstance(name, str) or name not in names:
            raise HoverlabError(f"{kind} name must be one of {', '.join(map(repr, names))}, got {describe(name)}",
                                "name")
        return names.index(name)

    def state(self, name: str) -> np.ndarray:
        """The time series of one state by name, e.g. ``traj.state("z")``."""
        return self.x[..., self._index("state", self.state_names, name)]

    def input(self, name: str) -> np.ndarray:
        """The time series of one input by name, e.g. ``traj.input("F1")``."""
        return self.u[..., self._index("input", self.input_names, name)]

    @property
    def final(self) -> np.ndarray:
        return self.x[-1]


#: default work limit of the fixed-step simulators: time steps times vehicles
MAX_WORK = 200_000_000
#: largest trajectory the fixed-step simulators will store, bytes
MAX_BYTES = 4 * 2**30


def _check_dt_le_T(dt, T) -> None:
    """A fixed step longer than the whole run would step past ``T``."""
    if float(dt) > float(T):
        raise HoverlabError(f"dt = {float(dt):g} s must be <= T = {float(T):g} s (one step would run past T)", "dt")


def _check_force(model, w, x, from_callable: bool) -> None:
    """``f_ext`` (its first value, for a function) must have one entry per external-force component."""
    n = {"planar_quadrotor": 2, "quadrotor": 3, "double_integrator": 1, "pendulum": 1}.get(model.name)
    if n is None:  # a model that ignores f_ext, or one we do not know
        return
    comps = {2: "Fy, Fz", 3: "Fx, Fy, Fz"}.get(n, "F" if model.name == "double_integrator" else "tau")
    got = np.shape(w)
    if len(got) == 0 or got[-1] != n:
        src = " (its first returned value)" if from_callable else ""
        raise ShapeError(f"f_ext must have {n} entries ({comps}, N){src}, got shape {got}", "f_ext")
    try:
        np.broadcast_shapes(got[:-1], x.shape[:-1])
    except ValueError:
        raise ShapeError(f"f_ext must have one force per vehicle of x0 (batch {x.shape[:-1]}), got shape {got}",
                         "f_ext") from None


def time_grid(T: float, dt: float, t0: float = 0.0) -> np.ndarray:
    """``t0 + k*dt`` for k = 0..K with ``K*dt`` the first multiple of dt reaching ``T`` (no float drift)."""
    dt = scalar("dt", dt, unit="s", low=0.0, low_open=True)
    T = scalar("T", T, unit="s", low=0.0, low_open=True)
    t0 = scalar("t0", t0, unit="s")
    steps = math.ceil(T / dt - 1e-9)
    if steps > 10 * MAX_WORK:
        raise HoverlabError(f"T / dt must be at most {10 * MAX_WORK:.3g} steps, got T = {T:g} s / dt = {dt:g} s = "
                            f"{steps:.3g} steps; shorten T or lengthen dt", "T")
    return t0 + dt * np.arange(steps + 1)


def _check_work(steps: int, batch: int, nx: int, max_steps: int | None) -> None:
    limit = MAX_WORK if max_steps is None else integer("max_steps", max_steps, low=1)
    work = steps * max(batch, 1)
    if work > limit:
        raise HoverlabError(f"T / dt times the batch size must be at most max_steps = {limit:.3g} steps, got "
                            f"{steps} steps x {batch} vehicles = {work:.3g}; shorten T, lengthen dt, or raise "
                            f"max_steps", "T")
    size = (steps + 1) * max(batch, 1) * nx * 8
    if size > MAX_BYTES:
        raise HoverlabError(f"the trajectory would need {size / 2**30:.1f} GiB (at most {MAX_BYTES / 2**30:.0f} "
                            f"GiB); shorten T or lengthen dt", "T")


def _as_controller(controller, name: str, size: int, form: str) -> Controller | None:
    if controller is None:
        return None
    if not callable(controller):
        u_const = as_vector(name, controller, size, what=f" (a function {form} or a constant)", batched=True)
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
             check_stability: bool = True, max_steps: int | None = None) -> Trajectory:
    """Integrate ``model`` from ``x0`` for ``T`` seconds with fixed step ``dt`` (s).

    ``controller(t, x) -> u`` is called every ``control_dt`` (a multiple of ``dt``, default ``dt``) and
    its output held in between (zero-order hold); a constant array or ``None`` (the model's
    equilibrium input) also work. With ``clip`` the input is saturated to the model's limits.
    ``f_ext(t, x) -> force`` (or a constant array) is an external force on the plant, N.
    Raises :class:`hoverlab.DivergenceError` when the state becomes non-finite or exceeds
    ``divergence_bound``, and :class:`hoverlab.HoverlabError` before starting when ``T / dt`` times the
    batch size exceeds ``max_steps`` (default :data:`MAX_WORK`).

    With ``check_stability`` (and the controller updated every step), the closed loop is linearized
    first and its modes checked against the method's stability region, for any controller: a
    :class:`~hoverlab.control.StateFeedback` at its reference, any other callable numerically (central
    differences of ``x -> f(x, controller(0, x))`` at ``x0`` and at the model's equilibrium; a
    controller with a ``reset()`` method is reset before every probe and after). A mode outside the
    region warns :class:`~hoverlab.sim.StepStabilityWarning` with the largest stable ``dt`` of every
    method (see :func:`~hoverlab.sim.check_step_stability`).
    """
    if not isinstance(model, Model):
        raise InputTypeError(f"model must be a hoverlab model (hoverlab.models), got {describe(model)}", "model")
    method = choice("method", method, Method)
    x = model.check_state(x0).astype(float).copy()
    t = time_grid(T, dt)
    _check_dt_le_T(dt, T)
    divergence_bound = scalar("divergence_bound", divergence_bound, low=0.0, low_open=True, allow_inf=True)
    _check_work(len(t) - 1, int(np.prod(x.shape[:-1])), model.nx, max_steps)
    hold = 1
    if control_dt is not None:
        control_dt = scalar("control_dt", control_dt, unit="s", low=0.0, low_open=True)
        hold = round(control_dt / dt)
        if hold < 1 or abs(hold * dt - control_dt) > 1e-9 * control_dt:
            raise HoverlabError(f"control_dt must be a whole multiple of dt = {dt:g} s, got {control_dt:g} s",
                                "control_dt")
    if controller is None:
        controller = np.broadcast_to(model.equilibrium()[1], x.shape[:-1] + (model.nu,))
    ctrl = _as_controller(controller, "controller", model.nu, "u(t, x)")
    force = None if f_ext is None else (f_ext if callable(f_ext) else
                                        (lambda t, x, w=as_array("f_ext", f_ext, what=" (N)"): w))
    if force is not None and not callable(f_ext):
        _check_force(model, force(t[0], x), x, False)
    if check_stability and hold == 1:
        _check_closed_loop(model, controller, ctrl, x, dt, method, clip)
    xs = np.empty((len(t),) + x.shape)
    us = np.empty((len(t) - 1,) + x.shape[:-1] + (model.nu,))
    xs[0] = x
    u = None
    for k in range(len(t) - 1):
        if k % hold == 0:
            u = np.asarray(ctrl(t[k], x), float)
            if u.shape[-1:] != (model.nu,):
                raise ShapeError(f"controller must return {model.nu} inputs ({', '.join(model.input.names)}), "
                                 f"got shape {u.shape}", "controller")
            if not np.all(np.isfinite(u)):
                raise DivergenceError(f"controller returned a non-finite input {u} at t = {t[k]:.4g} s", t[k], x)
            if clip:
                u = model.clip_input(u)
            try:
                u = np.broadcast_to(u, x.shape[:-1] + (model.nu,))
            except ValueError:
                raise ShapeError(f"controller must return inputs of shape {x.shape[:-1] + (model.nu,)} (one per "
                                 f"vehicle of x0), got {u.shape}", "controller") from None
        w = None if force is None else np.asarray(force(t[k], x), float)
        if k == 0 and w is not None and callable(f_ext):
            _check_force(model, w, x, True)
        if w is not None and not np.all(np.isfinite(w)):
            raise DivergenceError(f"f_ext returned a non-finite force {w} at t = {t[k]:.4g} s", t[k], x)
        x_next = plant_step(model, x, u, w, dt, method)  # the engine's compiled step for the quadrotors
        x = x_next if x_next is not None else model.project(step(method, lambda z: model.f(z, u, w), x, dt,
                                                                 model.velocity_mask))
        _check_finite(x, t[k + 1], divergence_bound)
        xs[k + 1] = x
        us[k] = u
    return Trajectory(t, xs, us, model.state.names, model.input.names,
                      {"method": method.value, "dt": dt, "control_dt": hold * dt})


def _probe_jacobian(model, ctrl, x, clip, reset):
    """Central-difference Jacobian of ``x -> f(x, ctrl(0, x))`` at every vehicle of ``x`` (..., nx)."""
    def g(z):
        if reset is not None:
            reset()
        u = np.asarray(ctrl(0.0, z), float)
        u = model.clip_input(u) if clip else u
        return model.f(z, np.broadcast_to(u, z.shape[:-1] + (model.nu,)))

    n = model.nx
    h = 1e-6 * np.maximum(1.0, np.abs(x))
    J = np.empty(x.shape + (n,))
    for i in range(n):
        e = np.zeros(n)
        e[i] = 1.0
        hi = h[..., i:i + 1]
        J[..., i] = (g(x + hi * e) - g(x - hi * e)) / (2 * hi)
    return J.reshape(-1, n, n)


def _check_closed_loop(model, controller, ctrl, x0, dt, method, clip):
    """Warn when the linearized closed loop has a mode outside ``method``'s stability region at ``dt``."""
    from ..models import linearize

    mats = []
    K = getattr(controller, "K", None)
    if K is not None and np.shape(K) == (model.nu, model.nx):
        try:
            A, B = linearize(model, getattr(controller, "x_ref", None), getattr(controller, "u_ref", None))
            mats.append((A - B @ np.asarray(K, float))[None])
        except Exception:  # a model with no natural equilibrium, a batched reference: probe numerically below
            pass
    if not mats:
        reset = getattr(controller, "reset", None)
        reset = reset if callable(reset) else None
        points = [x0.reshape(-1, model.nx)[:16]]
        try:
            x_eq = np.asarray(model.equilibrium()[0], float)
            if x_eq.shape == (model.nx,):
                points.append(x_eq[None])
        except Exception:  # no natural equilibrium
            pass
        try:
            with np.errstate(all="ignore"):
                for p in points:
                    mats.append(_probe_jacobian(model, ctrl, p, clip, reset))
        except Exception:  # the controller cannot be probed; the run itself will report what is wrong
            return
        finally:
            if reset is not None:
                reset()
    A = np.concatenate(mats)
    A = A[np.all(np.isfinite(A), axis=(1, 2))]
    if len(A):
        check_step_stability(A, dt, method, velocity_mask=model.velocity_mask, stacklevel=4)


def simulate_linear(model, x0, K, T: float, dt: float, divergence_bound: float = 1e6,
                    max_steps: int | None = None) -> Trajectory:
    """Exact response of the linear closed loop ``x_dot = (A - B K) x``, ``u = -K x`` on ``t0 + k dt``;
    the continuous input is recorded at every sample (``len(u) == len(t)``).

    For an autonomous linear system the matrix exponential is exact at any step, so this is the
    reference against which integrators and sampled controllers are judged. ``K`` must be ``nu x nx``
    and finite; a closed loop that grows past ``divergence_bound`` raises
    :class:`hoverlab.DivergenceError` at the first sample beyond it.
    """
    import scipy.linalg

    if not (hasattr(model, "A") and hasattr(model, "B")):
        raise InputTypeError(f"model must be a hoverlab.models.LinearModel (with A and B), got {describe(model)}; "
                             f"use LinearModel(*linearize(model)) for a nonlinear plant", "model")
    A, B = np.asarray(model.A, float), np.asarray(model.B, float)
    n, m = B.shape
    K = as_matrix("K", K, (m, n), what=" (inputs x states)")
    Acl = A - B @ K
    x = model.check_state(x0).astype(float)
    t = time_grid(T, dt)
    divergence_bound = scalar("divergence_bound", divergence_bound, low=0.0, low_open=True, allow_inf=True)
    _check_work(len(t) - 1, int(np.prod(x.shape[:-1])), n, max_steps)
    phi = scipy.linalg.expm(Acl * dt)
    xs = np.empty((len(t),) + x.shape)
    xs[0] = x
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(1, len(t)):
            xs[k] = xs[k - 1] @ phi.T
        # one check over the whole run: the first sample beyond the bound (or not finite) is reported
        inside = np.abs(xs.reshape(len(t), -1)) <= divergence_bound  # False for NaN too
        if not inside.all():
            k = int(np.argmin(inside.all(axis=1)))
            _check_finite(xs[k], t[k], divergence_bound)
        us = -(xs @ K.T)
    return Trajectory(t, xs, us, model.state.names, model.input.names, {"method": "expm", "dt": dt})


class AdaptiveMethod(str, Enum):
    """SciPy ``solve_ivp`` methods: explicit RK45/DOP853, stiff Radau/BDF, and LSODA (switches)."""

    RK45 = "RK45"
    DOP853 = "DOP853"
    RADAU = "Radau"
    BDF = "BDF"
    LSODA = "LSODA"


class _TooMuchWork(Exception):
    def __init__(self, t, x):
        self.t, self.x = t, x


def simulate_adaptive(model: Model, x0, controller=None, T: float = 1.0, t_eval=None,
                      method: AdaptiveMethod | str = "RK45", rtol: float = 1e-9, atol: float = 1e-12,
                      clip: bool = True, divergence_bound: float = 1e6, max_nfev: int = 500_000) -> Trajectory:
    """Reference solution with SciPy's adaptive ``solve_ivp`` (``Radau``/``BDF`` for stiff loops).

    The controller is evaluated continuously, so it must be a memoryless ``u(t, x)``. Returns the
    solution on ``t_eval`` (default 1001 points over ``[0, T]``, else increasing times in ``[0, T]``, s);
    ``u`` holds the input at those points. A terminal event stops the solver when a state leaves
    ``[-divergence_bound, divergence_bound]`` (raising :class:`hoverlab.DivergenceError` with the time and
    state), and more than ``max_nfev`` right-hand-side evaluations raise :class:`hoverlab.WorkLimitError`
    (a stiff loop on an explicit method, or a finite-time blow-up).
    """
    if not isinstance(model, Model):
        raise InputTypeError(f"model must be a hoverlab model (hoverlab.models), got {describe(model)}", "model")
    method = choice("method", method, AdaptiveMethod)
    x0 = model.check_state(x0, "x0")
    if x0.ndim != 1:
        raise ShapeError(f"x0 must be a single state of shape ({model.nx},) for simulate_adaptive, got a batch of "
                         f"shape {x0.shape}; loop over the vehicles or use simulate", "x0")
    T = scalar("T", T, unit="s", low=0.0, low_open=True)
    rtol = scalar("rtol", rtol, low=0.0, low_open=True)
    atol = scalar("atol", atol, low=0.0, low_open=True)
    divergence_bound = scalar("divergence_bound", divergence_bound, low=0.0, low_open=True)
    max_nfev = integer("max_nfev", max_nfev, low=1)
    if controller is None:
        controller = model.equilibrium()[1]
    ctrl = _as_controller(controller, "controller", model.nu, "u(t, x)")
    if t_eval is None:
        t_eval = np.linspace(0.0, T, 1001)
    else:
        t_eval = as_vector("t_eval", t_eval, what=" (times in s)")
        if np.any(np.diff(t_eval) <= 0) or t_eval[0] < 0 or t_eval[-1] > T * (1 + 1e-12):
            raise HoverlabError(f"t_eval must be strictly increasing times in [0, T = {T:g}] s, got "
                                f"{describe(t_eval)}", "t_eval")
    nfev = [0]

    def input_at(t, x):
        u = np.asarray(ctrl(t, x), float)
        if u.shape != (model.nu,):
            raise ShapeError(f"controller must return {model.nu} inputs ({', '.join(model.input.names)}), got shape "
                             f"{u.shape}", "controller")
        if not np.all(np.isfinite(u)):
            raise DivergenceError(f"controller returned a non-finite input {u} at t = {t:.4g} s", float(t), x)
        return model.clip_input(u) if clip else u

    def rhs(t, x):
        nfev[0] += 1
        if nfev[0] > max_nfev:
            raise _TooMuchWork(float(t), np.array(x))
        with np.errstate(over="ignore", invalid="ignore"):
            dx = model.f(x, input_at(t, x))
        return np.where(np.isfinite(dx), dx, np.sign(np.nan_to_num(dx, nan=1.0)) * 1e300)

    def escaped(t, x):
        return divergence_bound - np.max(np.abs(x)) if np.all(np.isfinite(x)) else -1.0

    escaped.terminal = True
    escaped.direction = -1
    try:
        sol = scipy.integrate.solve_ivp(rhs, (0.0, float(t_eval[-1])), x0, method=method.value, t_eval=t_eval,
                                        rtol=rtol, atol=atol, events=escaped)
    except _TooMuchWork as stop:
        raise WorkLimitError(f"simulate_adaptive ({method.value}) needed more than max_nfev = {max_nfev} evaluations "
                             f"of f by t = {stop.t:.4g} s of T = {T:g} s: the loop is stiff (try method='Radau' or "
                             f"'BDF') or blows up in finite time (check the controller); raise max_nfev to go on",
                             stop.t, stop.x) from None
    if sol.status == 1 and sol.t_events[0].size:
        te, xe = float(sol.t_events[0][0]), sol.y_events[0][0]
        raise DivergenceError(f"simulation diverged at t = {te:.4g} s: state "
                              f"{np.array2string(np.asarray(xe), precision=4)} left |x| <= {divergence_bound:g}. "
                              f"Check the controller's gains and the actuator limits.", te, np.array(xe))
    if not sol.success:
        raise DivergenceError(f"solve_ivp ({method.value}) failed: {sol.message}", float(sol.t[-1]), sol.y[:, -1])
    xs = sol.y.T
    if not np.all(np.isfinite(xs)) or np.max(np.abs(xs)) > divergence_bound:
        k = int(np.argmax(~np.all(np.isfinite(xs) & (np.abs(xs) <= divergence_bound), axis=-1)))
        _check_finite(xs[k], float(sol.t[k]), divergence_bound)
    us = np.array([input_at(tk, xk) for tk, xk in zip(sol.t[:-1], xs[:-1])]).reshape(len(sol.t) - 1, model.nu)
    return Trajectory(sol.t, xs, us, model.state.names, model.input.names,
                      {"method": method.value, "nfev": sol.nfev})
